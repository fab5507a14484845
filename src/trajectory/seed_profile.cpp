#include "armlab/trajectory/seed_profile.hpp"

#include <algorithm>
#include <cmath>

#include "input_check.hpp"

namespace armlab::trajectory {
namespace {

detail::InputProblem check(const SeedProfileInput& in) {
  if (!limits_ok(in.limits))
    return {false, "limits", -1, 0.0, 0.0, "are not valid (see validate(limits))"};
  if (auto p = detail::check_finite("start_rad", in.start_rad); !p.ok) return p;
  if (auto p = detail::check_finite("start_velocity_rad_s", in.start_velocity_rad_s); !p.ok)
    return p;
  if (auto p = detail::check_in_position_limits("target_rad", in.target_rad, in.limits); !p.ok)
    return p;
  if (!(in.max_velocity_rad_s > 0.0) || !std::isfinite(in.max_velocity_rad_s)) {
    return {false, "max_velocity_rad_s",         -1, in.max_velocity_rad_s,
            0.0,   "must be positive and finite"};
  }
  if (!(in.acceleration_fraction > 0.0) || !(in.acceleration_fraction <= 0.5)) {
    return {false, "acceleration_fraction",       -1, in.acceleration_fraction,
            0.5,   "must be in (0, 0.5], at most"};
  }
  return {};
}

}  // namespace

Status SeedProfileInput::validate() const {
  return detail::validate_input(
      *this, limits, check, "the seed profile moves between in-limit poses at a positive speed");
}

PlanResult append_seed_profile(const SeedProfileInput& in, double t_offset_s, Trajectory& out,
                               SeedProfileReport* report) {
  if (!check(in).ok) return PlanResult::kErrorInvalidInput;
  for (double v : in.start_velocity_rad_s) {
    if (v != 0.0) return PlanResult::kErrorNotAtRest;
  }
  const double f = in.acceleration_fraction;
  // The seed's rule, then the smallest stretch that keeps every joint's peak velocity
  // d / ((1 - f) T) and acceleration d / (f (1 - f) T^2) inside its limits.
  double largest = 0.0;
  double t_limits = 0.0;
  for (std::size_t i = 0; i < kJoints; ++i) {
    const double d = std::fabs(in.target_rad[i] - in.start_rad[i]);
    largest = std::max(largest, d);
    t_limits = std::max(t_limits, d / ((1.0 - f) * in.limits[i].velocity_rad_s));
    t_limits =
        std::max(t_limits, std::sqrt(d / (f * (1.0 - f) * in.limits[i].acceleration_rad_s2)));
  }
  const double t_seed = largest / in.max_velocity_rad_s;
  // A hair of margin so rounding never puts the sampled peak above the limit.
  const double t = t_limits > t_seed ? t_limits * (1.0 + 1e-12) : t_seed;
  for (std::size_t i = 0; i < kJoints; ++i) {
    if (out.joints[i].count + 3 > kMaxSegments) return PlanResult::kErrorCapacity;
  }
  const double ta = f * t;
  for (std::size_t i = 0; i < kJoints; ++i) {
    JointTrack& track = out.joints[i];
    const double q0 = in.start_rad[i];
    const double d = in.target_rad[i] - q0;
    if (t > 0.0) {
      const double v = d / (t - ta);
      const double a = v / ta;
      const double q1 = q0 + a * ta * ta / 2.0;
      const double q2 = q1 + v * (t - 2.0 * ta);
      track.segments[track.count++] = {t_offset_s, q0, 0.0, a, 0.0};
      if (t - 2.0 * ta > 0.0) track.segments[track.count++] = {t_offset_s + ta, q1, v, 0.0, 0.0};
      track.segments[track.count++] = {t_offset_s + t - ta, q2, v, -a, 0.0};
    }
    track.end_s = t_offset_s + t;
    track.end_position_rad = in.target_rad[i];
    track.end_velocity_rad_s = 0.0;
  }
  out.duration_s = t_offset_s + t;
  if (report != nullptr) {
    report->seed_duration_s = t_seed;
    report->duration_s = t;
    report->stretched = t > t_seed;
  }
  return PlanResult::kOk;
}

PlanResult plan_seed_profile(const SeedProfileInput& input, Trajectory& out,
                             SeedProfileReport* report) {
  return detail::plan_fresh(out, ProfileKind::kSeed,
                            [&] { return append_seed_profile(input, 0.0, out, report); });
}

}  // namespace armlab::trajectory
