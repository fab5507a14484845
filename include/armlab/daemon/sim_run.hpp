#pragma once
// Drives a simulated cell (sim_cell.hpp) through a run: waits for the controller to come up,
// calibrates the camera from the board's AprilTags (vision), stacks the scene's large blocks on the board's tags (one StackTask per stack, blocks located
// from the ground truth until the vision module gives the world model), lets everything settle,
// writes an image sequence if asked, and scores the scene's event from MuJoCo's ground truth.
// The same function drives the lockstep and the realtime cell.
//
// Not realtime (the planner side of the cell); allocates.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armlab/daemon/sim_cell.hpp"
#include "armlab/planner/stack_task.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/world/scoring.hpp"

namespace armlab::daemon {

struct SimRunOptions {
  bool calibrate = true;         // first find the camera from the board's AprilTags (and say how well)
  bool stack = true;             // false: keep the arm still (watch the physics, record frames)
  double time_limit_s = 600.0;   // simulated time before giving up on the task
  double hold_s = 1.0;           // after the task: let the blocks settle before scoring
  std::filesystem::path frames_dir;  // non-empty: an image sequence, frame_00000/ ... (snapshot layout)
  double frame_period_s = 0.5;
  std::function<void(const std::string&)> progress;  // one line per step of the task
  // Asked every control period; when it says yes, a snapshot of the cell as it is goes to
  // snapshot_dir/snapshot_NNN (the command answers it from SIGUSR1).
  std::function<bool()> snapshot_requested;
  // Asked every control period; yes stops the task: the arm brakes to rest and holds, the run
  // still settles and scores (the command answers it from SIGINT and SIGTERM).
  std::function<bool()> stop_requested;
  std::filesystem::path snapshot_dir = "runs";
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
  std::vector<sim::BlockState> blocks;  // at the end
};

// Which blocks go on which tag: stacks of `height` large blocks standing on the board, each on
// the free tag (no block within reach of its footprint) nearest the arm, from the blocks nearest
// that tag. Fewer blocks than a stack are left where they are.
std::vector<planner::StackRequest> plan_stacks(const std::vector<sim::BlockState>& blocks,
                                               const sim::ScoringRules& rules, const Vec3& arm_base_world);

// What the cell's camera sees now, with the ground truth, into dir/snapshot_NNN (NNN = `index`):
// the snapshots SIGUSR1 asks of `sim run` and of `armlabd run`. The folder written, or why not.
Result<std::filesystem::path> write_numbered_snapshot(SimCell& cell, const std::filesystem::path& dir,
                                                      std::size_t index);

// A block's pose for the planner: centre, yaw about the world z axis of whichever face is up.
planner::BlockPose block_pose(const sim::BlockState& block);

// An exception from a callback or a step brakes the arm to rest (brake_after_error) and is rethrown.
SimRunResult run_sim(SimCell& cell, const SimRunOptions& options);

// Brakes whatever the arm is doing to rest (resubmitting while the command queue is full) and
// advances the cell until it no longer moves, at most `timeout_s`. False when no stop was taken.
bool brake_to_rest(SimCell& cell, std::uint32_t command_id, double timeout_s = 3.0);

// After an exception: e-stops the arm (braking each joint within its acceleration limit, then the
// e-stop's torque policy) and advances the cell until the brake has ended and the joints have come to rest, at most `timeout_s`.
// False when it could not watch the brake end (the cell threw, or out of time). Never throws.
bool brake_after_error(SimCell& cell, double timeout_s = 3.0) noexcept;

// Advances the cell (with `advance`) until move `move_id` finishes, at most until `until`; returns
// what went wrong instead ("" when it arrived): refused, a fault or e-stop, out of time, or
// `keep_going` saying no.
std::string wait_for_move(SimCell& cell, std::uint32_t move_id, TimePoint until,
                          const std::function<bool()>& keep_going, const std::function<void()>& advance);

}  // namespace armlab::daemon
