// The out-of-sample check of a calibration: each tag left out of the fit in turn, its centre seen
// through the pose of the others onto the board and compared with board.yaml. On rendered frames
// every tag lands within 1.5 mm (issue 11); a tag board.yaml puts in the wrong place shows its
// whole offset left out, where the in-sample check hides part of it; on synthetic corners seen
// through a distorting lens the check is exact once the lens is undone; and with a tag covered the
// rest are fitted on two tags.

#include <cmath>
#include <cstdint>
#include <iostream>

#include "armlab/vision/calibration.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/vision/projection.hpp"
#include "vision_fixture.hpp"

namespace armlab::vision {
namespace {

using testing::BoardFrames;

constexpr double kMaxLeftOutXyM = 0.0015;  // issue 11's acceptance

class LeaveOneOutTest : public BoardFrames {
 protected:
  TagDetections found;

  TagDetections detect(const camera::Frame& frame) {
    board_detector().detect(frame, found);
    return found;
  }

  // Detections of the board's tags where the camera at T_world_camera puts their corners exactly
  // (through `k`'s lens).
  TagDetections synthetic(const camera::Intrinsics& k, const Transform& T_world_camera) const {
    TagDetections out;
    for (const auto& tag : board.tags) {
      TagDetection d;
      d.id = tag.id;
      const auto corners = camera::tag_corners_world(tag);
      for (int c = 0; c < 4; ++c) d.corners_px[c] = *world_to_pixel(corners[c], k, T_world_camera);
      d.centre_px = *world_to_pixel(tag.T_world_tag.translation(), k, T_world_camera);
      out.tags.push_back(d);
    }
    return out;
  }
};

TEST_F(LeaveOneOutTest, EachTagLeftOutLandsWithinAMillimetreAndAHalfOfBoardYaml) {
  const auto seed = armlab::testing::property_seed();
  for (std::uint64_t i = 0; i < armlab::testing::property_count(6); ++i) {
    const Transform truth =
        i == 0 ? sim::testing::lab_camera_pose() : random_camera_mount(seed + i, board);
    SCOPED_TRACE("seed " + std::to_string(seed) + " case " + std::to_string(i));
    const camera::Frame frame = render(truth, seed + i, 12);
    const TagDetections tags = detect(frame);
    ASSERT_EQ(tags.tags.size(), board.tags.size());
    const LeaveOneOutCheck check = check_tags_left_out(tags, board, frame.intrinsics);
    ASSERT_EQ(check.tags.size(), board.tags.size());
    EXPECT_EQ(check.refused, 0);
    double worst = 0.0;
    for (const LeftOutTag& t : check.tags) {
      ASSERT_TRUE(t.centre_error_m.has_value()) << "tag " << t.id << ": " << t.refusal;
      EXPECT_LT(t.centre_error_m->head<2>().norm(), kMaxLeftOutXyM) << "tag " << t.id;
      EXPECT_NEAR(t.centre_error_m->z(), 0.0, 1e-9);  // on the tag's plane
      worst = std::max(worst, t.centre_error_m->head<2>().norm());
    }
    EXPECT_DOUBLE_EQ(check.max_xy_m, worst);
    std::cout << "case " << i << ": worst tag left out " << worst * 1e3 << " mm\n";
  }
}

TEST_F(LeaveOneOutTest, InADimWarmSceneEveryTagIsFoundAndLandsAsClose) {
  // A quarter of the lab's light, a warm bulb, and the camera's fixed white balance.
  sim::RenderScene scene = sim::testing::board_scene(board, family, 12);
  for (auto& light : scene.lights) {
    light.intensity *= 0.25;
    light.colour_temperature_k = 2700.0;
  }
  scene.ambient_intensity *= 0.25;
  for (std::uint64_t seed = 40; seed < 44; ++seed) {
    const Transform truth = random_camera_mount(seed, board);
    sim::CameraRenderer renderer(camera, sim::RenderOptions{seed});
    camera::Frame frame;
    renderer.render(scene, truth, TimePoint{0}, frame);
    const TagDetections tags = detect(frame);
    ASSERT_EQ(tags.tags.size(), board.tags.size()) << "seed " << seed;
    const LeaveOneOutCheck check = check_tags_left_out(tags, board, frame.intrinsics);
    EXPECT_EQ(check.refused, 0);
    EXPECT_LT(check.max_xy_m, kMaxLeftOutXyM) << "seed " << seed;
    std::cout << "dim, seed " << seed << ": worst tag left out " << check.max_xy_m * 1e3 << " mm\n";
  }
}

TEST_F(LeaveOneOutTest, ATagBoardYamlMisplacesShowsItsOffsetWhenLeftOut) {
  const Transform truth = sim::testing::lab_camera_pose();
  const camera::Frame frame = render(truth, 3);  // drawn with the true board
  const TagDetections tags = detect(frame);
  camera::BoardConfig wrong = board;
  constexpr double kOffsetM = 0.004;
  for (auto& tag : wrong.tags) {
    if (tag.id == 3) tag.T_world_tag.translation().x() += kOffsetM;
  }
  const auto in_sample = calibrate_extrinsics(tags, wrong, frame.intrinsics);
  ASSERT_TRUE(in_sample) << in_sample.error().message;
  const TagCentreCheck in_sample_check = check_tag_centres(*in_sample, tags, wrong, frame);
  const LeaveOneOutCheck check = check_tags_left_out(tags, wrong, frame.intrinsics);
  for (const LeftOutTag& t : check.tags) {
    ASSERT_TRUE(t.centre_error_m.has_value()) << t.refusal;
    // Seen through the other three tags' pose, the tag is where it was printed.
    if (t.id == 3) {
      EXPECT_NEAR(t.centre_error_m->x(), -kOffsetM, 0.001);
    }
  }
  EXPECT_GT(check.max_xy_m, kMaxLeftOutXyM);
  // In sample the pose bends towards the wrong centre and hides part of the offset.
  for (const TagCentreError& e : in_sample_check.tags) {
    if (e.id == 3) {
      EXPECT_LT(std::abs(e.on_plane_m.x()), 0.75 * kOffsetM);
    }
  }
}

TEST_F(LeaveOneOutTest, ThroughADistortingLensTheLeftOutCentresAreExactOnceTheLensIsUndone) {
  camera::Intrinsics k = camera.intrinsics;
  k.distortion = camera::Distortion{-0.12, 0.08, 0.001, -0.0015, -0.02};
  const Transform truth = random_camera_mount(5, board);
  const TagDetections tags = synthetic(k, truth);
  for (const auto& tag : board.tags) {
    const auto centre = tag_centre_px(*tags.find(tag.id), k);
    ASSERT_TRUE(centre.has_value());
    EXPECT_LT((*centre - tags.find(tag.id)->centre_px).norm(), 1e-6) << "tag " << tag.id;
  }
  const LeaveOneOutCheck check = check_tags_left_out(tags, board, k);
  EXPECT_EQ(check.refused, 0);
  EXPECT_LT(check.max_xy_m, 1e-6);
  // The same corners taken for a pinhole's: the pose absorbs most of the lens, not all of it.
  camera::Intrinsics pinhole = k;
  pinhole.distortion = {};
  EXPECT_GT(check_tags_left_out(tags, board, pinhole).max_xy_m, 1e-4);
}

TEST_F(LeaveOneOutTest, WithOneTagCoveredTheRestAreFittedOnTwoTags) {
  const auto& covered = *board.find_tag(3);
  const camera::Frame frame =
      render(sim::testing::lab_camera_pose(), 8, 0,
             {sim::testing::block(sim::BlockColour::kRed, 0.038,
                                  covered.T_world_tag.translation() + Vec3(0, 0, 0.019))});
  const TagDetections tags = detect(frame);
  ASSERT_EQ(tags.tags.size(), 3u);
  const LeaveOneOutCheck check = check_tags_left_out(tags, board, frame.intrinsics);
  EXPECT_EQ(check.tags.size(), 3u);
  EXPECT_EQ(check.refused, 0);
  // min_tags 4 for the full fit leaves 3 for the rest, which two tags cannot meet.
  CalibrationOptions strict;
  strict.min_tags = 4;
  const LeaveOneOutCheck refused = check_tags_left_out(tags, board, frame.intrinsics, strict);
  EXPECT_EQ(refused.refused, 3);
  for (const LeftOutTag& t : refused.tags) {
    EXPECT_FALSE(t.centre_error_m.has_value());
    EXPECT_NE(t.refusal.find("at least 3 are needed"), std::string::npos) << t.refusal;
  }
}

// Issue 11's acceptance with a tag covered (a block on it, as the lab calibrates with blocks
// anywhere): every mount, each tag covered in turn, and each of the other three left out in turn
// lands within 1.5 mm; the camera within 3 mm. Two tags alone left the rotation about the line
// through them loose (up to 12 mm left out, 7 mm of camera); the grid lines fix it.
TEST_F(LeaveOneOutTest, WithATagCoveredEveryOtherTagLeftOutLandsWithinAMillimetreAndAHalf) {
  const auto seed = armlab::testing::property_seed();
  for (std::uint64_t i = 0; i < armlab::testing::property_count(3); ++i) {
    const Transform truth = random_camera_mount(seed + 100 + i, board);
    for (const auto& covered : board.tags) {
      SCOPED_TRACE("seed " + std::to_string(seed) + " case " + std::to_string(i) + ", tag " +
                   std::to_string(covered.id) + " covered");
      const camera::Frame frame =
          render(truth, seed + i, 0,
                 {sim::testing::block(sim::BlockColour::kGreen, 0.038,
                                      covered.T_world_tag.translation() + Vec3(0, 0, 0.019), 0.4)});
      const TagDetections tags = detect(frame);
      ASSERT_EQ(tags.tags.size(), board.tags.size() - 1);
      const auto cal = calibrate_extrinsics(tags, board, frame);
      ASSERT_TRUE(cal) << cal.error().message;
      EXPECT_LT(pose_error(cal->T_world_camera, truth).position_m, 0.003);
      const LeaveOneOutCheck check = check_tags_left_out(tags, board, frame);
      EXPECT_EQ(check.refused, 0);
      EXPECT_LT(check.max_xy_m, kMaxLeftOutXyM);
      std::cout << "case " << i << ", tag " << covered.id << " covered: worst left out "
                << check.max_xy_m * 1e3 << " mm\n";
    }
  }
}

}  // namespace
}  // namespace armlab::vision
