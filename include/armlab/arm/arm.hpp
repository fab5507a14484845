#pragma once
// The arm's hardware layer: its servos on a Dynamixel bus, in SI units. Implements ArmIo
// (arm_io.hpp) for the control loop.
//
// Lifecycle apart from the cycle: start() (ping, model check, EEPROM and mode set-up, torque on)
// runs outside the control tick (a latched hardware error is cleared in the tick: the controller's
// reset reboots the alerted servos, reboot_alerted()). The tick calls read_state() (one sync read
// of address 126, 10 bytes, from every joint servo and the gripper) and write_command() (one sync
// write of Goal Position to the joint servos and the gripper; the shoulder's shadow follows ID 2
// by its Secondary ID). Those, set_torque() and reboot_alerted() never allocate, lock, log or
// throw.
//
// The gripper runs in position mode with its PWM Limit register set to the configured grasp PWM
// (the vendor uses PWM mode at about the same effort): the servo itself never pushes harder, so
// closing on a rigid block cannot overload it, and its goal rides in the same sync write as the
// joints. GripperMonitor is the stall check.

#include <cstdint>
#include <string>
#include <vector>

#include "armlab/arm/arm_config.hpp"
#include "armlab/arm/arm_io.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/dynamixel/bus.hpp"

namespace armlab::arm {

// What start() found and did, servo by servo, for people.
struct ServoReport {
  std::string name;
  std::uint8_t id = 0;
  bool found = false;
  std::uint16_t model_number = 0;
  std::uint8_t firmware = 0;
  std::vector<std::string> changes;   // "Return Delay Time 250 -> 0"
  std::vector<std::string> problems;  // each names the servo and the likely cause
};

struct StartupReport {
  bool ok = false;
  std::vector<ServoReport> servos;        // in ArmConfig::servos order
  std::vector<std::string> torque_order;  // names, in the order torque came on
  int eeprom_writes = 0;
  ArmState state;  // read after torque on
  // Every problem, one per line ("" when ok).
  std::string problems() const;
  // The whole report, one line per servo.
  std::string str() const;
};

// start_or_throw() refused to run the arm; the report says why.
class ArmStartupError : public ArmlabError {
 public:
  explicit ArmStartupError(StartupReport report);
  const StartupReport& report() const { return report_; }

 private:
  StartupReport report_;
};

// What the gripper is doing, judged from the command and the readings.
enum class GripperStatus : std::uint8_t {
  kIdle,  // effort 0
  kMoving,
  kAtGoal,   // position mode: within 1 mm of the goal
  kHolding,  // closing, stalled with the fingers apart: something is between them
  kClosed,   // closing, reached the closed end: nothing grasped
  kOpen,     // opening, reached the open end
  kBlocked,  // opening (or moving to a position), stalled short of it
  kUnknown,  // no valid reading
};
std::string_view to_string(GripperStatus status);

// The stall check: a step function of command, reading and time. Realtime-safe.
class GripperMonitor {
 public:
  explicit GripperMonitor(const GripperConfig& config) : config_(config) {}
  GripperStatus update(const ArmCommand& command, const ArmState& state, TimePoint now);

 private:
  GripperConfig config_;
  int intent_ = 0;  // +1 closing, -1 opening, 0 idle, 2 to a position
  double goal_rad_ = 0.0;
  TimePoint intent_since_{};
  TimePoint slow_since_{};
  bool slow_ = false;
  // Where the fingers were when they last moved more than kStillTravel_m, and since when: squeezed
  // on a small block the servo's velocity reading chatters (+-10 counts) while the fingers stay
  // put, so stillness is also judged by position.
  double still_finger_m_ = 0.0;
  TimePoint still_since_{};
};

class Arm final : public ArmIo {
 public:
  Arm(dynamixel::Bus& bus, ArmConfig config);

  // The start-up sequence (set-up path):
  //  1. ping every configured servo and check its model number; on a missing or wrong servo,
  //     stop here (nothing written) with a report naming it and the likely cause;
  //  2. reboot servos with a latched hardware error;
  //  3. EEPROM where it differs from the config (Return Delay Time, Drive Mode, Operating Mode,
  //     Secondary ID, position limits, PWM Limit), turning torque off first only if needed;
  //  4. profile registers; Goal Position := Present Position so nothing jumps;
  //  5. torque on, in config.servos order; 6. read the state.
  // report.ok false means the arm must not run (torque is left off).
  StartupReport start(TimePoint now);
  // start(), throwing ArmStartupError when the report is not ok.
  StartupReport start_or_throw(TimePoint now);

  // ArmIo. read_state: `out` carries the previous reading in; entries of servos that did not
  // answer keep it, flagged stale.
  IoResult read_state(TimePoint now, ArmState& out) override;
  // Joint goals clamped to their limits; the gripper goal from its mode (effort: the sign picks
  // the closed or open end, the servo's PWM Limit caps the force; 0 holds where it is). A goal
  // that is not finite is replaced by the joint's last position read (it holds) and the result
  // is kPartial, so the fault is not hidden.
  IoResult write_command(const ArmCommand& command) override;
  // One sync write of Torque Enable to every servo. Turning on first sets every goal to the
  // last position read, so nothing jumps.
  IoResult set_torque(bool enabled) override;
  IoResult set_joints_limp() override;
  // Reboot for every servo whose last reading carried the Alert bit.
  IoResult reboot_alerted() override;

  // The gripper servo angle for a finger distance from the centre (clamped to the fingers'
  // range), and back.
  double gripper_rad_for_finger(double finger_m) const;
  double finger_for_gripper_rad(double servo_rad) const;

  const ArmConfig& config() const { return config_; }
  dynamixel::Bus& bus() { return bus_; }

 private:
  // Torque Enable as torque_data_ has it, to every servo in one sync write.
  IoResult write_torque();
  bool configure(const ServoSpec& spec, ServoReport& report, int& eeprom_writes);
  bool hold_and_profile(const ServoSpec& spec, ServoReport& report);
  bool reboot_and_wait(const ServoSpec& spec);
  static IoResult from_sync(const dynamixel::SyncResult& s, std::size_t n);

  dynamixel::Bus& bus_;
  ArmConfig config_;
  // The state read: the joints, the gripper, then every shadow (for its Alert bit and presence).
  static constexpr std::size_t kMaxServos = 2 * kNumJoints + 1;
  std::size_t state_count_ = 0;
  std::array<std::uint8_t, kMaxServos> state_ids_{};
  std::array<int, kMaxServos> state_joint_{};  // joint index per state entry; kNumJoints: gripper
  std::array<std::uint8_t, kMaxServos * 10> state_data_{};
  std::array<dynamixel::BusResult, kMaxServos> state_results_{};
  std::array<std::int32_t, kMaxServos> last_counts_{};  // last good Present Position
  std::array<bool, kMaxServos> have_counts_{};
  std::array<bool, kMaxServos> alerted_{};
  // The goal write: the joints and the gripper (shadows follow their primary).
  std::array<std::uint8_t, kNumJoints + 1> goal_ids_{};
  std::array<std::uint8_t, (kNumJoints + 1) * 4> goal_data_{};
  // Every servo, for the torque write.
  std::size_t servo_count_ = 0;
  std::array<std::uint8_t, kMaxServos> all_ids_{};
  std::array<std::uint8_t, kMaxServos> torque_data_{};
  double gripper_closed_rad_ = 0.0;  // servo angle at finger_min
  double gripper_open_rad_ = 0.0;    // at finger_max
};

}  // namespace armlab::arm
