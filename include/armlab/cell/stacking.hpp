#pragma once
// Stacks the large blocks the camera sees on the board's free tags, on any cell: the pick 'n stack
// the lab runs, driven from what CellVision (cell_vision.hpp) sees, never from a simulator's
// truth (it is given a Cell, which offers none). Looks from where the arm is (sleep) and from its
// look pose (each hides what the other shows), plans the stacks (stack_plan.hpp), runs a StackTask
// per stack with the camera watching, goes back to the sleep pose and looks again to see each
// stack standing where it was built.
//
// Planner side; allocates. The same call runs in lockstep and in realtime (`advance`).

#include <cstddef>
#include <string>
#include <vector>

#include "armlab/cell/cell.hpp"
#include "armlab/cell/cell_vision.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/planner/pick_place.hpp"

namespace armlab::cell {

struct StackingRequest {
  std::vector<Vec3> tags_m;  // where stacks may go (the board's tags)
  int height = 3;            // blocks a stack
  int looks_before = 3;      // frames the world model sees from each pose before planning
  int looks_after = 3;       // and from the sleep pose after
  // Of those looks, a block seen in fewer is not trusted (a reflection, a passing shadow).
  int sightings_to_plan = 3;
};

struct StackingResult {
  bool ok = false;
  std::string status;  // what was done, or why it stopped
  std::size_t stacks_planned = 0;
  std::size_t blocks_placed = 0;
  std::size_t placed_unseen = 0;         // placed on a block no frame had seen since it was put
  std::size_t stacks_seen_standing = 0;  // by the last look
  bool parked = false;                   // at the sleep pose at the end
  std::vector<std::string> retries;      // each grasp tried again, and why
  // Each block placed on the one before: how far that one came to rest from its aim (StackTask).
  std::vector<double> landing_misses_m;
};

StackingResult run_stacking(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                            const StackingRequest& request, const CellDriver& driver);

}  // namespace armlab::cell
