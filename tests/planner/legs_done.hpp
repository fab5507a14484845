#pragma once
// The controller as the planner's motions see it between legs, for tests without a cell: each
// move it is handed has finished (the goal jumps to the move's end, and the arm rests there, or
// `sag_rad` from there), the fingers stall on a block when closing (or close on nothing, when
// told) and reach the open end when opening.

#include <optional>

#include "armlab/control/controller.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::planner {

struct LegsDone {
  control::ControllerState state;
  TimePoint now{0};
  std::optional<control::ControlCommand> last;
  bool close_on_nothing = false;     // the next closes find no block (kClosed, not kHolding)
  kinematics::JointArray sag_rad{};  // measured minus commanded, at rest

  template <typename Motion>
  void step(Motion& motion) {
    now += from_seconds(0.3);  // past every leg's settle time
    state.safety = control::SafetyState::kIdle;
    if (last) {
      using Kind = control::ControlCommand::Kind;
      if (last->kind == Kind::kMove) {
        state.finished_move_id = last->id;
        state.commanded = last->trajectory.end_state();
        for (std::size_t j = 0; j < kinematics::kNumJoints; ++j)
          state.measured.position_rad[j] = state.commanded.position_rad[j] + sag_rad[j];
      }
      if (last->kind == Kind::kGripperClose)
        state.gripper =
            close_on_nothing ? arm::GripperStatus::kClosed : arm::GripperStatus::kHolding;
      if (last->kind == Kind::kGripperOpen) state.gripper = arm::GripperStatus::kOpen;
    }
    if (auto c = motion.step(now, state)) last = c;
  }
};

}  // namespace armlab::planner
