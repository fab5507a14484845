#include "armlab/control/controller.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::control {
namespace {

bool needs_reset(SafetyState s) { return s == SafetyState::kFault || s == SafetyState::kEStop; }

}  // namespace

ControllerConfig ControllerConfig::from(const kinematics::RobotModel& model, const arm::ArmConfig& arm) {
  ControllerConfig c;
  for (std::size_t i = 0; i < kNumJoints; ++i) c.limits[i] = model.joints[i].limits;
  c.gripper = arm.gripper;
  return c;
}

Controller::Controller(const ControllerConfig& config, arm::ArmIo& arm)
    : config_(config), arm_(arm), monitor_(config.safety, config.limits), gripper_monitor_(config.gripper) {
  // The gripper always runs on effort: + closes, - opens, 0 holds where it is.
  command_out_.gripper_mode = arm::GripperMode::kEffort;
}

bool Controller::submit(const ControlCommand& command) { return commands_.push(command); }

void Controller::post(const ControlEvent& event) {
  if (!events_.push(event)) ++events_dropped_;
}

void Controller::transition(SafetyState to, const Violation& cause, TimePoint now) {
  last_transition_ = Transition{now, safety_, to, cause};
  safety_ = to;
  ControlEvent e;
  e.kind = ControlEvent::Kind::kTransition;
  e.transition = last_transition_;
  post(e);
}

void Controller::refuse(std::uint32_t command_id, Reason reason, TimePoint now) {
  last_refusal_ = Violation{reason, -1, 0.0, 0.0};
  refused_command_id_ = command_id;
  ControlEvent e;
  e.kind = ControlEvent::Kind::kRefused;
  e.transition = Transition{now, safety_, safety_, last_refusal_};
  e.command_id = command_id;
  post(e);
}

void Controller::set_torque(bool enabled, TimePoint now) {
  const arm::IoResult r = arm_.set_torque(enabled);
  if (r == arm::IoResult::kOk) torque_enabled_ = enabled;
  ControlEvent e;
  e.kind = ControlEvent::Kind::kTorque;
  e.transition.time = now;
  e.transition.cause.value = enabled ? 1.0 : 0.0;
  e.io = r;
  post(e);
}

// A fault or e-stop: drop every motion, brake the goal to rest (no jump in position or velocity),
// then hold or cut torque as configured. A following error is the exception: the arm is held back
// by something, so braking would push the goal further into it; the goal goes straight to where
// the arm is instead, at a bounded speed.
void Controller::enter_fault(SafetyState to, const Violation& cause, TimePoint now) {
  active_.clear();
  active_id_ = 0;
  has_pending_ = false;
  braking_ = cause.reason != Reason::kFollowingError;
  if (!braking_) {
    commanded_.velocity_rad_s = {};
    commanded_.acceleration_rad_s2 = {};
  }
  brake_deceleration_ = config_.safety.estop_deceleration_rad_s2;
  transition(to, cause, now);
}

void Controller::start_move(const Trajectory& trajectory, TimePoint start_at, std::uint32_t id, TimePoint now) {
  JointState s;
  trajectory.sample(to_seconds(now - start_at), s);
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (std::abs(s.position_rad[i] - commanded_.position_rad[i]) > config_.safety.command_mismatch_rad ||
        std::abs(s.velocity_rad_s[i] - commanded_.velocity_rad_s[i]) > 10 * config_.safety.command_mismatch_rad) {
      refuse(id, Reason::kCommandMismatch, now);
      return;
    }
  }
  if (active_id_ != 0 && active_id_ != id) superseded_id_ = active_id_;
  active_ = trajectory;
  active_start_ = start_at;
  active_id_ = id;
  braking_ = false;
  if (safety_ != SafetyState::kMoving) transition(SafetyState::kMoving, {Reason::kMoveStarted}, now);
}

void Controller::apply(const ControlCommand& c, TimePoint now) {
  using Kind = ControlCommand::Kind;
  switch (c.kind) {
    case Kind::kMove: {
      if (needs_reset(safety_) || safety_ == SafetyState::kDisabled || recovering_) {
        refuse(c.id, Reason::kCommandRefused, now);
        return;
      }
      if (to_seconds(now - c.issued_at) > config_.safety.command_stale_s) {
        refuse(c.id, Reason::kCommandStale, now);
        return;
      }
      const TimePoint start_at = c.start_at.count() == 0 ? now : c.start_at;
      if (start_at > now) {
        if (has_pending_) superseded_id_ = pending_id_;
        pending_ = c.trajectory;
        pending_start_ = start_at;
        pending_id_ = c.id;
        has_pending_ = true;
        return;
      }
      start_move(c.trajectory, start_at, c.id, now);
      return;
    }
    case Kind::kStop:
      if (safety_ == SafetyState::kMoving) {
        active_.clear();
        active_id_ = 0;
        braking_ = true;
        brake_deceleration_ = config_.safety.estop_deceleration_rad_s2 * 0.5;
        transition(SafetyState::kHolding, {Reason::kStopRequested}, now);
      }
      has_pending_ = false;
      return;
    case Kind::kEStop:
      if (safety_ != SafetyState::kEStop) enter_fault(SafetyState::kEStop, {Reason::kEStopRequested}, now);
      return;
    case Kind::kReset:
      if (!needs_reset(safety_) || braking_) {
        refuse(c.id, Reason::kCommandRefused, now);
        return;
      }
      monitor_.clear();
      if (last_transition_.cause.reason == Reason::kHardwareError) {
        // Only a reboot clears a latched hardware error; torque comes back after it.
        (void)arm_.reboot_alerted();
        torque_enabled_ = false;
        recovering_ = true;
        recovery_until_ = now + from_seconds(config_.safety.reboot_wait_s);
        transition(SafetyState::kDisabled, {Reason::kRecovering}, now);
        return;
      }
      rest_at(measured_.position_rad);
      if (!torque_enabled_) set_torque(true, now);
      transition(SafetyState::kIdle, {Reason::kReset}, now);
      return;
    case Kind::kEnable:
      if (safety_ != SafetyState::kDisabled || recovering_) return;
      rest_at(measured_.position_rad);
      set_torque(true, now);
      if (torque_enabled_) transition(SafetyState::kIdle, {Reason::kEnabled}, now);
      return;
    case Kind::kDisable:
      if (safety_ == SafetyState::kDisabled) return;
      active_.clear();
      has_pending_ = false;
      braking_ = false;
      set_torque(false, now);
      transition(SafetyState::kDisabled, {Reason::kDisabled}, now);
      return;
    case Kind::kGripperOpen:
      gripper_effort_ = -std::clamp(c.gripper_effort, 0.0, 1.0);
      return;
    case Kind::kGripperClose:
      gripper_effort_ = std::clamp(c.gripper_effort, 0.0, 1.0);
      return;
  }
}

void Controller::rest_at(const JointArray& position_rad) {
  commanded_.position_rad = position_rad;
  commanded_.velocity_rad_s = {};
  commanded_.acceleration_rad_s2 = {};
}

void Controller::brake(double dt, double deceleration) {
  bool stopped = true;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    double& v = commanded_.velocity_rad_s[i];
    const double dv = deceleration * dt;
    const double v_new = std::abs(v) <= dv ? 0.0 : v - std::copysign(dv, v);
    commanded_.acceleration_rad_s2[i] = dt > 0 ? (v_new - v) / dt : 0.0;
    commanded_.position_rad[i] += 0.5 * (v + v_new) * dt;
    v = v_new;
    stopped = stopped && v == 0.0;
  }
  if (stopped) {
    braking_ = false;
    commanded_.acceleration_rad_s2 = {};
  }
}

// Holding after a fault means holding where the arm is: the goal creeps to the measured position
// at a bounded speed, so a blocked joint stops pushing and nothing jumps.
void Controller::settle_toward_measured(double dt) {
  const double step = config_.settle_velocity_rad_s * dt;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (measured_.stale[i]) continue;
    const double error = measured_.position_rad[i] - commanded_.position_rad[i];
    commanded_.position_rad[i] += std::clamp(error, -step, step);
  }
}

void Controller::tick(TimePoint now) {
  const double dt = started_ ? std::max(0.0, to_seconds(now - last_tick_)) : 0.0;
  last_tick_ = now;
  ++ticks_;

  // 1. Read every servo.
  const arm::IoResult io = arm_.read_state(now, measured_);
  ++bus_.reads;
  if (io == arm::IoResult::kPartial) ++bus_.partial;
  if (io == arm::IoResult::kTimeout) ++bus_.timeouts;
  if (io == arm::IoResult::kDisconnected) ++bus_.disconnected;

  if (!started_) {
    // Start holding exactly where the arm is.
    started_ = true;
    commanded_.position_rad = measured_.position_rad;
    torque_enabled_ = config_.start_enabled;
    transition(config_.start_enabled ? SafetyState::kIdle : SafetyState::kDisabled, {Reason::kStarted}, now);
  }

  // 2. An e-stop request first (it never waits behind the queue), then the commands from the
  // planner and the supervisor thread.
  if (const std::uint64_t requested = estop_requests_.load(std::memory_order_acquire); requested != estops_taken_) {
    estops_taken_ = requested;
    if (safety_ != SafetyState::kEStop) enter_fault(SafetyState::kEStop, {Reason::kEStopRequested}, now);
  }
  // Applied in place in the queue: a command carries a whole trajectory, not worth copying.
  while (commands_.read_available() > 0) {
    apply(commands_.front(), now);
    commands_.pop();
  }
  if (has_pending_ && now >= pending_start_) {
    has_pending_ = false;
    start_move(pending_, pending_start_, pending_id_, now);
  }

  // 3. Safety: the reading against the goal written last tick.
  if (recovering_) {
    if (now >= recovery_until_) {
      recovering_ = false;
      set_torque(true, now);
      const bool alert = std::any_of(measured_.alert.begin(), measured_.alert.end(), [](bool a) { return a; }) ||
                         measured_.gripper_alert;
      commanded_.position_rad = measured_.position_rad;
      if (alert || !torque_enabled_) {
        enter_fault(SafetyState::kFault, {Reason::kRecoveryFailed}, now);
      } else {
        transition(SafetyState::kIdle, {Reason::kReset}, now);
      }
    }
  } else if (safety_ != SafetyState::kDisabled) {
    const Violation v = monitor_.check(measured_, io, commanded_.position_rad, commanded_.velocity_rad_s, dt,
                                       /*check_following=*/!braking_ && !needs_reset(safety_));
    if (v && !needs_reset(safety_)) enter_fault(SafetyState::kFault, v, now);
  }

  // 4. The goal for this tick.
  switch (safety_) {
    case SafetyState::kMoving: {
      const double t = to_seconds(now - active_start_);
      active_.sample(t, commanded_);
      if (t >= active_.duration_s) {
        finished_id_ = active_id_;
        active_id_ = 0;
        rest_at(active_.end_state().position_rad);
        transition(SafetyState::kIdle, {Reason::kMoveFinished}, now);
      }
      const Violation v = monitor_.check_goal(commanded_.position_rad);
      if (v) enter_fault(SafetyState::kFault, v, now);
      break;
    }
    case SafetyState::kIdle:
    case SafetyState::kHolding:
      if (braking_) brake(dt, brake_deceleration_);
      break;
    case SafetyState::kFault:
    case SafetyState::kEStop: {
      if (braking_) {
        brake(dt, brake_deceleration_);
        if (!braking_) {
          const TorquePolicy policy =
              safety_ == SafetyState::kEStop ? config_.safety.estop_policy : config_.safety.fault_policy;
          if (policy == TorquePolicy::kTorqueOff) set_torque(false, now);
        }
      } else {
        settle_toward_measured(dt);
      }
      break;
    }
    case SafetyState::kDisabled:
      // Torque off: follow the arm, so enabling again starts where it is.
      rest_at(measured_.position_rad);
      break;
  }
  command_out_.position_rad = commanded_.position_rad;
  command_out_.gripper_effort = gripper_effort_;
  gripper_ = gripper_monitor_.update(command_out_, measured_, now);

  // 5. Write every goal.
  if (torque_enabled_ && safety_ != SafetyState::kDisabled) {
    ++bus_.writes;
    if (arm_.write_command(command_out_) != arm::IoResult::kOk) ++bus_.write_errors;
  }

  // 6. Publish.
  publish(now, io);
}

void Controller::publish(TimePoint now, arm::IoResult io) {
  ControllerState& s = published_.write_slot();
  s.time = now;
  s.safety = safety_;
  s.last_transition = last_transition_;
  s.last_refusal = last_refusal_;
  s.refused_command_id = refused_command_id_;
  s.measured = measured_;
  s.commanded = commanded_;
  s.torque_enabled = torque_enabled_;
  s.active_move_id = active_id_;
  s.finished_move_id = finished_id_;
  s.superseded_move_id = superseded_id_;
  s.estops_taken = estops_taken_;
  s.move_elapsed_s = active_id_ ? to_seconds(now - active_start_) : 0.0;
  s.move_duration_s = active_id_ ? active_.duration_s : 0.0;
  s.gripper = gripper_;
  s.gripper_effort = gripper_effort_;
  s.bus = bus_;
  s.ticks = ticks_;
  s.telemetry_dropped = telemetry_dropped_;
  s.events_dropped = events_dropped_;
  published_.publish();

  TelemetryRecord r;
  r.time = now;
  r.safety = safety_;
  r.io = io;
  r.commanded_rad = commanded_.position_rad;
  r.commanded_velocity_rad_s = commanded_.velocity_rad_s;
  r.commanded_acceleration_rad_s2 = commanded_.acceleration_rad_s2;
  r.measured_rad = measured_.position_rad;
  r.measured_velocity_rad_s = measured_.velocity_rad_s;
  r.measured_effort_nm = measured_.effort_nm;
  r.gripper_effort = gripper_effort_;
  r.gripper_measured_rad = measured_.gripper_position_rad;
  r.cycle = last_cycle_;
  r.wake = last_wake_;
  if (!telemetry_.push(r)) ++telemetry_dropped_;
}

}  // namespace armlab::control
