#include "armlab/core/units.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <string>

namespace armlab {
namespace {

struct UnitEntry {
  Quantity quantity;
  std::string_view name;
  double to_si;
};

constexpr double kDeg = kPi / 180.0;

constexpr std::array kUnits{
    UnitEntry{Quantity::kDimensionless, "%", 0.01},
    UnitEntry{Quantity::kLength, "m", 1.0},
    UnitEntry{Quantity::kLength, "cm", 1e-2},
    UnitEntry{Quantity::kLength, "mm", 1e-3},
    UnitEntry{Quantity::kLength, "um", 1e-6},
    UnitEntry{Quantity::kAngle, "rad", 1.0},
    UnitEntry{Quantity::kAngle, "mrad", 1e-3},
    UnitEntry{Quantity::kAngle, "deg", kDeg},
    UnitEntry{Quantity::kTime, "s", 1.0},
    UnitEntry{Quantity::kTime, "ms", 1e-3},
    UnitEntry{Quantity::kTime, "us", 1e-6},
    UnitEntry{Quantity::kTime, "min", 60.0},
    UnitEntry{Quantity::kLinearVelocity, "m/s", 1.0},
    UnitEntry{Quantity::kLinearVelocity, "mm/s", 1e-3},
    UnitEntry{Quantity::kAngularVelocity, "rad/s", 1.0},
    UnitEntry{Quantity::kAngularVelocity, "deg/s", kDeg},
    UnitEntry{Quantity::kAngularVelocity, "rpm", 2.0 * kPi / 60.0},
    UnitEntry{Quantity::kAngularAcceleration, "rad/s^2", 1.0},
    UnitEntry{Quantity::kAngularAcceleration, "deg/s^2", kDeg},
    UnitEntry{Quantity::kAngularJerk, "rad/s^3", 1.0},
    UnitEntry{Quantity::kAngularJerk, "deg/s^3", kDeg},
    UnitEntry{Quantity::kLinearAcceleration, "m/s^2", 1.0},
    UnitEntry{Quantity::kLinearAcceleration, "mm/s^2", 1e-3},
    UnitEntry{Quantity::kMass, "kg", 1.0},
    UnitEntry{Quantity::kMass, "g", 1e-3},
    UnitEntry{Quantity::kFrequency, "Hz", 1.0},
    UnitEntry{Quantity::kFrequency, "kHz", 1e3},
    UnitEntry{Quantity::kForce, "N", 1.0},
    UnitEntry{Quantity::kTorque, "N m", 1.0},
    UnitEntry{Quantity::kTorque, "Nm", 1.0},
    UnitEntry{Quantity::kCurrent, "A", 1.0},
    UnitEntry{Quantity::kCurrent, "mA", 1e-3},
    UnitEntry{Quantity::kVoltage, "V", 1.0},
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string accepted_units(Quantity quantity) {
  std::string out;
  for (const auto& u : kUnits) {
    if (u.quantity != quantity) continue;
    if (!out.empty()) out += ", ";
    out += u.name;
  }
  return out.empty() ? std::string("none (a plain number)") : out;
}

}  // namespace

std::string_view si_unit(Quantity quantity) {
  for (const auto& u : kUnits) {
    if (u.quantity == quantity && u.to_si == 1.0) return u.name;
  }
  return "";
}

Result<double> parse_quantity(std::string_view text, Quantity quantity) {
  const std::string_view s = trim(text);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc{} || end == s.data()) {
    return make_error("'" + std::string(text) +
                      "' is not a number (write e.g. 0.5, or a string with a unit: " +
                      accepted_units(quantity) + ")");
  }
  if (!std::isfinite(value))
    return make_error("'" + std::string(text) + "' is not a finite number");
  const std::string_view unit = trim(std::string_view(end, s.data() + s.size() - end));
  if (unit.empty()) return value;
  for (const auto& u : kUnits) {
    if (u.quantity == quantity && u.name == unit) return value * u.to_si;
  }
  return make_error("unit '" + std::string(unit) +
                    "' does not fit here; accepted: " + accepted_units(quantity));
}

double wrap_angle_slow(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

}  // namespace armlab
