#include "armlab/control/safety.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

namespace armlab::control {

const char* to_string(SafetyState state) {
  switch (state) {
    case SafetyState::kDisabled:
      return "disabled";
    case SafetyState::kIdle:
      return "idle";
    case SafetyState::kMoving:
      return "moving";
    case SafetyState::kHolding:
      return "holding";
    case SafetyState::kFault:
      return "fault";
    case SafetyState::kEStop:
      return "e-stop";
  }
  return "unknown";
}

const char* reason_key(Reason reason) {
  switch (reason) {
    case Reason::kNone:
      return "none";
    case Reason::kStarted:
      return "started";
    case Reason::kEnabled:
      return "enabled";
    case Reason::kDisabled:
      return "disabled";
    case Reason::kMoveStarted:
      return "move_started";
    case Reason::kMoveFinished:
      return "move_finished";
    case Reason::kStopRequested:
      return "stop_requested";
    case Reason::kCommandStale:
      return "command_stale";
    case Reason::kCommandMismatch:
      return "command_mismatch";
    case Reason::kCommandRefused:
      return "command_refused";
    case Reason::kJointLimit:
      return "joint_limit";
    case Reason::kCommandLimit:
      return "command_limit";
    case Reason::kVelocityLimit:
      return "velocity_limit";
    case Reason::kFollowingError:
      return "following_error";
    case Reason::kHardwareError:
      return "hardware_error";
    case Reason::kBusFailure:
      return "bus_failure";
    case Reason::kEStopRequested:
      return "e_stop_requested";
    case Reason::kReset:
      return "reset";
    case Reason::kRecovering:
      return "recovering";
    case Reason::kRecoveryFailed:
      return "recovery_failed";
    case Reason::kEStopTorqueOff:
      return "e_stop_torque_off";
    case Reason::kFaultTorqueOff:
      return "fault_torque_off";
    case Reason::kTeach:
      return "teach";
  }
  return "unknown";
}

const char* to_string(Reason reason) {
  switch (reason) {
    case Reason::kNone:
      return "none";
    case Reason::kStarted:
      return "control loop started";
    case Reason::kEnabled:
      return "enabled";
    case Reason::kDisabled:
      return "disabled on request";
    case Reason::kMoveStarted:
      return "move started";
    case Reason::kMoveFinished:
      return "move finished";
    case Reason::kStopRequested:
      return "stop requested";
    case Reason::kCommandStale:
      return "move refused: issued too long ago";
    case Reason::kCommandMismatch:
      return "move refused: it does not start at the current goal";
    case Reason::kCommandRefused:
      return "move refused: arm in fault, e-stop or disabled";
    case Reason::kJointLimit:
      return "joint beyond its position limit";
    case Reason::kCommandLimit:
      return "commanded position beyond its limit";
    case Reason::kVelocityLimit:
      return "joint beyond its velocity limit";
    case Reason::kFollowingError:
      return "following error: joint not where it was commanded (blocked?)";
    case Reason::kHardwareError:
      return "servo hardware error (overload, overheating, voltage, encoder)";
    case Reason::kBusFailure:
      return "servo not answering on the bus";
    case Reason::kEStopRequested:
      return "e-stop";
    case Reason::kReset:
      return "reset";
    case Reason::kRecovering:
      return "rebooting servos after a hardware error";
    case Reason::kRecoveryFailed:
      return "servos still report a hardware error after reboot";
    case Reason::kEStopTorqueOff:
      return "e-stop braked to rest, torque off (estop_policy: torque_off)";
    case Reason::kFaultTorqueOff:
      return "fault braked to rest, torque off (fault_policy: torque_off)";
    case Reason::kTeach:
      return "teach: the joints limp, the gripper on";
  }
  return "unknown";
}

namespace {

// A value as people write it: angles in degrees, everything else in its SI unit.
std::string shown(double si, Quantity quantity) {
  std::ostringstream s;
  s << std::setprecision(4);
  if (quantity == Quantity::kAngle) {
    s << rad_to_deg(si) << " deg";
  } else {
    s << si;
    if (const auto unit = si_unit(quantity); !unit.empty()) s << " " << unit;
  }
  return s.str();
}

// An optional key within [min, max] (SI), else `fallback`. Out of range names the range, what the
// key is for and its default, so the fix is in the message.
double read_bounded(config::Map& m, const char* key, Quantity quantity, double fallback, double min,
                    double max, const char* what) {
  const auto v = m.optional(key);
  if (!v) return fallback;
  if (!v->is_scalar()) {
    (void)v->number(quantity);  // reports the type
    return fallback;
  }
  const auto parsed = parse_quantity(v->string(), quantity);
  if (!parsed) {
    v->error(parsed.error().message);
    return fallback;
  }
  if (*parsed < min || *parsed > max) {
    const std::string range = shown(min, quantity) + " to " + shown(max, quantity);
    v->error(shown(*parsed, quantity) + " is out of range: give " + range + " (" + what +
             "; default " + shown(fallback, quantity) + ")");
    return fallback;
  }
  return *parsed;
}

}  // namespace

SafetyConfig SafetyConfig::read(config::Map& m) {
  SafetyConfig c;
  using Q = Quantity;
  c.limit_margin_rad = read_bounded(m, "limit_margin", Q::kAngle, c.limit_margin_rad, 0.0,
                                    deg_to_rad(20), "the tolerated overshoot of a position limit");
  c.velocity_margin = read_bounded(m, "velocity_margin", Q::kDimensionless, c.velocity_margin, 0.0,
                                   1.0, "the tolerated fraction above a joint's velocity limit");
  c.following_error_rad =
      read_bounded(m, "following_error", Q::kAngle, c.following_error_rad, deg_to_rad(0.5),
                   deg_to_rad(60), "how far a joint may trail its goal at rest");
  c.following_lag_s = read_bounded(m, "following_lag", Q::kTime, c.following_lag_s, 0.0, 1.0,
                                   "how long a servo trails a moving goal");
  c.following_error_time_s =
      read_bounded(m, "following_error_time", Q::kTime, c.following_error_time_s, 0.0, 2.0,
                   "how long a following error lasts before it faults");
  if (auto v = m.optional("max_consecutive_bus_failures")) {
    c.max_consecutive_bus_failures = static_cast<int>(v->integer_in(1, 1000));
  }
  c.command_stale_s = read_bounded(m, "command_stale", Q::kTime, c.command_stale_s, 0.01, 10.0,
                                   "how old a move may be when it reaches the control loop");
  c.command_mismatch_rad =
      read_bounded(m, "command_mismatch", Q::kAngle, c.command_mismatch_rad, deg_to_rad(0.1),
                   deg_to_rad(30), "how far a move may start from the current goal");
  c.estop_deceleration_rad_s2 =
      read_bounded(m, "estop_deceleration", Q::kAngularAcceleration, c.estop_deceleration_rad_s2,
                   0.1, 100.0, "the braking rate of an e-stop or fault");
  auto policy = [&](const char* key, TorquePolicy fallback) {
    auto v = m.optional(key);
    if (!v) return fallback;
    return v->choice({"hold", "torque_off"}) == "torque_off" ? TorquePolicy::kTorqueOff
                                                             : TorquePolicy::kHold;
  };
  c.fault_policy = policy("fault_policy", c.fault_policy);
  c.estop_policy = policy("estop_policy", c.estop_policy);
  c.reboot_wait_s = read_bounded(m, "reboot_wait", Q::kTime, c.reboot_wait_s, 0.1, 10.0,
                                 "the wait after rebooting a servo before torque comes back");
  m.finish();
  return c;
}

SafetyMonitor::SafetyMonitor(const SafetyConfig& config,
                             const std::array<kinematics::JointLimits, kNumJoints>& limits)
    : config_(config), limits_(limits) {}

void SafetyMonitor::clear() {
  following_time_s_.fill(0.0);
  speed_envelope_.fill(0.0);
  bus_failures_.fill(0);
}

Violation SafetyMonitor::check(const arm::ArmState& state, arm::IoResult io,
                               const JointArray& commanded_rad,
                               const JointArray& commanded_velocity_rad_s, double dt_s,
                               bool check_following) {
  // Bus health first: stale values must not be judged as if they were fresh.
  for (std::size_t i = 0; i <= kNumJoints; ++i) {
    const bool stale = io == arm::IoResult::kTimeout || io == arm::IoResult::kDisconnected ||
                       (i < kNumJoints ? state.stale[i] : state.gripper_stale);
    bus_failures_[i] = stale ? bus_failures_[i] + 1 : 0;
    if (bus_failures_[i] >= config_.max_consecutive_bus_failures) {
      return {Reason::kBusFailure, static_cast<int>(i), static_cast<double>(bus_failures_[i]),
              static_cast<double>(config_.max_consecutive_bus_failures)};
    }
  }
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (state.alert[i]) return {Reason::kHardwareError, static_cast<int>(i), 1.0, 0.0};
  }
  if (state.gripper_alert) return {Reason::kHardwareError, static_cast<int>(kNumJoints), 1.0, 0.0};

  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (state.stale[i]) continue;
    const auto& l = limits_[i];
    const double q = state.position_rad[i];
    if (q > l.max_rad + config_.limit_margin_rad)
      return {Reason::kJointLimit, static_cast<int>(i), q, l.max_rad};
    if (q < l.min_rad - config_.limit_margin_rad)
      return {Reason::kJointLimit, static_cast<int>(i), q, l.min_rad};
    const double v_max = l.velocity_rad_s * (1.0 + config_.velocity_margin);
    if (std::abs(state.velocity_rad_s[i]) > v_max) {
      return {Reason::kVelocityLimit, static_cast<int>(i), state.velocity_rad_s[i], v_max};
    }
    // A position loop trails a moving goal by about lag x speed, and after the goal stops it
    // closes that gap over a few lag times: the allowance follows the recent peak speed.
    const double decay =
        config_.following_lag_s > 0 ? std::exp(-dt_s / (3.0 * config_.following_lag_s)) : 0.0;
    speed_envelope_[i] =
        std::max(std::abs(commanded_velocity_rad_s[i]), speed_envelope_[i] * decay);
    const double error = std::abs(commanded_rad[i] - q);
    const double allowed =
        config_.following_error_rad + config_.following_lag_s * speed_envelope_[i];
    following_time_s_[i] = (check_following && error > allowed) ? following_time_s_[i] + dt_s : 0.0;
    if (following_time_s_[i] >= config_.following_error_time_s) {
      return {Reason::kFollowingError, static_cast<int>(i), error, allowed};
    }
  }
  return {};
}

Violation SafetyMonitor::check_goal(const JointArray& goal_rad) const {
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const auto& l = limits_[i];
    if (goal_rad[i] > l.max_rad + 1e-9)
      return {Reason::kCommandLimit, static_cast<int>(i), goal_rad[i], l.max_rad};
    if (goal_rad[i] < l.min_rad - 1e-9)
      return {Reason::kCommandLimit, static_cast<int>(i), goal_rad[i], l.min_rad};
  }
  return {};
}

}  // namespace armlab::control
