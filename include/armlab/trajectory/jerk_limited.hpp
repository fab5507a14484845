#pragma once
// The jerk-limited, time-optimal, synchronised joint-space profile (the model is Ruckig's offline
// `calculate`): from any current position, velocity and acceleration to a target position and
// velocity (zero acceleration) for all five joints. Per joint the motion is at most 8 constant-jerk
// pieces: an optional acceleration recovery (when |a0| is above the limit), a velocity change to a
// cruise velocity, a cruise, and a velocity change to the target velocity. The slowest joint takes
// the shortest time its limits allow; the others are slowed to the same duration by lowering their
// cruise velocity. Durations a joint cannot meet (blocked intervals, e.g. a joint moving fast
// towards a near target that can either stop short and return or overshoot) are skipped: the common
// duration is the smallest that every joint can meet.
//
// Limits: |v| <= velocity_rad_s, |a| <= acceleration_rad_s2, |j| <= jerk_rad_s3 throughout, except
// while recovering from an initial state that is already beyond them (|a0| over the limit, or a
// velocity that must overshoot because braking takes time): then the profile brakes at full jerk.
// Positions stay in [min_rad, max_rad] or planning fails with kErrorPositionLimit.
//
// Realtime-safe: no allocation, no exceptions; about a few microseconds for five joints.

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
