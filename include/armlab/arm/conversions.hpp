#pragma once
// Register units to SI for the X430 servos on the arm, and the gripper's horn-and-link geometry.
// All functions are pure, constexpr or allocation-free: realtime-safe.
//
// Servo angle: count 2048 is 0 rad, 4096 counts a turn, after the servo's own Drive Mode reversal
// (the firmware already mirrors a reversed servo's counts). Joint angle = direction * servo angle
// + zero_offset_rad.

#include <cmath>
#include <cstdint>

#include "armlab/dynamixel/control_table.hpp"

namespace armlab::arm {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kCountsPerTurn = 4096.0;
inline constexpr double kCenterCount = 2048.0;
inline constexpr double kRadPerCount = 2.0 * kPi / kCountsPerTurn;
inline constexpr double kRadPerSPerVelocityUnit = 0.229 * 2.0 * kPi / 60.0;    // 0.229 rpm
inline constexpr double kRadPerS2PerAccelUnit = 214.577 * 2.0 * kPi / 3600.0;  // rev/min^2
inline constexpr double kAmpsPerCurrentUnit = 0.00269;                         // XM430
inline constexpr double kLoadFractionPerUnit = 0.001;                          // XL430: 0.1 %
inline constexpr double kPwmFull = 885.0;

// How one servo maps to a joint angle.
struct JointMapping {
  int direction = 1;             // +1 or -1
  double zero_offset_rad = 0.0;  // joint angle where the servo reads 2048
};

constexpr double servo_rad_from_counts(std::int64_t counts) {
  return (static_cast<double>(counts) - kCenterCount) * kRadPerCount;
}
inline std::int32_t counts_from_servo_rad(double servo_rad) {
  return static_cast<std::int32_t>(std::lround(servo_rad / kRadPerCount + kCenterCount));
}

constexpr double joint_rad_from_counts(const JointMapping& m, std::int64_t counts) {
  return m.direction * servo_rad_from_counts(counts) + m.zero_offset_rad;
}
inline std::int32_t counts_from_joint_rad(const JointMapping& m, double joint_rad) {
  return counts_from_servo_rad((joint_rad - m.zero_offset_rad) / m.direction);
}

// Present Velocity (0.229 rpm units) to joint rad/s, and a rate to the nearest register value
// (Profile Velocity, Velocity Limit), rounded up so a limit is never tightened by rounding.
constexpr double joint_velocity_from_units(const JointMapping& m, std::int64_t units) {
  return m.direction * static_cast<double>(units) * kRadPerSPerVelocityUnit;
}
inline std::uint32_t velocity_units_from_rad_s(double rad_s) {
  return static_cast<std::uint32_t>(std::ceil(std::abs(rad_s) / kRadPerSPerVelocityUnit));
}
inline std::uint32_t accel_units_from_rad_s2(double rad_s2) {
  return static_cast<std::uint32_t>(std::ceil(std::abs(rad_s2) / kRadPerS2PerAccelUnit));
}

// Register 126 as output torque, signed as the joint turns: Present Current on the XM430-W350
// (2.69 mA units; 4.1 N m at its 2.3 A stall current, 12 V), Present Load on the XL430-W250
// (0.1 % of its 1.5 N m stall torque). ROBOTIS figures; linear, so an estimate.
inline constexpr double kXmNmPerAmp = 4.1 / 2.3;
inline constexpr double kXlStallTorqueNm = 1.5;
constexpr double effort_nm_from_units(dynamixel::Model model, const JointMapping& m,
                                      std::int64_t units) {
  const double nm = model == dynamixel::Model::kXm430W350
                        ? static_cast<double>(units) * kAmpsPerCurrentUnit * kXmNmPerAmp
                        : static_cast<double>(units) * kLoadFractionPerUnit * kXlStallTorqueNm;
  return m.direction * nm;
}

// The gripper: the servo turns a horn of radius r; a link of length l pushes each finger.
// finger = r sin(t) + sqrt(l^2 - (r cos t)^2), t the servo angle. Monotonic for t in
// [-pi/2, pi/2], which is the range used; t outside it is clamped.
struct GripperGeometry {
  double horn_radius_m = 0.014;
  double link_length_m = 0.024;
  double finger_min_m = 0.015;  // each finger from the centre
  double finger_max_m = 0.037;
};
double finger_from_servo_rad(const GripperGeometry& g, double servo_rad);
// Inverse by bisection on [-pi/2, pi/2] (40 steps: below a nanometre). Widths beyond the reach
// of the linkage return the nearest end.
double servo_rad_from_finger(const GripperGeometry& g, double finger_m);
// d finger / d t, for converting the servo's velocity to finger speed.
double finger_rate_per_rad(const GripperGeometry& g, double servo_rad);

}  // namespace armlab::arm
