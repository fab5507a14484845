#pragma once
// The control loop's step: Controller::tick(now) reads every servo (one sync read), checks safety,
// samples the active trajectory, writes every goal (one sync write) and publishes the state. It
// is a step function of explicit time: a realtime thread calls it at a fixed rate (ControlLoop), a
// lockstep runner calls it on a virtual clock; the code is the same.
//
// Other threads talk to it only through lock-free queues: submit() enqueues a command, state()
// reads the newest published state, and the telemetry and event rings are drained by a writer
// thread. tick() never allocates, locks, logs or does file I/O. The Controller is large (it holds
// its queues inline); create it with std::make_unique.

#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstdint>
#include <memory>

#include "armlab/arm/arm.hpp"
#include "armlab/arm/arm_io.hpp"
#include "armlab/control/safety.hpp"
#include "armlab/control/triple_buffer.hpp"
#include "armlab/trajectory/trajectory.hpp"

namespace armlab::control {

using trajectory::JointState;
using trajectory::Trajectory;

struct ControllerConfig {
  double rate_hz = 200.0;
  bool start_enabled = true;  // the arm layer turned torque on at start-up
  SafetyConfig safety;
  arm::GripperConfig gripper;  // geometry and stall check, as the arm layer has it
  std::array<kinematics::JointLimits, kNumJoints> limits{};
  double settle_velocity_rad_s = 1.0;  // how fast a blocked joint's goal moves to where it stopped

  // Joint limits from the robot model, the gripper from the arm layer's config.
  static ControllerConfig from(const kinematics::RobotModel& model, const arm::ArmConfig& arm);
};

struct ControlCommand {
  enum class Kind : std::uint8_t {
    kMove,
    kStop,
    kEStop,
    kReset,
    kEnable,
    kDisable,
    kGripperOpen,
    kGripperClose,
    kTeach  // from idle or holding: the joints limp (disabled), the gripper working; kEnable ends
            // it
  };
  Kind kind = Kind::kStop;
  std::uint32_t id = 0;  // echoed in the state so the sender can wait for its move
  TimePoint issued_at{
      0};  // when the sender made it; moves older than safety.command_stale_s are refused
  TimePoint start_at{0};  // a move takes over at this time (0: on receipt), sampled from there
  double gripper_effort = 1.0;  // kGripperOpen/kGripperClose: fraction of the gripper's PWM limit
  Trajectory trajectory;        // kMove
};

struct Transition {
  TimePoint time{0};
  SafetyState from = SafetyState::kDisabled;
  SafetyState to = SafetyState::kDisabled;
  Violation cause;  // reason, joint, value, limit
};

// Fixed-size record the realtime thread posts; the writer thread turns it into a log line.
struct ControlEvent {
  enum class Kind : std::uint8_t { kTransition, kRefused, kTorque, kIoError };
  Kind kind = Kind::kTransition;
  Transition transition;  // kTransition; kRefused, kTorque: cause.reason says why (kTorque: value 1
                          // on, 0 off)
  std::uint32_t command_id = 0;
  arm::IoResult io = arm::IoResult::kOk;
};

struct BusCounters {
  std::uint64_t reads = 0, writes = 0, partial = 0, timeouts = 0, disconnected = 0,
                write_errors = 0;
  // Reads that brought no fresh value from this servo: the joints waist first, then the gripper.
  std::array<std::uint64_t, kNumJoints + 1> missed_by_servo{};
};

struct ControllerState {
  TimePoint time{0};
  SafetyState safety = SafetyState::kDisabled;
  Transition last_transition;
  Violation last_refusal;
  std::uint32_t refused_command_id = 0;  // the command last_refusal was for
  arm::ArmState measured;
  JointState commanded;  // the goal written this tick, with its velocity and acceleration
  bool torque_enabled = false;
  bool teaching = false;  // disabled by kTeach: the joints limp, the gripper's torque on
  std::uint32_t active_move_id = 0;
  std::uint32_t finished_move_id = 0;
  std::uint32_t superseded_move_id = 0;  // the last move a newer one replaced before it finished
  std::uint64_t estops_taken = 0;        // request_estop() calls the loop has acted on
  std::uint64_t estop_taken_tick = 0;    // the tick (1-based count) that took the last of them
  // Safety state changes since start, by their cause's reason (index: Reason).
  std::array<std::uint64_t, kReasonCount> transitions{};
  double move_elapsed_s = 0.0;
  double move_duration_s = 0.0;
  arm::GripperStatus gripper = arm::GripperStatus::kIdle;
  double gripper_effort = 0.0;  // as commanded: + closing, - opening, 0 holding
  BusCounters bus;
  std::uint64_t ticks = 0;
  std::uint64_t telemetry_dropped = 0;
  std::uint64_t events_dropped = 0;
};

// One tick for the telemetry CSV.
struct TelemetryRecord {
  TimePoint time{0};
  SafetyState safety = SafetyState::kDisabled;
  arm::IoResult io = arm::IoResult::kOk;
  JointArray commanded_rad{};
  JointArray commanded_velocity_rad_s{};
  JointArray commanded_acceleration_rad_s2{};
  JointArray measured_rad{};
  JointArray measured_velocity_rad_s{};
  JointArray measured_effort_nm{};
  double gripper_effort = 0.0;
  double gripper_measured_rad = 0.0;
  Duration cycle{0};  // of the previous tick, filled by ControlLoop (0 in lockstep)
  Duration wake{0};
};

class Controller {
 public:
  static constexpr std::size_t kCommandQueue = 4;
  static constexpr std::size_t kTelemetryRing = 4096;
  static constexpr std::size_t kEventRing = 256;

  Controller(const ControllerConfig& config, arm::ArmIo& arm);

  // One control cycle at time `now`. Realtime-safe.
  void tick(TimePoint now);

  // From any one other thread (single producer). False when the queue is full.
  bool submit(const ControlCommand& command);
  // From any thread, at any time: the next tick enters e-stop before it applies any queued
  // command. Never blocks, never fails, never allocates: an e-stop never waits behind the queue.
  // Returns the count to wait for in ControllerState::estops_taken.
  std::uint64_t request_estop() noexcept {
    return estop_requests_.fetch_add(1, std::memory_order_acq_rel) + 1;
  }
  // From any thread: how many ticks have begun. An e-stop requested after reading n is taken by
  // tick n or n + 1 (ControllerState::estop_taken_tick says which): within one control period.
  std::uint64_t ticks_begun() const noexcept {
    return ticks_begun_.load(std::memory_order_acquire);
  }
  // The newest published state (single consumer).
  const ControllerState& state() { return published_.read(); }

  // Drained by the writer thread (single consumer each).
  boost::lockfree::spsc_queue<TelemetryRecord, boost::lockfree::capacity<kTelemetryRing>>&
  telemetry() {
    return telemetry_;
  }
  boost::lockfree::spsc_queue<ControlEvent, boost::lockfree::capacity<kEventRing>>& events() {
    return events_;
  }

  // Timing of the previous cycle, recorded into the next telemetry record (ControlLoop calls it).
  void note_timing(Duration cycle, Duration wake) {
    last_cycle_ = cycle;
    last_wake_ = wake;
  }

  const ControllerConfig& config() const { return config_; }

 private:
  void apply(const ControlCommand& command, TimePoint now);
  void start_move(const Trajectory& trajectory, TimePoint start_at, std::uint32_t id,
                  TimePoint now);
  void transition(SafetyState to, const Violation& cause, TimePoint now);
  void estop(TimePoint now);
  void enter_fault(SafetyState to, const Violation& cause, TimePoint now);
  void refuse(std::uint32_t command_id, Reason reason, TimePoint now);
  // The goal at rest at `position_rad` (zero velocity and acceleration).
  void rest_at(const JointArray& position_rad);
  // Brakes every joint at `fraction` of its brake rate (SafetyConfig::estop_deceleration_rad_s2,
  // capped at the joint's acceleration limit).
  void start_brake(double fraction);
  void brake(double dt);
  // A blocked joint's goal to where it stopped (following-error faults only).
  void settle(double dt);
  JointArray clamped_to_limits(const JointArray& position_rad) const;
  void set_torque(bool enabled, TimePoint now, Reason why);
  void post(const ControlEvent& event);
  void publish(TimePoint now, arm::IoResult io);

  ControllerConfig config_;
  arm::ArmIo& arm_;
  SafetyMonitor monitor_;

  boost::lockfree::spsc_queue<ControlCommand, boost::lockfree::capacity<kCommandQueue>> commands_;
  boost::lockfree::spsc_queue<TelemetryRecord, boost::lockfree::capacity<kTelemetryRing>>
      telemetry_;
  boost::lockfree::spsc_queue<ControlEvent, boost::lockfree::capacity<kEventRing>> events_;
  TripleBuffer<ControllerState> published_;
  std::atomic<std::uint64_t> estop_requests_{0};
  std::atomic<std::uint64_t> ticks_begun_{0};
  std::uint64_t estop_taken_tick_ = 0;

  // Loop state.
  SafetyState safety_ = SafetyState::kDisabled;
  Transition last_transition_;
  std::array<std::uint64_t, kReasonCount> transitions_{};
  Violation last_refusal_;
  std::uint32_t refused_command_id_ = 0;
  arm::ArmState measured_;
  JointState commanded_;
  bool started_ = false;
  bool torque_enabled_ = false;
  bool braking_ = false;
  JointArray brake_rate_rad_s2_{};
  bool settling_ = false;
  std::size_t settle_joint_ = 0;
  double settle_target_rad_ = 0.0;
  TimePoint last_tick_{0};
  TimePoint recovery_until_{0};
  bool recovering_ = false;
  bool teaching_ = false;

  Trajectory active_;
  TimePoint active_start_{0};
  std::uint32_t active_id_ = 0;
  std::uint32_t finished_id_ = 0;
  std::uint32_t superseded_id_ = 0;
  std::uint64_t estops_taken_ = 0;
  bool has_pending_ = false;
  Trajectory pending_;
  TimePoint pending_start_{0};
  std::uint32_t pending_id_ = 0;

  arm::GripperMonitor gripper_monitor_;
  arm::GripperStatus gripper_ = arm::GripperStatus::kIdle;
  double gripper_effort_ = 0.0;

  arm::ArmCommand command_out_;
  BusCounters bus_;
  std::uint64_t ticks_ = 0;
  std::uint64_t telemetry_dropped_ = 0;
  std::uint64_t events_dropped_ = 0;
  Duration last_cycle_{0};
  Duration last_wake_{0};
};

}  // namespace armlab::control
