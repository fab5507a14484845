#include "armlab/trajectory/seed_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "trajectory_check.hpp"

namespace armlab::trajectory {
namespace {

SeedProfileInput seed_move(const JointArray& from, const JointArray& to, double speed) {
  SeedProfileInput in;
  in.start_rad = from;
  in.target_rad = to;
  in.max_velocity_rad_s = speed;
  in.limits = testing::rx200_limits();
  return in;
}

TEST(SeedProfile, TravelTimeIsTheLargestDisplacementOverTheMaximumVelocity) {
  const SeedProfileInput in = seed_move({0, 0, 0, 0, 0}, {1.5, 0.2, -0.6, 0.3, 0.0}, 1.0);
  Trajectory traj;
  SeedProfileReport report;
  ASSERT_EQ(plan_seed_profile(in, traj, &report), PlanResult::kOk);
  EXPECT_DOUBLE_EQ(traj.duration_s, 1.5 / 1.0);
  EXPECT_FALSE(report.stretched);
  EXPECT_EQ(traj.kind, ProfileKind::kSeed);
  // A quarter of the time accelerating at constant rate, then cruising, then a quarter braking.
  const double t = traj.duration_s;
  for (std::size_t i = 0; i < kJoints; ++i) {
    const double d = in.target_rad[i];
    if (d == 0.0) continue;
    JointState s;
    traj.sample(0.1 * t, s);
    const double a = s.acceleration_rad_s2[i];
    EXPECT_NEAR(a, d / (0.25 * 0.75 * t * t), 1e-9) << i;
    traj.sample(0.5 * t, s);
    EXPECT_NEAR(s.velocity_rad_s[i], d / (0.75 * t), 1e-9) << i;
    EXPECT_EQ(s.acceleration_rad_s2[i], 0.0);
    traj.sample(0.9 * t, s);
    EXPECT_NEAR(s.acceleration_rad_s2[i], -a, 1e-9) << i;
  }
  EXPECT_TRUE(testing::respects_limits(traj, in.limits, {}, /*check_jerk=*/false));
  EXPECT_LT(testing::largest_step(traj, /*accel=*/false), 1e-12);
}

TEST(SeedProfile, AllJointsArriveTogetherAtTheTarget) {
  const SeedProfileInput in =
      seed_move({0.1, 0.2, 0.3, 0.4, 0.5}, {-0.5, 0.4, 0.0, 1.0, -1.0}, 1.0);
  Trajectory traj;
  ASSERT_EQ(plan_seed_profile(in, traj), PlanResult::kOk);
  const JointState end = traj.end_state();
  JointState before;
  traj.sample(traj.duration_s - 1e-3, before);
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(traj.start_state().position_rad[i], in.start_rad[i]);
    EXPECT_EQ(end.position_rad[i], in.target_rad[i]);
    EXPECT_EQ(end.velocity_rad_s[i], 0.0);
    EXPECT_EQ(traj.joints[i].end_s, traj.duration_s);
    EXPECT_NE(before.position_rad[i], in.target_rad[i]) << "joint " << i << " arrived early";
  }
}

TEST(SeedProfile, IsStretchedWhenTheSeedRuleWouldExceedAJointLimit) {
  // The seed's rule at 1 rad/s peaks at 4/3 rad/s: over the shoulder's 1 rad/s limit.
  const SeedProfileInput in = seed_move({0, 0, 0, 0, 0}, {0, 1.0, 0, 0, 0}, 1.0);
  Trajectory traj;
  SeedProfileReport report;
  ASSERT_EQ(plan_seed_profile(in, traj, &report), PlanResult::kOk);
  EXPECT_TRUE(report.stretched);
  EXPECT_DOUBLE_EQ(report.seed_duration_s, 1.0);
  EXPECT_NEAR(traj.duration_s, 1.0 / 0.75, 1e-9);
  EXPECT_TRUE(testing::respects_limits(traj, in.limits, {}, false));
  JointState mid;
  traj.sample(0.5 * traj.duration_s, mid);
  EXPECT_NEAR(mid.velocity_rad_s[1], 1.0, 1e-9);
}

TEST(SeedProfile, RefusesToStartFromMotionAndReportsBadInput) {
  SeedProfileInput in = seed_move({0, 0, 0, 0, 0}, {1, 0, 0, 0, 0}, 1.0);
  in.start_velocity_rad_s[2] = 0.1;
  Trajectory traj;
  EXPECT_EQ(plan_seed_profile(in, traj), PlanResult::kErrorNotAtRest);
  in.start_velocity_rad_s = {};
  in.max_velocity_rad_s = 0.0;
  EXPECT_EQ(plan_seed_profile(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_NE(in.validate().error().message.find("max_velocity_rad_s"), std::string::npos);
  in.max_velocity_rad_s = 1.0;
  in.target_rad[3] = 3.0;
  EXPECT_EQ(plan_seed_profile(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_NE(in.validate().error().message.find("target_rad[3]"), std::string::npos);
  EXPECT_TRUE(traj.empty());
}

TEST(SeedProfile, NoDisplacementTakesNoTime) {
  const SeedProfileInput in = seed_move({0.3, 0, 0, 0, 0}, {0.3, 0, 0, 0, 0}, 1.0);
  Trajectory traj;
  ASSERT_EQ(plan_seed_profile(in, traj), PlanResult::kOk);
  EXPECT_EQ(traj.duration_s, 0.0);
  EXPECT_EQ(traj.end_state().position_rad[0], 0.3);
}

}  // namespace
}  // namespace armlab::trajectory
