#pragma once
// The arm as the control loop sees it each tick: one read of every joint, one write of every goal,
// in SI joint units. The arm hardware layer implements ArmIo over the Dynamixel bus (a real tty,
// the emulator on a pty, or the in-memory transport in lockstep); the control loop only uses this.
//
// Both calls are realtime-safe in every implementation: no allocation, no locks, no logging, no
// file I/O, no exceptions. Start-up, torque switching, mode changes and reboots are separate,
// off-tick operations of the arm layer.

#include <array>
#include <cstdint>

#include "armlab/core/clock.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::arm {

using kinematics::JointArray;
using kinematics::kNumJoints;
using JointFlags = std::array<bool, kNumJoints>;

enum class [[nodiscard]] IoResult : std::uint8_t{
    kOk = 0,
    kPartial,       // some servos did not answer (or answered corrupt): their `stale` flags are set
    kTimeout,       // no servo answered
    kDisconnected,  // the port is gone (unplugged, closed)
};

inline const char* to_string(IoResult result) {
  switch (result) {
    case IoResult::kOk:
      return "ok";
    case IoResult::kPartial:
      return "some servos did not answer";
    case IoResult::kTimeout:
      return "no servo answered";
    case IoResult::kDisconnected:
      return "the bus port is gone";
  }
  return "unknown";
}

// One reading of the arm. A joint whose reply was missing or corrupt keeps its last good values
// and has stale[i] set; a value is never made up.
struct ArmState {
  TimePoint time{};
  JointArray position_rad{};
  JointArray velocity_rad_s{};
  JointArray effort_nm{};  // motor torque estimated from current (XM) or load (XL)
  JointFlags stale{};
  JointFlags alert{};  // the servo's status carried the Alert bit: a latched hardware error
  double gripper_position_rad = 0.0;  // gripper servo angle
  double gripper_velocity_rad_s = 0.0;
  double gripper_effort_nm = 0.0;
  bool gripper_stale = false;
  bool gripper_alert = false;
};

enum class GripperMode : std::uint8_t {
  kPosition,  // drive the gripper servo to gripper_position_rad
  kEffort,    // push with gripper_effort (fraction of full PWM, signed: + closes)
};

// Goals for one tick.
struct ArmCommand {
  JointArray position_rad{};
  GripperMode gripper_mode = GripperMode::kPosition;
  double gripper_position_rad = 0.0;
  double gripper_effort = 0.0;  // -1..1 of the configured PWM limit
};

class ArmIo {
 public:
  virtual ~ArmIo() = default;
  // One sync read of every servo. Fills `out` (see ArmState for stale values).
  virtual IoResult read_state(TimePoint now, ArmState& out) = 0;
  // One write of every goal.
  virtual IoResult write_command(const ArmCommand& command) = 0;
  // Torque Enable on or off for every servo, in one write. The control thread uses it on a safety
  // transition (fault with the torque-off policy, disable, recovery), never in the steady cycle.
  virtual IoResult set_torque(bool enabled) = 0;
  // Torque off on the arm's joints, on for the gripper, in one write: teaching, where a person
  // moves the arm by hand and the fingers keep what they hold. set_torque(true) ends it.
  virtual IoResult set_joints_limp() = 0;
  // Sends Reboot to every servo whose last status carried the Alert bit: the only way to clear a
  // latched hardware error. The servo comes back after about a second with torque off.
  virtual IoResult reboot_alerted() = 0;
};

}  // namespace armlab::arm
