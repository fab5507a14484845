#pragma once
// Drives a simulated cell (sim_cell.hpp) through a run: waits for the controller to come up,
// calibrates the camera from the board's AprilTags, stacks the large blocks the camera sees on the
// board's free tags (stacking.hpp: planned and checked from vision's world model only), lets
// everything settle, writes an image sequence if asked, and scores the scene's event from
// MuJoCo's ground truth. The truth is read for the score and for the errors reported against it
// (calibration), never by the stacking. The same function drives the lockstep and the realtime
// cell.
//
// Not realtime (the planner side of the cell); allocates.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armlab/cell/cell_vision.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/cell/sim_cell.hpp"
#include "armlab/cell/snapshots.hpp"
#include "armlab/cell/stacking.hpp"
#include "armlab/cell/task_run.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/world/scoring.hpp"

namespace armlab::cell {

struct SimRunOptions {
  bool calibrate = true;  // first find the camera from the board's AprilTags (and say how well)
  bool stack = true;      // false: keep the arm still (watch the physics, record frames)
  // With stack: run this task file (task_run.hpp) instead of the built-in pick 'n stack. Must
  // outlive the run.
  const planner::TaskFile* task = nullptr;
  double time_limit_s = 600.0;  // simulated time before giving up on the task
  double hold_s = 1.0;          // after the task: let the blocks settle before scoring
  std::filesystem::path
      frames_dir;  // non-empty: an image sequence, frame_00000/ ... (snapshot layout)
  double frame_period_s = 0.5;
  std::function<void(const std::string&)> progress;  // one line per step of the task
  // Asked every control period; when it says yes, a snapshot of the cell as it is goes to
  // snapshot_dir/snapshot_NNN (the command answers it from SIGUSR1).
  std::function<bool()> snapshot_requested;
  // Asked every control period; yes stops the task: the arm brakes to rest and holds, the run
  // still settles and scores (the command answers it from SIGINT and SIGTERM).
  std::function<bool()> stop_requested;
  std::filesystem::path snapshot_dir = "runs";
  CellVisionOptions vision;  // the camera's look rate, the detector and the world model
};

// One line the run said (a step begun), at the cell's time since the run started.
struct SimRunStep {
  double at_s = 0.0;
  std::string what;
};

struct SimRunResult {
  std::optional<vision::ExtrinsicCalibration> calibration;  // when asked for and it succeeded
  std::optional<vision::PoseError> calibration_error;       // against the scene's true camera pose
  bool task_ok = false;
  std::string task_status;  // what the task did, or why it stopped
  sim::ScoreReport score;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  std::size_t frames_written = 0;
  std::vector<sim::BlockState> blocks;    // at the end
  StackingResult stacking;                // what the stacking saw and did
  std::optional<TaskRunResult> task_run;  // what the task file's run did (options.task)
  std::size_t looks = 0;                  // frames vision looked at
  std::vector<SimRunStep> steps;          // every line said, in order
  std::vector<vision::WorldBlock> world;  // the world model's blocks at the end
  std::vector<std::string> colour_names;  // WorldBlock::colour indexes these
};

// An exception from a callback or a step brakes the arm to rest (brake_after_error) and is
// rethrown.
SimRunResult run_sim(SimCell& cell, const SimRunOptions& options);

}  // namespace armlab::cell
