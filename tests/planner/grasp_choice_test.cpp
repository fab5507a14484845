// Which pair of faces the fingers close on, from the blocks around.

#include "armlab/planner/grasp_choice.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "support/property.hpp"

namespace armlab::planner {
namespace {

const kinematics::GripperSpec& gripper() {
  static const kinematics::RobotModel model =
      kinematics::load_robot_model(testing::source_path("config/rx200.yaml"));
  return model.gripper;
}

BlockPose block(double x, double y, double yaw_rad = 0.0) {
  BlockPose b;
  b.centre_m = Vec3(x, y, 0.019);
  b.yaw_rad = yaw_rad;
  b.side_m = 0.038;
  return b;
}

TEST(GraspChoice, AloneTheUsualGraspIsTaken) {
  const GraspClearance g = choose_grasp(block(0.1, 0.2), 0.0, {}, gripper());
  EXPECT_FALSE(g.take_other);
}

TEST(GraspChoice, ANeighbourWhereAFingerWouldGoTurnsTheGraspAQuarter) {
  // Square to the world, a neighbour 55 mm along x: the fingers closing along x would land on
  // it (open, the grip face 37 - 5 mm out, the pad 8 mm thick: 40 mm; the neighbour's face at
  // 36 mm).
  const std::vector<BlockPose> around{block(0.155, 0.2)};
  const GraspClearance g = choose_grasp(block(0.1, 0.2), 0.0, around, gripper());
  EXPECT_EQ(g.usual_m, 0.0);
  EXPECT_GT(g.other_m, 0.02);
  EXPECT_TRUE(g.take_other);
  // The same neighbour along y instead: the usual grasp closes along x, clear of it.
  const std::vector<BlockPose> beside{block(0.1, 0.26)};
  EXPECT_FALSE(choose_grasp(block(0.1, 0.2), 0.0, beside, gripper()).take_other);
}

TEST(GraspChoice, TheBlocksYawTurnsTheFingersWithIt) {
  // Turned 30 deg: its usual grasp closes along 30 deg; a neighbour 60 mm out along that line.
  const double yaw = 30.0 * kPi / 180.0;
  const std::vector<BlockPose> around{
      block(0.1 + 0.06 * std::cos(yaw), 0.2 + 0.06 * std::sin(yaw))};
  EXPECT_TRUE(choose_grasp(block(0.1, 0.2, yaw), yaw, around, gripper()).take_other);
}

TEST(GraspChoice, TheUsualAxisNotTheBlocksYawSaysWhereTheFingersGo) {
  // Square to the world, but the wrist's usual turn closes the fingers along y (a quarter from
  // the block's yaw, as for a block the arm reaches side-on): a neighbour along y is in their way,
  // one along x is not.
  const std::vector<BlockPose> along_y{block(0.1, 0.26)};
  EXPECT_TRUE(choose_grasp(block(0.1, 0.2), kPi / 2, along_y, gripper()).take_other);
  const std::vector<BlockPose> along_x{block(0.155, 0.2)};
  const GraspClearance g = choose_grasp(block(0.1, 0.2), kPi / 2, along_x, gripper());
  EXPECT_GT(g.usual_m, 0.02);
  EXPECT_EQ(g.other_m, 0.0);
  EXPECT_FALSE(g.take_other);
}

TEST(GraspChoice, BlocksOnBothSidesLeaveTheUsualGraspUnlessTheOtherClearsByMore) {
  // Neighbours 70 mm along x and 72 mm along y: about the same room either way.
  const std::vector<BlockPose> around{block(0.17, 0.2), block(0.1, 0.272)};
  const GraspClearance g = choose_grasp(block(0.1, 0.2), 0.0, around, gripper());
  EXPECT_NEAR(g.other_m - g.usual_m, 0.002, 1e-9);
  EXPECT_FALSE(g.take_other);
}

}  // namespace
}  // namespace armlab::planner
