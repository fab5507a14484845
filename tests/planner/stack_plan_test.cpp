#include "armlab/planner/stack_plan.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "armlab/core/units.hpp"

namespace armlab::planner {
namespace {

constexpr double kLarge_m = 0.038;
constexpr double kSmall_m = 0.025;

BoardBlock block(double side_m, double x, double y, double z = -1) {
  return {Transform(Eigen::Translation3d(x, y, z < 0 ? side_m / 2 : z)), side_m,
          side_m == kLarge_m};
}

TEST(PlanStacks, ThreeLargeBlocksGoOnTheFreeTagNearestTheArmNearestBlocksFirst) {
  const std::vector<Vec3> tags{{0.30, 0.0, 0.0}, {-0.20, 0.0, 0.0}, {0.0, 0.35, 0.0}};
  const std::vector<BoardBlock>
      blocks{
          block(kLarge_m, -0.20, 0.03),  // on the nearest tag: it is not free
          block(kLarge_m, 0.20, 0.10),        block(kSmall_m, 0.20, -0.05),
          block(kLarge_m, 0.10, 0.20),        block(kLarge_m, 0.0, -0.20),
          block(kLarge_m, 0.10, 0.10, 0.057),  // on top of something: not on the board
      };
  const auto stacks = plan_stacks(blocks, tags, 3, Vec3::Zero());
  ASSERT_EQ(stacks.size(), 1u);
  EXPECT_EQ(stacks[0].base_m, Vec3(0.30, 0.0, 0.0));
  // Large, standing on the board, nearest to the tag first; the small block and the raised one
  // stay.
  EXPECT_EQ(stacks[0].blocks, (std::vector<std::size_t>{1, 3, 4}));
}

TEST(PlanStacks, FewerThanAStackOfBlocksBuildsNothing) {
  const std::vector<BoardBlock> blocks{block(kLarge_m, 0.1, 0.1), block(kLarge_m, -0.1, 0.1)};
  EXPECT_TRUE(plan_stacks(blocks, {{0.3, 0.0, 0.0}}, 3, Vec3::Zero()).empty());
}

TEST(BlockPose, TheYawIsTheSideFacesWhicheverFaceIsUp) {
  BoardBlock b = block(kLarge_m, 0.1, 0.2);
  b.T_world_block.linear() = Eigen::AngleAxisd(0.4, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(std::remainder(block_pose(b.T_world_block, b.side_m).yaw_rad - 0.4, kPi / 2), 0.0,
              1e-12);
  // Rolled onto a side face, then turned: the yaw is still the turn.
  b.T_world_block.linear() =
      (Eigen::AngleAxisd(0.4, Vec3::UnitZ()) * Eigen::AngleAxisd(kPi / 2, Vec3::UnitX()))
          .toRotationMatrix();
  EXPECT_NEAR(std::remainder(block_pose(b.T_world_block, b.side_m).yaw_rad - 0.4, kPi / 2), 0.0,
              1e-12);
  EXPECT_EQ(block_pose(b.T_world_block, b.side_m).centre_m, Vec3(0.1, 0.2, kLarge_m / 2));
}

}  // namespace
}  // namespace armlab::planner
