#include "armlab/trajectory/waypoints.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "armlab/trajectory/jerk_limited.hpp"
#include "support/property.hpp"
#include "trajectory/fixtures.hpp"
#include "trajectory_check.hpp"

namespace armlab::trajectory {
namespace {

void expect_passes_each_waypoint(const WaypointInput& in, const Trajectory& traj,
                                 const WaypointReport& report) {
  ASSERT_EQ(report.count, in.count);
  for (int k = 0; k < in.count; ++k) {
    JointState s;
    traj.sample(report.arrival_s[k], s);
    for (std::size_t i = 0; i < kJoints; ++i) {
      EXPECT_NEAR(s.position_rad[i], in.waypoints_rad[k][i], 1e-9)
          << "waypoint " << k << " joint " << i;
      EXPECT_NEAR(s.velocity_rad_s[i], report.via_velocity_rad_s[k][i], 1e-9)
          << "waypoint " << k << " joint " << i;
    }
  }
  const JointState end = traj.end_state();
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(end.position_rad[i], in.waypoints_rad[in.count - 1][i]);
    EXPECT_EQ(end.velocity_rad_s[i], 0.0);
  }
  EXPECT_DOUBLE_EQ(traj.duration_s, report.arrival_s[in.count - 1]);
}

TEST(Waypoints, SeedTableIIIRunsWithTheSeedProfileStoppingAtEachWaypoint) {
  const WaypointInput in = testing::seed_table_iii(Profile::kSeed, testing::rx200_limits());
  Trajectory traj;
  WaypointReport report;
  ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk);
  EXPECT_EQ(traj.kind, ProfileKind::kWaypoints);
  expect_passes_each_waypoint(in, traj, report);
  for (int k = 0; k < in.count; ++k) EXPECT_EQ(report.via_velocity_rad_s[k], JointArray{});
  EXPECT_TRUE(testing::respects_limits(traj, in.limits, {}, /*check_jerk=*/false));
  EXPECT_LT(testing::largest_step(traj, /*accel=*/false), 1e-9);
}

TEST(Waypoints, SeedTableIIIRunsWithTheJerkLimitedProfileWithoutStoppingWhereItCan) {
  const WaypointInput in = testing::seed_table_iii(Profile::kJerkLimited, testing::rx200_limits());
  Trajectory traj;
  WaypointReport report;
  ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk);
  expect_passes_each_waypoint(in, traj, report);
  EXPECT_TRUE(testing::respects_limits(traj, in.limits));
  EXPECT_LT(testing::largest_step(traj), 1e-8);
  // The waist keeps going up from waypoint 1 to 4 (-pi/4 -> 0 -> pi/8 -> pi/4): it passes
  // waypoints 2 and 3 without stopping, and stops at 4 where it turns.
  EXPECT_GT(report.via_velocity_rad_s[1][0], 0.1);
  EXPECT_GT(report.via_velocity_rad_s[2][0], 0.1);
  EXPECT_EQ(report.via_velocity_rad_s[3][0], 0.0);
  // The shoulder turns at every waypoint of the table: it stops each time.
  for (int k = 0; k < in.count; ++k) EXPECT_EQ(report.via_velocity_rad_s[k][1], 0.0);

  // Each leg of Table III is timed by a joint that turns at its end (shoulder, wrist angle or
  // wrist rotate), so passing through cannot shorten it; it must not lengthen it either.
  WaypointInput stops = in;
  stops.stop_at_each = true;
  Trajectory stopping;
  ASSERT_EQ(plan_waypoints(stops, stopping), PlanResult::kOk);
  EXPECT_LE(traj.duration_s, stopping.duration_s + 1e-9);
}

TEST(Waypoints, AStraightRunOfWaypointsIsPassedAtSpeed) {
  WaypointInput in;
  in.limits = testing::rx200_limits();
  in.count = 4;
  for (int k = 0; k < in.count; ++k)
    in.waypoints_rad[k] = {0.5 * (k + 1), 0.0, 0.2 * (k + 1), 0, 0};
  Trajectory traj;
  WaypointReport report;
  ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk);
  expect_passes_each_waypoint(in, traj, report);
  for (int k = 0; k + 1 < in.count; ++k) {
    EXPECT_GT(report.via_velocity_rad_s[k][0], 0.8) << k;
    EXPECT_GT(report.via_velocity_rad_s[k][2], 0.3) << k;
  }
  EXPECT_TRUE(testing::respects_limits(traj, in.limits));
  // One jerk-limited move straight to the end is the lower bound; stopping at each the upper one.
  JerkLimitedInput direct;
  direct.limits = in.limits;
  direct.target_position_rad = in.waypoints_rad[3];
  Trajectory one;
  ASSERT_EQ(plan_jerk_limited(direct, one), PlanResult::kOk);
  EXPECT_GE(traj.duration_s, one.duration_s - 1e-9);
  WaypointInput stops = in;
  stops.stop_at_each = true;
  Trajectory stopping;
  ASSERT_EQ(plan_waypoints(stops, stopping), PlanResult::kOk);
  EXPECT_LT(traj.duration_s, 0.8 * stopping.duration_s);
}

TEST(Waypoints, AGivenViaVelocityThatWouldCrossAPositionLimitBecomesAStop) {
  // The shoulder runs up to 1.95 rad (limit 1.9722) and then a little further: passing 1.95 at
  // 0.9 rad/s would carry it over the limit, so it stops there instead.
  WaypointInput in;
  in.limits = testing::rx200_limits();
  in.count = 2;
  in.waypoints_rad[0] = {0, 1.95, 0, 0, 0};
  in.waypoints_rad[1] = {0, 1.97, 0, 0, 0};
  in.given_via_velocities = true;
  in.via_velocity_rad_s[0] = {0, 0.9, 0, 0, 0};
  Trajectory traj;
  WaypointReport report;
  ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk);
  EXPECT_EQ(report.limit_stops, 1);
  EXPECT_EQ(report.via_velocity_rad_s[0][1], 0.0);
  EXPECT_TRUE(testing::respects_limits(traj, in.limits));
  expect_passes_each_waypoint(in, traj, report);
  // A via velocity the limits allow is kept.
  in.waypoints_rad[1] = {0, 1.95, 0.5, 0, 0};
  in.waypoints_rad[0] = {0, 1.5, 0.25, 0, 0};
  in.via_velocity_rad_s[0] = {0, 0.0, 0.3, 0, 0};
  ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk);
  EXPECT_EQ(report.limit_stops, 0);
  EXPECT_EQ(report.via_velocity_rad_s[0][2], 0.3);
  expect_passes_each_waypoint(in, traj, report);
}

TEST(Waypoints, StartsFromAMovingStateContinuously) {
  WaypointInput in = testing::seed_table_iii(Profile::kJerkLimited, testing::rx200_limits());
  in.start.position_rad = {0.1, 0.1, 0.1, 0.1, 0.1};
  in.start.velocity_rad_s = {0.5, -0.2, 0.3, 0.0, -1.0};
  in.start.acceleration_rad_s2 = {1.0, 0.0, -2.0, 0.0, 0.0};
  Trajectory traj;
  WaypointReport report;
  ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk);
  const JointState s = traj.start_state();
  EXPECT_EQ(s.velocity_rad_s, in.start.velocity_rad_s);
  EXPECT_EQ(s.acceleration_rad_s2, in.start.acceleration_rad_s2);
  expect_passes_each_waypoint(in, traj, report);
  EXPECT_LT(testing::largest_step(traj), 1e-8);
  in.profile = Profile::kSeed;
  EXPECT_EQ(plan_waypoints(in, traj), PlanResult::kErrorNotAtRest);
}

TEST(Waypoints, BadInputNamesTheProblem) {
  WaypointInput in = testing::seed_table_iii(Profile::kJerkLimited, testing::rx200_limits());
  in.count = 0;
  Trajectory traj;
  EXPECT_EQ(plan_waypoints(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_NE(in.validate().error().message.find("count"), std::string::npos);
  in.count = 5;
  in.waypoints_rad[2][1] = -2.5;
  EXPECT_EQ(plan_waypoints(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_NE(in.validate().error().message.find("waypoint"), std::string::npos)
      << in.validate().error().message;
  EXPECT_TRUE(traj.empty());
}

TEST(WaypointsProperty, RandomSequencesInsideTheRX200LimitsAlwaysPlanWithinThem) {
  const std::uint64_t seed = armlab::testing::property_seed();
  const std::uint64_t count = armlab::testing::property_count(10000) / 20 + 1;
  std::mt19937_64 rng(seed + 2);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const JointLimitsArray limits = testing::rx200_limits();
  Trajectory traj;
  for (std::uint64_t n = 0; n < count; ++n) {
    WaypointInput in;
    in.limits = limits;
    in.count = 1 + static_cast<int>(unit(rng) * kMaxWaypoints);
    in.count = std::min(in.count, kMaxWaypoints);
    for (int k = 0; k < in.count; ++k) {
      for (std::size_t i = 0; i < kJoints; ++i) {
        // Half the sequences run near the limits, where passing through is refused most.
        const double u =
            n % 2 ? unit(rng) : (unit(rng) < 0.5 ? 0.02 * unit(rng) : 1.0 - 0.02 * unit(rng));
        in.waypoints_rad[k][i] = limits[i].min_rad + u * (limits[i].max_rad - limits[i].min_rad);
      }
    }
    WaypointReport report;
    ASSERT_EQ(plan_waypoints(in, traj, &report), PlanResult::kOk)
        << "case " << n << " seed " << seed;
    ASSERT_TRUE(testing::respects_limits(traj, limits)) << "case " << n << " seed " << seed;
    ASSERT_LT(testing::largest_step(traj), 1e-8) << "case " << n << " seed " << seed;
    expect_passes_each_waypoint(in, traj, report);
    if (::testing::Test::HasFailure()) FAIL() << "case " << n << " seed " << seed;
  }
}

}  // namespace
}  // namespace armlab::trajectory
