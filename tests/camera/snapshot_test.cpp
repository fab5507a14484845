#include "armlab/camera/snapshot.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "support/property.hpp"

namespace armlab::camera {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("armlab_snapshot_test_" + name);
  fs::remove_all(dir);
  return dir;
}

Snapshot random_snapshot(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Snapshot s;
  s.frame.allocate(Intrinsics{64, 48, 60.25, 61.5, 31.7, 23.9,
                              Distortion{0.0625, -0.21, 0.00125, -0.0007, 0.043}});
  cv::RNG cvrng(seed);
  cvrng.fill(s.frame.color_bgr, cv::RNG::UNIFORM, 0, 256);
  cvrng.fill(s.frame.depth_mm, cv::RNG::UNIFORM, 0, 65536);
  s.frame.time = TimePoint{1234567890123};
  s.frame.sequence = 17;
  s.truth.scene = "config/sim/pick_sort_1.yaml";
  s.truth.seed = seed;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_pose = [&] {
    const Eigen::Quaterniond q(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized());
    return make_transform(q.toRotationMatrix(), Vec3(u(rng), u(rng), u(rng)));
  };
  s.truth.T_world_camera = random_pose();
  s.truth.blocks.push_back(BlockTruth{"block0", "red", 0.038, random_pose()});
  s.truth.blocks.push_back(BlockTruth{"block1", "violet", 0.025, random_pose()});
  return s;
}

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(Snapshot, RoundTripsImagesIntrinsicsAndTruthExactly) {
  const auto seed = armlab::testing::property_seed();
  const Snapshot s = random_snapshot(seed);
  const fs::path dir = fresh_dir("roundtrip");
  ASSERT_TRUE(write_snapshot(dir, s).ok());
  EXPECT_TRUE(fs::exists(dir / "color.png"));
  EXPECT_TRUE(fs::exists(dir / "depth.png"));
  EXPECT_TRUE(fs::exists(dir / "intrinsics.yaml"));
  EXPECT_TRUE(fs::exists(dir / "truth.json"));

  auto r = read_snapshot(dir);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(same_image(r->frame.color_bgr, s.frame.color_bgr));
  EXPECT_TRUE(same_image(r->frame.depth_mm, s.frame.depth_mm));
  EXPECT_EQ(r->frame.intrinsics.width_px, 64);
  EXPECT_EQ(r->frame.intrinsics.height_px, 48);
  EXPECT_DOUBLE_EQ(r->frame.intrinsics.fx_px, 60.25);
  EXPECT_DOUBLE_EQ(r->frame.intrinsics.fy_px, 61.5);
  EXPECT_DOUBLE_EQ(r->frame.intrinsics.cx_px, 31.7);
  EXPECT_DOUBLE_EQ(r->frame.intrinsics.cy_px, 23.9);
  const Distortion& lens = r->frame.intrinsics.distortion;
  EXPECT_DOUBLE_EQ(lens.k1, 0.0625);
  EXPECT_DOUBLE_EQ(lens.k2, -0.21);
  EXPECT_DOUBLE_EQ(lens.p1, 0.00125);
  EXPECT_DOUBLE_EQ(lens.p2, -0.0007);
  EXPECT_DOUBLE_EQ(lens.k3, 0.043);
  EXPECT_EQ(r->frame.time, s.frame.time);
  EXPECT_EQ(r->frame.sequence, 17u);
  EXPECT_EQ(r->truth.scene, s.truth.scene);
  EXPECT_EQ(r->truth.seed, seed);
  EXPECT_TRUE(r->truth.T_world_camera.isApprox(s.truth.T_world_camera, 1e-12));
  ASSERT_EQ(r->truth.blocks.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(r->truth.blocks[i].name, s.truth.blocks[i].name);
    EXPECT_EQ(r->truth.blocks[i].colour, s.truth.blocks[i].colour);
    EXPECT_DOUBLE_EQ(r->truth.blocks[i].size_m, s.truth.blocks[i].size_m);
    EXPECT_TRUE(r->truth.blocks[i].T_world_block.isApprox(s.truth.blocks[i].T_world_block, 1e-12));
  }
  fs::remove_all(dir);
}

TEST(Snapshot, ImagesThatDoNotMatchTheIntrinsicsAreRefusedWithBothSizes) {
  Snapshot s = random_snapshot(1);
  const fs::path dir = fresh_dir("mismatch");
  ASSERT_TRUE(write_snapshot(dir, s).ok());
  std::ofstream(dir / "intrinsics.yaml")
      << "width: 80\nheight: 48\nfx: 60\nfy: 60\ncx: 32\ncy: 24\ntime_ns: 0\n";
  auto r = read_snapshot(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("64x48"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("80x48"), std::string::npos) << r.error().message;

  s.frame.intrinsics.width_px = 80;
  const auto w = write_snapshot(dir, s);
  EXPECT_FALSE(w.ok());
  fs::remove_all(dir);
}

TEST(Snapshot, AMissingDirectoryNamesTheFile) {
  auto r = read_snapshot(fresh_dir("missing"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("intrinsics.yaml"), std::string::npos) << r.error().message;
}

TEST(Snapshot, ACorruptTruthFileIsAnErrorNotAThrow) {
  const fs::path dir = fresh_dir("corrupt");
  ASSERT_TRUE(write_snapshot(dir, random_snapshot(2)).ok());
  std::ofstream(dir / "truth.json") << "{\"T_world_camera\": {\"translation_m\": [1, 2]";
  auto r = read_snapshot(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("truth.json"), std::string::npos) << r.error().message;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace armlab::camera
