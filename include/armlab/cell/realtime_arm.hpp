#pragma once
// The arm's control stack in realtime on a serial port: the port (the U2D2's tty, or the
// emulator's pty), the arm's start-up on it, then the ControlStack with its control loop thread
// on CLOCK_MONOTONIC. What the realtime sim cell, the hardware cell and `armlabd waypoints` run.
//
// Set-up throws TransportError (the port), ConfigError (the servo map), arm::ArmStartupError
// (the servos did not start: the report says which and why). stop() and the destructor stop the
// loop and turn the torque off.

#include <functional>
#include <memory>
#include <string>

#include "armlab/arm/serial_arm.hpp"
#include "armlab/cell/control_stack.hpp"

namespace armlab::cell {

struct RealtimeArmOptions {
  ControlStackOptions stack;
  // Reply timeout slack on top of the wire time: 0 for real servos; a few ms for the emulator,
  // an ordinary thread on a shared machine rather than a servo with its own MCU.
  Duration reply_margin = dynamixel::SerialOptions{}.margin;
  // Called once the arm has started, before the control loop does (the sim cell turns the
  // physics on: the arm lies still on its sleep pose while the servos are configured).
  std::function<void()> on_started;
};

class RealtimeArm {
 public:
  RealtimeArm(const kinematics::RobotModel& model, const std::string& port,
              const RealtimeArmOptions& options);
  ~RealtimeArm();
  RealtimeArm(const RealtimeArm&) = delete;
  RealtimeArm& operator=(const RealtimeArm&) = delete;

  const std::string& port() const { return port_; }
  const Clock& clock() const { return clock_; }
  arm::Arm& arm() { return serial_->arm(); }
  const arm::StartupReport& startup_report() const { return report_; }
  control::Controller& controller() { return stack_->controller(); }
  ControlStack& stack() { return *stack_; }
  const ControlStack& stack() const { return *stack_; }

  // Sleeps until the next control period (a caller that fell behind does not try to catch up),
  // then rethrows what stopped the control loop, if anything did.
  void advance();

  // A fresh control stack on the same started arm (its own controller, telemetry and loop), the
  // torque left as it is: `armlabd waypoints` gives each profile its own telemetry file.
  void restart_stack(const ControlStackOptions& options);

  // Stops the loop, turns the torque off (idempotent); the stack's report.
  std::string stop();

 private:
  const kinematics::RobotModel* model_ = nullptr;
  std::string port_;
  MonotonicClock clock_;
  std::unique_ptr<arm::SerialArm> serial_;
  arm::StartupReport report_;
  std::unique_ptr<ControlStack> stack_;
  Duration period_{0};
  TimePoint next_{0};
  std::string report_text_;
  bool stopped_ = false;
};

}  // namespace armlab::cell
