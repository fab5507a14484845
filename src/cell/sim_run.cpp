#include "armlab/cell/sim_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "armlab/camera/snapshot.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/vision/tag_detector.hpp"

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
    if (!o.progress) return;
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "[%7.2f s] ", to_seconds(cell.now() - t0));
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

  if (o.calibrate && result.task_ok) {
    // The camera pose as the lab finds it: from the tags in one frame (the scene's true pose is
    // known only to the simulator, and used here just to say how close the calibration came).
    const camera::Snapshot frame = cell.snapshot();
    vision::TagDetector detector(config.board);
    vision::TagDetections tags;
    detector.detect(frame.frame, tags);
    auto calibration = vision::calibrate_extrinsics(tags, config.board, frame.frame);
    if (calibration) {
      const vision::PoseError error =
          vision::pose_error(calibration->T_world_camera, frame.truth.T_world_camera);
      char line[200];
      std::snprintf(line, sizeof line,
                    "camera calibrated from %d AprilTags: reprojection RMS %.2f px; %.1f mm and "
                    "%.2f deg from the true pose",
                    calibration->tags_used, calibration->reprojection_rms_px,
                    error.position_m * 1e3, rad_to_deg(error.rotation_rad));
      say(line);
      result.calibration = std::move(calibration.value());
      result.calibration_error = error;
    } else {
      say("camera calibration failed: " + calibration.error().message);
    }
  }

  const sim::ScoringRules rules = sim::scoring_rules_for(config.board);
  if (o.stack && result.task_ok) {
    const std::vector<sim::BlockState> start = cell.blocks();
    std::vector<planner::BoardBlock> seen;
    seen.reserve(start.size());
    for (const sim::BlockState& b : start) seen.push_back(board_block(b));
    const auto stacks = planner::plan_stacks(seen, rules.tag_positions_m, rules.stack_height,
                                             config.robot.T_world_base.translation());
    if (stacks.empty()) {
      result.task_ok = false;
      result.task_status = "no stack to build: fewer than " + std::to_string(rules.stack_height) +
                           " large blocks standing on the board, or no free tag";
    }
    const planner::BlockLocator locate =
        [&cell](std::size_t index) -> std::optional<planner::BlockPose> {
      const auto now = cell.blocks();
      if (index >= now.size()) return std::nullopt;
      return truth_pose(now[index]);
    };
    for (std::size_t k = 0; k < stacks.size() && result.task_ok; ++k) {
      std::string which;
      for (const std::size_t b : stacks[k].blocks) {
        which += (which.empty() ? "" : ", ") + std::string(sim::colour_name(start[b].colour)) +
                 " at " + format_mm(start[b].T_world_block.translation());
      }
      say("stack " + std::to_string(k + 1) + " of " + std::to_string(stacks.size()) +
          " on the tag at " + format_mm(stacks[k].base_m) + ": " + which);
      planner::StackTask task(config.robot, ids, locate, stacks[k]);
      std::string last;
      std::optional<control::ControlCommand> pending;  // a command the full queue did not take yet
      while (!task.finished() && cell.now() < limit && keep_going()) {
        if (!pending) pending = task.step(cell.now(), cell.controller().state());
        if (pending && cell.controller().submit(*pending)) pending.reset();
        if (const std::string status = task.status(); status != last) {
          say("  " + status);
          last = status;
        }
        advance();
      }
      result.task_ok = task.succeeded();
      if (task.finished()) {
        result.task_status = task.status();  // (already printed as the last status)
      } else {
        result.task_status = (stopped ? "interrupted: " : "out of time: ") + task.status();
        if (!stopped) brake("out of time");
      }
    }
    if (result.task_ok)
      result.task_status =
          "stacked " + std::to_string(stacks.size() * rules.stack_height) + " blocks";
  }

  if (o.stack && result.task_ok) {
    // Back to the sleep pose, out of the camera's way, as the lab leaves the arm.
    control::ControlCommand park;
    park.kind = control::ControlCommand::Kind::kMove;
    park.id = ids.take();
    park.issued_at = cell.now();
    std::string failed;
    if (const auto r =
            trajectory::plan_jerk_limited_move(config.robot, cell.controller().state().commanded,
                                               config.robot.sleep_rad, park.trajectory);
        r != trajectory::PlanResult::kOk) {
      failed = std::string("cannot plan the move: ") + trajectory::to_string(r);
    } else if (!cell.controller().submit(park)) {
      failed = "the controller's command queue is full";
    } else {
      say("back to the sleep pose");
      failed =
          wait_for_move(cell, park.id, cell.now() + from_seconds(park.trajectory.duration_s + 2.0),
                        keep_going, advance);
    }
    if (!failed.empty())
      say("the arm stays where it is: going to the sleep pose failed: " + failed);
  }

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

planner::BoardBlock board_block(const sim::BlockState& block) {
  return planner::BoardBlock{block.T_world_block, sim::block_side_m(block.size),
                             block.size == sim::BlockSize::kLarge};
}

planner::BlockPose truth_pose(const sim::BlockState& block) {
  return planner::block_pose(block.T_world_block, sim::block_side_m(block.size));
}

}  // namespace armlab::cell
