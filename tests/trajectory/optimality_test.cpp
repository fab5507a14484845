// The planner's shortest durations against an independent brute-force search (brute_force.hpp) on
// small random cases, in the four families: start at rest or moving, target at rest or moving.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "armlab/trajectory/jerk_limited.hpp"
#include "brute_force.hpp"
#include "support/property.hpp"
#include "trajectory/joint_profile.hpp"
#include "trajectory_check.hpp"

namespace armlab::trajectory {
namespace {

// A moving start the limits allow: braking the acceleration alone stays within |v| <= v_max.
void moving_start(std::mt19937_64& rng, const JointLimits& l, double& v0, double& a0) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (;;) {
    v0 = l.velocity_rad_s * unit(rng);
    a0 = l.acceleration_rad_s2 * unit(rng);
    if (std::fabs(v0 + a0 * std::fabs(a0) / (2.0 * l.jerk_rad_s3)) <= l.velocity_rad_s) return;
  }
}

TEST(JerkLimitedOptimality, EveryShortestDurationIsWithinATenthOfAPercentOfTheBruteForceOptimum) {
  const std::uint64_t seed = armlab::testing::property_seed();
  const std::uint64_t count = armlab::testing::property_count(40);
  std::mt19937_64 rng(seed + 2);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  // Two limit sets: the RX200 waist's, and a slow one where every limit binds at once.
  const std::array<JointLimits, 2> limit_sets = {JointLimits{-20.0, 20.0, 3.14, 5.0, 50.0},
                                                 JointLimits{-20.0, 20.0, 1.0, 2.0, 10.0}};
  int brute_force_worse = 0;
  for (std::uint64_t n = 0; n < count; ++n) {
    const JointLimits& l = limit_sets[n / 4 % 2];
    const bool moving = n % 2 == 1;
    const bool via = n % 4 >= 2;
    JerkLimitedInput in;
    in.limits = testing::rx200_limits();
    in.limits[0] = l;
    double v0 = 0.0;
    double a0 = 0.0;
    if (moving) moving_start(rng, l, v0, a0);
    in.current.velocity_rad_s[0] = v0;
    in.current.acceleration_rad_s2[0] = a0;
    in.target_position_rad[0] = unit(rng);
    if (via) in.target_velocity_rad_s[0] = l.velocity_rad_s * unit(rng);
    Trajectory traj;
    JerkLimitedReport report;
    ASSERT_EQ(plan_jerk_limited(in, traj, &report), PlanResult::kOk)
        << "case " << n << " seed " << seed;
    ASSERT_TRUE(testing::respects_limits(traj, in.limits)) << "case " << n << " seed " << seed;
    const double ours = report.min_duration_s[0];
    testing::BruteForce search(0.0, v0, a0, in.target_position_rad[0], in.target_velocity_rad_s[0],
                               {l.velocity_rad_s, l.acceleration_rad_s2, l.jerk_rad_s3});
    const double best = search.min_duration(1.2 * ours + 0.2);
    std::ostringstream profile;
    for (int k = 0; k < 7; ++k)
      profile << " " << search.best_durations()[k] << "@" << search.best_jerks()[k];
    ASSERT_LE(ours, best * (1.0 + 1e-3))
        << "case " << n << " seed " << seed << ": v0 " << v0 << " a0 " << a0 << " pf "
        << in.target_position_rad[0] << " vf " << in.target_velocity_rad_s[0] << " limits "
        << l.velocity_rad_s << "/" << l.acceleration_rad_s2 << "/" << l.jerk_rad_s3
        << "; brute force:" << profile.str();
    if (best > ours * (1.0 + 1e-3)) ++brute_force_worse;
  }
  // How often the search missed the optimum by more than 0.1 % (the planner's profile is valid, so
  // then the search is what fell short).
  RecordProperty("brute_force_worse", brute_force_worse);
}

// Every duration a joint says it can meet (the synchronisation relies on it) builds into a profile
// of exactly that duration, ending exactly on the target and within the limits: members, dip
// members and blends alike.
TEST(JerkLimitedOptimality, EveryDurationAJointCanMeetBuildsExactlyAndWithinTheLimits) {
  const std::uint64_t seed = armlab::testing::property_seed();
  const std::uint64_t count = armlab::testing::property_count(4000);
  std::mt19937_64 rng(seed + 3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const JointLimits l{-50.0, 50.0, 3.14, 5.0, 50.0};
  JointLimitsArray limits = testing::rx200_limits();
  limits[0] = l;
  int unmet = 0;
  for (std::uint64_t n = 0; n < count; ++n) {
    const bool moving = n % 2 == 1;
    const bool via = n / 2 % 2 == 1;
    double v0 = 0.0;
    double a0 = 0.0;
    if (moving) moving_start(rng, l, v0, a0);
    const double pf = 2.0 * unit(rng);
    const double vf = via ? l.velocity_rad_s * unit(rng) : 0.0;
    detail::JointProblem problem;
    problem.setup(0.0, v0, a0, pf, vf, {l.velocity_rad_s, l.acceleration_rad_s2, l.jerk_rad_s3});
    const double t = problem.min_duration() + 0.75 * (unit(rng) + 1.0);
    if (!problem.can_meet(t)) {
      ++unmet;
      continue;
    }
    std::ostringstream where;
    where.precision(17);
    where << "case " << n << " seed " << seed << ": v0 " << v0 << " a0 " << a0 << " pf " << pf
          << " vf " << vf << " t " << t;
    detail::Profile1 profile;
    ASSERT_TRUE(problem.build(t, profile)) << where.str();
    Trajectory traj;
    traj.kind = ProfileKind::kJerkLimited;
    double p = 0.0;
    double v = v0;
    double a = a0;
    ASSERT_TRUE(detail::append_pieces(profile, 0.0, p, v, a, traj.joints[0]));
    traj.joints[0].end_s = traj.duration_s = t;
    traj.joints[0].end_position_rad = pf;
    traj.joints[0].end_velocity_rad_s = vf;
    ASSERT_NEAR(profile.duration_s, t, 1e-9) << where.str();
    ASSERT_NEAR(p, pf, 1e-8) << where.str();
    ASSERT_NEAR(v, vf, 1e-8) << where.str();
    ASSERT_NEAR(a, 0.0, 1e-8) << where.str();
    ASSERT_TRUE(testing::respects_limits(traj, limits)) << where.str();
  }
  RecordProperty("unmet", unmet);
}

}  // namespace
}  // namespace armlab::trajectory
