// Block detection on frames the real renderer draws of a MuJoCo world built from scenes written
// here: the test knows where it put each block, and the detector only gets the frame, the camera
// pose and the arm's mask.

#include "armlab/vision/block_detector.hpp"

#include <gtest/gtest.h>

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/cell/vision_eval.hpp"
#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/arm_mask.hpp"
#include "armlab/vision/perception.hpp"
#include "armlab/vision/projection.hpp"
#include "armlab/world/palette.hpp"
#include "support/property.hpp"

namespace armlab::vision {
namespace {

using sim::BlockColour;
using sim::BlockSize;

class BlockDetection : public ::testing::Test {
 protected:
  kinematics::RobotModel robot =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  camera::CameraConfig camera =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));

  sim::Scene scene() const {
    sim::Scene s;
    s.name = "test";
    s.seed = 7;
    // The lab's mount (facts/armlab.md): 1 m up, looking down, 5.5 deg of tilt.
    s.T_world_camera = make_transform(
        (Eigen::AngleAxisd(M_PI, Vec3::UnitX()) * Eigen::AngleAxisd(0.096, Vec3::UnitY()))
            .toRotationMatrix(),
        Vec3(0.0088, 0.1504, 1.001));
    return s;
  }
  static void add_block(sim::Scene& s, BlockColour colour, BlockSize size, double x, double y,
                        double yaw, double bottom_z = 0.0) {
    sim::BlockState b;
    b.colour = colour;
    b.size = size;
    b.T_world_block = make_transform(Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(),
                                     Vec3(x, y, bottom_z + 0.5 * sim::block_side_m(size)));
    s.blocks.push_back(b);
  }
  camera::Snapshot snap(const sim::Scene& s) const {
    return sim::take_scene_snapshot(robot, s, camera, board);
  }
  BlockDetections detect(const camera::Snapshot& shot, BlockDetectorOptions options = {}) {
    BlockDetector detector(board, std::move(options));
    ArmMask arm(robot);
    cv::Mat mask;
    kinematics::JointArray q{};
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = shot.arm_joints_rad.at(i);
    arm.draw(q, shot.frame.intrinsics, shot.truth.T_world_camera, mask);
    BlockDetections out;
    detector.detect(shot.frame, shot.truth.T_world_camera, mask, out);
    return out;
  }
  // One frame through a detector kept across frames, the arm masked at the snapshot's joints.
  static void detect_into(BlockDetector& detector, ArmMask& arm, cv::Mat& mask,
                          const camera::Snapshot& shot, BlockDetections& found) {
    kinematics::JointArray q{};
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = shot.arm_joints_rad.at(i);
    arm.draw(q, shot.frame.intrinsics, shot.truth.T_world_camera, mask);
    detector.detect(shot.frame, shot.truth.T_world_camera, mask, found);
  }
  static const DetectedBlock* near(const BlockDetections& d, double x, double y) {
    for (const auto& b : d.blocks) {
      if (std::hypot(b.top_centre_world_m.x() - x, b.top_centre_world_m.y() - y) < 0.012) return &b;
    }
    return nullptr;
  }
  static std::string colour_of(const BlockDetector& detector, const DetectedBlock& b) {
    return detector.colours().classes().at(b.colour).name;
  }
  static double yaw_error(double a, double b) {
    return std::abs(std::remainder(a - b, M_PI / 2.0));
  }
};

TEST_F(BlockDetection, FindsEveryBlockWithItsColourSizeYawAndTopCentre) {
  sim::Scene s = scene();
  struct Placed {
    BlockColour colour;
    BlockSize size;
    double x, y, yaw;
  };
  const std::vector<Placed> placed = {
      {BlockColour::kRed, BlockSize::kLarge, -0.20, 0.20, 0.3},
      {BlockColour::kOrange, BlockSize::kLarge, -0.05, 0.30, -0.6},
      {BlockColour::kYellow, BlockSize::kSmall, 0.12, 0.25, 0.1},
      {BlockColour::kGreen, BlockSize::kSmall, 0.30, 0.10, 0.7},
      {BlockColour::kBlue, BlockSize::kLarge, -0.32, 0.05, -0.2},
      {BlockColour::kViolet, BlockSize::kSmall, 0.20, 0.38, 0.45},
  };
  for (const auto& p : placed) add_block(s, p.colour, p.size, p.x, p.y, p.yaw);
  const camera::Snapshot shot = snap(s);
  BlockDetector names(board);
  BlockDetectorOptions traced;
  traced.trace = true;
  const BlockDetections found = detect(shot, traced);
  ASSERT_TRUE(found.problem.empty()) << found.problem;
  std::string trace;
  for (const auto& line : found.trace) trace += line + "\n";
  for (const auto& r : found.rejected) trace += "rejected: " + r.reason + "\n";
  EXPECT_EQ(found.blocks.size(), placed.size()) << trace;
  for (const auto& p : placed) {
    const DetectedBlock* b = near(found, p.x, p.y);
    ASSERT_NE(b, nullptr) << sim::colour_name(p.colour) << " at " << p.x << ", " << p.y;
    const double side = sim::block_side_m(p.size);
    EXPECT_NEAR(b->side_m, side, 1e-9);
    EXPECT_EQ(colour_of(names, *b), sim::colour_name(p.colour));
    EXPECT_EQ(b->level, 1);
    EXPECT_LT((b->top_centre_world_m - Vec3(p.x, p.y, side)).norm(), 0.003)
        << sim::colour_name(p.colour);
    EXPECT_LT(yaw_error(b->yaw_rad, p.yaw), 5.0 * M_PI / 180.0) << sim::colour_name(p.colour);
    EXPECT_GT(b->confidence, 0.5);
  }
}

// Small blocks are about 15 px across at 1 m: their yaw and centre from the depth outline alone
// (ragged by the holes at its edges) and from a band of image edges round it (which takes in the
// sides' bottom edges and the shadows) were 3-5 deg and 1-2 mm off. A lamp well off vertical, dim
// and warm, throws a shadow beside each block; the square fitted to the colour edges still finds
// each top.
TEST_F(BlockDetection, SmallBlocksYawAndCentreComeFromTheirColourEdges) {
  sim::Scene s = scene();
  s.seed = 11;
  sim::SceneLighting lighting;
  sim::RenderLight lamp;
  const double zenith = 35.0 * M_PI / 180.0;
  lamp.direction_world =
      -Vec3(std::sin(zenith) * std::cos(0.8), std::sin(zenith) * std::sin(0.8), std::cos(zenith));
  lamp.intensity = 0.8;
  lamp.colour_temperature_k = 3000.0;
  lighting.lights = {lamp};
  lighting.ambient_intensity = 0.2;
  lighting.ambient_colour_temperature_k = 4000.0;
  lighting.brightness = 0.5;
  s.lighting = lighting;
  const std::array colours = {BlockColour::kRed,   BlockColour::kOrange, BlockColour::kYellow,
                              BlockColour::kGreen, BlockColour::kBlue,   BlockColour::kViolet};
  struct Placed {
    double x, y, yaw;
  };
  std::vector<Placed> placed;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 4; ++col) {
      const int i = row * 4 + col;
      // Clear of the sleeping arm and its gripper (x = 0, y up to 0.13 m).
      placed.push_back({(col < 2 ? -0.32 : 0.16) + 0.12 * (col % 2) + 0.01 * row, 0.06 + 0.12 * row,
                        -0.7 + 0.13 * i});
      add_block(s, colours[i % colours.size()], BlockSize::kSmall, placed.back().x, placed.back().y,
                placed.back().yaw);
    }
  }
  const BlockDetections found = detect(snap(s));
  ASSERT_TRUE(found.problem.empty()) << found.problem;
  std::vector<double> yaw_deg, centre_mm;
  for (const auto& p : placed) {
    const DetectedBlock* b = near(found, p.x, p.y);
    ASSERT_NE(b, nullptr) << "the block at " << p.x << ", " << p.y;
    yaw_deg.push_back(yaw_error(b->yaw_rad, p.yaw) * 180.0 / M_PI);
    centre_mm.push_back(
        std::hypot(b->top_centre_world_m.x() - p.x, b->top_centre_world_m.y() - p.y) * 1e3);
  }
  for (std::size_t i = 0; i < placed.size(); ++i) {
    // 2.09 deg the worst since a face's noisy steep pixels join it (2.0 before; the edge fit
    // starts from the depth's centre, which they move).
    EXPECT_LT(yaw_deg[i], 2.5) << "the block at " << placed[i].x << ", " << placed[i].y;
    EXPECT_LT(centre_mm[i], 1.5) << "the block at " << placed[i].x << ", " << placed[i].y;
  }
}

// The figures issue 11 asks for, on the detector alone (the true camera pose): over random
// scenes of `armlabd eval vision` (lighting dim to bright, warm to cool, stacks, touching pairs,
// distractors), the yaw's 95th percentile under 3 deg and the centre's under 3 mm. Before the
// square was fitted to the colour edges the yaw's was 3.9 deg.
TEST_F(BlockDetection, YawAndCentreOverRandomScenesMeetIssue11) {
  std::vector<double> yaw_deg, centre_mm;
  BlockDetector detector(board);
  ArmMask arm(robot);
  cv::Mat mask;
  BlockDetections found;
  for (std::uint64_t seed = 20900; seed < 20930; ++seed) {
    const camera::Snapshot shot = snap(cell::random_vision_scene(seed, board));
    detect_into(detector, arm, mask, shot, found);
    ASSERT_TRUE(found.problem.empty()) << "seed " << seed << ": " << found.problem;
    const auto truth = cell::visible_blocks(shot.truth);
    const auto matches = cell::match_blocks(truth, found, detector.colours().classes());
    for (const auto& m : matches.matched) {
      yaw_deg.push_back(m.yaw_error_rad * 180.0 / M_PI);
      const Vec3 e = found.blocks[m.detection].top_centre_world_m - truth[m.truth].top_centre_m;
      centre_mm.push_back(std::hypot(e.x(), e.y()) * 1e3);
    }
  }
  ASSERT_GT(yaw_deg.size(), 150u);
  auto p95 = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(0.95 * static_cast<double>(v.size() - 1))];
  };
  EXPECT_LT(p95(yaw_deg), 2.5) << yaw_deg.size() << " blocks";
  EXPECT_LT(p95(centre_mm), 1.5) << centre_mm.size() << " blocks";
}

// A cylinder's top (38 mm across) measures 32-33 mm by its spread, within the large size's
// tolerance, and its ragged outline's fourth moment reaches 0.2-0.26, over the squareness limit:
// in these scenes each was reported as a large block. Its colour edges prefer no turn.
TEST_F(BlockDetection, ACylinderWithARaggedOutlineIsNotTakenForALargeBlock) {
  BlockDetector detector(board);
  ArmMask arm(robot);
  cv::Mat mask;
  BlockDetections found;
  int cylinders = 0;
  for (std::uint64_t seed : {20040u, 20126u, 20129u, 20161u, 20216u, 20236u}) {
    const sim::Scene s = cell::random_vision_scene(seed, board);
    const camera::Snapshot shot = snap(s);
    detect_into(detector, arm, mask, shot, found);
    ASSERT_TRUE(found.problem.empty()) << "seed " << seed << ": " << found.problem;
    for (const auto& o : s.distractors) {
      if (o.shape != sim::DistractorShape::kCylinder) continue;
      ++cylinders;
      const Vec3 at = o.T_world_object.translation();
      EXPECT_EQ(near(found, at.x(), at.y()), nullptr)
          << "seed " << seed << ": the cylinder at " << at.x() << ", " << at.y();
    }
  }
  EXPECT_GE(cylinders, 6);
}

// Small blocks whose top the depth shows only in part (a taller neighbour's side hides a strip
// in perspective: a rectangle 27 x 17 mm, which read as "long") or with a ragged outline (a corner
// lost to the depth's holes: "round"), in scenes where each was missed. The square on their colour
// edges places them.
TEST_F(BlockDetection, SmallBlocksPartlyHiddenOrRaggedInDepthAreFoundByTheirColourEdges) {
  struct Case {
    std::uint64_t seed;
    double x_m, y_m;
  };
  const std::vector<Case> cases = {{20003, -0.218, 0.390}, {20012, 0.356, 0.028},
                                   {20154, 0.057, 0.273},  {20344, 0.378, -0.026},
                                   {20385, 0.314, 0.154},  {20422, -0.141, 0.188}};
  BlockDetector detector(board);
  ArmMask arm(robot);
  cv::Mat mask;
  BlockDetections found;
  for (const Case& c : cases) {
    const camera::Snapshot shot = snap(cell::random_vision_scene(c.seed, board));
    detect_into(detector, arm, mask, shot, found);
    const DetectedBlock* b = near(found, c.x_m, c.y_m);
    ASSERT_NE(b, nullptr) << "seed " << c.seed << ": the small block at " << c.x_m << ", " << c.y_m;
    EXPECT_NEAR(b->side_m, 0.025, 1e-9) << "seed " << c.seed;
    EXPECT_EQ(b->level, 1) << "seed " << c.seed;
    EXPECT_LT(std::hypot(b->top_centre_world_m.x() - c.x_m, b->top_centre_world_m.y() - c.y_m),
              0.004)
        << "seed " << c.seed;
  }
}

// Blocks that were missed: small tops far from the camera whose depth noise marked a line of
// "steep" pixels across them, which cut the face in two; and large pairs touching at an angle,
// of two paints, whose top (once those pixels joined it) measured 83-86 mm long, taken for an
// arch (70-78 mm).
TEST_F(BlockDetection, NoisyDistantTopsAndTurnedPairsOfTwoPaintsAreFound) {
  struct Case {
    std::uint64_t seed;
    double x_m, y_m, side_m;
  };
  const std::vector<Case> cases = {{20192, -0.003, 0.322, 0.025},  {20507, 0.393, 0.121, 0.025},
                                   {20942, -0.394, 0.167, 0.025},  {20995, -0.439, 0.341, 0.025},
                                   {20250, 0.333, 0.192, 0.025},   {20250, 0.345, 0.164, 0.025},
                                   {20068, -0.401, 0.160, 0.038},  {20068, -0.408, 0.116, 0.038},
                                   {20710, -0.420, -0.004, 0.038}, {20710, -0.388, 0.026, 0.038}};
  BlockDetector detector(board);
  ArmMask arm(robot);
  cv::Mat mask;
  BlockDetections found;
  for (const Case& c : cases) {
    const sim::Scene s = cell::random_vision_scene(c.seed, board);
    detect_into(detector, arm, mask, snap(s), found);
    const DetectedBlock* b = near(found, c.x_m, c.y_m);
    ASSERT_NE(b, nullptr) << "seed " << c.seed << ": the block at " << c.x_m << ", " << c.y_m;
    EXPECT_NEAR(b->side_m, c.side_m, 1e-9) << "seed " << c.seed;
    // The arches in these scenes are still refused.
    for (const auto& o : s.distractors) {
      if (o.shape != sim::DistractorShape::kArch) continue;
      const Vec3 at = o.T_world_object.translation();
      EXPECT_EQ(near(found, at.x(), at.y()), nullptr) << "seed " << c.seed << ": an arch";
    }
  }
}

// Touching pairs missed: split at their neck, the colour's reassignment gave one part the
// other block's shaded edge pixels (a stray piece far from its core: "long", squareness 1.5-4).
TEST_F(BlockDetection, TouchingPairsAreSplitIntoPartsJoinedToTheirCores) {
  struct Case {
    std::uint64_t seed;
    double x_m, y_m, side_m;
  };
  const std::vector<Case> cases = {{20080, -0.425, 0.039, 0.025}, {20403, -0.394, -0.004, 0.025},
                                   {20715, 0.196, 0.408, 0.025},  {20879, 0.361, 0.401, 0.025},
                                   {20921, 0.159, 0.123, 0.025},  {20282, 0.328, 0.405, 0.025},
                                   {20324, -0.424, 0.093, 0.038}};
  BlockDetector detector(board);
  ArmMask arm(robot);
  cv::Mat mask;
  BlockDetections found;
  for (const Case& c : cases) {
    detect_into(detector, arm, mask, snap(cell::random_vision_scene(c.seed, board)), found);
    const DetectedBlock* b = near(found, c.x_m, c.y_m);
    ASSERT_NE(b, nullptr) << "seed " << c.seed << ": the block at " << c.x_m << ", " << c.y_m;
    EXPECT_NEAR(b->side_m, c.side_m, 1e-9) << "seed " << c.seed;
    EXPECT_LT(std::hypot(b->top_centre_world_m.x() - c.x_m, b->top_centre_world_m.y() - c.y_m),
              0.004)
        << "seed " << c.seed;
  }
}

TEST_F(BlockDetection, StackLevelsComeFromTheHeightAndTheRimsOfLargerBlocks) {
  sim::Scene s = scene();
  // Four small (level 4, 100 mm: as high as two large and one small, which shows a rim).
  for (int i = 0; i < 4; ++i)
    add_block(s, BlockColour::kGreen, BlockSize::kSmall, -0.2, 0.3, 0.1 * i, 0.025 * i);
  // Large, large, small: 101 mm, level 3.
  add_block(s, BlockColour::kRed, BlockSize::kLarge, 0.15, 0.3, 0.0, 0.0);
  add_block(s, BlockColour::kYellow, BlockSize::kLarge, 0.15, 0.3, 0.1, 0.038);
  add_block(s, BlockColour::kBlue, BlockSize::kSmall, 0.15, 0.3, -0.1, 0.076);
  // Large, small, small: 88 mm, level 3.
  add_block(s, BlockColour::kOrange, BlockSize::kLarge, 0.3, 0.15, 0.0, 0.0);
  add_block(s, BlockColour::kViolet, BlockSize::kSmall, 0.3, 0.15, 0.2, 0.038);
  add_block(s, BlockColour::kRed, BlockSize::kSmall, 0.3, 0.15, 0.3, 0.063);
  const BlockDetections found = detect(snap(s));
  BlockDetector names(board);
  ASSERT_EQ(found.blocks.size(), 3u);  // only the tops: the rest is covered
  const DetectedBlock* four = near(found, -0.2, 0.3);
  const DetectedBlock* lls = near(found, 0.15, 0.3);
  const DetectedBlock* lss = near(found, 0.3, 0.15);
  ASSERT_TRUE(four && lls && lss);
  EXPECT_EQ(four->level, 4);
  EXPECT_EQ(lls->level, 3);
  EXPECT_EQ(lss->level, 3);
  EXPECT_NEAR(four->top_centre_world_m.z(), 0.100, 0.003);
  EXPECT_NEAR(lls->top_centre_world_m.z(), 0.101, 0.003);
  EXPECT_EQ(colour_of(names, *lls), "blue");
  EXPECT_EQ(colour_of(names, *lss), "red");
}

// Stacks whose level read one high (large, large, small as four small; large, large, small,
// small as five small: two large blocks stand as high as three small), where the larger block's
// rim shows on the near side only or under two small blocks, and stacks of four small whose
// third block, set off under the top, showed a strip that passed for a rim (read as three).
TEST_F(BlockDetection, StackLevelsOverRandomScenesWhereARimWasMissedOrImagined) {
  BlockDetector detector(board);
  ArmMask arm(robot);
  cv::Mat mask;
  BlockDetections found;
  int stacks = 0;
  for (std::uint64_t seed :
       {20021u, 20053u, 20119u, 20128u, 20218u, 20326u, 20518u, 20551u, 20278u, 20475u, 20913u}) {
    const camera::Snapshot shot = snap(cell::random_vision_scene(seed, board));
    detect_into(detector, arm, mask, shot, found);
    ASSERT_TRUE(found.problem.empty()) << "seed " << seed << ": " << found.problem;
    const auto truth = cell::visible_blocks(shot);
    const auto matches = cell::match_blocks(truth, found, detector.colours().classes());
    for (const auto& m : matches.matched) {
      if (truth[m.truth].level < 3) continue;
      ++stacks;
      EXPECT_EQ(found.blocks[m.detection].level, truth[m.truth].level)
          << "seed " << seed << ": " << truth[m.truth].name;
    }
  }
  EXPECT_GE(stacks, 11);
}

TEST_F(BlockDetection, TouchingBlocksAreSplitAndDistractorsAndOffBoardThingsRefused) {
  sim::Scene s = scene();
  // A small block's corner against a large block's face (the small one turned 30 deg).
  add_block(s, BlockColour::kBlue, BlockSize::kLarge, 0.20, 0.22, 0.0);
  const double reach = 0.5 * 0.025 * (std::cos(0.52) + std::sin(0.52));
  add_block(s, BlockColour::kYellow, BlockSize::kSmall, 0.20 + 0.019 + reach + 0.0005, 0.22, 0.52);
  sim::DistractorState cylinder;
  cylinder.shape = sim::DistractorShape::kCylinder;
  cylinder.colour = BlockColour::kOrange;
  cylinder.T_world_object = translation(Vec3(-0.15, 0.32, 0.019));
  sim::DistractorState arch;
  arch.shape = sim::DistractorShape::kArch;
  arch.colour = BlockColour::kGreen;
  arch.T_world_object = make_transform(Eigen::AngleAxisd(0.4, Vec3::UnitZ()).toRotationMatrix(),
                                       Vec3(-0.3, 0.15, 0.019));
  s.distractors = {cylinder, arch};
  // Beyond the board's +x edge (board.yaml: 500 mm), still in the camera's view.
  add_block(s, BlockColour::kRed, BlockSize::kLarge, 0.53, 0.15, 0.0);
  const BlockDetections found = detect(snap(s));
  ASSERT_TRUE(found.problem.empty()) << found.problem;
  EXPECT_NE(near(found, 0.20, 0.22), nullptr);
  EXPECT_NE(near(found, 0.20 + 0.019 + reach, 0.22), nullptr);
  EXPECT_EQ(found.blocks.size(), 2u);
  EXPECT_EQ(near(found, -0.15, 0.32), nullptr);
  EXPECT_EQ(near(found, -0.3, 0.15), nullptr);
  EXPECT_EQ(near(found, 0.53, 0.15), nullptr);
  // Both distractors are looked at and refused with a reason.
  int refused = 0;
  for (const auto& r : found.rejected) {
    if (std::hypot(r.centre_world_m.x() + 0.15, r.centre_world_m.y() - 0.32) < 0.02 ||
        std::hypot(r.centre_world_m.x() + 0.3, r.centre_world_m.y() - 0.15) < 0.03) {
      ++refused;
      EXPECT_FALSE(r.reason.empty());
    }
  }
  EXPECT_GE(refused, 2);
}

TEST_F(BlockDetection, ADepthOffsetAndTiltAreTakenOutByTheBoardPlane) {
  sim::Scene s = scene();
  add_block(s, BlockColour::kGreen, BlockSize::kLarge, 0.1, 0.25, 0.2);
  add_block(s, BlockColour::kGreen, BlockSize::kLarge, 0.1, 0.25, 0.25, 0.038);
  camera::Snapshot shot = snap(s);
  const BlockDetections before = detect(shot);
  // What a D435 does: 25 mm too far in the middle and 30 mm more from one side to the other.
  for (int v = 0; v < shot.frame.depth_mm.rows; ++v) {
    for (int u = 0; u < shot.frame.depth_mm.cols; ++u) {
      auto& d = shot.frame.depth_mm.at<std::uint16_t>(v, u);
      if (d != 0) d = static_cast<std::uint16_t>(d + 25 + (u - 320) * 30 / 640);
    }
  }
  const BlockDetections after = detect(shot);
  ASSERT_EQ(before.blocks.size(), 1u);
  ASSERT_EQ(after.blocks.size(), 1u);
  EXPECT_EQ(after.blocks[0].level, 2);
  EXPECT_NEAR(after.blocks[0].top_centre_world_m.z(), 0.076, 0.004);
  EXPECT_LT((after.blocks[0].top_centre_world_m - Vec3(0.1, 0.25, 0.076)).norm(), 0.004);
  EXPECT_GT(std::abs(after.plane.offset_m), 0.015);  // it was measured, not assumed
}

TEST_F(BlockDetection, TheArmIsMaskedByItsKinematicsNotByItsShape) {
  sim::Scene s = scene();
  add_block(s, BlockColour::kRed, BlockSize::kLarge, -0.25, 0.3, 0.0);
  const camera::Snapshot shot = snap(s);
  // Without the mask the sleeping arm's links stand above the board; with the mask nothing of
  // the arm is looked at, and the block is still found.
  BlockDetector detector(board);
  BlockDetections unmasked;
  detector.detect(shot.frame, shot.truth.T_world_camera, cv::Mat(), unmasked);
  const BlockDetections masked = detect(shot);
  auto near_arm = [](const Vec3& p) { return std::hypot(p.x(), p.y()) < 0.2; };
  int arm_things = 0;
  for (const auto& r : unmasked.rejected) arm_things += near_arm(r.centre_world_m) ? 1 : 0;
  for (const auto& b : unmasked.blocks) arm_things += near_arm(b.top_centre_world_m) ? 1 : 0;
  EXPECT_GT(arm_things, 0) << "the unmasked arm should show up as something above the board";
  for (const auto& r : masked.rejected) EXPECT_FALSE(near_arm(r.centre_world_m)) << r.reason;
  for (const auto& b : masked.blocks) EXPECT_FALSE(near_arm(b.top_centre_world_m));
  ASSERT_EQ(masked.blocks.size(), 1u);
}

TEST_F(BlockDetection, AFrameWithoutDepthIsAProblemNotAGuess) {
  sim::Scene s = scene();
  add_block(s, BlockColour::kRed, BlockSize::kLarge, -0.25, 0.3, 0.0);
  camera::Snapshot shot = snap(s);
  shot.frame.depth_mm.setTo(0);
  const BlockDetections found = detect(shot);
  EXPECT_TRUE(found.blocks.empty());
  EXPECT_NE(found.problem.find("depth"), std::string::npos) << found.problem;
}

TEST_F(BlockDetection, PerceptionCalibratesFromTheTagsThenDetectsWithThatPose) {
  sim::Scene s = scene();
  add_block(s, BlockColour::kViolet, BlockSize::kSmall, 0.05, 0.2, 0.3);
  const camera::Snapshot shot = snap(s);
  Perception perception(robot, board);
  const BlockDetections& before = perception.detect(shot.frame, shot.arm_joints_rad);
  EXPECT_NE(before.problem.find("not calibrated"), std::string::npos) << before.problem;
  auto cal = perception.calibrate(shot.frame);
  ASSERT_TRUE(cal.ok()) << cal.error().message;
  const BlockDetections& found = perception.detect(shot.frame, shot.arm_joints_rad);
  ASSERT_EQ(found.blocks.size(), 1u);
  EXPECT_LT((found.blocks[0].top_centre_world_m - Vec3(0.05, 0.2, 0.025)).norm(), 0.003);
  EXPECT_FALSE(perception.arm_mask().empty());
}

TEST(ArmMaskTest, CoversTheToolAndTheElbowAtEveryPoseAndLittleElse) {
  const auto robot =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  const camera::Intrinsics k{640, 480, 608.0704, 608.2894, 317.8551, 239.5375, {}};
  const Transform T_world_camera = make_transform(
      Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix(), Vec3(0.0, 0.15, 1.0));
  ArmMask arm(robot);
  cv::Mat mask;
  for (const kinematics::JointArray& q :
       {robot.sleep_rad, robot.home_rad, kinematics::JointArray{0.8, 0.3, 0.4, 0.6, 0.0},
        kinematics::JointArray{-1.2, -0.2, 0.9, 0.8, 1.0}}) {
    arm.draw(q, k, T_world_camera, mask);
    const auto fk = kinematics::fk_pox_frames(robot, q);
    for (const Vec3& p : {Vec3(robot.T_world_base * fk.T_base_tool.translation()),
                          Vec3(robot.T_world_base * fk.T_base_joint[2].translation())}) {
      const auto px = world_to_pixel(p, k, T_world_camera);
      ASSERT_TRUE(px.has_value());
      if (!in_image(*px, k)) continue;
      EXPECT_NE(mask.at<std::uint8_t>(static_cast<int>(px->y()), static_cast<int>(px->x())), 0);
    }
    // The arm is a few links, not the board.
    EXPECT_LT(cv::countNonZero(mask), mask.total() / 5);
  }
}

}  // namespace
}  // namespace armlab::vision
