#pragma once
// Where a block can be put down in a region: a spot on the board whose footprint lies inside the
// region, clear of every block already there by room for the open fingers, and that the arm can
// reach. What sort, unstack and any "place in a region" need. Plain geometry on the blocks as the
// tracker last saw them; the arm's reach is asked of the caller (an IK check), only for spots that
// pass the rest, best first.
//
// World frame (the board, z up), metres. Allocates; not for the control tick.

#include <functional>
#include <optional>
#include <span>

#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::planner {

struct SpotRules {
  // The board's extent: what a half-plane is clipped to.
  BoxRegion board{-0.5, 0.5, -0.175, 0.475};
  double edge_margin_m = 0.015;  // the footprint this far inside the region and the board
  // Between a block's footprint and the next (each taken as the circle round its square, any yaw):
  // the open fingers go down beside the block being put, and beside it when it is picked again.
  double gap_m = 0.030;
  // From the centre to a neighbour whose top is above the gripper's bar when the block is put
  // down (a stack): the bar reaches 45 mm either side of the tool, its underside about 30 mm above
  // the middle of the block in the fingers.
  double tall_clear_m = 0.055;
  double bar_above_centre_m = 0.030;
  double grid_m = 0.005;  // candidate spots on this grid
  // From the arm's waist axis: its base and the links folded over it take the middle.
  double min_reach_m = 0.15;
};

// The spot nearest `prefer_m` (horizontal) for a block of side `side_m`, its faces square to the
// world axes, inside `region`, clear of `occupied` and accepted by `reachable`; nothing when no
// spot qualifies. `base_m`: the waist axis.
std::optional<Vec2> find_free_spot(const Region& region, double side_m,
                                   std::span<const BlockPose> occupied, const Vec2& prefer_m,
                                   const Vec2& base_m, const SpotRules& rules,
                                   const std::function<bool(const Vec2&)>& reachable);

}  // namespace armlab::planner
