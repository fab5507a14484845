#include "armlab/servo_emulator/motor_plant.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace armlab::sim {

MotorPlantConfig MotorPlantConfig::for_model(Model model, double supply_voltage_v) {
  const ServoModelSpec& spec = model_spec(model);
  const double scale = supply_voltage_v / 12.0;
  MotorPlantConfig c;
  c.no_load_speed_rad_s = spec.no_load_speed_rad_s * scale;
  c.stall_torque_nm = spec.stall_torque_nm * scale;
  c.inertia_kg_m2 = spec.output_inertia_kg_m2;
  return c;
}

MotorPlant::MotorPlant(const MotorPlantConfig& config) : config_(config) {
  state_.position_rad = config.initial_position_rad;
}

void MotorPlant::set_stops(std::optional<double> min_rad, std::optional<double> max_rad) {
  config_.stop_min_rad = min_rad;
  config_.stop_max_rad = max_rad;
}

double MotorLoop::torque_nm(const PlantCommand& command, const MotorPlantConfig& motor,
                            double theta, double omega, double h) {
  if (!command.torque_enabled) {
    integral_rad_s_ = 0.0;
    return 0.0;
  }
  const double error = command.position_rad - theta;
  integral_rad_s_ += error * h;
  if (command.ki_per_rad_s > 0.0) {
    // Anti-windup: the integral alone never asks for more than full drive.
    const double cap = 1.0 / command.ki_per_rad_s;
    integral_rad_s_ = std::clamp(integral_rad_s_, -cap, cap);
  }
  const double limit = std::clamp(command.effort_limit, 0.0, 1.0);
  double drive = command.kp_per_rad * error + command.ki_per_rad_s * integral_rad_s_ +
                 command.kd_per_rad_per_s * (command.velocity_rad_s - omega);
  drive = std::clamp(drive, -limit, limit);
  return motor.stall_torque_nm * (drive - omega / motor.no_load_speed_rad_s);
}

void integrate_shaft(const ShaftLoad& load, double torque_nm, double h, double& theta,
                     double& omega) {
  const double driving = torque_nm - load.viscous_friction_nm_s * omega;
  const double coulomb = load.coulomb_friction_nm;
  if (omega == 0.0) {
    if (std::abs(driving) > coulomb)
      omega += (driving - std::copysign(coulomb, driving)) / load.inertia_kg_m2 * h;
  } else {
    const double next = omega + (driving - std::copysign(coulomb, omega)) / load.inertia_kg_m2 * h;
    // Friction stops the shaft; it never reverses it.
    omega = (next * omega < 0.0 && std::abs(driving) <= coulomb) ? 0.0 : next;
  }
  theta += omega * h;
  if (load.stop_min_rad && theta < *load.stop_min_rad) {
    theta = *load.stop_min_rad;
    omega = std::max(omega, 0.0);
  }
  if (load.stop_max_rad && theta > *load.stop_max_rad) {
    theta = *load.stop_max_rad;
    omega = std::min(omega, 0.0);
  }
}

int substeps_for(double dt_s, double max_substep_s) {
  return std::max(1, static_cast<int>(std::ceil(dt_s / max_substep_s)));
}

void MotorPlant::step(const PlantCommand& command, double dt_s) {
  if (dt_s <= 0.0) return;
  const int substeps = substeps_for(dt_s, config_.max_substep_s);
  const double h = dt_s / substeps;
  const ShaftLoad load{config_.inertia_kg_m2, config_.viscous_friction_nm_s,
                       config_.coulomb_friction_nm, config_.stop_min_rad, config_.stop_max_rad};
  double theta = state_.position_rad;
  double omega = state_.velocity_rad_s;
  double motor_torque = 0.0;
  for (int i = 0; i < substeps; ++i) {
    motor_torque = loop_.torque_nm(command, config_, theta, omega, h);
    integrate_shaft(load, motor_torque, h, theta, omega);
  }
  state_.position_rad = theta;
  state_.velocity_rad_s = omega;
  state_.torque_nm = motor_torque;
}

// ---- SharedShaft ----

struct SharedShaft::Motor {
  MotorPlantConfig config;
  double sign = 1.0;
  PlantCommand command{};
  MotorLoop loop;
  double torque_nm = 0.0;  // in the motor's own frame
};

class SharedShaft::Handle final : public ServoPlant {
 public:
  Handle(std::shared_ptr<SharedShaft> shaft, std::size_t index)
      : shaft_(std::move(shaft)), index_(index) {}
  void step(const PlantCommand& command, double dt_s) override {
    shaft_->step(index_, command, dt_s);
  }
  PlantState state() const override { return shaft_->state(index_); }

 private:
  std::shared_ptr<SharedShaft> shaft_;
  std::size_t index_;
};

SharedShaft::SharedShaft(double initial_position_rad) : theta_(initial_position_rad) {}
SharedShaft::~SharedShaft() = default;

std::shared_ptr<SharedShaft> SharedShaft::make(double initial_position_rad) {
  return std::shared_ptr<SharedShaft>(new SharedShaft(initial_position_rad));
}

std::unique_ptr<ServoPlant> SharedShaft::attach(const MotorPlantConfig& motor, double sign) {
  auto m = std::make_unique<Motor>();
  m->config = motor;
  m->sign = sign < 0.0 ? -1.0 : 1.0;
  motors_.push_back(std::move(m));
  load_.inertia_kg_m2 += motor.inertia_kg_m2;
  load_.viscous_friction_nm_s += motor.viscous_friction_nm_s;
  load_.coulomb_friction_nm += motor.coulomb_friction_nm;
  max_substep_s_ = std::min(max_substep_s_, motor.max_substep_s);
  return std::make_unique<Handle>(shared_from_this(), motors_.size() - 1);
}

void SharedShaft::step(std::size_t index, const PlantCommand& command, double dt_s) {
  motors_[index]->command = command;
  if (index != 0 || dt_s <= 0.0) return;  // the first servo's step moves the shaft
  const int substeps = substeps_for(dt_s, max_substep_s_);
  const double h = dt_s / substeps;
  for (int i = 0; i < substeps; ++i) {
    double shaft_torque = 0.0;
    for (const auto& m : motors_) {
      m->torque_nm =
          m->loop.torque_nm(m->command, m->config, m->sign * theta_, m->sign * omega_, h);
      shaft_torque += m->sign * m->torque_nm;
    }
    integrate_shaft(load_, shaft_torque, h, theta_, omega_);
  }
}

PlantState SharedShaft::state(std::size_t index) const {
  const Motor& m = *motors_[index];
  return PlantState{m.sign * theta_, m.sign * omega_, m.torque_nm};
}

}  // namespace armlab::sim
