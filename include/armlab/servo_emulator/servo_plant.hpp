#pragma once
// What an emulated servo drives: the motor and the load behind its horn. The servo emulator runs
// the X430's own profile and hands the profile output to a plant each step; the plant says where
// the shaft is. The emulator's built-in motor model is one plant; a MuJoCo joint is another, so a
// joint blocked in the simulated world shows up on the bus as following error and rising current.
//
// Angles are the servo's output shaft in rad (count 2048 = 0 rad, before Drive Mode reversal).

namespace armlab::sim {

struct PlantCommand {
  double position_rad = 0.0;    // the servo's profile output (Position Trajectory register)
  double velocity_rad_s = 0.0;  // its velocity (Velocity Trajectory register)
  double effort_limit = 1.0;    // fraction of stall torque allowed (PWM limit / Goal PWM over 885)
  bool torque_enabled = false;  // false: the shaft is free (back-drivable, no holding torque)
  // The servo's position loop, from its Position P/I/D Gain registers, as drive (fraction of full
  // PWM) per rad of position error, per rad s of integrated error, per rad/s of velocity error.
  // The defaults are an XM430's factory gains (P 800, I 0, D 0). A plant that has its own
  // controller (a MuJoCo actuator) may use or ignore them.
  double kp_per_rad = 4.6;
  double ki_per_rad_s = 0.0;
  double kd_per_rad_per_s = 0.0;
};

struct PlantState {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_nm = 0.0;  // what the motor delivers; the servo reports it as current or load
};

class ServoPlant {
 public:
  virtual ~ServoPlant() = default;
  // Advance by dt seconds under `command`. Deterministic: same inputs, same result.
  virtual void step(const PlantCommand& command, double dt_s) = 0;
  virtual PlantState state() const = 0;
};

}  // namespace armlab::sim
