#pragma once
// The emulator's default ServoPlant: the X430's DC motor and gearbox with the servo's position
// loop. The loop (gains from the command) gives a drive fraction u, clamped to the command's effort
// limit; the motor delivers torque = stall_torque * (u - w / no_load_speed), so it reaches the
// no-load speed at full drive and the stall torque at rest; the output inertia integrates it
// against viscous and Coulomb friction. Optional hard stops (a gripper closing on a block) hold
// the shaft while the motor keeps pushing, so current rises and the servo's overload check trips.
//
// Angles in rad at the output shaft (0 = count 2048, before Drive Mode reversal), SI throughout.
// Deterministic; step() is realtime-safe (no allocation) and sub-steps internally at
// `max_substep_s` so any dt the caller uses is stable.

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "armlab/servo_emulator/servo_plant.hpp"
#include "armlab/servo_emulator/x430_model.hpp"

namespace armlab::sim {

struct MotorPlantConfig {
  double no_load_speed_rad_s = 4.817;  // XM430-W350 at 12 V (46 rpm)
  double stall_torque_nm = 4.1;
  double inertia_kg_m2 = 0.012;         // rotor through the gearbox plus whatever the horn carries
  double viscous_friction_nm_s = 0.02;  // on top of the back-EMF damping the motor law gives
  double coulomb_friction_nm = 0.02;
  double initial_position_rad = 0.0;
  std::optional<double> stop_min_rad;  // hard stops: the shaft cannot pass them
  std::optional<double> stop_max_rad;
  double max_substep_s = 0.0005;

  // The motor of `model` at `supply_voltage_v` (speed scales with voltage, stall torque too).
  static MotorPlantConfig for_model(Model model, double supply_voltage_v = 12.0);
};

// The servo's position loop and motor law for one sub-step of `h` s: the torque the motor
// delivers with the shaft at (theta, omega), in the motor's own frame. Keeps the loop's integral.
class MotorLoop {
 public:
  double torque_nm(const PlantCommand& command, const MotorPlantConfig& motor, double theta,
                   double omega, double h);

 private:
  double integral_rad_s_ = 0.0;
};

// What a shaft carries: inertia, friction and hard stops.
struct ShaftLoad {
  double inertia_kg_m2 = 0.0;
  double viscous_friction_nm_s = 0.0;
  double coulomb_friction_nm = 0.0;
  std::optional<double> stop_min_rad;
  std::optional<double> stop_max_rad;
};
// Advances (theta, omega) by h under `torque_nm` against the load's friction and stops.
void integrate_shaft(const ShaftLoad& load, double torque_nm, double h, double& theta,
                     double& omega);

class MotorPlant final : public ServoPlant {
 public:
  explicit MotorPlant(const MotorPlantConfig& config);

  void step(const PlantCommand& command, double dt_s) override;
  PlantState state() const override { return state_; }

  // Moves the hard stops (a block placed between the fingers, or taken away). Not during step().
  void set_stops(std::optional<double> min_rad, std::optional<double> max_rad);

 private:
  MotorPlantConfig config_;
  PlantState state_{};
  MotorLoop loop_;
};

// Servos geared to one shaft: the RX200's shoulder, ID 2 and its shadow (ID 3, mounted mirrored).
// Each servo drives the shaft through its own plant (attach()); the shaft moves under the sum of
// their torques, so servos that disagree fight: each pushes up to its stall torque, the current
// rises on both and their overload protection trips, as on the arm. Each servo's loop sees the
// shaft in its own frame (`sign` -1 for a mirrored mount) and reports its own motor's torque.
// The first servo attached leads: its step() moves the shaft under its new command and the
// latest command of each other servo (theirs only latch), so a follower's command acts from the
// next step on (*: the bus steps its servos in ID order, the shoulder before its shadow).
// Deterministic; step() is realtime-safe. The plants share the shaft (it lives while any does).
class SharedShaft : public std::enable_shared_from_this<SharedShaft> {
 public:
  static std::shared_ptr<SharedShaft> make(double initial_position_rad = 0.0);
  ~SharedShaft();
  SharedShaft(const SharedShaft&) = delete;
  SharedShaft& operator=(const SharedShaft&) = delete;

  // Set-up: a plant for one more servo on the shaft (its motor, inertia and friction add to the
  // shaft's; its stops are ignored). Its shaft angle is `sign` (+1 or -1) x the shaft's.
  std::unique_ptr<ServoPlant> attach(const MotorPlantConfig& motor, double sign = 1.0);

 private:
  struct Motor;
  class Handle;
  explicit SharedShaft(double initial_position_rad);
  void step(std::size_t index, const PlantCommand& command, double dt_s);
  PlantState state(std::size_t index) const;

  std::vector<std::unique_ptr<Motor>> motors_;
  ShaftLoad load_{};
  double max_substep_s_ = 0.0005;
  double theta_ = 0.0;
  double omega_ = 0.0;
};

}  // namespace armlab::sim
