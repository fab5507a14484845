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
  const GraspClearance g = choose_grasp(block(0.1, 0.2), {}, gripper());
  EXPECT_FALSE(g.take_across);
}

TEST(GraspChoice, ANeighbourWhereAFingerWouldGoTurnsTheGraspAQuarter) {
  // Square to the world, a neighbour 60 mm along x: the fingers closing along x would land on
  // it (finger 37 mm out, pad 8 mm: 45 mm, the neighbour's face at 41 mm).
  const std::vector<BlockPose> around{block(0.16, 0.2)};
  const GraspClearance g = choose_grasp(block(0.1, 0.2), around, gripper());
  EXPECT_EQ(g.along_m, 0.0);
  EXPECT_GT(g.across_m, 0.02);
  EXPECT_TRUE(g.take_across);
  // The same neighbour along y instead: the usual grasp closes along x, clear of it.
  const std::vector<BlockPose> beside{block(0.1, 0.26)};
  EXPECT_FALSE(choose_grasp(block(0.1, 0.2), beside, gripper()).take_across);
}

TEST(GraspChoice, TheBlocksYawTurnsTheFingersWithIt) {
  // Turned 30 deg: its usual grasp closes along 30 deg; a neighbour 60 mm out along that line.
  const double yaw = 30.0 * kPi / 180.0;
  const std::vector<BlockPose> around{
      block(0.1 + 0.06 * std::cos(yaw), 0.2 + 0.06 * std::sin(yaw))};
  EXPECT_TRUE(choose_grasp(block(0.1, 0.2, yaw), around, gripper()).take_across);
}

TEST(GraspChoice, BlocksOnBothSidesLeaveTheUsualGraspUnlessTheOtherClearsByMore) {
  // Neighbours 70 mm along x and 72 mm along y: about the same room either way.
  const std::vector<BlockPose> around{block(0.17, 0.2), block(0.1, 0.272)};
  const GraspClearance g = choose_grasp(block(0.1, 0.2), around, gripper());
  EXPECT_NEAR(g.across_m - g.along_m, 0.002, 1e-9);
  EXPECT_FALSE(g.take_across);
}

}  // namespace
}  // namespace armlab::planner
