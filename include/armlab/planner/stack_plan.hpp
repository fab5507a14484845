#pragma once
// Which blocks go on which tag for a stacking event, and a block's pose as the planner takes it,
// from what is seen on the board (the simulator's truth today, vision's world model next): plain
// geometry, no physics.
//
// World frame, metres. Allocates; not for the control tick.

#include <cstddef>
#include <vector>

#include "armlab/core/frames.hpp"
#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/stack_task.hpp"

namespace armlab::planner {

// A block on the board as the stack planner needs it.
struct BoardBlock {
  Transform T_world_block = Transform::Identity();  // its centre
  double side_m = 0.0;
  bool large = false;
};

// True when the block rests on the board (not on another block, not tipped over).
bool stands_on_board(const BoardBlock& block);

// Stacks of `height` large blocks standing on the board, each on the free tag (no block within
// reach of its footprint) nearest the arm, from the blocks nearest that tag. Fewer blocks than a
// stack are left where they are. The request's indices are into `blocks`.
std::vector<StackRequest> plan_stacks(const std::vector<BoardBlock>& blocks,
                                      const std::vector<Vec3>& tags_m, int height,
                                      const Vec3& arm_base_world);

// A block's pose for a pick: centre, yaw about the world z axis of whichever face is up.
BlockPose block_pose(const Transform& T_world_block, double side_m);

}  // namespace armlab::planner
