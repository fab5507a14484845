#include "armlab/daemon/supervisor.hpp"

#include "armlab/control/telemetry_writer.hpp"
#include "armlab/trajectory/jerk_limited.hpp"

namespace armlab::daemon {
namespace {

using nlohmann::json;
using Kind = control::ControlCommand::Kind;

json error(const std::string& message) { return {{"ok", false}, {"error", message}}; }

}  // namespace

bool Supervisor::control_alive(Duration within) const {
  return cell_.now() - cell_.controller().state().time < within;
}

json Supervisor::status() {
  const control::ControllerState s = cell_.controller().state();
  const auto names = cell_.config().robot.joint_names();
  json joints = json::object();
  for (std::size_t i = 0; i < names.size(); ++i) joints[names[i]] = rad_to_deg(s.measured.position_rad[i]);
  return {{"ok", true},
          {"cell", cell_.describe()},
          {"safety", control::to_string(s.safety)},
          {"torque", s.torque_enabled},
          {"joints_deg", joints},
          {"gripper", arm::to_string(s.gripper)},
          {"moving", s.active_move_id != 0 && s.finished_move_id != s.active_move_id},
          {"last_transition", control::TelemetryWriter::describe(s.last_transition, names)},
          {"ticks", s.ticks},
          {"bus", {{"reads", s.bus.reads}, {"timeouts", s.bus.timeouts}, {"write_errors", s.bus.write_errors}}}};
}

json Supervisor::submit(control::ControlCommand c, const char* what) {
  c.id = ids_.take();
  c.issued_at = cell_.now();
  if (!cell_.controller().submit(c)) return error(std::string(what) + ": the controller's command queue is full; try again");
  return {{"ok", true}, {"id", c.id}};
}

// Moves and the gripper are refused in a fault or e-stop; say so now rather than after the fact.
std::optional<json> Supervisor::refuse_if_stopped(const char* what) {
  const control::SafetyState safety = cell_.controller().state().safety;
  if (safety != control::SafetyState::kFault && safety != control::SafetyState::kEStop && safety != control::SafetyState::kDisabled) {
    return std::nullopt;
  }
  return error(std::string(what) + ": the arm is in " + control::to_string(safety) + " (" +
               control::TelemetryWriter::describe(cell_.controller().state().last_transition, cell_.config().robot.joint_names()) +
               "): armlabctl reset (or enable) first");
}

json Supervisor::move_to_pose(const std::string& name) {
  const auto& robot = cell_.config().robot;
  if (auto refused = refuse_if_stopped("pose")) return *refused;
  if (name != "home" && name != "sleep") return error("pose '" + name + "': the poses are home and sleep");
  control::ControlCommand c;
  c.kind = Kind::kMove;
  const kinematics::JointArray& target = name == "home" ? robot.home_rad : robot.sleep_rad;
  if (const auto r = trajectory::plan_jerk_limited_move(robot, cell_.controller().state().commanded, target, c.trajectory);
      r != trajectory::PlanResult::kOk) {
    return error("pose " + name + ": planning failed: " + trajectory::to_string(r));
  }
  json reply = submit(c, "pose");
  if (reply["ok"]) reply["duration_s"] = c.trajectory.duration_s;
  return reply;
}

json Supervisor::handle(const json& request) {
  const std::string command = request.value("command", "");
  control::ControlCommand c;
  if (command == "status") return status();
  if (command == "stop") return c.kind = Kind::kStop, submit(c, "stop");
  if (command == "estop") return c.kind = Kind::kEStop, submit(c, "estop");
  if (command == "reset") return c.kind = Kind::kReset, submit(c, "reset");
  if (command == "enable") return c.kind = Kind::kEnable, submit(c, "enable");
  if (command == "disable") return c.kind = Kind::kDisable, submit(c, "disable");
  if (command == "pose") return move_to_pose(request.value("name", ""));
  if (command == "gripper") {
    const std::string action = request.value("action", "");
    if (action != "open" && action != "close") return error("gripper: the actions are open and close");
    if (auto refused = refuse_if_stopped("gripper")) return *refused;
    c.kind = action == "open" ? Kind::kGripperOpen : Kind::kGripperClose;
    return submit(c, "gripper");
  }
  if (command == "snapshot") {
    const std::string dir = request.value("dir", "");
    if (dir.empty()) return error("snapshot: give the folder to write, {\"command\": \"snapshot\", \"dir\": \"/tmp/snap\"}");
    if (const Status st = camera::write_snapshot(dir, cell_.snapshot()); !st) return error("snapshot: " + st.error().message);
    return {{"ok", true}, {"dir", dir}};
  }
  if (command == "blocks") {
    json blocks = json::array();
    for (const auto& b : cell_.blocks()) {
      const Vec3 p = b.T_world_block.translation();
      blocks.push_back({{"colour", sim::colour_name(b.colour)}, {"size", sim::size_name(b.size)},
                        {"position_mm", {p.x() * 1e3, p.y() * 1e3, p.z() * 1e3}}});
    }
    return {{"ok", true}, {"blocks", blocks}};
  }
  return error("unknown command '" + command +
               "': the commands are status, stop, estop, reset, enable, disable, pose, gripper, snapshot, blocks");
}

}  // namespace armlab::daemon
