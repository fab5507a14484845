#include "trajectory_check.hpp"

#include <gtest/gtest.h>

namespace armlab::trajectory {
namespace {

using testing::respects_limits;
using testing::rx200_limits;

// One segment on joint 0 whose ends are inside [-pi, pi] but which passes the upper limit between.
Trajectory one_segment(double position_rad, double velocity_rad_s, double acceleration_rad_s2,
                       double jerk_rad_s3, double duration_s) {
  Trajectory traj;
  traj.kind = ProfileKind::kJerkLimited;
  traj.duration_s = duration_s;
  JointTrack& track = traj.joints[0];
  track.segments[0] = {0.0, position_rad, velocity_rad_s, acceleration_rad_s2, jerk_rad_s3};
  track.count = 1;
  track.end_s = duration_s;
  return traj;
}

TEST(TrajectoryCheck, AnOvershootPastAPositionLimitInsideASegmentFails) {
  // q = 3 + tau - tau^2: 3.0 at both ends, 3.25 at tau = 0.5 (limit 3.1416).
  EXPECT_FALSE(respects_limits(one_segment(3.0, 1.0, -2.0, 0.0, 1.0), rx200_limits()));
  // A cubic whose velocity 0.5 - 3 tau + 3 tau^2 vanishes twice inside: q = 3.1 at both ends and
  // 3.148 at tau = 0.211.
  EXPECT_FALSE(respects_limits(one_segment(3.1, 0.5, -3.0, 6.0, 1.0), rx200_limits()));
  // The same shapes lower down stay inside.
  EXPECT_TRUE(respects_limits(one_segment(2.0, 1.0, -2.0, 0.0, 1.0), rx200_limits()));
  EXPECT_TRUE(respects_limits(one_segment(2.0, 0.5, -3.0, 6.0, 1.0), rx200_limits()));
}

}  // namespace
}  // namespace armlab::trajectory
