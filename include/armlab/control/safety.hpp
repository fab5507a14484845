#pragma once
// The safety supervisor's vocabulary and its checks. Every tick the monitor compares the reading
// with what was commanded and with the limits; the first violation it finds becomes a fault with a
// reason that names the joint, the value and the limit. States and reasons are small enums so the
// realtime thread can publish them; to_string gives fixed texts for logs and the CLI.

#include <array>
#include <cstddef>
#include <cstdint>

#include "armlab/arm/arm_io.hpp"
#include "armlab/core/config.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::control {

using arm::JointArray;
using arm::kNumJoints;

enum class SafetyState : std::uint8_t {
  kDisabled,  // torque off; the loop only reads
  kIdle,      // torque on, holding the last goal, ready for a move
  kMoving,    // following a trajectory
  kHolding,   // a move was stopped or refused; holding, ready for the next move
  kFault,     // a safety check failed; holding (or torque off); needs an explicit reset
  kEStop,     // e-stop: braking, then holding (or torque off); needs an explicit reset
};

enum class Reason : std::uint8_t {
  kNone,
  kStarted,  // the loop began, holding where the arm is
  kEnabled,
  kDisabled,
  kMoveStarted,
  kMoveFinished,
  kStopRequested,
  kCommandStale,     // a move issued too long ago (its start state is out of date)
  kCommandMismatch,  // a move that does not start where the arm is commanded now
  kCommandRefused,   // a move while in fault, e-stop or disabled
  kJointLimit,       // measured position beyond a limit (plus margin)
  kCommandLimit,     // a trajectory sample beyond a limit: a planner bug caught here
  kVelocityLimit,
  kFollowingError,  // commanded and measured apart beyond the threshold for too long
  kHardwareError,   // a servo reported a latched hardware error (Alert bit)
  kBusFailure,      // too many consecutive failed reads of a servo
  kEStopRequested,
  kReset,
  kRecovering,      // reset after a hardware error: servos rebooting
  kRecoveryFailed,  // the rebooted servos did not come back clean
  kEStopTorqueOff,  // torque cut once an e-stop's brake ended (estop_policy: torque_off)
  kFaultTorqueOff,  // torque cut once a fault's brake ended (fault_policy: torque_off)
  kTeach,           // the arm's joints limp for a person to move, the gripper on (teach mode)
};
inline constexpr std::size_t kReasonCount = static_cast<std::size_t>(Reason::kTeach) + 1;

// A fault or e-stop: the states only an explicit reset leaves (moves are refused until then).
inline bool needs_reset(SafetyState s) {
  return s == SafetyState::kFault || s == SafetyState::kEStop;
}

const char* to_string(SafetyState state);
const char* to_string(Reason reason);
// A short stable name ("following_error"), for metrics labels and JSON keys.
const char* reason_key(Reason reason);

// What happens to torque when the arm faults or e-stops.
enum class TorquePolicy : std::uint8_t { kHold, kTorqueOff };

struct SafetyConfig {
  double limit_margin_rad = 0.035;       // tolerated overshoot of a position limit
  double velocity_margin = 0.25;         // fraction above the velocity limit tolerated
  double following_error_rad = 0.15;     // commanded vs measured, at rest
  double following_lag_s = 0.1;          // ... plus this much of the recent peak commanded speed:
                                         // a servo's position loop trails a moving goal
  double following_error_time_s = 0.15;  // ... for at least this long
  int max_consecutive_bus_failures = 5;  // per servo
  double command_stale_s = 0.25;         // a move older than this is refused
  double command_mismatch_rad = 0.02;    // a move must start within this of the current goal
  // Braking rate of an e-stop or fault (a stop request brakes at half of it), per joint capped at
  // that joint's acceleration limit in rx200.yaml: a brake never asks a joint for more than a
  // planned move may, so the servos can follow the braking goal (docs/safety.md).
  double estop_deceleration_rad_s2 = 8.0;
  TorquePolicy fault_policy = TorquePolicy::kHold;
  TorquePolicy estop_policy = TorquePolicy::kHold;
  double reboot_wait_s = 1.5;  // after Reboot before torque comes back

  // Reads the `safety:` mapping of armlabd.yaml; every key optional.
  static SafetyConfig read(config::Map& map);
};

// One finding of the monitor.
struct Violation {
  Reason reason = Reason::kNone;
  int joint = -1;      // 0..4, 5 the gripper, -1 none
  double value = 0.0;  // what was seen (SI)
  double limit = 0.0;  // what it broke (SI)
  explicit operator bool() const { return reason != Reason::kNone; }
};

// The checks, with the little memory they need (timers, failure counts). Realtime-safe.
class SafetyMonitor {
 public:
  SafetyMonitor(const SafetyConfig& config,
                const std::array<kinematics::JointLimits, kNumJoints>& limits);

  // Checks one reading against the goal written on the previous tick (`commanded_rad`, moving at
  // `commanded_velocity_rad_s`), dt after the previous check. `check_following` is false while
  // braking (the goal moves by design then).
  Violation check(const arm::ArmState& state, arm::IoResult io, const JointArray& commanded_rad,
                  const JointArray& commanded_velocity_rad_s, double dt_s, bool check_following);
  // A goal about to be written, against the position limits.
  Violation check_goal(const JointArray& goal_rad) const;
  // Forget timers and counters (after a reset).
  void clear();

 private:
  SafetyConfig config_;
  std::array<kinematics::JointLimits, kNumJoints> limits_;
  std::array<double, kNumJoints> following_time_s_{};
  std::array<double, kNumJoints> speed_envelope_{};
  std::array<int, kNumJoints + 1> bus_failures_{};
};

}  // namespace armlab::control
