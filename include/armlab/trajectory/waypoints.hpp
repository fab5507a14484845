#pragma once
// A sequence of joint-space waypoints as one Trajectory. With the jerk-limited profile the arm
// passes through each via-point without stopping where the limits allow: a joint keeps moving
// through a waypoint when it moves the same way before and after it, at the slower of the two
// legs' mean speeds; it stops there when it turns round (or when keeping speed would carry it
// past a position limit; the built-in rule rarely comes near that). Every waypoint is passed
// exactly, all joints together, and the motion is continuous in position, velocity and
// acceleration. With the seed profile the arm stops at every waypoint, as the seed did.
//
// Realtime-safe in the sense of allocation-free (no heap, no locks); it plans two profiles a leg,
// so it belongs off the control tick (tens of microseconds for the seed's five waypoints).

#include <array>

#include "armlab/trajectory/plan_result.hpp"
#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory {

inline constexpr int kMaxWaypoints = 16;

enum class Profile : std::uint8_t { kSeed, kJerkLimited };

struct WaypointInput {
  JointState start{};  // any state for the jerk-limited profile; at rest for the seed profile
  std::array<JointArray, kMaxWaypoints> waypoints_rad{};
  int count = 0;  // 1 .. kMaxWaypoints
  JointLimitsArray limits{};
  Profile profile = Profile::kJerkLimited;
  bool stop_at_each = false;  // jerk-limited: come to rest at every waypoint anyway
  // Jerk-limited: pass the via-points at these velocities instead of the built-in rule (the last
  // waypoint is always a stop). A via velocity that would carry a joint past a position limit is
  // replaced by a stop there (counted in WaypointReport::limit_stops).
  bool given_via_velocities = false;
  std::array<JointArray, kMaxWaypoints> via_velocity_rad_s{};
  double seed_max_velocity_rad_s = 1.0;  // seed profile: its one speed (see seed_profile.hpp)

  Status validate() const;
};

struct WaypointReport {
  std::array<double, kMaxWaypoints> arrival_s{};               // when each waypoint is passed
  std::array<JointArray, kMaxWaypoints> via_velocity_rad_s{};  // the velocity there (last: zero)
  int count = 0;
  int limit_stops = 0;  // via-points where keeping speed would have crossed a position limit
};

// Plans into `out` (overwritten; kind kWaypoints). On an error `out` is cleared.
PlanResult plan_waypoints(const WaypointInput& input, Trajectory& out,
                          WaypointReport* report = nullptr);

}  // namespace armlab::trajectory
