#pragma once
// How high the arm passes over the board between two places. A move from above one block to above
// another is a joint move: the tool swings about the base on an arc, its height going from one
// end's to the other's. Over low blocks that clears everything; a stack standing near the arc
// (stack 'em high's first rainbow, while the second is built) is struck by the carried block or the
// open fingers. So the arc is checked against every block near it, and where it passes lower than
// a block's top plus what hangs below the tool, the transit is raised to one level height that
// clears the tallest of them.
//
// World frame, metres. Plain geometry; allocates nothing.

#include <optional>
#include <span>

#include "armlab/core/frames.hpp"
#include "armlab/planner/pick_place.hpp"

namespace armlab::planner {

struct TransitSpec {
  Vec3 base_m = Vec3::Zero();  // the arm's base (world): the arc's centre
  // What moves with the tool: how far it hangs below the tool point (a carried block's bottom),
  // and its horizontal reach around it (the open fingers, or the carried block's corners).
  double hang_below_m = 0.0;
  double reach_m = 0.0;
  double clearance_m = 0.025;  // passing this far above every top it comes near
  double margin_m = 0.015;     // near: within the reach plus this of a block's footprint
};

// The level height (world z of the tool point) a move from tool point `from_m` to `to_m` must be
// raised to, so that it clears every block of `around`; nothing when the move as it is clears them
// all. The tool's path is taken as the base-centred arc from one to the other, its height changing
// linearly along it. Blocks under either end are not in the way: the move lifts straight off them
// and goes straight down onto them.
std::optional<double> transit_height(const Vec3& from_m, const Vec3& to_m,
                                     std::span<const BlockPose> around, const TransitSpec& spec);

}  // namespace armlab::planner
