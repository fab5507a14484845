#pragma once
// SI inside. Config numbers are SI; strings with a unit ("38 mm", "90 deg", "2 rad/s") are
// converted here. Output helpers format positions in mm and angles in degrees for people.

#include <string>
#include <string_view>

#include "armlab/core/result.hpp"

namespace armlab {

inline constexpr double kPi = 3.14159265358979323846;

constexpr double deg_to_rad(double deg) {
  return deg * kPi / 180.0;
}
constexpr double rad_to_deg(double rad) {
  return rad * 180.0 / kPi;
}

// What a number measures; decides which unit strings are accepted for it.
enum class Quantity {
  kDimensionless,
  kLength,               // m
  kAngle,                // rad
  kTime,                 // s
  kLinearVelocity,       // m/s
  kAngularVelocity,      // rad/s
  kAngularAcceleration,  // rad/s^2
  kAngularJerk,          // rad/s^3
  kLinearAcceleration,   // m/s^2
  kMass,                 // kg
  kFrequency,            // Hz
  kForce,                // N
  kTorque,               // N m
  kCurrent,              // A
  kVoltage,              // V
};

// Name of the SI unit of a quantity, for messages ("m", "rad/s").
std::string_view si_unit(Quantity quantity);

// Parses "<number> <unit>" (or a bare number, taken as SI) into SI. Errors name the accepted units.
Result<double> parse_quantity(std::string_view text, Quantity quantity);

double wrap_angle_slow(double angle_rad);
// Wraps an angle into (-pi, pi]. Realtime-safe; cheap for angles already in range.
inline double wrap_angle(double angle_rad) {
  if (angle_rad > -kPi && angle_rad <= kPi) return angle_rad;
  if (angle_rad > kPi && angle_rad <= 3 * kPi) return angle_rad - 2 * kPi;
  if (angle_rad <= -kPi && angle_rad > -3 * kPi) return angle_rad + 2 * kPi;
  return wrap_angle_slow(angle_rad);
}

}  // namespace armlab
