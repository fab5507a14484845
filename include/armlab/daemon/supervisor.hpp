#pragma once
// What the control socket's requests do to a running cell (design.md: the supervisor). One
// request, one JSON reply; the supervisor's thread is the controller's only command producer and
// state consumer. Requests:
//   {"command": "status"}                  safety state, joints (deg), gripper, bus, the last transition
//   {"command": "stop" | "estop" | "reset" | "enable" | "disable"}
//   {"command": "pose", "name": "home" | "sleep"}     a jerk-limited move to a named pose
//   {"command": "gripper", "action": "open" | "close"}
//   {"command": "snapshot", "dir": "DIR"}  what the camera sees now, with the ground truth (sim)
//   {"command": "blocks"}                  the blocks' ground truth (sim)
// Anything else gets {"ok": false, "error": ...} naming what is accepted. Not realtime.

#include <nlohmann/json.hpp>

#include <optional>

#include "armlab/daemon/sim_cell.hpp"
#include "armlab/planner/pick_place.hpp"

namespace armlab::daemon {

class Supervisor {
 public:
  explicit Supervisor(SimCell& cell) : cell_(cell) {}

  nlohmann::json handle(const nlohmann::json& request);
  // The IDs of every command this thread sends the controller (the shutdown's too: one source, so
  // a new move never carries the ID of one already finished).
  planner::CommandIds& command_ids() { return ids_; }
  // The control loop ticked recently (for the systemd watchdog).
  bool control_alive(Duration within) const;

 private:
  nlohmann::json status();
  nlohmann::json submit(control::ControlCommand command, const char* what);
  nlohmann::json move_to_pose(const std::string& name);
  std::optional<nlohmann::json> refuse_if_stopped(const char* what);

  SimCell& cell_;
  planner::CommandIds ids_;
};

}  // namespace armlab::daemon
