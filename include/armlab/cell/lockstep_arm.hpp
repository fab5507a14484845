#pragma once
// The arm's real control stack in lockstep on a virtual clock: Controller -> arm::Arm ->
// dynamixel::Bus -> in-memory link -> the X430 emulator (ServoBus) driving motor plants. Nothing
// is a stand-in but the wire, which is memory instead of a tty; step() ticks the controller, then
// advances the servos by dt. Tests, benchmarks and fast evaluations run the arm this way. The
// servos drive motor models of their own, or the plants `plant_for` gives them (the MuJoCo
// world's joints: the lockstep sim cell).
//
// Set-up throws arm::ArmStartupError when the emulated arm does not start. Not thread-safe.

#include <functional>
#include <map>
#include <memory>

#include "armlab/arm/arm.hpp"
#include "armlab/cell/control_stack.hpp"
#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "armlab/servo_emulator/motor_plant.hpp"
#include "armlab/servo_emulator/servo_bus.hpp"

namespace armlab::cell {

class LockstepArm {
 public:
  // `configure` edits the controller's config (safety policies, rates) before it is built.
  explicit LockstepArm(const kinematics::RobotModel& model, const sim::FaultConfig& faults = {},
                       double dt_s = 0.005, const sim::PlantFactory& plant_for = {},
                       const std::function<void(control::ControllerConfig&)>& configure = {});

  // One lockstep cycle: the controller ticks at now, then the servos advance by dt.
  void step();

  control::Controller& controller() { return stack_->controller(); }
  ControlStack& stack() { return *stack_; }
  sim::ServoBus& servos() { return servos_; }
  // The motor plant behind servo `id` (to block a joint, or put a block between the fingers);
  // only when the servos drive their own motor models.
  sim::MotorPlant& plant(std::uint8_t id) { return *plants_.at(id); }
  dynamixel::MemoryLink& link() { return link_; }
  arm::Arm& arm() { return arm_; }
  VirtualClock& clock() { return clock_; }
  const VirtualClock& clock() const { return clock_; }
  double dt() const { return dt_s_; }
  const arm::StartupReport& startup_report() const { return report_; }

 private:
  VirtualClock clock_;
  sim::ServoBus servos_;
  dynamixel::MemoryLink link_;
  sim::MemoryServoLink served_;
  dynamixel::Bus bus_;
  arm::Arm arm_;
  double dt_s_;
  std::map<std::uint8_t, sim::MotorPlant*> plants_;
  arm::StartupReport report_;
  std::unique_ptr<ControlStack> stack_;
};

}  // namespace armlab::cell
