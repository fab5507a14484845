#include "armlab/daemon/request_handler.hpp"

#include <thread>

#include "armlab/cell/sim_truth.hpp"
#include "armlab/cell/snapshots.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/trajectory/jerk_limited.hpp"

namespace armlab::daemon {
namespace {

using nlohmann::json;
using Kind = control::ControlCommand::Kind;

// Polls the controller's published state every `step` until `done` holds for it or `timeout`
// passes; the state that satisfied `done`, or nothing.
template <class Done>
std::optional<control::ControllerState> wait_for_state(control::Controller& controller,
                                                       std::chrono::milliseconds timeout,
                                                       std::chrono::microseconds step, Done done) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const control::ControllerState& s = controller.state();
    if (done(s)) return s;
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(step);
  }
}

json error(const std::string& message) {
  return {{"ok", false}, {"error", message}};
}

}  // namespace

bool RequestHandler::control_alive(Duration within) const {
  return cell_.now() - cell_.controller().state().time < within;
}

json RequestHandler::status() {
  const control::ControllerState s = cell_.controller().state();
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
            {"write_errors", s.bus.write_errors}}}};
}

// Straight to the controller: the next tick takes it before any queued command, whatever the
// queue holds. The reply waits (briefly) to say the loop has it.
json RequestHandler::estop(std::chrono::steady_clock::time_point received) {
  last_move_id_ = 0;
  control::Controller& controller = cell_.controller();
  const std::uint64_t ticket = controller.request_estop();
  if (const auto s = wait_for_state(controller, kEStopWait, std::chrono::microseconds(500),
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
  control::Controller& controller = cell_.controller();
  const control::SafetyState before = controller.state().safety;
  json reply = submit(c, what);
  if (!reply["ok"]) return reply;
  const std::uint32_t id = reply["id"];
  const auto names = cell_.robot().joint_names();
  const auto answered = wait_for_state(
      controller, kCommandWait, std::chrono::milliseconds(1),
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
  const control::ControllerState& s = cell_.controller().state();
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
  const char* name = to_string(pose);
  if (auto refused = refuse_if_stopped("pose")) return *refused;
  control::ControlCommand c;
  c.kind = Kind::kMove;
  const control::ControllerState& s = cell_.controller().state();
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
  const kinematics::JointArray& target =
      pose == Request::Pose::kHome ? robot.home_rad : robot.sleep_rad;
  if (const auto r = trajectory::plan_jerk_limited_move(robot, s.commanded, target, c.trajectory);
      r != trajectory::PlanResult::kOk) {
    return error(std::string("pose ") + name + ": planning failed: " + trajectory::to_string(r));
  }
  json reply = submit(c, "pose");
  if (!reply["ok"]) return reply;
  last_move_id_ = reply["id"];
  last_move_ticks_ = cell_.controller().state().ticks;  // after the queueing (s is stale from here)
  reply["duration_s"] = c.trajectory.duration_s;
  if (replaces != 0) reply["replaces"] = replaces;
  return reply;
}

json RequestHandler::handle(const Request& request,
                            std::chrono::steady_clock::time_point received) {
  using Command = Request::Command;
  const control::SafetyState safety = cell_.controller().state().safety;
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
    case Command::kBlocks: {
      cell::SimTruth* truth = cell_.truth();
      if (!truth) {
        return error(
            "blocks: this is the real cell, which has no ground truth; the blocks the camera sees "
            "come from block detection, which is not built yet");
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
