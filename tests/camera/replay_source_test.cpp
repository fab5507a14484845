#include "armlab/camera/replay_source.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "armlab/camera/snapshot.hpp"
#include "armlab/core/errors.hpp"

namespace armlab::camera {
namespace {
namespace fs = std::filesystem;

const Intrinsics kSmall{16, 12, 15.0, 15.0, 8.0, 6.0, {}};

// Writes snapshots whose colour value is 10 * (index + 1), in subdirectories frame_000, ...
fs::path write_sequence(const std::string& name, int count) {
  fs::path root = fs::temp_directory_path() / ("armlab_replay_test_" + name);
  fs::remove_all(root);
  for (int i = 0; i < count; ++i) {
    Snapshot s;
    s.frame.allocate(kSmall);
    s.frame.color_bgr.setTo(cv::Scalar::all(10 * (i + 1)));
    s.frame.depth_mm.setTo(1000 + i);
    char sub[32];
    std::snprintf(sub, sizeof sub, "frame_%03d", i);
    EXPECT_TRUE(write_snapshot(root / sub, s).ok());
  }
  return root;
}

int colour_of(const Frame& f) {
  return f.color_bgr.at<cv::Vec3b>(0, 0)[0];
}

TEST(ReplaySource, PlaysSnapshotsInNameOrderAtTheRate) {
  const fs::path root = write_sequence("order", 3);
  ReplaySource src(root, ReplayOptions{10.0, false, TimePoint{0}});
  EXPECT_EQ(src.frame_count(), 3u);
  EXPECT_EQ(src.intrinsics().width_px, 16);
  Frame f;
  ASSERT_EQ(src.grab(from_seconds(0.0), f), GrabResult::kFrame);
  EXPECT_EQ(colour_of(f), 10);
  EXPECT_EQ(f.depth_mm.at<std::uint16_t>(5, 5), 1000);
  EXPECT_EQ(src.grab(from_seconds(0.05), f), GrabResult::kNotReady);
  ASSERT_EQ(src.grab(from_seconds(0.1), f), GrabResult::kFrame);
  EXPECT_EQ(colour_of(f), 20);
  EXPECT_EQ(f.time, from_seconds(0.1));
  ASSERT_EQ(src.grab(from_seconds(0.2), f), GrabResult::kFrame);
  EXPECT_EQ(colour_of(f), 30);
  EXPECT_EQ(f.sequence, 2u);
  EXPECT_EQ(src.grab(from_seconds(0.3), f), GrabResult::kEnd);
  fs::remove_all(root);
}

TEST(ReplaySource, ALateGrabSkipsToTheNewestDueFrameAndLoopingStartsOver) {
  const fs::path root = write_sequence("loop", 3);
  ReplaySource src(root, ReplayOptions{10.0, true, TimePoint{0}});
  Frame f;
  ASSERT_EQ(src.grab(from_seconds(0.25), f), GrabResult::kFrame);
  EXPECT_EQ(colour_of(f), 30);
  ASSERT_EQ(src.grab(from_seconds(0.3), f), GrabResult::kFrame);
  EXPECT_EQ(colour_of(f), 10);
  EXPECT_EQ(f.sequence, 1u);
  fs::remove_all(root);
}

TEST(ReplaySource, ASingleSnapshotDirectoryIsAOneFrameReplay) {
  const fs::path root = write_sequence("single", 1);
  ReplaySource src(root / "frame_000");
  Frame f;
  EXPECT_EQ(src.grab(TimePoint{0}, f), GrabResult::kFrame);
  EXPECT_EQ(src.grab(from_seconds(1.0), f), GrabResult::kEnd);
  fs::remove_all(root);
}

TEST(ReplaySource, APathWithoutSnapshotsThrowsNamingIt) {
  const fs::path empty = fs::temp_directory_path() / "armlab_replay_test_empty";
  fs::create_directories(empty);
  try {
    ReplaySource src(empty);
    FAIL() << "an empty directory must not make a source";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find(empty.string()), std::string::npos) << e.what();
  }
}

TEST(ReplaySource, ASnapshotThatDisappearsIsAnErrorValue) {
  const fs::path root = write_sequence("vanish", 2);
  ReplaySource src(root);
  fs::remove(root / "frame_001" / "color.png");
  Frame f;
  ASSERT_EQ(src.grab(TimePoint{0}, f), GrabResult::kFrame);
  EXPECT_EQ(src.grab(from_seconds(1.0 / 30.0), f), GrabResult::kError);
  EXPECT_NE(src.last_error().find("color.png"), std::string::npos) << src.last_error();
  fs::remove_all(root);
}

}  // namespace
}  // namespace armlab::camera
