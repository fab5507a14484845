// How high the arm passes between two places: over low blocks as it is, over a stack near its arc
// raised to clear the stack.

#include "armlab/planner/transit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace armlab::planner {
namespace {

constexpr double kSide_m = 0.038;

// A stack of `count` large blocks at (x, y): its top block, the one a transit must clear.
BlockPose stack_top(double x, double y, int count) {
  BlockPose b;
  b.centre_m = Vec3(x, y, kSide_m * (count - 0.5));
  b.side_m = kSide_m;
  return b;
}

// The carried large block's bottom 24 mm under the tool, its corners and the open fingers 40 mm
// around it; the base at the origin.
TransitSpec spec() {
  TransitSpec s;
  s.hang_below_m = 0.024;
  s.reach_m = 0.040;
  return s;
}

// From above a block 250 mm out on +x to above a place 250 mm out on +y: a quarter turn about the
// base, the tool 94 mm over the board at both ends.
const Vec3 kFrom(0.25, 0.0, 0.094);
const Vec3 kTo(0.0, 0.25, 0.094);

TEST(TransitHeight, NothingNearTheArcLeavesTheMoveAsItIs) {
  EXPECT_FALSE(transit_height(kFrom, kTo, {}, spec()));
  // A tall stack well off the arc: inside it (near the base) and outside it.
  const std::vector<BlockPose> off{stack_top(0.08, 0.08, 6), stack_top(0.30, 0.30, 6)};
  EXPECT_FALSE(transit_height(kFrom, kTo, off, spec()));
}

TEST(TransitHeight, SingleBlocksOnTheArcAreClearedAtTheHoverHeight) {
  // One large block on the board, its top at 38 mm: the carried block's bottom passes 70 mm over
  // the board, 32 mm over it.
  const double mid = 0.25 * std::sqrt(0.5);
  EXPECT_FALSE(transit_height(kFrom, kTo, std::vector{stack_top(mid, mid, 1)}, spec()));
}

TEST(TransitHeight, AStackOnTheArcRaisesTheTransitToClearItsTop) {
  // Five high, 190 mm, midway: the transit rises to its top plus the carried block's hang and the
  // clearance: 190 + 24 + 25 mm.
  const double mid = 0.25 * std::sqrt(0.5);
  const auto z = transit_height(kFrom, kTo, std::vector{stack_top(mid, mid, 5)}, spec());
  ASSERT_TRUE(z);
  EXPECT_NEAR(*z, 0.190 + 0.024 + 0.025, 1e-9);
  // The tallest of several sets it, whatever their order.
  const std::vector<BlockPose> two{stack_top(mid, mid, 3), stack_top(0.25, 0.08, 5)};
  const auto z2 = transit_height(kFrom, kTo, two, spec());
  ASSERT_TRUE(z2);
  EXPECT_NEAR(*z2, 0.239, 1e-9);
}

TEST(TransitHeight, TheArcNotTheStraightLineIsWhatPasses) {
  // A quarter turn 300 mm out: a stack on the chord from one end to the other, 212 mm from the
  // base, is not on the arc the waist swings the tool along: nothing to clear. On the arc: raised.
  const Vec3 from(0.30, 0.0, 0.094);
  const Vec3 to(0.0, 0.30, 0.094);
  const std::vector<BlockPose> on_chord{stack_top(0.15, 0.15, 5)};
  EXPECT_FALSE(transit_height(from, to, on_chord, spec()));
  const std::vector<BlockPose> on_arc{stack_top(0.30 * std::cos(0.3), 0.30 * std::sin(0.3), 5)};
  EXPECT_TRUE(transit_height(from, to, on_arc, spec()));
}

TEST(TransitHeight, TheStacksUnderEitherEndAreLeftToTheLiftAndTheDescent) {
  // Going to the top of a four-high stack (its top 152 mm, the tool to 249 mm over it), and coming
  // from it to a low place: the stack is what the move goes onto or leaves, not in its way.
  const Vec3 above_stack(0.0, 0.25, 0.249);
  const std::vector<BlockPose> stack{stack_top(0.0, 0.25, 4)};
  EXPECT_FALSE(transit_height(kFrom, above_stack, stack, spec()));
  EXPECT_FALSE(transit_height(above_stack, kFrom, stack, spec()));
  // But a second stack as tall beside the first, on the way: raised over it, never below the
  // higher end.
  const std::vector<BlockPose> both{stack_top(0.0, 0.25, 4), stack_top(0.25, 0.07, 4)};
  const auto z = transit_height(kFrom, above_stack, both, spec());
  ASSERT_TRUE(z);
  EXPECT_NEAR(*z, 0.249, 1e-9);
  // Coming off the top of one stack 30 mm above it, down past its edge: not raised either.
  const Vec3 off_stack(0.0, 0.25, 0.182);
  EXPECT_FALSE(transit_height(off_stack, kFrom, stack, spec()));
}

TEST(TransitHeight, TheSwingGoesTheShortWayRound) {
  // From +y to -y past +x (a half turn less a little): the stack on -x is not passed.
  const Vec3 from(0.02, 0.25, 0.094);
  const Vec3 to(0.02, -0.25, 0.094);
  EXPECT_FALSE(transit_height(from, to, std::vector{stack_top(-0.25, 0.0, 5)}, spec()));
  EXPECT_TRUE(transit_height(from, to, std::vector{stack_top(0.25, 0.0, 5)}, spec()));
}

}  // namespace
}  // namespace armlab::planner
