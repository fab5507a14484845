#pragma once
// A task on any cell, from what its camera sees: calibrate the camera from the board's AprilTags,
// then run a task file (task_run.hpp) or, without one, the built-in pick 'n stack (stacking.hpp).
// What `armlabd sim run` does between bringing the cell up and scoring it, and what the daemon's
// planner thread does for `armlabctl task run` on the simulated or the real cell: the same code
// on every body, since it sees only Cell, never a simulator's truth.
//
// Planner side; allocates; runs on the one thread that drives the cell.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armlab/cell/cell.hpp"
#include "armlab/cell/cell_vision.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/cell/stacking.hpp"
#include "armlab/cell/task_run.hpp"
#include "armlab/planner/task_file.hpp"
#include "armlab/vision/calibration.hpp"

namespace armlab::cell {

struct CellTaskRequest {
  const planner::TaskFile* task = nullptr;  // nullptr: the built-in pick 'n stack
  std::vector<Vec3> tags_m;                 // the board's tags (stacks go on them)
  int stack_height = 3;                     // the built-in pick 'n stack's
  bool calibrate = true;  // false: the vision's calibration stands (no task without one)
  // Appended to the calibration's line (the simulator says how close to the true pose it came).
  std::function<std::string(const vision::ExtrinsicCalibration&)> calibration_note;
};

struct CellTaskResult {
  bool ok = false;
  std::string status;                                       // what the task did, or why it stopped
  std::optional<vision::ExtrinsicCalibration> calibration;  // when it calibrated
  std::optional<TaskRunResult> task_run;                    // with a task file
  StackingResult stacking;                                  // without one
};

// The camera pose as the lab finds it, from the tags in the camera's frame, said in one line (with
// `note`'s words after it); nothing when it failed (`why` says why, and so does the line).
std::optional<vision::ExtrinsicCalibration> calibrate_camera(
    Cell& cell, CellVision& vision, const CellDriver& driver,
    const std::function<std::string(const vision::ExtrinsicCalibration&)>& note, std::string& why);

// The arm must be idle or holding (a fault or e-stop is refused with the controller's reason).
CellTaskResult run_cell_task(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                             const CellTaskRequest& request, const CellDriver& driver);

}  // namespace armlab::cell
