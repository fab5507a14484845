#include "armlab/sim_camera/sim_camera_source.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "armlab/camera/replay_source.hpp"
#include "armlab/camera/snapshot.hpp"
#include "sim_test_scenes.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

// A world with one block that moves 1 mm per millisecond along x.
class MovingBlock final : public RenderSceneProvider {
 public:
  void fill_render_scene(TimePoint now, RenderScene& scene) override {
    ++calls;
    last = now;
    scene.primitives.clear();
    if (scene.lights.empty()) testing::add_lab_lighting(scene);
    RenderPrimitive board;
    board.shape = RenderShape::kPlane;
    board.half_size_m = Vec3(0.5, 0.4, 0.0);
    scene.primitives.push_back(board);
    scene.primitives.push_back(
        testing::block(BlockColour::kRed, 0.038, Vec3(to_seconds(now), 0.0, 0.019)));
  }
  int calls = 0;
  TimePoint last{-1};
};

camera::CameraConfig d435() {
  return camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
}

TEST(SimCameraSource, RendersOneFrameAtEachFramePeriod) {
  MovingBlock world;
  SimCameraSource source(d435(), testing::lab_camera_pose(), world);
  camera::Frame f;
  ASSERT_EQ(source.grab(TimePoint{0}, f), camera::GrabResult::kFrame);
  EXPECT_EQ(f.sequence, 0u);
  EXPECT_EQ(f.time, TimePoint{0});
  EXPECT_EQ(source.grab(from_seconds(0.02), f), camera::GrabResult::kNotReady);
  EXPECT_EQ(world.calls, 1);
  ASSERT_EQ(source.grab(from_seconds(0.034), f), camera::GrabResult::kFrame);
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(f.time, from_seconds(1.0 / 30.0));  // stamped at the frame's due time
  EXPECT_EQ(world.last, from_seconds(1.0 / 30.0));
  // A late grab gives the newest due frame, once.
  ASSERT_EQ(source.grab(from_seconds(0.5), f), camera::GrabResult::kFrame);
  EXPECT_EQ(f.time, from_seconds(15.0 / 30.0));
  EXPECT_EQ(source.grab(from_seconds(0.5), f), camera::GrabResult::kNotReady);
  EXPECT_EQ(f.intrinsics.width_px, 640);
}

TEST(SimCameraSource, TheMovingBlockMovesInTheImage) {
  MovingBlock world;
  SimCameraSource source(d435(), testing::lab_camera_pose(), world, RenderOptions{1, 4, 24, false});
  camera::Frame a, b;
  ASSERT_EQ(source.grab(TimePoint{0}, a), camera::GrabResult::kFrame);
  ASSERT_EQ(source.grab(from_seconds(0.1), b), camera::GrabResult::kFrame);
  // 0.1 s later the block is 0.1 m further along +x: its red pixels moved right by about 63 px.
  auto red_centroid = [](const camera::Frame& f) {
    cv::Mat mask;
    cv::inRange(f.color_bgr, cv::Scalar(0, 0, 100), cv::Scalar(80, 80, 255), mask);
    const cv::Moments m = cv::moments(mask, true);
    return m.m10 / m.m00;
  };
  // Through the lens (camera.yaml's distortion stretches the image this far from its centre).
  const camera::Intrinsics& in = source.intrinsics();
  const Transform T_camera_world = testing::lab_camera_pose().inverse();
  const double expected = in.project(T_camera_world * Vec3(0.1, 0.0, 0.019))->x() -
                          in.project(T_camera_world * Vec3(0.0, 0.0, 0.019))->x();
  EXPECT_GT(expected, 61.5);  // a pinhole would give 60.8 px
  EXPECT_LT(expected, 66.0);
  EXPECT_NEAR(red_centroid(b) - red_centroid(a), expected, 1.5);
}

TEST(SimCameraSource, ARenderedFrameSurvivesTheSnapshotRoundTripIntoTheReplaySource) {
  namespace fs = std::filesystem;
  const camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  TagFamily family(board.tag_family);
  const RenderScene scene = testing::board_scene(board, family, 12);
  CameraRenderer renderer(d435(), RenderOptions{21});
  camera::Snapshot snap;
  renderer.render(scene, testing::lab_camera_pose(), from_seconds(2.0), snap.frame);
  snap.truth.scene = "board with 12 blocks";
  snap.truth.seed = 21;
  snap.truth.T_world_camera = testing::lab_camera_pose();
  snap.truth.blocks.push_back(
      camera::BlockTruth{"block0", "red", 0.038, scene.primitives.back().T_world_geom});

  const fs::path dir = fs::temp_directory_path() / "armlab_sim_snapshot_test";
  fs::remove_all(dir);
  ASSERT_TRUE(camera::write_snapshot(dir, snap).ok());
  camera::ReplaySource replay(dir);
  camera::Frame back;
  ASSERT_EQ(replay.grab(TimePoint{0}, back), camera::GrabResult::kFrame);
  EXPECT_EQ(cv::norm(back.color_bgr, snap.frame.color_bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(back.depth_mm, snap.frame.depth_mm, cv::NORM_INF), 0.0);
  EXPECT_DOUBLE_EQ(back.intrinsics.fx_px, 608.0704);
  auto read = camera::read_snapshot(dir);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->frame.time, from_seconds(2.0));
  EXPECT_TRUE(read->truth.T_world_camera.isApprox(testing::lab_camera_pose(), 1e-12));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace armlab::sim
