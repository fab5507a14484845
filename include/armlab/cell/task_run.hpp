#pragma once
// Runs a checked task file (planner/task_file.hpp) on any cell, from what its camera sees: the
// executor behind `armlabd sim run --task` and the lab's events other than the hard-wired pick 'n
// stack. It looks from where the arm is and from the look pose, follows every block it trusts,
// and runs the steps in order: moves to named poses or joints, waits, unstacks (the top blocks of
// each stack in a region to free spots), sorts (each block to a free spot of its size's or
// colour's region), lines up (blocks in colour order on slots along a segment, the fingers across
// the line), and stacks (in colour order or any, on a point or a free tag, or as high as the arm
// reaches). Every block is moved by a StackTask (a stack of one when it goes to a spot), so each
// pick has its grasp choice and its retries from a fresh look.
//
// A block the arm cannot reach, or that is not found again, is reported and skipped; a fault or an
// e-stop from the controller ends the task with the controller's reason; out of time or a stop
// asked brakes the arm to rest.
//
// Planner side; allocates. The same call runs in lockstep and in realtime (`advance`).

#include <cstddef>
#include <string>
#include <vector>

#include "armlab/cell/cell.hpp"
#include "armlab/cell/cell_vision.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/planner/block_tracker.hpp"
#include "armlab/planner/free_spot.hpp"
#include "armlab/planner/task.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::cell {

struct TaskRunRequest {
  std::vector<Vec3> tags_m;   // the board's tags, for places on a tag
  int looks = 3;              // frames the world model sees from each pose before the first step
  int sightings_to_plan = 3;  // a block seen in fewer frames is not trusted
  planner::SpotRules spots;   // where blocks may be put down in a region
};

struct TaskRunResult {
  bool ok = false;
  std::string status;  // what was done, or why it stopped (with the step's file:line:column)
  std::size_t steps_done = 0;
  std::size_t blocks_moved = 0;
  std::vector<std::string> retries;  // each grasp tried again, and why
  // Each block placed on the one before: how far that one came to rest from its aim (StackTask).
  std::vector<double> landing_misses_m;
  std::vector<std::string> skipped;  // each block left where it was, and why
  int stack_limit = 0;               // for a stack as high as possible: the blocks the arm reaches
  // ... and the blocks it would reach with the fingers level where straight down fails
  int level_stack_limit = 0;
};

TaskRunResult run_task(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                       const planner::TaskFile& task, const TaskRunRequest& request,
                       const CellDriver& driver);

// What a task does before it plans: looks `looks` frames from where the arm is, moves to the look
// pose and looks again (each pose hides what the other shows; the world model keeps what it saw
// while it is hidden). "" when done, else why not ("interrupted: while looking, before the first
// <first>", or the move's failure).
std::string survey(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                   const CellDriver& driver, int looks, const std::string& first);

// Runs `task` to its end with the camera watching: every control period the world model's newest
// look goes to `tracker`, the task steps and its command goes to the controller, and its status is
// said when it changes. "" when the task finished (done or failed: ask it); otherwise why it did
// not: out of time (the arm braked to rest) or interrupted (a stop asked).
std::string drive_task(Cell& cell, CellVision& vision, planner::BlockTracker& tracker,
                       planner::Task& task, planner::CommandIds& ids, const CellDriver& driver);

}  // namespace armlab::cell
