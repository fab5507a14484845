#pragma once
// The jerk-limited, time-optimal, synchronised joint-space profile (the model is Ruckig's offline
// `calculate`): from any current position, velocity and acceleration to a target position and
// velocity (zero acceleration) for all five joints. Per joint: a recovery when the start is beyond
// the limits (below), then constant-jerk pieces. The slowest joint takes the shortest time its
// limits allow, found among every profile of up to 7 pieces of jerk +-j / 0: a velocity change to a
// cruise velocity, a cruise and a change to the target velocity, or (from a moving start) a profile
// whose acceleration never passes zero between the start and the arrival. The other joints meet
// that duration: with a slower cruise, or, where no such member has exactly that duration, with a
// blend of two motions of that duration ending either side of the target (the motions of a fixed
// duration within the limits form a convex set; the blend has up to 13 pieces, its jerks between
// the limits). Durations a joint cannot meet at all (blocked intervals) are skipped: the common
// duration is the smallest that every joint can meet.
//
// Limits: |v| <= velocity_rad_s, |a| <= acceleration_rad_s2, |j| <= jerk_rad_s3 throughout, except
// while recovering from an initial state that is already beyond them: |a0| over the limit is ramped
// back at full jerk, and a velocity that must overshoot (braking the acceleration alone would pass
// the limit) is braked at full jerk and then full deceleration, back under the limit in the
// shortest time possible.
// Positions stay in [min_rad, max_rad] or planning fails with kErrorPositionLimit.
//
// Realtime-safe: no allocation, no exceptions; a few microseconds for five joints.

#include "armlab/trajectory/limits.hpp"
#include "armlab/trajectory/plan_result.hpp"
#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory {

struct JerkLimitedInput {
  JointState current{};                // at t = 0 (any velocity and acceleration)
  JointArray target_position_rad{};    // inside [min_rad, max_rad]
  JointArray target_velocity_rad_s{};  // |v| <= velocity limit; zero to stop there
  JointLimitsArray limits{};
  double min_duration_s = 0.0;  // the motion takes at least this long (0: as fast as allowed)

  // Names the first bad field, joint, value and limit. Allocates only on failure; not for the tick.
  Status validate() const;
};

// Per-joint figures of a plan, for diagnostics and tests.
struct JerkLimitedReport {
  JointArray min_duration_s{};  // the shortest each joint could take on its own
  double duration_s = 0.0;      // the common duration chosen
  int limiting_joint = -1;      // the joint whose limits set the duration
  bool blocked = false;         // true when a blocked interval pushed the duration up
};

// Plans into `out` (overwritten; kind kJerkLimited). On an error `out` is cleared. Realtime-safe.
PlanResult plan_jerk_limited(const JerkLimitedInput& input, Trajectory& out,
                             JerkLimitedReport* report = nullptr);

// The everyday move: from `current` (the goal the controller holds) to rest at `target_rad`,
// within the model's joint limits (limits_of). Realtime-safe.
PlanResult plan_jerk_limited_move(const kinematics::RobotModel& model, const JointState& current,
                                  const JointArray& target_rad, Trajectory& out);

// Appends the profile at local time `t_offset_s` of `out` (for sequences). Realtime-safe.
PlanResult append_jerk_limited(const JerkLimitedInput& input, double t_offset_s, Trajectory& out,
                               JerkLimitedReport* report = nullptr);

}  // namespace armlab::trajectory
