#include "armlab/cell/lockstep_arm.hpp"

#include "armlab/servo_emulator/arm_servos.hpp"

namespace armlab::cell {

LockstepArm::LockstepArm(const kinematics::RobotModel& model, const sim::FaultConfig& faults,
                         double dt_s, const sim::PlantFactory& plant_for,
                         const std::function<void(control::ControllerConfig&)>& configure)
    : servos_(faults),
      link_(clock_, static_cast<std::uint32_t>(model.bus.baud)),
      served_(servos_, link_.device),
      bus_(link_.host),
      arm_(bus_, arm::arm_config_from(model)),
      dt_s_(dt_s) {
  // The kit's servos as they come: IDs and baud set, the rest for the arm's start-up to set.
  sim::add_arm_servos(
      servos_, model,
      [this, &plant_for](const sim::ServoConfig& c) -> std::unique_ptr<sim::ServoPlant> {
        if (plant_for) return plant_for(c);
        auto plant = std::make_unique<sim::MotorPlant>(sim::MotorPlantConfig::for_model(c.model));
        plants_[c.id] = plant.get();
        return plant;
      });
  report_ = arm_.start_or_throw(clock_.now());
  ControlStackOptions options;
  options.rate_hz = 1.0 / dt_s;
  options.configure = configure;
  stack_ = std::make_unique<ControlStack>(model, arm_, ControlStack::Mode::kLockstep, options);
}

void LockstepArm::step() {
  stack_->controller().tick(clock_.now());
  served_.step(dt_s_);
  clock_.advance(from_seconds(dt_s_));
}

}  // namespace armlab::cell
