#pragma once
// What the control socket's requests do to a running cell, whichever body it is (cell/cell.hpp).
// One checked request (daemon/request.hpp), one JSON reply that says what actually happened. The
// handler's thread is the controller's only command producer and state consumer. Requests:
//   {"command": "status"}                  safety state, joints (deg), gripper, bus, the last
//   transition,
//                                          the move IDs (active, finished, superseded)
//   {"command": "estop"}                   straight to the controller (never the queue); the reply
//                                          says whether the loop took it and how long after arrival
//   {"command": "stop" | "reset" | "enable" | "disable"}   reset and enable are refused up front
//                                          when they would do nothing, and otherwise wait briefly
//                                          for the controller to act; the reply gives the new state
//   {"command": "pose", "name": "home" | "sleep"}     a jerk-limited move to a named pose; the
//                                          reply names the move it replaces, if any
//   {"command": "gripper", "action": "open" | "close"}
//   {"command": "snapshot", "dir": "DIR"}  what the camera sees now (with the ground truth in sim)
//   {"command": "blocks"}                  the blocks' ground truth (sim; refused on hardware)
// Not realtime; may throw (the control server turns that into an error reply).

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>

#include "armlab/cell/cell.hpp"
#include "armlab/daemon/request.hpp"
#include "armlab/daemon/task_service.hpp"
#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::daemon {

class RequestHandler {
 public:
  // `tasks`: the planner thread that runs task_run's tasks (null: the task commands are refused).
  explicit RequestHandler(cell::Cell& cell, TaskService* tasks = nullptr)
      : cell_(cell), tasks_(tasks) {}

  // `received`: when the request arrived (the e-stop's latency is counted from there); `by`: who
  // sent it (kept with a task it starts).
  nlohmann::json handle(
      const Request& request,
      std::chrono::steady_clock::time_point received = std::chrono::steady_clock::now(),
      const Requester& by = {});
  // The IDs of every command this thread sends the controller (the shutdown's too: one source, so
  // a new move never carries the ID of one already finished).
  planner::CommandIds& command_ids() { return ids_; }
  // The control loop ticked recently (for the systemd watchdog).
  bool control_alive(Duration within);
  // The controller's newest state: read directly, or as the task's thread published it while a
  // task drives the cell.
  control::ControllerState read_state();
  // What `status` and `stats` answer, without counting a request (the web page's snapshots).
  nlohmann::json status();
  nlohmann::json stats();

  // How long an e-stop reply waits for the loop to take it; reset and enable for their effect.
  static constexpr std::chrono::milliseconds kEStopWait{100};
  static constexpr std::chrono::milliseconds kCommandWait{300};

 private:
  nlohmann::json estop(std::chrono::steady_clock::time_point received);
  nlohmann::json submit(control::ControlCommand command, const char* what);
  nlohmann::json submit_and_wait(control::ControlCommand command, const char* what);
  nlohmann::json move_to_pose(Request::Pose pose);
  nlohmann::json move_to_point(const std::array<double, 3>& point_mm);
  nlohmann::json move_to_joints(const kinematics::JointArray& target, const std::string& what);
  std::optional<nlohmann::json> refuse_if_stopped(const char* what);
  std::optional<nlohmann::json> refuse_if_task_runs(const Request& request);
  nlohmann::json task_brief();
  nlohmann::json teach_start();
  nlohmann::json teach_record(const Request& request);
  nlohmann::json teach_save(const Request& request);
  nlohmann::json teach_stop();
  nlohmann::json sim_hand(const Request& request);

  cell::Cell& cell_;
  TaskService* tasks_ = nullptr;
  std::uint64_t requests_ = 0;
  std::vector<planner::RecordedWaypoint> taught_;  // teach_record's, since the last teach_start
  planner::CommandIds ids_;
  std::uint32_t last_move_id_ = 0;  // the newest move sent, until a stop, e-stop, reset or disable
  std::uint64_t last_move_ticks_ = 0;  // the loop's published tick count just after it was queued
};

}  // namespace armlab::daemon
