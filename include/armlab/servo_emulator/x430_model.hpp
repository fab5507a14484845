#pragma once
// What the emulator knows about an X430 model beyond its control table (which is the dynamixel
// module's): the motor's physical figures at 12 V (ROBOTIS), and the register units the firmware
// converts with. Realtime-safe: constexpr data.

#include <string_view>

#include "armlab/dynamixel/control_table.hpp"

namespace armlab::sim {

using dynamixel::Model;

struct ServoModelSpec {
  Model model = Model::kXm430W350;
  double no_load_speed_rad_s = 0.0;   // at 12 V
  double stall_torque_nm = 0.0;       // at 12 V
  double stall_current_a = 0.0;       // at 12 V
  double output_inertia_kg_m2 = 0.0;  // rotor through the gearbox, seen at the horn
  bool has_current_control = false;   // current modes, Current Limit, Goal Current, Present Current
};
const ServoModelSpec& model_spec(Model model);

// Register units.
inline constexpr double kCountsPerRev = 4096.0;
inline constexpr double kCountsPerRad = kCountsPerRev / (2.0 * 3.14159265358979323846);
inline constexpr double kCountsPerSPerVelocityUnit = 0.229 / 60.0 * kCountsPerRev;  // 0.229 rpm
inline constexpr double kCountsPerS2PerAccelUnit =
    214.577 / 3600.0 * kCountsPerRev;  // 214.577 rev/min^2
inline constexpr double kRadPerSPerVelocityUnit = kCountsPerSPerVelocityUnit / kCountsPerRad;
inline constexpr double kAmpsPerCurrentUnit = 0.00269;
inline constexpr double kPwmFull = 885.0;
inline constexpr double kVoltsPerVoltageUnit = 0.1;

}  // namespace armlab::sim
