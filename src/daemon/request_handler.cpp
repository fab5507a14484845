#include "armlab/daemon/request_handler.hpp"

#include <cstdio>
#include <fstream>
#include <thread>

#include "armlab/cell/motion.hpp"
#include "armlab/cell/sim_truth.hpp"
#include "armlab/cell/snapshots.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/daemon/task_files.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "armlab/trajectory/jerk_limited.hpp"

namespace armlab::daemon {
namespace {

using nlohmann::json;
using Kind = control::ControlCommand::Kind;

// Polls the controller's published state (through `read`) every `step` until `done` holds for it
// or `timeout` passes; the state that satisfied `done`, or nothing.
template <class Read, class Done>
std::optional<control::ControllerState> wait_for_state(Read read, std::chrono::milliseconds timeout,
                                                       std::chrono::microseconds step, Done done) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const control::ControllerState s = read();
    if (done(s)) return s;
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(step);
  }
}

json error(const std::string& message) {
  return {{"ok", false}, {"error", message}};
}

}  // namespace

bool RequestHandler::control_alive(Duration within) {
  return cell_.now() - read_state().time < within;
}

control::ControllerState RequestHandler::read_state() {
  if (tasks_ != nullptr && tasks_->running()) return tasks_->controller_state();
  return cell_.controller().state();
}

json RequestHandler::status() {
  const control::ControllerState s = read_state();
  const auto names = cell_.robot().joint_names();
  json joints = json::object();
  for (std::size_t i = 0; i < names.size(); ++i)
    joints[names[i]] = rad_to_deg(s.measured.position_rad[i]);
  return {{"ok", true},
          {"cell", cell_.describe()},
          {"safety", control::to_string(s.safety)},
          {"torque", s.torque_enabled},
          {"joints_deg", joints},
          {"gripper", arm::to_string(s.gripper)},
          {"moving", s.active_move_id != 0 && s.finished_move_id != s.active_move_id},
          {"moves",
           {{"active", s.active_move_id},
            {"finished", s.finished_move_id},
            {"superseded", s.superseded_move_id}}},
          {"estops_taken", s.estops_taken},
          {"last_transition", control::TelemetryWriter::describe(s.last_transition, names)},
          {"ticks", s.ticks},
          {"bus",
           {{"reads", s.bus.reads},
            {"timeouts", s.bus.timeouts},
            {"write_errors", s.bus.write_errors}}},
          {"task", task_brief()}};
}

// The task running or last run, in a few fields (task_status has the rest).
json RequestHandler::task_brief() {
  if (tasks_ == nullptr) return nullptr;
  const json t = tasks_->status();
  if (t.value("task", "").empty()) return nullptr;
  return {{"task", t["task"]},
          {"state", t["state"]},
          {"step", t["step"]},
          {"elapsed_s", t["elapsed_s"]}};
}

json RequestHandler::stats() {
  const control::ControllerState s = read_state();
  json out = {{"ok", true},
              {"cell", cell_.describe()},
              {"ticks", s.ticks},
              {"telemetry_dropped", s.telemetry_dropped},
              {"events_dropped", s.events_dropped},
              {"bus",
               {{"reads", s.bus.reads},
                {"writes", s.bus.writes},
                {"partial_reads", s.bus.partial},
                {"timeouts", s.bus.timeouts},
                {"disconnected", s.bus.disconnected},
                {"write_errors", s.bus.write_errors}}}};
  if (const std::optional<control::LoopReport> r = cell_.loop_report()) {
    const auto us = [](Duration d) { return static_cast<double>(d.count()) / 1000.0; };
    out["loop"] = {
        {"target_rate_hz", r->target_rate_hz},
        {"achieved_rate_hz", r->achieved_rate_hz},
        {"cycles", r->cycles},
        {"overruns", r->overruns},
        {"cycle_us",
         {{"p50", us(r->cycle_p50)}, {"p99", us(r->cycle_p99)}, {"max", us(r->cycle_max)}}},
        {"wake_late_us",
         {{"p50", us(r->wake_p50)}, {"p99", us(r->wake_p99)}, {"max", us(r->wake_max)}}}};
    json at_most = json::array();
    for (std::size_t i = 0; i < r->wake_at_most.size(); ++i) {
      at_most.push_back({us(control::LoopReport::kWakeBounds[i]), r->wake_at_most[i]});
    }
    out["loop"]["wake_late_histogram_us"] = {{"at_most", at_most}, {"sum", us(r->wake_sum)}};
  } else {
    out["loop"] = nullptr;
  }
  const json world = tasks_ ? tasks_->world() : json();
  out["vision"] = {{"looks", world.value("looks", 0)}};
  if (world.contains("age_s")) out["vision"]["world_age_s"] = world["age_s"];
  if (tasks_) {
    const json v = tasks_->vision_stats();
    out["vision"]["detect_s"] = v["detect_s"];
    out["vision"]["calibration_rms_px"] = v["calibration_rms_px"];
  }
  // Safety state changes by cause, and the servos' missed reads (joints, then the gripper).
  json by_reason = json::object();
  for (std::size_t i = 1; i < control::kReasonCount; ++i) {
    if (s.transitions[i] != 0)
      by_reason[control::reason_key(static_cast<control::Reason>(i))] = s.transitions[i];
  }
  out["transitions"] = by_reason;
  json missed = json::object();
  const auto names = cell_.robot().joint_names();
  for (std::size_t j = 0; j < names.size(); ++j) missed[names[j]] = s.bus.missed_by_servo[j];
  missed["gripper"] = s.bus.missed_by_servo[names.size()];
  out["bus"]["missed_by_servo"] = missed;
  out["socket"] = {{"requests", requests_}};
  out["task_runs"] = tasks_ ? tasks_->runs_by_outcome() : json::object();
  return out;
}

// Straight to the controller: the next tick takes it before any queued command, whatever the
// queue holds. The reply waits (briefly) to say the loop has it.
json RequestHandler::estop(std::chrono::steady_clock::time_point received) {
  last_move_id_ = 0;
  const std::uint64_t ticket = cell_.controller().request_estop();
  if (const auto s = wait_for_state([this] { return read_state(); }, kEStopWait,
                                    std::chrono::microseconds(500),
                                    [&](const auto& st) { return st.estops_taken >= ticket; })) {
    const auto now = std::chrono::steady_clock::now();
    return {{"ok", true},
            {"taken", true},
            {"latency_ms", std::chrono::duration<double, std::milli>(now - received).count()},
            {"safety", control::to_string(s->safety)}};
  }
  return error(
      "estop: requested, but the control loop has not taken it within " +
      std::to_string(kEStopWait.count()) +
      " ms (is it running? armlabctl status shows its ticks); it takes it on its next tick");
}

json RequestHandler::submit(control::ControlCommand c, const char* what) {
  c.id = ids_.take();
  c.issued_at = cell_.now();
  if (!cell_.controller().submit(c))
    return error(std::string(what) + ": the controller's command queue is full; try again");
  return {{"ok", true}, {"id", c.id}};
}

// For commands whose effect is a change of safety state: the reply says what the controller did
// (the new state, or its refusal), not merely that the command was queued.
json RequestHandler::submit_and_wait(control::ControlCommand c, const char* what) {
  const control::SafetyState before = read_state().safety;
  json reply = submit(c, what);
  if (!reply["ok"]) return reply;
  const std::uint32_t id = reply["id"];
  const auto names = cell_.robot().joint_names();
  const auto answered = wait_for_state(
      [this] { return read_state(); }, kCommandWait, std::chrono::milliseconds(1),
      [&](const auto& st) { return st.refused_command_id == id || st.safety != before; });
  if (answered) {
    const control::ControllerState& s = *answered;
    if (s.refused_command_id == id) {
      return error(
          std::string(what) + ": the controller refused it (" +
          control::to_string(s.last_refusal.reason) + ") while the arm is " +
          control::to_string(s.safety) +
          (control::needs_reset(s.safety) ? " and still braking: try again in a moment" : ""));
    }
    reply["safety"] = control::to_string(s.safety);
    reply["last_transition"] = control::TelemetryWriter::describe(s.last_transition, names);
    return reply;
  }
  return error(std::string(what) + ": sent, but the arm is still " + control::to_string(before) +
               " after " + std::to_string(kCommandWait.count()) + " ms: see armlabctl status");
}

// Moves and the gripper are refused in a fault, e-stop or with torque off; say so now rather
// than after the fact, with what clears it.
std::optional<json> RequestHandler::refuse_if_stopped(const char* what) {
  const control::ControllerState s = read_state();
  const control::SafetyState safety = s.safety;
  if (!control::needs_reset(safety) && safety != control::SafetyState::kDisabled) {
    return std::nullopt;
  }
  return error(std::string(what) + ": the arm is in " + control::to_string(safety) + " (" +
               control::TelemetryWriter::describe(s.last_transition, cell_.robot().joint_names()) +
               "): " +
               (safety == control::SafetyState::kDisabled ? "armlabctl enable first"
                                                          : "armlabctl reset first"));
}

json RequestHandler::move_to_pose(Request::Pose pose) {
  const auto& robot = cell_.robot();
  return move_to_joints(pose == Request::Pose::kHome ? robot.home_rad : robot.sleep_rad,
                        std::string("pose ") + to_string(pose));
}

// The seed's click-to-move: the tool to a point, pointing straight down when it can, tilted
// toward horizontal when that is out of reach; refused, saying why, when no approach reaches.
json RequestHandler::move_to_point(const std::array<double, 3>& point_mm) {
  const auto& robot = cell_.robot();
  const Vec3 world(point_mm[0] * 1e-3, point_mm[1] * 1e-3, point_mm[2] * 1e-3);
  char where[96];
  std::snprintf(where, sizeof where, "move_to (%.0f, %.0f, %.0f) mm", point_mm[0], point_mm[1],
                point_mm[2]);
  if (world.z() < 0.0) return error(std::string(where) + ": below the board (z < 0)");
  const Result<kinematics::ReachableSolution> ik =
      kinematics::solve_reachable(robot, robot.T_world_base.inverse() * world, kPi / 2, 0.0,
                                  read_state().commanded.position_rad);
  if (!ik) return error(std::string(where) + ": out of reach: " + ik.error().message);
  json reply = move_to_joints(ik->solution.q_rad, where);
  if (reply["ok"]) reply["approach_deg"] = rad_to_deg(ik->psi_rad);
  return reply;
}

json RequestHandler::move_to_joints(const kinematics::JointArray& target, const std::string& what) {
  const auto& robot = cell_.robot();
  if (auto refused = refuse_if_stopped(what.c_str())) return *refused;
  control::ControlCommand c;
  c.kind = Kind::kMove;
  const control::ControllerState s = read_state();
  // The move this one replaces: the last one sent, if the loop has it running or not yet taken
  // (IDs only grow, so an active ID below it means not taken yet). last_move_ticks_ was read just
  // after that move was queued: the tick after it may have begun before the queueing and taken
  // nothing, every later one has taken it.
  std::uint32_t replaces = 0;
  if (last_move_id_ != 0 && s.finished_move_id != last_move_id_ &&
      s.refused_command_id != last_move_id_ && s.superseded_move_id != last_move_id_ &&
      s.active_move_id <= last_move_id_ &&
      (s.active_move_id == last_move_id_ || s.ticks <= last_move_ticks_ + 1)) {
    replaces = last_move_id_;
  }
  if (const auto r = trajectory::plan_jerk_limited_move(robot, s.commanded, target, c.trajectory);
      r != trajectory::PlanResult::kOk) {
    return error(what + ": planning failed: " + trajectory::to_string(r));
  }
  json reply = submit(c, "pose");
  if (!reply["ok"]) return reply;
  last_move_id_ = reply["id"];
  last_move_ticks_ = read_state().ticks;  // after the queueing (s is stale from here)
  reply["duration_s"] = c.trajectory.duration_s;
  if (replaces != 0) reply["replaces"] = replaces;
  return reply;
}

// While a task's thread drives the cell, the socket's thread may read what it publishes, e-stop,
// and cancel; everything that would move the arm or read the camera waits for the task to end.
std::optional<json> RequestHandler::refuse_if_task_runs(const Request& request) {
  using Command = Request::Command;
  if (tasks_ == nullptr || !tasks_->running()) return std::nullopt;
  switch (request.command) {
    case Command::kStatus:
    case Command::kEStop:
    case Command::kStop:
    case Command::kTaskCancel:
    case Command::kTaskStatus:
    case Command::kTaskList:
    case Command::kTaskRun:  // refused by the service, with what runs
    case Command::kWorld:
    case Command::kStats:
    case Command::kBlocks:
      return std::nullopt;
    default:
      break;
  }
  const json t = tasks_->status();
  return error(std::string(to_string(request.command)) + ": task " + t.value("task", "") +
               " is running (" + t.value("step", "") +
               "): armlabctl task cancel stops it (the arm brakes and holds), then try again");
}

// Teach mode: the joints limp (the gripper on) for a person to move the arm, only from the sleep
// pose, where the arm rests on itself and nothing falls when the torque goes.
json RequestHandler::teach_start() {
  const control::ControllerState s = read_state();
  if (s.teaching) return error("teach_start: already teaching (armlabctl teach stop ends it)");
  if (s.safety != control::SafetyState::kIdle && s.safety != control::SafetyState::kHolding) {
    return error(std::string("teach_start: the arm is ") + control::to_string(s.safety) +
                 ": teaching starts only with the arm at rest and its torque on");
  }
  const kinematics::RobotModel& robot = cell_.robot();
  const auto names = robot.joint_names();
  constexpr double kAtSleep_rad = 0.14;  // 8 deg
  for (std::size_t j = 0; j < names.size(); ++j) {
    const double off = s.measured.position_rad[j] - robot.sleep_rad[j];
    if (std::abs(off) > kAtSleep_rad) {
      return error("teach_start: the arm is not at its sleep pose (" + names[j] + " is " +
                   std::to_string(static_cast<int>(std::lround(rad_to_deg(off)))) +
                   " deg away), where it rests when the joints go limp: armlabctl pose sleep, "
                   "then teach start");
    }
  }
  control::ControlCommand c;
  c.kind = control::ControlCommand::Kind::kTeach;
  json reply = submit_and_wait(c, "teach_start");
  if (!reply.value("ok", false)) return reply;
  taught_.clear();
  last_move_id_ = 0;
  reply["note"] =
      "the joints are limp: hold the arm and move it by hand; armlabctl teach record keeps a "
      "waypoint, teach stop holds the arm where it is";
  return reply;
}

json RequestHandler::teach_record(const Request& request) {
  const control::ControllerState s = read_state();
  if (!s.teaching) return error("teach_record: not teaching (armlabctl teach start first)");
  if (taught_.size() >= planner::kMaxRecordedWaypoints) {
    return error("teach_record: " + std::to_string(taught_.size()) +
                 " waypoints already, the most a recording holds: teach save it");
  }
  planner::RecordedWaypoint w;
  const auto& joints = cell_.robot().joints;
  for (std::size_t j = 0; j < w.joints_rad.size(); ++j) {
    w.joints_rad[j] =
        std::clamp(s.measured.position_rad[j], joints[j].limits.min_rad, joints[j].limits.max_rad);
  }
  json reply = {{"ok", true}};
  if (request.teach_gripper) {
    const bool close = *request.teach_gripper == Request::Gripper::kClose;
    w.close_gripper = close;
    control::ControlCommand g;
    g.kind = close ? Kind::kGripperClose : Kind::kGripperOpen;
    if (json sent = submit(g, "teach_record"); !sent.value("ok", false)) return sent;
    reply["gripper"] = close ? "close" : "open";
  }
  taught_.push_back(w);
  json deg = json::array();
  for (double q : w.joints_rad) deg.push_back(rad_to_deg(q));
  reply["waypoint"] = taught_.size();
  reply["joints_deg"] = deg;
  return reply;
}

// The waypoints, and a task that replays them (`times` over), side by side: NAME in the state
// folder's taught/, or the path given. The task is checked as any task is before it is kept.
json RequestHandler::teach_save(const Request& request) {
  if (taught_.empty()) return error("teach_save: nothing recorded (armlabctl teach record)");
  namespace fs = std::filesystem;
  fs::path task_path = request.teach_file;
  if (task_path.is_relative()) {
    const fs::path state = tasks_ != nullptr ? tasks_->config().state_dir : fs::path("runs");
    task_path = state / "taught" / task_path;
  }
  if (task_path.extension() != ".yaml") task_path += ".yaml";
  const std::string stem = task_path.stem().string();
  const fs::path waypoints_path = task_path.parent_path() / (stem + ".waypoints.yaml");
  std::error_code ec;
  fs::create_directories(task_path.parent_path(), ec);
  // Half the arm's limits: a block in the fingers rides the moves the way it was carried by hand
  // (at full speed it slips along the pads a few mm a move). The file says how to change it.
  const std::string replay =
      "replay: {file: " + waypoints_path.filename().string() + ", speed: 0.5}";
  std::string task = "# Taught with armlabctl teach (" + std::to_string(taught_.size()) +
                     " waypoints); armlabctl task run " + task_path.string() +
                     "\n# speed: the fraction of the arm's limits the replay moves at (0.01 to 1)" +
                     "\nname: " + stem + "\nsteps:\n";
  task += request.teach_times > 1 ? "  - repeat: {times: " + std::to_string(request.teach_times) +
                                        ", steps: [" + replay + "]}\n"
                                  : "  - " + replay + "\n";
  for (const auto& [path, text] :
       {std::pair{waypoints_path, planner::format_waypoints(taught_, cell_.robot().joint_names())},
        std::pair{task_path, task}}) {
    std::ofstream out(path);
    out << text;
    out.close();
    if (!out) {
      return error("teach_save: cannot write " + path.string() +
                   " (a folder armlabd may write to: a plain name goes to its state folder)");
    }
  }
  json reply = {{"ok", true},
                {"task", task_path.string()},
                {"waypoints", waypoints_path.string()},
                {"count", taught_.size()},
                {"times", request.teach_times}};
  if (tasks_ != nullptr) {
    config::Diagnostics diagnostics;
    if (!load_checked_task(tasks_->config().config_dir, task_path, diagnostics)) {
      std::string why;
      for (const auto& d : diagnostics.items()) why += d.str() + "\n";
      return error("teach_save: written, but the task does not check:\n" + why);
    }
  }
  return reply;
}

json RequestHandler::teach_stop() {
  if (!read_state().teaching) return error("teach_stop: not teaching");
  control::ControlCommand c;
  c.kind = Kind::kEnable;
  json reply = submit_and_wait(c, "teach_stop");
  // The arm holds where the hand left it; then the hand lets go (simulator).
  if (reply.value("ok", false) && cell_.truth() != nullptr) cell_.truth()->guide_arm(std::nullopt);
  if (reply.value("ok", false)) reply["recorded"] = taught_.size();
  return reply;
}

json RequestHandler::sim_hand(const Request& request) {
  cell::SimTruth* truth = cell_.truth();
  if (truth == nullptr)
    return error("sim_hand: this is the real cell: the hand on the arm is yours");
  if (request.hand_joints_rad && !read_state().teaching) {
    return error(
        "sim_hand: the joints are not limp, and a hand fighting the servos faults the arm: "
        "armlabctl teach start first");
  }
  if (!request.hand_joints_rad) {
    truth->guide_arm(std::nullopt);
    return {{"ok", true}, {"hand", "let go"}};
  }
  kinematics::JointArray q{};
  for (std::size_t j = 0; j < q.size(); ++j) q[j] = (*request.hand_joints_rad)[j];
  truth->guide_arm(q);
  return {{"ok", true}, {"hand", "moving the arm"}};
}

json RequestHandler::handle(const Request& request, std::chrono::steady_clock::time_point received,
                            const Requester& by) {
  using Command = Request::Command;
  ++requests_;
  if (auto refused = refuse_if_task_runs(request)) return *refused;
  if (tasks_ != nullptr) {
    switch (request.command) {
      case Command::kTaskRun: {
        Result<json> started = tasks_->start(request.task, by, ids_);
        if (!started) return error(started.error().message);
        last_move_id_ = 0;
        return *started;
      }
      case Command::kTaskStatus:
        return tasks_->status();
      case Command::kTaskList:
        return tasks_->list();
      case Command::kWorld:
        return tasks_->world();
      case Command::kStop:
      case Command::kTaskCancel:
        if (tasks_->cancel()) {
          return {{"ok", true},
                  {"cancelled", tasks_->status().value("task", "")},
                  {"note", "the task stops: the arm brakes to rest and holds"}};
        }
        if (request.command == Command::kTaskCancel)
          return error("task_cancel: no task is running (armlabctl task status shows the last)");
        break;
      default:
        break;
    }
  }
  switch (request.command) {
    case Command::kTaskRun:
    case Command::kTaskStatus:
    case Command::kTaskCancel:
    case Command::kTaskList:
    case Command::kWorld:
      return error(std::string(to_string(request.command)) +
                   ": this daemon runs no tasks (it was started without a planner)");
    case Command::kStats:
      return stats();
    case Command::kTeachStart:
      return teach_start();
    case Command::kTeachRecord:
      return teach_record(request);
    case Command::kTeachSave:
      return teach_save(request);
    case Command::kTeachStop:
      return teach_stop();
    case Command::kSimHand:
      return sim_hand(request);
    default:
      break;
  }
  const control::SafetyState safety = read_state().safety;
  const bool stopped = control::needs_reset(safety);
  control::ControlCommand c;
  switch (request.command) {
    case Command::kStatus:
      return status();
    case Command::kEStop:
      return estop(received);
    case Command::kStop:
      last_move_id_ = 0;
      c.kind = Kind::kStop;
      return submit(c, "stop");
    case Command::kReset:
      if (!stopped) {
        return error(std::string("reset: the arm is ") + control::to_string(safety) +
                     ", not in a fault or e-stop: nothing to reset" +
                     (safety == control::SafetyState::kDisabled
                          ? " (armlabctl enable turns the torque on)"
                          : ""));
      }
      last_move_id_ = 0;
      c.kind = Kind::kReset;
      return submit_and_wait(c, "reset");
    case Command::kEnable:
      if (stopped) {
        return error(std::string("enable: the arm is in ") + control::to_string(safety) +
                     ": enable only turns the torque on from disabled; armlabctl reset leaves a "
                     "fault or e-stop");
      }
      if (safety != control::SafetyState::kDisabled) {
        return {{"ok", true},
                {"safety", control::to_string(safety)},
                {"note", "the torque is already on: nothing to do"}};
      }
      c.kind = Kind::kEnable;
      return submit_and_wait(c, "enable");
    case Command::kDisable:
      if (safety == control::SafetyState::kDisabled) {
        return {{"ok", true},
                {"safety", control::to_string(safety)},
                {"note", "the torque is already off: nothing to do"}};
      }
      last_move_id_ = 0;
      c.kind = Kind::kDisable;
      return submit_and_wait(c, "disable");
    case Command::kPose:
      return move_to_pose(request.pose);
    case Command::kMoveTo:
      return move_to_point(request.point_mm);
    case Command::kGripper:
      if (auto refused = refuse_if_stopped("gripper")) return *refused;
      c.kind =
          request.gripper == Request::Gripper::kOpen ? Kind::kGripperOpen : Kind::kGripperClose;
      return submit(c, "gripper");
    case Command::kSnapshot:
      if (const Status st = cell::write_snapshot(cell_, request.snapshot_dir); !st) {
        return error("snapshot: " + st.error().message);
      }
      return {{"ok", true}, {"dir", request.snapshot_dir}};
    case Command::kTaskRun:
    case Command::kTaskStatus:
    case Command::kTaskCancel:
    case Command::kTaskList:
    case Command::kWorld:
    case Command::kStats:
    case Command::kTeachStart:
    case Command::kTeachRecord:
    case Command::kTeachSave:
    case Command::kTeachStop:
    case Command::kSimHand:
      break;  // answered above
    case Command::kBlocks: {
      cell::SimTruth* truth = cell_.truth();
      if (!truth) {
        return error(
            "blocks: this is the real cell, which has no ground truth; armlabctl world shows the "
            "blocks the camera sees");
      }
      json blocks = json::array();
      for (const auto& b : truth->blocks()) {
        const Vec3 p = b.T_world_block.translation();
        blocks.push_back({{"colour", sim::colour_name(b.colour)},
                          {"size", sim::size_name(b.size)},
                          {"position_mm", {p.x() * 1e3, p.y() * 1e3, p.z() * 1e3}}});
      }
      return {{"ok", true}, {"blocks", blocks}};
    }
  }
  return error("unknown command");
}

}  // namespace armlab::daemon
