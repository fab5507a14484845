#include "armlab/cell/sim_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "armlab/camera/snapshot.hpp"
#include "armlab/cell/cell_task.hpp"
#include "armlab/control/telemetry_writer.hpp"

namespace armlab::cell {
namespace {

class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Writes a frame of the image sequence when one is due.
class FrameRecorder {
 public:
  FrameRecorder(const std::filesystem::path& dir, double period_s)
      : dir_(dir), period_(from_seconds(period_s)) {}

  // Returns an error message when a frame could not be written (the run goes on without frames).
  std::string poll(SimCell& cell) {
    if (dir_.empty() || cell.now() < next_) return {};
    next_ = cell.now() + period_;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05zu", written_);
    if (const Status st = camera::write_snapshot(dir_ / name, cell.snapshot()); !st) {
      dir_.clear();
      return st.error().message;
    }
    ++written_;
    return {};
  }
  std::size_t written() const { return written_; }

 private:
  std::filesystem::path dir_;
  Duration period_;
  TimePoint next_{0};
  std::size_t written_ = 0;
};

// The run's body; run_sim() brakes the arm when anything in it throws.
SimRunResult run_sim_steps(SimCell& cell, const SimRunOptions& o) {
  const Stopwatch wall;
  const TimePoint t0 = cell.now();
  SimRunResult result;
  const auto say = [&](const std::string& line) {
    const double at_s = to_seconds(cell.now() - t0);
    result.steps.push_back({at_s, line});
    if (!o.progress) return;
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "[%7.2f s] ", at_s);
    o.progress(stamp + line);
  };
  FrameRecorder frames(o.frames_dir, o.frame_period_s);
  std::size_t snapshots = 0;
  const auto advance = [&] {
    if (const std::string error = frames.poll(cell); !error.empty())
      say("no more frames: " + error);
    if (o.snapshot_requested && o.snapshot_requested()) {
      const Result<std::filesystem::path> written =
          write_numbered_snapshot(cell, o.snapshot_dir, snapshots++);
      say(written ? "snapshot written to " + written->string()
                  : "snapshot failed: " + written.error().message);
    }
    cell.advance();
  };
  const TimePoint limit = cell.now() + from_seconds(o.time_limit_s);
  const SimCellConfig& config = cell.config();
  planner::CommandIds ids;

  const auto brake = [&](const std::string& why) {
    const bool sent = brake_to_rest(cell, ids.take());
    say(why + (sent ? ": the arm brakes to rest and holds"
                    : ": the controller took no stop command (queue full)"));
  };
  bool stopped = false;
  const auto keep_going = [&] {
    if (!stopped && o.stop_requested && o.stop_requested()) {
      stopped = true;
      brake("interrupted");
    }
    return !stopped;
  };

  // The controller comes up idle once it has read the arm; a fault at start-up is final.
  const TimePoint up_by = cell.now() + from_seconds(2.0);
  for (;;) {
    const control::SafetyState safety = cell.controller().state().safety;
    if (safety == control::SafetyState::kIdle) break;
    const bool gave_up = control::needs_reset(safety) || cell.now() >= up_by;
    if (gave_up || !keep_going()) {
      result.task_ok = false;
      result.task_status =
          stopped ? "interrupted before the task started"
                  : "the controller did not come up (" +
                        control::TelemetryWriter::describe(
                            cell.controller().state().last_transition, config.robot.joint_names()) +
                        "): see the log and the control telemetry";
      break;
    }
    advance();
  }
  if (cell.controller().state().safety == control::SafetyState::kIdle) {
    result.task_ok = true;
    result.task_status = "nothing to do";
  }

  CellVision vision(config.robot, config.board, o.vision);
  const sim::ScoringRules rules = sim::scoring_rules_for(config.board);
  if (result.task_ok && (o.calibrate || o.stack)) {
    CellTaskRequest request;
    request.task = o.task;
    request.calibrate = o.calibrate;
    request.tags_m = rules.tag_positions_m;
    request.stack_height = rules.stack_height;
    // The scene's true camera pose is known only to the simulator, and read here just to say how
    // close the calibration came.
    request.calibration_note = [&](const vision::ExtrinsicCalibration& found) {
      const vision::PoseError error =
          vision::pose_error(found.T_world_camera, cell.snapshot().truth.T_world_camera);
      result.calibration_error = error;
      char line[80];
      std::snprintf(line, sizeof line, "; %.1f mm and %.2f deg from the true pose",
                    error.position_m * 1e3, rad_to_deg(error.rotation_rad));
      return std::string(line);
    };
    CellDriver driver{advance, keep_going, say, limit};
    if (o.stack) {
      // From here on the run sees the cell as any body offers it (Cell): the camera, not the truth.
      CellTaskResult done = run_cell_task(static_cast<Cell&>(cell), vision, ids, request, driver);
      result.calibration = std::move(done.calibration);
      result.task_run = std::move(done.task_run);
      result.stacking = std::move(done.stacking);
      result.task_ok = done.ok;
      result.task_status = done.status;
    } else {
      std::string why;
      result.calibration = calibrate_camera(cell, vision, driver, request.calibration_note, why);
    }
  }
  result.looks = vision.looks();
  result.world = vision.world().blocks();
  result.colour_names = vision.colour_names();

  // Let the blocks settle (or, with --motion hold, watch); a stop ends it early.
  const TimePoint settled = cell.now() + from_seconds(o.hold_s);
  while (cell.now() < settled && (stopped || keep_going())) {
    if (stopped && o.stop_requested && o.stop_requested()) break;  // a second Ctrl-C: score now
    advance();
  }
  if (const std::string error = frames.poll(cell); !error.empty()) say("no more frames: " + error);

  result.blocks = cell.blocks();
  const sim::Event event =
      sim::event_from_name(config.scene.event).value_or(sim::Event::kPickNStack);
  result.score = sim::score_event(event, result.blocks, rules);
  result.sim_time_s = to_seconds(cell.now() - t0);
  result.wall_time_s = wall.seconds();
  result.frames_written = frames.written();
  return result;
}

}  // namespace

SimRunResult run_sim(SimCell& cell, const SimRunOptions& options) {
  try {
    return run_sim_steps(cell, options);
  } catch (...) {
    // A callback or a step threw, perhaps mid-move: the arm must not be left moving (lockstep) or
    // to the cell's destructor, which cuts torque with no brake. The caller gets the exception.
    brake_after_error(cell);
    throw;
  }
}

}  // namespace armlab::cell
