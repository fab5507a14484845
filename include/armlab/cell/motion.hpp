#pragma once
// Driving any cell's arm from the thread that drives the cell (cell.hpp): braking it to rest,
// waiting for a move. Each advances the cell while it waits, so the same call runs in lockstep
// (advance() steps the world) and in realtime (advance() sleeps a control period).
//
// Not realtime (the planner side of the cell).

#include <cstdint>
#include <functional>
#include <string>

#include "armlab/cell/cell.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::cell {

// How the run drives the cell: one control period on (recording, snapshots), whether to go on
// (a stop asked), one line of progress, and the time the task must end by.
struct CellDriver {
  std::function<void()> advance;
  std::function<bool()> keep_going;
  std::function<void(const std::string&)> say;
  TimePoint deadline{0};
};

// Moves the arm to `goal_rad` (jerk-limited, from where the controller holds it), saying `what`,
// and waits for it; "" when it got there, else what went wrong.
std::string move_joints(Cell& cell, std::uint32_t command_id, const CellDriver& driver,
                        const kinematics::JointArray& goal_rad, const std::string& what);

// Plans a trajectory from the controller's state (its commanded goal at state.time) into `out`:
// "" when planned, else why not.
using TrajectoryPlanner =
    std::function<std::string(const control::ControllerState& state, trajectory::Trajectory& out)>;
// Sends the trajectory `plan` makes, saying `what`, and waits for the arm to finish it: "" when
// it did, else what went wrong (move_joints is this with a jerk-limited move to one goal).
std::string move_along(Cell& cell, std::uint32_t command_id, const CellDriver& driver,
                       const std::string& what, const TrajectoryPlanner& plan);

// Brakes whatever the arm is doing to rest (resubmitting while the command queue is full) and
// advances the cell until it no longer moves, at most `timeout_s`. False when no stop was taken.
bool brake_to_rest(Cell& cell, std::uint32_t command_id, double timeout_s = 3.0);

// After an exception: e-stops the arm (braking each joint within its acceleration limit, then the
// e-stop's torque policy) and advances the cell until the brake has ended and the joints have
// come to rest, at most `timeout_s`. False when it could not watch the brake end (the cell threw,
// or out of time). Never throws.
bool brake_after_error(Cell& cell, double timeout_s = 3.0) noexcept;

// Advances the cell (with `advance`) until move `move_id` finishes, at most until `until`; returns
// what went wrong instead ("" when it arrived): refused, a fault or e-stop, out of time, or
// `keep_going` saying no.
std::string wait_for_move(Cell& cell, std::uint32_t move_id, TimePoint until,
                          const std::function<bool()>& keep_going,
                          const std::function<void()>& advance);

}  // namespace armlab::cell
