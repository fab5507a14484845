#include "armlab/control/controller.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::control {

ControllerConfig ControllerConfig::from(const kinematics::RobotModel& model,
                                        const arm::ArmConfig& arm) {
  ControllerConfig c;
  for (std::size_t i = 0; i < kNumJoints; ++i) c.limits[i] = model.joints[i].limits;
  c.gripper = arm.gripper;
  return c;
}

Controller::Controller(const ControllerConfig& config, arm::ArmIo& arm)
    : config_(config),
      arm_(arm),
      monitor_(config.safety, config.limits),
      gripper_monitor_(config.gripper) {
  // The gripper always runs on effort: + closes, - opens, 0 holds where it is.
  command_out_.gripper_mode = arm::GripperMode::kEffort;
}

bool Controller::submit(const ControlCommand& command) {
  return commands_.push(command);
}

void Controller::post(const ControlEvent& event) {
  if (!events_.push(event)) ++events_dropped_;
}

void Controller::transition(SafetyState to, const Violation& cause, TimePoint now) {
  last_transition_ = Transition{now, safety_, to, cause};
  ++transitions_[static_cast<std::size_t>(cause.reason)];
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

void Controller::set_torque(bool enabled, TimePoint now, Reason why) {
  const arm::IoResult r = arm_.set_torque(enabled);
  if (r == arm::IoResult::kOk) torque_enabled_ = enabled;
  ControlEvent e;
  e.kind = ControlEvent::Kind::kTorque;
  e.transition = Transition{now, safety_, safety_, Violation{why, -1, enabled ? 1.0 : 0.0, 0.0}};
  e.io = r;
  post(e);
}

// A fault or e-stop: drop every motion, brake the goal to rest (no jump in position or velocity),
// then hold that goal, or cut torque as configured. The goal never follows the measured position
// afterwards: under gravity the arm sags a little below any goal it holds, so a goal that tracked
// it would walk the arm down to the floor. A following error is the one exception: that joint is
// held back by something, so braking would push its goal further into it; its goal goes instead to
// where the joint was when the fault was found, once, at a bounded speed, and stays there.
void Controller::enter_fault(SafetyState to, const Violation& cause, TimePoint now) {
  active_.clear();
  active_id_ = 0;
  has_pending_ = false;
  start_brake(1.0);
  settling_ = cause.reason == Reason::kFollowingError && cause.joint >= 0 &&
              cause.joint < static_cast<int>(kNumJoints);
  if (settling_) {
    settle_joint_ = static_cast<std::size_t>(cause.joint);
    const auto& l = config_.limits[settle_joint_];
    settle_target_rad_ = std::clamp(measured_.position_rad[settle_joint_], l.min_rad, l.max_rad);
    commanded_.velocity_rad_s[settle_joint_] = 0.0;
    commanded_.acceleration_rad_s2[settle_joint_] = 0.0;
  }
  transition(to, cause, now);
}

// An e-stop. While teaching, the joints are limp in a person's hands: they hold where they are
// first (torque on, the goal the measured pose), then the e-stop holds that goal as any other.
void Controller::estop(TimePoint now) {
  if (teaching_) {
    teaching_ = false;
    rest_at(clamped_to_limits(measured_.position_rad));
    set_torque(true, now, Reason::kEStopRequested);
  }
  enter_fault(SafetyState::kEStop, {Reason::kEStopRequested}, now);
}

void Controller::start_brake(double fraction) {
  braking_ = true;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const double joint_limit = config_.limits[i].acceleration_rad_s2;
    const double rate = config_.safety.estop_deceleration_rad_s2;
    brake_rate_rad_s2_[i] = fraction * (joint_limit > 0.0 ? std::min(rate, joint_limit) : rate);
  }
}

JointArray Controller::clamped_to_limits(const JointArray& position_rad) const {
  JointArray q = position_rad;
  for (std::size_t i = 0; i < kNumJoints; ++i)
    q[i] = std::clamp(q[i], config_.limits[i].min_rad, config_.limits[i].max_rad);
  return q;
}

void Controller::start_move(const Trajectory& trajectory, TimePoint start_at, std::uint32_t id,
                            TimePoint now) {
  JointState s;
  trajectory.sample(to_seconds(now - start_at), s);
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (std::abs(s.position_rad[i] - commanded_.position_rad[i]) >
            config_.safety.command_mismatch_rad ||
        std::abs(s.velocity_rad_s[i] - commanded_.velocity_rad_s[i]) >
            10 * config_.safety.command_mismatch_rad) {
      refuse(id, Reason::kCommandMismatch, now);
      return;
    }
  }
  if (active_id_ != 0 && active_id_ != id) superseded_id_ = active_id_;
  active_ = trajectory;
  active_start_ = start_at;
  active_id_ = id;
  braking_ = false;
  if (safety_ != SafetyState::kMoving)
    transition(SafetyState::kMoving, {Reason::kMoveStarted}, now);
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
        start_brake(0.5);
        transition(SafetyState::kHolding, {Reason::kStopRequested}, now);
      }
      has_pending_ = false;
      return;
    case Kind::kEStop:
      if (safety_ != SafetyState::kEStop) estop(now);
      return;
    case Kind::kReset:
      if (!needs_reset(safety_) || braking_ || settling_) {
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
      // With torque on, the servos hold the braked goal: keep it (taking the measured position
      // would lower the goal by the arm's sag at every reset). With torque off the goal starts
      // where the arm lies. Either is clamped into the joint limits, so a joint that sagged or was
      // pushed slightly past one can move back: write_command() and the servos' own position
      // limits clamp every goal the same way, so the servos' goal does not change, only the
      // controller's record of it (a joint beyond a limit by more than limit_margin faults).
      rest_at(
          clamped_to_limits(torque_enabled_ ? commanded_.position_rad : measured_.position_rad));
      if (!torque_enabled_) set_torque(true, now, Reason::kReset);
      transition(SafetyState::kIdle, {Reason::kReset}, now);
      return;
    case Kind::kEnable:
      if (safety_ != SafetyState::kDisabled || recovering_) return;
      rest_at(clamped_to_limits(measured_.position_rad));
      set_torque(true, now, Reason::kEnabled);
      if (torque_enabled_) {
        teaching_ = false;
        transition(SafetyState::kIdle, {Reason::kEnabled}, now);
      }
      return;
    case Kind::kDisable:
      if (safety_ == SafetyState::kDisabled && !teaching_) return;
      active_.clear();
      has_pending_ = false;
      braking_ = false;
      settling_ = false;
      set_torque(false, now, Reason::kDisabled);
      teaching_ = false;
      transition(SafetyState::kDisabled, {Reason::kDisabled}, now);
      return;
    case Kind::kTeach: {
      // Only from rest: never let go of an arm that is moving, braking or faulted.
      if ((safety_ != SafetyState::kIdle && safety_ != SafetyState::kHolding) || braking_ ||
          recovering_) {
        refuse(c.id, Reason::kCommandRefused, now);
        return;
      }
      const arm::IoResult r = arm_.set_joints_limp();
      ControlEvent e;
      e.kind = ControlEvent::Kind::kTorque;
      e.transition = Transition{now, safety_, safety_, Violation{Reason::kTeach, -1, 0.0, 0.0}};
      e.io = r;
      post(e);
      if (r != arm::IoResult::kOk) {
        refuse(c.id, Reason::kCommandRefused, now);
        return;
      }
      active_.clear();
      has_pending_ = false;
      torque_enabled_ = false;
      teaching_ = true;
      transition(SafetyState::kDisabled, {Reason::kTeach}, now);
      return;
    }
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

void Controller::brake(double dt) {
  bool stopped = true;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    double& v = commanded_.velocity_rad_s[i];
    // The deceleration eases out at the joint's jerk limit in the last moments of the brake
    // (sqrt(2 j |v|) falls at exactly j), so the goal comes to rest without a kick.
    const double jerk = config_.limits[i].jerk_rad_s3;
    const double ease = jerk > 0.0 ? std::sqrt(2.0 * jerk * std::abs(v)) : brake_rate_rad_s2_[i];
    const double dv = std::min(brake_rate_rad_s2_[i], ease) * dt;
    double v_new = std::abs(v) <= dv ? 0.0 : v - std::copysign(dv, v);
    double q = commanded_.position_rad[i] + 0.5 * (v + v_new) * dt;
    // A brake from within the limits at a planned move's speed stops inside them; a goal that
    // would still pass one stops at it (the servos clamp it there anyway).
    const auto& l = config_.limits[i];
    if (q < l.min_rad || q > l.max_rad) {
      q = std::clamp(q, l.min_rad, l.max_rad);
      v_new = 0.0;
    }
    commanded_.acceleration_rad_s2[i] = dt > 0 ? (v_new - v) / dt : 0.0;
    commanded_.position_rad[i] = q;
    v = v_new;
    stopped = stopped && v == 0.0;
  }
  if (stopped) {
    braking_ = false;
    commanded_.acceleration_rad_s2 = {};
  }
}

void Controller::settle(double dt) {
  double& q = commanded_.position_rad[settle_joint_];
  const double step = config_.settle_velocity_rad_s * dt;
  q += std::clamp(settle_target_rad_ - q, -step, step);
  if (q == settle_target_rad_) settling_ = false;
}

void Controller::tick(TimePoint now) {
  const double dt = started_ ? std::max(0.0, to_seconds(now - last_tick_)) : 0.0;
  last_tick_ = now;
  ++ticks_;
  ticks_begun_.store(ticks_, std::memory_order_release);

  // 1. Read every servo.
  const arm::IoResult io = arm_.read_state(now, measured_);
  ++bus_.reads;
  if (io == arm::IoResult::kPartial) ++bus_.partial;
  if (io == arm::IoResult::kTimeout) ++bus_.timeouts;
  if (io == arm::IoResult::kDisconnected) ++bus_.disconnected;
  for (std::size_t j = 0; j < kNumJoints; ++j) bus_.missed_by_servo[j] += measured_.stale[j];
  bus_.missed_by_servo[kNumJoints] += measured_.gripper_stale;

  if (!started_) {
    // Start holding exactly where the arm is.
    started_ = true;
    commanded_.position_rad = measured_.position_rad;
    torque_enabled_ = config_.start_enabled;
    transition(config_.start_enabled ? SafetyState::kIdle : SafetyState::kDisabled,
               {Reason::kStarted}, now);
  }

  // 2. An e-stop request first (it never waits behind the queue), then the commands from the
  // planner and the supervisor thread.
  if (const std::uint64_t requested = estop_requests_.load(std::memory_order_acquire);
      requested != estops_taken_) {
    estops_taken_ = requested;
    estop_taken_tick_ = ticks_;
    if (safety_ != SafetyState::kEStop) estop(now);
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
      set_torque(true, now, Reason::kRecovering);
      const bool alert =
          std::any_of(measured_.alert.begin(), measured_.alert.end(), [](bool a) { return a; }) ||
          measured_.gripper_alert;
      rest_at(clamped_to_limits(measured_.position_rad));
      if (alert || !torque_enabled_) {
        enter_fault(SafetyState::kFault, {Reason::kRecoveryFailed}, now);
      } else {
        transition(SafetyState::kIdle, {Reason::kReset}, now);
      }
    }
  } else if (safety_ != SafetyState::kDisabled) {
    const Violation v =
        monitor_.check(measured_, io, commanded_.position_rad, commanded_.velocity_rad_s, dt,
                       /*check_following=*/!braking_ && !needs_reset(safety_));
    if (v && !needs_reset(safety_)) enter_fault(SafetyState::kFault, v, now);
  }

  // 4. The goal for this tick.
  switch (safety_) {
    case SafetyState::kMoving: {
      // A late tick must not make the goal jump ahead: the servos would race to catch up, past
      // their velocity limit. The move's clock advances at most two periods a tick; after an
      // overrun the arm runs behind the plan's schedule instead (the move ends that much later).
      const double max_step_s = 2.0 / config_.rate_hz;
      if (dt > max_step_s) active_start_ += from_seconds(dt - max_step_s);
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
      if (braking_) brake(dt);
      break;
    case SafetyState::kFault:
    case SafetyState::kEStop: {
      const bool was_stopping = braking_ || settling_;
      if (braking_) brake(dt);
      if (settling_) settle(dt);
      if (was_stopping && !braking_ && !settling_) {
        const bool estop = safety_ == SafetyState::kEStop;
        const TorquePolicy policy =
            estop ? config_.safety.estop_policy : config_.safety.fault_policy;
        if (policy == TorquePolicy::kTorqueOff && torque_enabled_) {
          set_torque(false, now, estop ? Reason::kEStopTorqueOff : Reason::kFaultTorqueOff);
        }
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
  // (Teaching: the limp joints take their goal, the measured pose, without moving; the gripper's
  // effort is what matters.)
  if ((torque_enabled_ && safety_ != SafetyState::kDisabled) || teaching_) {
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
  s.transitions = transitions_;
  s.last_refusal = last_refusal_;
  s.refused_command_id = refused_command_id_;
  s.measured = measured_;
  s.commanded = commanded_;
  s.torque_enabled = torque_enabled_;
  s.teaching = teaching_;
  s.active_move_id = active_id_;
  s.finished_move_id = finished_id_;
  s.superseded_move_id = superseded_id_;
  s.estops_taken = estops_taken_;
  s.estop_taken_tick = estop_taken_tick_;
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
