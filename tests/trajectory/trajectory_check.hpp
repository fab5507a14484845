#pragma once
// Exact checks of a Trajectory against joint limits, for the tests. The motion is piecewise cubic,
// so jerk is checked per segment, acceleration at segment ends (it is linear inside), velocity at
// segment ends and at its one interior extreme, position at segment ends and at the (up to two)
// zeros of the velocity inside each segment.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/trajectory/trajectory.hpp"
#include "trajectory/fixtures.hpp"

namespace armlab::trajectory::testing {

// Limits hold to this relative tolerance (plus the same absolute amount): 1e-9.
inline constexpr double kLimitTol = 1e-9;

struct Allowance {
  // An initial state beyond the limits may keep its excess while it brakes: allow up to these.
  JointArray velocity_rad_s{};
  JointArray acceleration_rad_s2{};
};

inline bool within(double value, double limit) {
  return std::fabs(value) <= limit * (1.0 + kLimitTol) + kLimitTol;
}

inline ::testing::AssertionResult respects_limits(const Trajectory& traj,
                                                  const JointLimitsArray& limits,
                                                  const Allowance& allow = {},
                                                  bool check_jerk = true) {
  for (std::size_t i = 0; i < kJoints; ++i) {
    const JointTrack& track = traj.joints[i];
    const JointLimits& l = limits[i];
    const double v_lim = std::max(l.velocity_rad_s, allow.velocity_rad_s[i]);
    const double a_lim = std::max(l.acceleration_rad_s2, allow.acceleration_rad_s2[i]);
    for (int k = 0; k < track.count; ++k) {
      const Segment& s = track.segments[k];
      const double end = k + 1 < track.count ? track.segments[k + 1].start_s : track.end_s;
      const double d = end - s.start_s;
      std::ostringstream where;
      where << "joint " << i << " segment " << k << " (t " << s.start_s << " .. " << end << "): ";
      if (d < 0.0) return ::testing::AssertionFailure() << where.str() << "negative duration";
      if (check_jerk && !within(s.jerk_rad_s3, l.jerk_rad_s3)) {
        return ::testing::AssertionFailure()
               << where.str() << "jerk " << s.jerk_rad_s3 << " > " << l.jerk_rad_s3;
      }
      auto v_at = [&](double tau) {
        return s.velocity_rad_s + s.acceleration_rad_s2 * tau + s.jerk_rad_s3 * tau * tau / 2;
      };
      auto q_at = [&](double tau) {
        return s.position_rad + s.velocity_rad_s * tau + s.acceleration_rad_s2 * tau * tau / 2 +
               s.jerk_rad_s3 * tau * tau * tau / 6;
      };
      for (double a : {s.acceleration_rad_s2, s.acceleration_rad_s2 + s.jerk_rad_s3 * d}) {
        if (!within(a, a_lim))
          return ::testing::AssertionFailure()
                 << where.str() << "acceleration " << a << " > " << a_lim;
      }
      double taus[3] = {0.0, d, d};
      if (s.jerk_rad_s3 != 0.0)
        taus[2] = std::clamp(-s.acceleration_rad_s2 / s.jerk_rad_s3, 0.0, d);
      for (double tau : taus) {
        if (!within(v_at(tau), v_lim)) {
          return ::testing::AssertionFailure()
                 << where.str() << "velocity " << v_at(tau) << " > " << v_lim << " at tau " << tau;
        }
      }
      // Position extremes: the segment ends and the zeros of the velocity (a quadratic) inside it.
      double q_taus[4] = {0.0, d, 0.0, 0.0};
      const double ha = s.jerk_rad_s3 / 2, hb = s.acceleration_rad_s2, hc = s.velocity_rad_s;
      if (ha != 0.0) {
        const double disc = hb * hb - 4 * ha * hc;
        if (disc >= 0.0) {
          q_taus[2] = std::clamp((-hb - std::sqrt(disc)) / (2 * ha), 0.0, d);
          q_taus[3] = std::clamp((-hb + std::sqrt(disc)) / (2 * ha), 0.0, d);
        }
      } else if (hb != 0.0) {
        q_taus[2] = std::clamp(-hc / hb, 0.0, d);
      }
      for (double tau : q_taus) {
        const double q = q_at(tau);
        if (q < l.min_rad - kLimitTol || q > l.max_rad + kLimitTol) {
          return ::testing::AssertionFailure() << where.str() << "position " << q << " outside ["
                                               << l.min_rad << ", " << l.max_rad << "]";
        }
      }
    }
  }
  return ::testing::AssertionSuccess();
}

// Largest jump in position, velocity or acceleration (each joint) between the end of one segment
// and the start of the next; with `accel` false, acceleration steps are not counted.
inline double largest_step(const Trajectory& traj, bool accel = true) {
  double worst = 0.0;
  for (const JointTrack& track : traj.joints) {
    for (int k = 0; k + 1 < track.count; ++k) {
      const Segment& s = track.segments[k];
      const Segment& n = track.segments[k + 1];
      const double d = n.start_s - s.start_s;
      const double q = s.position_rad + s.velocity_rad_s * d + s.acceleration_rad_s2 * d * d / 2 +
                       s.jerk_rad_s3 * d * d * d / 6;
      const double v = s.velocity_rad_s + s.acceleration_rad_s2 * d + s.jerk_rad_s3 * d * d / 2;
      const double a = s.acceleration_rad_s2 + s.jerk_rad_s3 * d;
      worst = std::max({worst, std::fabs(q - n.position_rad), std::fabs(v - n.velocity_rad_s)});
      if (accel) worst = std::max(worst, std::fabs(a - n.acceleration_rad_s2));
    }
    if (track.count > 0) {
      const Segment& s = track.segments[track.count - 1];
      const double d = track.end_s - s.start_s;
      const double q = s.position_rad + s.velocity_rad_s * d + s.acceleration_rad_s2 * d * d / 2 +
                       s.jerk_rad_s3 * d * d * d / 6;
      const double v = s.velocity_rad_s + s.acceleration_rad_s2 * d + s.jerk_rad_s3 * d * d / 2;
      const double a = s.acceleration_rad_s2 + s.jerk_rad_s3 * d;
      worst = std::max(
          {worst, std::fabs(q - track.end_position_rad), std::fabs(v - track.end_velocity_rad_s)});
      if (accel) worst = std::max(worst, std::fabs(a));
    }
  }
  return worst;
}

}  // namespace armlab::trajectory::testing
