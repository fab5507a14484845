#include "armlab/cell/motion.hpp"

#include <algorithm>
#include <cmath>

#include "armlab/control/telemetry_writer.hpp"
#include "armlab/trajectory/jerk_limited.hpp"

namespace armlab::cell {
namespace {

constexpr double kAtRest_rad_s = 0.05;  // two of the X430's velocity units

// The e-stop taken, its brake ended (the goal at rest), and the servos caught up with the goal.
bool braked_to_rest(const control::ControllerState& s, std::uint64_t ticket) {
  if (s.estops_taken < ticket || s.safety != control::SafetyState::kEStop) return false;
  const auto slow = [](double v) { return std::abs(v) < kAtRest_rad_s; };
  return std::all_of(s.commanded.velocity_rad_s.begin(), s.commanded.velocity_rad_s.end(),
                     [](double v) { return v == 0.0; }) &&
         std::all_of(s.measured.velocity_rad_s.begin(), s.measured.velocity_rad_s.end(), slow);
}

}  // namespace

bool brake_after_error(Cell& cell, double timeout_s) noexcept {
  try {
    const std::uint64_t ticket = cell.controller().request_estop();
    const TimePoint until = cell.now() + from_seconds(timeout_s);
    while (!braked_to_rest(cell.controller().state(), ticket) && cell.now() < until) cell.advance();
    return braked_to_rest(cell.controller().state(), ticket);
  } catch (...) {
    // A realtime cell rethrows its control loop's failure here; that loop has braked already.
    return false;
  }
}

bool brake_to_rest(Cell& cell, std::uint32_t command_id, double timeout_s) {
  control::ControlCommand stop;
  stop.kind = control::ControlCommand::Kind::kStop;
  stop.id = command_id;
  const TimePoint until = cell.now() + from_seconds(timeout_s);
  bool sent = false;
  while (cell.now() < until) {
    if (!sent) {
      stop.issued_at = cell.now();
      sent = cell.controller().submit(stop);
    }
    if (sent && cell.controller().state().safety != control::SafetyState::kMoving) break;
    cell.advance();
  }
  return sent;
}

std::string wait_for_move(Cell& cell, std::uint32_t move_id, TimePoint until,
                          const std::function<bool()>& keep_going,
                          const std::function<void()>& advance) {
  for (;;) {
    const auto& state = cell.controller().state();
    if (state.finished_move_id == move_id) return {};
    if (state.refused_command_id == move_id)
      return std::string("refused: ") + control::to_string(state.last_refusal.reason);
    if (control::needs_reset(state.safety)) {
      return control::TelemetryWriter::describe(state.last_transition, cell.robot().joint_names());
    }
    if (cell.now() >= until) return "it did not finish in time";
    if (keep_going && !keep_going()) return "interrupted";
    advance();
  }
}

std::string move_joints(Cell& cell, std::uint32_t command_id, const CellDriver& driver,
                        const kinematics::JointArray& goal_rad, const std::string& what) {
  return move_along(cell, command_id, driver, what,
                    [&](const control::ControllerState& state, trajectory::Trajectory& out) {
                      const auto r = trajectory::plan_jerk_limited_move(
                          cell.robot(), state.commanded, goal_rad, out);
                      return r == trajectory::PlanResult::kOk
                                 ? std::string()
                                 : std::string("cannot plan the move: ") + trajectory::to_string(r);
                    });
}

std::string move_along(Cell& cell, std::uint32_t command_id, const CellDriver& driver,
                       const std::string& what, const TrajectoryPlanner& plan) {
  control::ControlCommand go;
  go.kind = control::ControlCommand::Kind::kMove;
  go.id = command_id;
  go.issued_at = cell.now();
  const control::ControllerState& state = cell.controller().state();
  if (std::string failed = plan(state, go.trajectory); !failed.empty()) return failed;
  // From the goal of the tick the state is from: the arm may still be moving (a lift that ends a
  // task blends into what follows), and the controller takes the move over from that time on.
  go.start_at = state.time;
  if (!cell.controller().submit(go)) return "the controller's command queue is full";
  driver.say(what);
  return wait_for_move(cell, go.id, cell.now() + from_seconds(go.trajectory.duration_s + 2.0),
                       driver.keep_going, driver.advance);
}

}  // namespace armlab::cell
