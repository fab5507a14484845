#include "armlab/trajectory/jerk_limited.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "support/property.hpp"
#include "trajectory/joint_profile.hpp"
#include "trajectory_check.hpp"

namespace armlab::trajectory {
namespace {

using testing::respects_limits;
using testing::rx200_limits;

JerkLimitedInput rest_to(const JointArray& from, const JointArray& to) {
  JerkLimitedInput in;
  in.current.position_rad = from;
  in.target_position_rad = to;
  in.limits = rx200_limits();
  return in;
}

// Rest-to-rest time-optimal duration of one joint, from the textbook case analysis.
double rest_to_rest_time(double d, double v, double a, double j) {
  d = std::fabs(d);
  // Peak velocity vp < v: solve d = vp * T_change(vp).
  auto change = [&](double x) { return x <= a * a / j ? 2.0 * std::sqrt(x / j) : x / a + a / j; };
  const double d_at_vmax = v * change(v);
  if (d >= d_at_vmax) return d / v + change(v);
  double lo = 0.0;
  double hi = v;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid * change(mid) < d ? lo : hi) = mid;
  }
  return 2.0 * change(lo);
}

TEST(JerkLimited, RestToRestTakesTheTextbookTimeOfTheSlowestJoint) {
  const JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {2.0, 0.3, -1.0, 0.01, -3.0});
  Trajectory traj;
  JerkLimitedReport report;
  ASSERT_EQ(plan_jerk_limited(in, traj, &report), PlanResult::kOk);
  double expected = 0.0;
  for (std::size_t i = 0; i < kJoints; ++i) {
    const JointLimits& l = in.limits[i];
    const double t = rest_to_rest_time(in.target_position_rad[i], l.velocity_rad_s,
                                       l.acceleration_rad_s2, l.jerk_rad_s3);
    EXPECT_NEAR(report.min_duration_s[i], t, 1e-9) << "joint " << i;
    expected = std::max(expected, t);
  }
  EXPECT_NEAR(traj.duration_s, expected, 1e-9);
  EXPECT_EQ(report.limiting_joint, 4);
  EXPECT_FALSE(report.blocked);
  EXPECT_TRUE(respects_limits(traj, in.limits));
}

TEST(JerkLimited, StartsAndEndsExactlyAtTheRequestedStatesAndAllJointsArriveTogether) {
  JerkLimitedInput in = rest_to({0.1, -0.2, 0.3, 0.0, 1.0}, {-1.0, 0.5, 0.0, 1.5, 1.0});
  in.current.velocity_rad_s = {0.5, -0.3, 1.0, 0.0, 0.2};
  in.current.acceleration_rad_s2 = {1.0, 2.0, -3.0, 0.0, 0.5};
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  const JointState start = traj.start_state();
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(start.position_rad[i], in.current.position_rad[i]);
    EXPECT_EQ(start.velocity_rad_s[i], in.current.velocity_rad_s[i]);
    EXPECT_EQ(start.acceleration_rad_s2[i], in.current.acceleration_rad_s2[i]);
    EXPECT_EQ(traj.joints[i].end_s, traj.duration_s);
  }
  const JointState end = traj.end_state();
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(end.position_rad[i], in.target_position_rad[i]);
    EXPECT_EQ(end.velocity_rad_s[i], 0.0);
    EXPECT_EQ(end.acceleration_rad_s2[i], 0.0);
  }
  // Every joint is still moving shortly before the end: they arrive together, none waits.
  JointState before;
  traj.sample(traj.duration_s - 0.02, before);
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_GT(std::fabs(before.position_rad[i] - in.target_position_rad[i]), 1e-7) << "joint " << i;
  }
  EXPECT_LT(testing::largest_step(traj), 1e-9);
  EXPECT_TRUE(respects_limits(traj, in.limits));
}

TEST(JerkLimited, ReplanningMidMotionIsContinuousInPositionVelocityAndAcceleration) {
  const JerkLimitedInput first = rest_to({0, 0, 0, 0, 0}, {2.5, 1.0, -1.2, 1.5, -2.0});
  Trajectory a;
  ASSERT_EQ(plan_jerk_limited(first, a), PlanResult::kOk);
  for (double t_switch : {0.05, 0.3, 0.5 * a.duration_s, a.duration_s - 0.1}) {
    JerkLimitedInput second = first;
    a.sample(t_switch, second.current);
    second.target_position_rad = {-1.0, -0.5, 0.8, -1.0, 2.0};
    Trajectory b;
    ASSERT_EQ(plan_jerk_limited(second, b), PlanResult::kOk) << "switch at " << t_switch;
    const JointState at_switch = b.start_state();
    for (std::size_t i = 0; i < kJoints; ++i) {
      EXPECT_EQ(at_switch.position_rad[i], second.current.position_rad[i]);
      EXPECT_EQ(at_switch.velocity_rad_s[i], second.current.velocity_rad_s[i]);
      EXPECT_EQ(at_switch.acceleration_rad_s2[i], second.current.acceleration_rad_s2[i]);
    }
    // One control tick later the old and new plans differ by no more than the jerk allows.
    const double dt = 0.005;
    JointState old_next;
    JointState new_next;
    a.sample(t_switch + dt, old_next);
    b.sample(dt, new_next);
    for (std::size_t i = 0; i < kJoints; ++i) {
      const double j2 = 2.0 * first.limits[i].jerk_rad_s3;
      EXPECT_LE(std::fabs(new_next.acceleration_rad_s2[i] - old_next.acceleration_rad_s2[i]),
                j2 * dt + 1e-9);
      EXPECT_LE(std::fabs(new_next.velocity_rad_s[i] - old_next.velocity_rad_s[i]),
                j2 * dt * dt / 2 + 1e-9);
    }
    EXPECT_LT(testing::largest_step(b), 1e-9);
    EXPECT_TRUE(respects_limits(b, second.limits));
  }
}

TEST(JerkLimited, AJointMovingFasterThanItsLimitBrakesAtFullJerkFirst) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {1.0, 0, 0, 0, 0});
  in.current.velocity_rad_s[0] = 3.0;
  in.current.velocity_rad_s[1] = 1.5;  // shoulder at 1.5 rad/s, limit 1.0
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  EXPECT_LT(traj.joints[1].segments[0].jerk_rad_s3, 0.0);
  EXPECT_EQ(traj.joints[1].segments[0].jerk_rad_s3, -in.limits[1].jerk_rad_s3);
  testing::Allowance allow;
  allow.velocity_rad_s[1] = 1.5;
  EXPECT_TRUE(respects_limits(traj, in.limits, allow));
  // Once below the limit it stays there.
  JointState s;
  bool below = false;
  for (double t = 0.0; t <= traj.duration_s; t += 1e-3) {
    traj.sample(t, s);
    if (std::fabs(s.velocity_rad_s[1]) <= 1.0) below = true;
    if (below) {
      ASSERT_LE(std::fabs(s.velocity_rad_s[1]), 1.0 + 1e-9) << "t " << t;
    }
  }
  EXPECT_TRUE(below);
  EXPECT_EQ(traj.end_state().position_rad[1], 0.0);
}

TEST(JerkLimited, AnAccelerationAboveTheLimitIsRampedDownFirst) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {0.5, 0, 0, 0, 0});
  in.current.acceleration_rad_s2[0] = 8.0;
  in.current.acceleration_rad_s2[2] = -7.0;
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  EXPECT_EQ(traj.joints[0].segments[0].jerk_rad_s3, -50.0);
  EXPECT_EQ(traj.joints[2].segments[0].jerk_rad_s3, 50.0);
  testing::Allowance allow;
  allow.acceleration_rad_s2 = {8.0, 0.0, 7.0, 0.0, 0.0};
  allow.velocity_rad_s = {3.14, 0, 3.14, 0, 0};
  EXPECT_TRUE(respects_limits(traj, in.limits, allow));
  EXPECT_LT(testing::largest_step(traj), 1e-9);
}

TEST(JerkLimited, ZeroDisplacementAtRestTakesNoTimeAndStaysPut) {
  const JerkLimitedInput in = rest_to({0.2, 0.1, 0, 0, 0}, {0.2, 0.1, 0, 0, 0});
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  EXPECT_EQ(traj.duration_s, 0.0);
  JointState s;
  traj.sample(0.5, s);
  EXPECT_EQ(s.position_rad[0], 0.2);
  EXPECT_EQ(s.velocity_rad_s[0], 0.0);
}

TEST(JerkLimited, AJointWithNothingToDoWaitsWhileTheOthersMove) {
  const JerkLimitedInput in = rest_to({0, 0.3, 0, 0, 0}, {1.0, 0.3, 0, 0, 0});
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  JointState s;
  for (double t = 0.0; t <= traj.duration_s; t += 0.01) {
    traj.sample(t, s);
    ASSERT_EQ(s.position_rad[1], 0.3);
    ASSERT_EQ(s.velocity_rad_s[1], 0.0);
  }
}

TEST(JerkLimited, VerySmallMovesAreExactAndWithinLimits) {
  for (double d : {1e-9, 1e-6, 1e-4}) {
    const JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {d, -d, 0.5 * d, 0, 0});
    Trajectory traj;
    JerkLimitedReport report;
    ASSERT_EQ(plan_jerk_limited(in, traj, &report), PlanResult::kOk) << d;
    EXPECT_NEAR(traj.duration_s, rest_to_rest_time(d, 3.14, 5, 50), 1e-9);
    EXPECT_EQ(traj.end_state().position_rad[0], d);
    EXPECT_TRUE(respects_limits(traj, in.limits));
    EXPECT_LT(testing::largest_step(traj), 1e-12);
  }
}

// How long a joint starting at (v, a) stays above its velocity limit under a full-jerk brake (jerk
// against the overshoot until the deceleration limit, then hold it), simulated finely: the least
// time above the limit any profile can take.
double full_jerk_brake_time_above(double v, double a, const JointLimits& l) {
  const double s = v + a * std::fabs(a) / (2.0 * l.jerk_rad_s3) > 0.0 ? 1.0 : -1.0;
  const double dt = 1e-6;
  double t = 0.0;
  double above = 0.0;
  while (t < 10.0) {
    if (std::fabs(v) > l.velocity_rad_s)
      above = t + dt;
    else if (s * a < 0.0)
      break;
    a -= s * l.jerk_rad_s3 * dt;
    if (s * a < -l.acceleration_rad_s2) a = -s * l.acceleration_rad_s2;
    v += a * dt;
    t += dt;
  }
  return above;
}

// The time `traj` spends with joint i above its velocity limit, sampled finely.
double time_above(const Trajectory& traj, std::size_t i, double v_max) {
  JointState s;
  double above = 0.0;
  const double dt = 1e-5;
  for (double t = 0.0; t <= traj.duration_s; t += dt) {
    traj.sample(t, s);
    if (std::fabs(s.velocity_rad_s[i]) > v_max + 1e-9) above = t + dt;
  }
  return above;
}

// Rest-to-rest distance for the shoulder (1 rad/s, 5 rad/s^2, 50 rad/s^3) that takes `t` on its
// own.
double shoulder_distance_taking(double t) {
  double lo = 0.0;
  double hi = 1.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (rest_to_rest_time(mid, 1.0, 5.0, 50.0) < t ? lo : hi) = mid;
  }
  return lo;
}

TEST(JerkLimited, DurationsBetweenTwoCruiseMembersAreMetByBlendingThemSoNoJointWaits) {
  // Joint 0 rushes at 3 rad/s at a target 1.2 rad away (braking alone takes 1.05 rad). Cruise
  // members exist for the fast and the slow durations, none in between (splitting the braking into
  // two changes overshoots); the motions in between exist (the set of motions of a fixed duration
  // is convex), and a shoulder move taking such a time on its own must not be slowed.
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {1.2, 0, 0, 0, 0});
  in.current.velocity_rad_s[0] = 3.0;
  const double t_mid = 0.775;
  detail::JointProblem p0;
  p0.setup(0.0, 3.0, 0.0, 1.2, 0.0, {3.14, 5.0, 50.0});
  EXPECT_TRUE(p0.can_meet(t_mid));
  in.target_position_rad[1] = shoulder_distance_taking(t_mid);
  Trajectory traj;
  JerkLimitedReport report;
  ASSERT_EQ(plan_jerk_limited(in, traj, &report), PlanResult::kOk);
  EXPECT_FALSE(report.blocked);
  EXPECT_EQ(report.limiting_joint, 1);
  EXPECT_NEAR(traj.duration_s, t_mid, 1e-9);
  EXPECT_TRUE(respects_limits(traj, in.limits));
  EXPECT_EQ(traj.end_state().position_rad[0], 1.2);
  EXPECT_LT(testing::largest_step(traj), 1e-9);
}

// The issue's first worked case: joint 3 from rest at 0.744673 rad to -0.420817 rad arriving at
// -3.084701 rad/s. On its own it is fast (0.7362 s), but its cruise members then jump to 0.8169 s;
// synchronised with a joint taking 0.743851 s, the reference finishes both in 0.743851 s.
TEST(JerkLimited, IssueCaseJointThreeArrivingFastKeepsPaceWithASlowerJoint) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0.744673, 0}, {0, 0, 0, -0.420817, 0});
  in.target_velocity_rad_s[3] = -3.084701;
  in.target_position_rad[1] = shoulder_distance_taking(0.743851);
  Trajectory traj;
  JerkLimitedReport report;
  ASSERT_EQ(plan_jerk_limited(in, traj, &report), PlanResult::kOk);
  EXPECT_NEAR(traj.duration_s, 0.743851, 1e-6);
  EXPECT_LT(report.min_duration_s[3], 0.743851);
  const JointState end = traj.end_state();
  EXPECT_EQ(end.position_rad[3], -0.420817);
  EXPECT_EQ(end.velocity_rad_s[3], -3.084701);
  EXPECT_TRUE(respects_limits(traj, in.limits));
  EXPECT_LT(testing::largest_step(traj), 1e-9);
}

// The issue's second worked case: joint 4 from 2.447274 rad, -2.962810 rad/s, -4.564621 rad/s^2
// (it must overshoot -3.14 rad/s) to 1.567754 rad at 2.206055 rad/s: 1.276197 s in the reference.
// Its fastest profile never passes through zero acceleration between the brake and the arrival.
TEST(JerkLimited, IssueCaseJointFourFromAMovingStartTakesTheReferenceTime) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 2.447274}, {0, 0, 0, 0, 1.567754});
  in.current.velocity_rad_s[4] = -2.962810;
  in.current.acceleration_rad_s2[4] = -4.564621;
  in.target_velocity_rad_s[4] = 2.206055;
  Trajectory traj;
  JerkLimitedReport report;
  ASSERT_EQ(plan_jerk_limited(in, traj, &report), PlanResult::kOk);
  EXPECT_NEAR(report.min_duration_s[4], 1.276197, 1e-6);
  EXPECT_NEAR(traj.duration_s, 1.276197, 1e-6);
  const JointState end = traj.end_state();
  EXPECT_EQ(end.position_rad[4], 1.567754);
  EXPECT_EQ(end.velocity_rad_s[4], 2.206055);
  testing::Allowance allow;
  allow.velocity_rad_s[4] = 3.172;
  EXPECT_TRUE(respects_limits(traj, in.limits, allow));
  EXPECT_LT(testing::largest_step(traj), 1e-9);
}

TEST(JerkLimited,
     AStartThatMustOvershootTheVelocityLimitIsBackUnderItAsSoonAsAFullJerkBrakeAllows) {
  const JointLimits l = rx200_limits()[0];
  struct Start {
    double v;
    double a;
  };
  for (const Start st : {Start{3.0, 4.0}, Start{3.1, 2.0}, Start{3.3, 0.0}, Start{3.3, 3.0},
                         Start{-3.0, -4.5}, Start{-3.5, 1.0}, Start{2.9, 7.0}}) {
    for (double target : {-2.0, 0.5, 2.5}) {
      JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {target, 0, 0, 0, 0});
      in.current.velocity_rad_s[0] = st.v;
      in.current.acceleration_rad_s2[0] = st.a;
      in.limits[0].min_rad = -20.0;
      in.limits[0].max_rad = 20.0;
      Trajectory traj;
      ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk)
          << st.v << " " << st.a << " " << target;
      const double brake = full_jerk_brake_time_above(st.v, st.a, l);
      EXPECT_LE(time_above(traj, 0, l.velocity_rad_s), brake + 2e-5)
          << st.v << " " << st.a << " " << target;
      EXPECT_EQ(traj.end_state().position_rad[0], target);
    }
  }
}

TEST(JerkLimited, ReachesANonzeroTargetVelocity) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {1.0, 0.5, -0.5, 0.2, 0.0});
  in.target_velocity_rad_s = {1.0, 0.5, -2.0, 0.0, 0.3};
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  const JointState end = traj.end_state();
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(end.velocity_rad_s[i], in.target_velocity_rad_s[i]);
    EXPECT_EQ(end.position_rad[i], in.target_position_rad[i]);
  }
  EXPECT_TRUE(respects_limits(traj, in.limits));
  EXPECT_LT(testing::largest_step(traj), 1e-9);
}

TEST(JerkLimited, BrakingThatWouldPassAPositionLimitIsRefused) {
  JerkLimitedInput in = rest_to({0, 1.8, 0, 0, 0}, {0, 1.9, 0, 0, 0});
  in.current.velocity_rad_s[1] = 1.0;  // 0.17 rad from the 1.9722 limit at full speed
  in.current.acceleration_rad_s2[1] = 5.0;
  Trajectory traj;
  EXPECT_EQ(plan_jerk_limited(in, traj), PlanResult::kErrorPositionLimit);
  EXPECT_TRUE(traj.empty());
}

TEST(JerkLimited, BadInputIsRejectedWithAMessageNamingFieldJointAndLimit) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {0, 2.5, 0, 0, 0});
  Trajectory traj;
  EXPECT_EQ(plan_jerk_limited(in, traj), PlanResult::kErrorInvalidInput);
  const Status s = in.validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("target_position_rad[1]"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("1.97"), std::string::npos) << s.error().message;
  in.target_position_rad[1] = 0.0;
  in.limits[3].jerk_rad_s3 = 0.0;
  EXPECT_EQ(plan_jerk_limited(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_NE(in.validate().error().message.find("jerk_rad_s3"), std::string::npos);
  in.limits = rx200_limits();
  in.current.velocity_rad_s[2] = std::nan("");
  EXPECT_EQ(plan_jerk_limited(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_TRUE(rest_to({0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}).validate().ok());
}

TEST(JerkLimited, MinimumDurationSlowsTheMotionDown) {
  JerkLimitedInput in = rest_to({0, 0, 0, 0, 0}, {0.5, 0.2, 0, 0, 0});
  in.min_duration_s = 3.0;
  Trajectory traj;
  ASSERT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  EXPECT_NEAR(traj.duration_s, 3.0, 1e-12);
  EXPECT_TRUE(respects_limits(traj, in.limits));
}

// Random initial states a joint can bring inside its limits without overshooting the velocity
// limit (|v0| <= v, |a0| <= a, and braking the acceleration at full jerk stays below v).
void random_state(std::mt19937_64& rng, const JointLimits& l, double& v0, double& a0) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (;;) {
    v0 = l.velocity_rad_s * unit(rng);
    a0 = l.acceleration_rad_s2 * unit(rng);
    if (std::fabs(v0 + a0 * std::fabs(a0) / (2.0 * l.jerk_rad_s3)) <= l.velocity_rad_s) return;
  }
}

TEST(JerkLimitedProperty, RandomTargetsAndInitialStatesAlwaysGiveAValidProfile) {
  const std::uint64_t seed = armlab::testing::property_seed();
  const std::uint64_t count = armlab::testing::property_count(10000);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-3.0, 3.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  JointLimitsArray limits = rx200_limits();
  for (JointLimits& l : limits) {  // wide position limits: this test is about the profile math
    l.min_rad = -50.0;
    l.max_rad = 50.0;
  }
  int blocked = 0;
  Trajectory traj;
  for (std::uint64_t n = 0; n < count; ++n) {
    JerkLimitedInput in;
    in.limits = limits;
    // The four families in turn: start at rest or moving, target at rest or moving.
    const bool moving = n % 2 == 1;
    const bool via = n / 2 % 2 == 1;
    const bool lattice = n % 5 == 0;  // a fifth on a coarse lattice, where coincidences happen
    for (std::size_t i = 0; i < kJoints; ++i) {
      in.current.position_rad[i] = pos(rng);
      in.target_position_rad[i] = unit(rng) < 0.05 ? in.current.position_rad[i] : pos(rng);
      if (moving)
        random_state(rng, limits[i], in.current.velocity_rad_s[i],
                     in.current.acceleration_rad_s2[i]);
      if (via) in.target_velocity_rad_s[i] = limits[i].velocity_rad_s * (2.0 * unit(rng) - 1.0);
      if (lattice) {
        auto snap = [](double x, double step) { return std::round(x / step) * step; };
        in.current.position_rad[i] = snap(in.current.position_rad[i], 0.25);
        in.target_position_rad[i] = snap(in.target_position_rad[i], 0.25);
        in.current.velocity_rad_s[i] =
            snap(in.current.velocity_rad_s[i], 0.25 * limits[i].velocity_rad_s);
        in.current.acceleration_rad_s2[i] =
            snap(in.current.acceleration_rad_s2[i], 0.5 * limits[i].acceleration_rad_s2);
        in.target_velocity_rad_s[i] =
            snap(in.target_velocity_rad_s[i], 0.5 * limits[i].velocity_rad_s);
        const JointLimits& l = limits[i];
        const double a0 = in.current.acceleration_rad_s2[i];
        if (std::fabs(in.current.velocity_rad_s[i] + a0 * std::fabs(a0) / (2.0 * l.jerk_rad_s3)) >
            l.velocity_rad_s) {
          in.current.acceleration_rad_s2[i] = 0.0;
        }
      }
    }
    JerkLimitedReport report;
    const PlanResult r = plan_jerk_limited(in, traj, &report);
    ASSERT_EQ(r, PlanResult::kOk) << "case " << n << " seed " << seed << ": " << to_string(r);
    ASSERT_TRUE(respects_limits(traj, limits)) << "case " << n << " seed " << seed;
    ASSERT_LT(testing::largest_step(traj), 1e-8) << "case " << n << " seed " << seed;
    const JointState start = traj.start_state();
    const JointState end = traj.end_state();
    double slowest = 0.0;
    for (std::size_t i = 0; i < kJoints; ++i) {
      ASSERT_EQ(start.position_rad[i], in.current.position_rad[i]);
      ASSERT_EQ(start.velocity_rad_s[i], in.current.velocity_rad_s[i]);
      ASSERT_EQ(start.acceleration_rad_s2[i], in.current.acceleration_rad_s2[i]);
      ASSERT_EQ(end.position_rad[i], in.target_position_rad[i]);
      ASSERT_EQ(end.velocity_rad_s[i], in.target_velocity_rad_s[i]);
      ASSERT_EQ(traj.joints[i].end_s, traj.duration_s);
      slowest = std::max(slowest, report.min_duration_s[i]);
    }
    ASSERT_GE(traj.duration_s, slowest - 1e-12);
    if (report.blocked) {
      ++blocked;
    } else {
      ASSERT_NEAR(traj.duration_s, slowest, 1e-9) << "case " << n;
    }
  }
  RecordProperty("blocked", blocked);
}

// No member of the profile family is faster than the chosen minimum: a dense scan of cruise
// velocities (the family is one-parameter) finds nothing shorter.
TEST(JerkLimitedProperty, TheMinimumDurationIsTheFastestOfTheWholeFamily) {
  const std::uint64_t seed = armlab::testing::property_seed();
  const std::uint64_t count = armlab::testing::property_count(10000) / 20 + 1;
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> pos(-3.0, 3.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const JointLimits l = rx200_limits()[0];
  for (std::uint64_t n = 0; n < count; ++n) {
    double v0 = 0.0;
    double a0 = 0.0;
    random_state(rng, l, v0, a0);
    const double pf = pos(rng);
    const double vf = n % 2 ? 0.0 : l.velocity_rad_s * (2.0 * unit(rng) - 1.0);
    detail::JointProblem p;
    p.setup(0.0, v0, a0, pf, vf, {l.velocity_rad_s, l.acceleration_rad_s2, l.jerk_rad_s3});
    const int steps = 4000;
    for (int k = 0; k <= steps; ++k) {
      const double vc = -l.velocity_rad_s + 2.0 * l.velocity_rad_s * k / steps;
      if (vc == 0.0) continue;
      const detail::JointProblem::Eval e = p.eval(vc);
      const double cruise = (pf - e.s) / vc;
      if (cruise < 0.0) continue;
      ASSERT_GE(e.tp + cruise, p.min_duration() - 1e-9)
          << "case " << n << " seed " << seed << ": v0 " << v0 << " a0 " << a0 << " pf " << pf
          << " vf " << vf;
    }
  }
}

}  // namespace
}  // namespace armlab::trajectory
