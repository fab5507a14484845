// Physics sanity of the simulated workcell: blocks settle, stacks stand or fall as real ones do,
// and the same scene and seed give the same poses bit for bit.

#include <gtest/gtest.h>

#include "armlab/world/scene.hpp"
#include "armlab/world/scoring.hpp"
#include "armlab/world/world.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

using std::chrono::milliseconds;

BlockState large_at(double x, double y, double z, BlockColour colour = BlockColour::kRed) {
  return {colour, BlockSize::kLarge, translation(Vec3(x, y, z))};
}

void run_for(World& world, double seconds) {
  const auto steps = static_cast<int>(seconds * 100.0);
  for (int i = 0; i < steps; ++i) world.step(milliseconds(10));
}

TEST(Physics, ABlockDroppedFrom5cmSettlesFlatOnTheBoard) {
  const double half = kLargeBlockSide_m / 2.0;
  World world({large_at(0.1, 0.2, half + 0.05)});
  run_for(world, 1.5);
  const BlockState b = world.block(0);
  EXPECT_NEAR(b.T_world_block.translation().z(), half, 0.0005);
  EXPECT_NEAR(b.T_world_block.translation().x(), 0.1, 0.001);
  EXPECT_NEAR(b.T_world_block.translation().y(), 0.2, 0.001);
  EXPECT_LT(world.block_speed_m_s(0), 1e-3);
  EXPECT_EQ(find_stacks(world.blocks()).size(), 1u);
}

TEST(Physics, AStackOfFiveCentredLargeBlocksStandsForTenSeconds) {
  std::vector<BlockState> blocks;
  blocks.reserve(5);
  for (int i = 0; i < 5; ++i) {
    blocks.push_back(
        large_at(0.0, 0.25, kLargeBlockSide_m * (i + 0.5), static_cast<BlockColour>(i)));
  }
  World world(blocks);
  run_for(world, 10.0);
  EXPECT_EQ(world.time(), std::chrono::seconds(10));
  for (int i = 0; i < 5; ++i) {
    const Vec3 p = world.block(i).T_world_block.translation();
    EXPECT_NEAR(p.x(), 0.0, 0.001) << "block " << i;
    EXPECT_NEAR(p.y(), 0.25, 0.001) << "block " << i;
    EXPECT_NEAR(p.z(), kLargeBlockSide_m * (i + 0.5), 0.002) << "block " << i;
  }
  const auto stacks = find_stacks(world.blocks());
  ASSERT_EQ(stacks.size(), 1u);
  EXPECT_EQ(stacks[0].blocks.size(), 5u);
}

TEST(Physics, AMisalignedStackOfTenLargeBlocksStandsForAMinuteWithoutCreeping) {
  // As the arm builds them: each block a few millimetres off the centre line and a few degrees off
  // in yaw. Soft contacts with MuJoCo's default friction impedance let this stack creep apart
  // (0.3 mm/s) and fall within 20 s; a wooden stack does not move.
  const double s = kLargeBlockSide_m;
  const double dx[5] = {0.0, 0.003, -0.002, 0.004, -0.003};
  const double dy[5] = {0.0, -0.002, 0.003, 0.001, -0.004};
  const double yaw[5] = {0.0, 0.15, -0.1, 0.2, -0.05};
  std::vector<BlockState> blocks;
  for (int i = 0; i < 10; ++i) {
    Transform T = translation(Vec3(0.1 + dx[i % 5], 0.2 + dy[i % 5], s * (i + 0.5) + 0.0005));
    T.linear() = Eigen::AngleAxisd(yaw[i % 5], Vec3::UnitZ()).toRotationMatrix();
    blocks.push_back({static_cast<BlockColour>(i % 6), BlockSize::kLarge, T});
  }
  World world(blocks);
  run_for(world, 1.0);
  const Vec3 settled = world.block(9).T_world_block.translation();
  EXPECT_NEAR(settled.z(), 9.5 * s, 0.002);
  run_for(world, 60.0);
  const Vec3 later = world.block(9).T_world_block.translation();
  EXPECT_LT((later - settled).head<2>().norm(), 0.001) << "the top block crept";
  const auto stacks = find_stacks(world.blocks());
  ASSERT_EQ(stacks.size(), 1u);
  EXPECT_EQ(stacks[0].blocks.size(), 10u);
}

TEST(Physics, ABlockTwentyMillimetresOffCentreOnATwoBlockStackFalls) {
  const double s = kLargeBlockSide_m;
  World world(
      {large_at(0.0, 0.25, s * 0.5), large_at(0.0, 0.25, s * 1.5), large_at(0.020, 0.25, s * 2.5)});
  run_for(world, 2.0);
  const Vec3 top = world.block(2).T_world_block.translation();
  EXPECT_LT(top.z(), 2.0 * s) << "the top block should have fallen off";
  // The two below it still stand.
  EXPECT_NEAR(world.block(1).T_world_block.translation().z(), 1.5 * s, 0.002);
  for (const auto& stack : find_stacks(world.blocks())) EXPECT_LT(stack.blocks.size(), 3u);
}

TEST(Physics, ABlockTenMillimetresOffCentreOnATwoBlockStackStays) {
  // The counterpart of the falling case: under half a side off, the centre of mass is supported.
  const double s = kLargeBlockSide_m;
  World world(
      {large_at(0.0, 0.25, s * 0.5), large_at(0.0, 0.25, s * 1.5), large_at(0.010, 0.25, s * 2.5)});
  run_for(world, 2.0);
  EXPECT_NEAR(world.block(2).T_world_block.translation().z(), 2.5 * s, 0.002);
  EXPECT_NEAR(world.block(2).T_world_block.translation().x(), 0.010, 0.001);
}

TEST(Physics, DistractorsStandWhereTheyArePutAndAreNoBlocks) {
  config::Diagnostics diag;
  const Scene scene =
      load_scene(testing::source_path("config/sim/pick_n_sort_level3.yaml"), std::nullopt, diag);
  ASSERT_TRUE(diag.empty());
  World world(scene);
  run_for(world, 1.0);
  ASSERT_EQ(world.distractor_count(), 2u);
  EXPECT_EQ(world.block_count(), scene.blocks.size());
  for (std::size_t i = 0; i < world.distractor_count(); ++i) {
    const Transform& start = scene.distractors[i].T_world_object;
    const Transform now = world.distractor(i).T_world_object;
    EXPECT_LT((now.translation() - start.translation()).norm(), 0.001) << "distractor " << i;
    EXPECT_GT(now.rotation()(2, 2), 0.999) << "distractor " << i << " stays upright";
  }
  // The camera sees them: a cylinder, and an arch of two legs and a lintel.
  RenderScene render;
  world.append_render_primitives(render);
  EXPECT_EQ(render.primitives.size(), scene.blocks.size() + 1 + 3);
}

TEST(Physics, TwoRunsOfTheSameSceneAndSeedEndWithIdenticalBlockPoses) {
  // Twelve blocks of two sizes, some pre-stacked up to four high.
  config::Diagnostics diag;
  const Scene scene = load_scene(testing::source_path("config/sim/line_em_up.yaml"), 7, diag);
  ASSERT_TRUE(diag.empty());
  ASSERT_EQ(scene.blocks.size(), 12u);
  std::vector<std::vector<BlockState>> ends;
  for (int run = 0; run < 2; ++run) {
    World world(scene.blocks);
    // An odd control period: the world carries the remainder of each 2 ms step over.
    for (int i = 0; i < 300; ++i) world.step(std::chrono::microseconds(3300));
    ends.push_back(world.blocks());
  }
  for (std::size_t i = 0; i < scene.blocks.size(); ++i) {
    const auto& a = ends[0][i].T_world_block;
    const auto& b = ends[1][i].T_world_block;
    EXPECT_TRUE(a.matrix() == b.matrix()) << "block " << i << " differs between runs";
  }
  // And the pre-stacked blocks did move (the test would be empty if nothing happened).
  double moved = 0.0;
  for (std::size_t i = 0; i < scene.blocks.size(); ++i) {
    moved += (ends[0][i].T_world_block.translation() - scene.blocks[i].T_world_block.translation())
                 .norm();
  }
  EXPECT_GT(moved, 0.0);
}

}  // namespace
}  // namespace armlab::sim
