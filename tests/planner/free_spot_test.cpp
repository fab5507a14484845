// Where a block can be put down in a region: inside it, clear of the others, reachable.

#include "armlab/planner/free_spot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace armlab::planner {
namespace {

constexpr double kLarge_m = 0.038;

Region box(double x0, double x1, double y0, double y1) {
  return Region{"zone", BoxRegion{x0, x1, y0, y1}, false, {}};
}

BlockPose block_at(double x, double y, double side = kLarge_m) {
  BlockPose b;
  b.centre_m = Vec3(x, y, side / 2);
  b.side_m = side;
  return b;
}

const auto kAnywhere = [](const Vec2&) { return true; };

TEST(FreeSpot, IsTheSpotNearestThePreferredPointWithTheFootprintInside) {
  const SpotRules rules;
  const Region zone = box(0.0, 0.5, -0.175, 0.0);
  const auto spot =
      find_free_spot(zone, kLarge_m, {}, Vec2(0.3, 0.2), Vec2::Zero(), rules, kAnywhere);
  ASSERT_TRUE(spot);
  // Straight "below" the preferred point, the footprint just inside the zone's top edge.
  EXPECT_NEAR(spot->x(), 0.3, rules.grid_m);
  EXPECT_LE(spot->y() + kLarge_m / 2 + rules.edge_margin_m, 1e-9);
  EXPECT_GT(spot->y() + kLarge_m / 2 + rules.edge_margin_m, -rules.grid_m - 1e-9);
}

TEST(FreeSpot, KeepsRoomForTheFingersFromEveryBlockThere) {
  const SpotRules rules;
  const Region zone = box(0.1, 0.4, -0.175, 0.0);
  std::vector<BlockPose> there{block_at(0.2, -0.05), block_at(0.3, -0.05), block_at(0.25, -0.12)};
  const Vec2 prefer(0.25, -0.06);
  const auto spot = find_free_spot(zone, kLarge_m, there, prefer, Vec2::Zero(), rules, kAnywhere);
  ASSERT_TRUE(spot);
  const double needed = 2 * kLarge_m * std::sqrt(0.5) + rules.gap_m;
  for (const BlockPose& b : there) EXPECT_GE((*spot - b.centre_m.head<2>()).norm(), needed - 1e-9);
  // And not farther than it has to be: a spot one grid step nearer the preferred point is taken
  // or is too close to a block.
  EXPECT_LT((*spot - prefer).norm(), 0.12);
}

TEST(FreeSpot, AskTheArmOnlyAboutSpotsThatPassTheRestAndTakesTheFirstItReaches) {
  const SpotRules rules;
  const Region zone = box(-0.5, 0.0, -0.175, 0.0);
  int asked = 0;
  // The arm reaches nothing nearer than 0.3 m from its base.
  const auto far_enough = [&](const Vec2& p) {
    ++asked;
    EXPECT_LE(p.x() + kLarge_m / 2, 1e-9);
    return p.norm() >= 0.3;
  };
  const auto spot =
      find_free_spot(zone, kLarge_m, {}, Vec2(-0.05, -0.05), Vec2::Zero(), rules, far_enough);
  ASSERT_TRUE(spot);
  EXPECT_GE(spot->norm(), 0.3);
  EXPECT_GT(asked, 1);
}

TEST(FreeSpot, NoneWhenTheRegionIsFullOrTooSmall) {
  const SpotRules rules;
  const Region tiny = box(0.2, 0.23, 0.2, 0.23);  // narrower than a block
  EXPECT_FALSE(find_free_spot(tiny, kLarge_m, {}, Vec2(0.2, 0.2), Vec2::Zero(), rules, kAnywhere));
  const Region zone = box(0.2, 0.28, 0.2, 0.28);
  const std::vector<BlockPose> full{block_at(0.24, 0.24)};
  EXPECT_TRUE(find_free_spot(zone, kLarge_m, {}, Vec2(0.2, 0.2), Vec2::Zero(), rules, kAnywhere));
  EXPECT_FALSE(
      find_free_spot(zone, kLarge_m, full, Vec2(0.2, 0.2), Vec2::Zero(), rules, kAnywhere));
}

TEST(FreeSpot, AHalfPlaneIsClippedToTheBoardAndKeepsTheArmsBaseClear) {
  const SpotRules rules;
  const Region front{"front", HalfPlaneRegion{Vec2::Zero(), Vec2(0.0, 1.0)}, false, {}};
  const auto spot =
      find_free_spot(front, kLarge_m, {}, Vec2(0.0, 0.0), Vec2::Zero(), rules, kAnywhere);
  ASSERT_TRUE(spot);
  EXPECT_GE(spot->norm(), rules.min_reach_m - 1e-9);
  EXPECT_GE(spot->y() - kLarge_m / 2, -1e-9);
  const auto corner =
      find_free_spot(front, kLarge_m, {}, Vec2(0.9, 0.9), Vec2::Zero(), rules, kAnywhere);
  ASSERT_TRUE(corner);
  EXPECT_LE(corner->x() + kLarge_m / 2 + rules.edge_margin_m, rules.board.x_max_m + 1e-9);
  EXPECT_LE(corner->y() + kLarge_m / 2 + rules.edge_margin_m, rules.board.y_max_m + 1e-9);
}

TEST(FreeSpot, AStackNearbyKeepsTheGrippersBarClear) {
  const SpotRules rules;
  const Region zone = box(0.0, 0.5, 0.0, 0.3);
  BlockPose single = block_at(0.25, 0.15);
  BlockPose stack_top = block_at(0.25, 0.15);
  stack_top.centre_m.z() = 2.5 * kLarge_m;  // the third block of a stack
  const Vec2 prefer(0.25, 0.15);
  // A small block put down: beside a lone large block its fingers' room is enough; beside a
  // stack the bar needs more.
  const double small = 0.025;
  const double r_large = kLarge_m * std::sqrt(0.5);
  const double r_small = small * std::sqrt(0.5);
  const auto by_single =
      find_free_spot(zone, small, std::vector{single}, prefer, Vec2::Zero(), rules, kAnywhere);
  const auto by_stack =
      find_free_spot(zone, small, std::vector{stack_top}, prefer, Vec2::Zero(), rules, kAnywhere);
  ASSERT_TRUE(by_single && by_stack);
  EXPECT_NEAR((*by_single - prefer).norm(), r_large + r_small + rules.gap_m, 2 * rules.grid_m);
  EXPECT_NEAR((*by_stack - prefer).norm(), r_large + rules.tall_clear_m, 2 * rules.grid_m);
  EXPECT_GT((*by_stack - prefer).norm(), (*by_single - prefer).norm() + 0.005);
}

}  // namespace
}  // namespace armlab::planner
