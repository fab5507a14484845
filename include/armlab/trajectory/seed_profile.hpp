#pragma once
// The seed's synchronised profile (seed report II.A), kept because its users know it: the travel
// time is the largest joint displacement divided by a maximum velocity, the first and last quarter
// of it accelerate and decelerate at constant rate (a trapezoid in velocity), and every joint
// arrives together. The acceleration steps at the corners (jerk is unbounded by construction).
//
// The seed's rule peaks at 4/3 of `max_velocity_rad_s` (a quarter of the time at each end is spent
// ramping). When that peak or the ramp's acceleration would exceed a joint's limit, the travel
// time is stretched just enough and `stretched` is reported. Starts and ends at rest only.
//
// Realtime-safe (no allocation).

#include "armlab/trajectory/plan_result.hpp"
#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory {

struct SeedProfileInput {
  JointArray start_rad{};
  JointArray start_velocity_rad_s{};  // must be zero: the seed profile starts from rest
  JointArray target_rad{};
  double max_velocity_rad_s = 1.0;      // the seed's one speed for every joint (> 0)
  double acceleration_fraction = 0.25;  // share of the time spent accelerating (and decelerating)
  JointLimitsArray limits{};

  Status validate() const;
};

struct SeedProfileReport {
  double seed_duration_s = 0.0;  // max |displacement| / max_velocity_rad_s: the seed's rule
  double duration_s = 0.0;       // after stretching to the joint limits
  bool stretched = false;
};

// Plans into `out` (overwritten; kind kSeed). On an error `out` is cleared.
PlanResult plan_seed_profile(const SeedProfileInput& input, Trajectory& out,
                             SeedProfileReport* report = nullptr);
PlanResult append_seed_profile(const SeedProfileInput& input, double t_offset_s, Trajectory& out,
                               SeedProfileReport* report = nullptr);

}  // namespace armlab::trajectory
