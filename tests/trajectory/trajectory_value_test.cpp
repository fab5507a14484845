#include <gtest/gtest.h>

#include <cstring>
#include <type_traits>

#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/trajectory/trajectory.hpp"
#include "trajectory_check.hpp"

namespace armlab::trajectory {
namespace {

TEST(Trajectory, IsAFixedSizeValueThatSurvivesAByteCopy) {
  static_assert(std::is_trivially_copyable_v<Trajectory>);
  JerkLimitedInput in;
  in.limits = testing::rx200_limits();
  in.target_position_rad = {1.0, 0.5, -0.5, 0.2, 0.1};
  Trajectory a;
  ASSERT_EQ(plan_jerk_limited(in, a), PlanResult::kOk);
  Trajectory b;
  std::memcpy(static_cast<void*>(&b), &a, sizeof(Trajectory));
  for (double t = 0.0; t <= a.duration_s + 0.1; t += 0.037) {
    JointState sa;
    JointState sb;
    a.sample(t, sa);
    b.sample(t, sb);
    EXPECT_EQ(sa.position_rad, sb.position_rad);
    EXPECT_EQ(sa.velocity_rad_s, sb.velocity_rad_s);
  }
}

TEST(Trajectory, SamplingBeforeTheStartGivesTheStartAndAfterTheEndTheEnd) {
  JerkLimitedInput in;
  in.limits = testing::rx200_limits();
  in.current.position_rad = {0.1, 0.2, 0.3, 0.4, 0.5};
  in.target_position_rad = {1.0, 0.5, -0.5, 0.2, 0.1};
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  JointState s;
  traj.sample(-1.0, s);
  EXPECT_EQ(s.position_rad, in.current.position_rad);
  traj.sample(traj.duration_s + 10.0, s);
  EXPECT_EQ(s.position_rad, in.target_position_rad);
  EXPECT_EQ(s.velocity_rad_s, JointArray{});
  EXPECT_EQ(s.acceleration_rad_s2, JointArray{});
  traj.clear();
  EXPECT_TRUE(traj.empty());
  EXPECT_EQ(traj.duration_s, 0.0);
}

TEST(Trajectory, SamplesMatchTheSegmentPolynomialsAtEveryTick) {
  JerkLimitedInput in;
  in.limits = testing::rx200_limits();
  in.target_position_rad = {2.0, 0.0, 0.0, 0.0, 0.0};
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  // Numerical derivative of the sampled position matches the sampled velocity (and so on).
  const double h = 1e-6;
  for (double t = h; t < traj.duration_s - h; t += 0.005) {
    JointState lo;
    JointState mid;
    JointState hi;
    traj.sample(t - h, lo);
    traj.sample(t, mid);
    traj.sample(t + h, hi);
    EXPECT_NEAR((hi.position_rad[0] - lo.position_rad[0]) / (2 * h), mid.velocity_rad_s[0], 1e-6)
        << t;
    EXPECT_NEAR((hi.velocity_rad_s[0] - lo.velocity_rad_s[0]) / (2 * h), mid.acceleration_rad_s2[0],
                1e-4)
        << t;
  }
}

}  // namespace
}  // namespace armlab::trajectory
