#include "armlab/servo_emulator/servo_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace armlab::sim {
namespace {

constexpr double kVelocityUnit = 0.229 / 60.0 * 4096.0;  // counts/s per Profile Velocity unit
constexpr double kAccelUnit =
    214.577 / 3600.0 * 4096.0;  // counts/s^2 per Profile Acceleration unit
constexpr double kDt = 0.0001;

struct ProfileRun {
  double time_s = 0.0;
  double peak_velocity = 0.0;
  double max_velocity_jump = 0.0;
  double max_position = -1e300;
};

ProfileRun run_to_end(ServoProfile& p, double max_s = 10.0) {
  ProfileRun r;
  double last_v = p.velocity();
  while (p.in_progress() && r.time_s < max_s) {
    p.advance(kDt);
    r.time_s += kDt;
    r.peak_velocity = std::max(r.peak_velocity, std::abs(p.velocity()));
    r.max_position = std::max(r.max_position, p.position());
    r.max_velocity_jump = std::max(r.max_velocity_jump, std::abs(p.velocity() - last_v));
    last_v = p.velocity();
  }
  return r;
}

TEST(ServoProfile, VelocityBasedQuarterTurnTakesTheTrapezoidsTime) {
  ServoProfile p;
  p.hold(2048);
  const double v = 100 * kVelocityUnit;
  const double a = 20 * kAccelUnit;
  p.plan_velocity_based(2048 + 1024, v, a);
  EXPECT_EQ(p.type(), ProfileType::kTrapezoidal);
  // Accelerating for v/a (the e-Manual's 64 * PV / PA ms = 320 ms), cruising for the rest.
  const double expected = 1024.0 / v + v / a;
  EXPECT_NEAR(p.remaining_s(), expected, 1e-9);
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.time_s, expected, 2 * kDt);
  EXPECT_NEAR(r.peak_velocity, v, 1e-6);
  EXPECT_LE(r.max_velocity_jump, a * kDt * 1.0001);
  EXPECT_DOUBLE_EQ(p.position(), 2048 + 1024);
  EXPECT_DOUBLE_EQ(p.velocity(), 0.0);
  EXPECT_NEAR(v / a, 0.064 * 100 / 20, 0.001);
}

TEST(ServoProfile, AShortMoveIsTriangular) {
  ServoProfile p;
  p.hold(1000);
  const double v = 200 * kVelocityUnit;
  const double a = 10 * kAccelUnit;
  p.plan_velocity_based(1000 - 60, v, a);
  EXPECT_EQ(p.type(), ProfileType::kTriangular);
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.time_s, 2.0 * std::sqrt(60.0 / a), 2 * kDt);
  EXPECT_NEAR(r.peak_velocity, std::sqrt(60.0 * a), 1.0);
  EXPECT_LT(r.peak_velocity, v);
  EXPECT_DOUBLE_EQ(p.position(), 940);
}

TEST(ServoProfile, ZeroAccelerationIsRectangular) {
  ServoProfile p;
  p.hold(0);
  const double v = 50 * kVelocityUnit;
  p.plan_velocity_based(500, v, 0.0);
  EXPECT_EQ(p.type(), ProfileType::kRectangular);
  p.advance(kDt);
  EXPECT_DOUBLE_EQ(p.velocity(), v);
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.time_s + kDt, 500.0 / v, 2 * kDt);
}

TEST(ServoProfile, TimeBasedMoveTakesTheGivenTime) {
  ServoProfile p;
  p.hold(2048);
  p.plan_time_based(1024, 1.5, 0.4);
  EXPECT_EQ(p.type(), ProfileType::kTrapezoidal);
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.time_s, 1.5, 2 * kDt);
  EXPECT_NEAR(r.peak_velocity, 1024.0 / (1.5 - 0.4), 1e-6);
  EXPECT_DOUBLE_EQ(p.position(), 1024);
}

TEST(ServoProfile, TimeBasedAccelerationIsClampedToHalfTheMove) {
  ServoProfile p;
  p.hold(0);
  p.plan_time_based(300, 0.6, 0.5);
  EXPECT_EQ(p.type(), ProfileType::kTriangular);
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.time_s, 0.6, 2 * kDt);
  EXPECT_NEAR(r.peak_velocity, 300.0 / 0.3, 1e-6);
}

TEST(ServoProfile, ANewGoalMidMoveReplansWithoutAVelocityJump) {
  ServoProfile p;
  p.hold(0);
  const double v = 150 * kVelocityUnit;
  const double a = 15 * kAccelUnit;
  p.plan_velocity_based(3000, v, a);
  for (int i = 0; i < 2500; ++i) p.advance(kDt);  // 0.25 s: still accelerating
  const double v_before = p.velocity();
  ASSERT_GT(v_before, 0.0);
  p.plan_velocity_based(1500, v, a);
  EXPECT_DOUBLE_EQ(p.velocity(), v_before);
  const ProfileRun r = run_to_end(p);
  EXPECT_LE(r.max_velocity_jump, a * kDt * 1.0001);
  EXPECT_DOUBLE_EQ(p.position(), 1500);
}

TEST(ServoProfile, AGoalBehindTheMotionBrakesThenComesBack) {
  ServoProfile p;
  p.hold(0);
  const double v = 200 * kVelocityUnit;
  const double a = 10 * kAccelUnit;
  p.plan_velocity_based(4000, v, a);
  for (int i = 0; i < 6000; ++i) p.advance(kDt);
  const double here = p.position();
  const double v_before = p.velocity();
  p.plan_velocity_based(here + 10, v, a);  // too close to stop in time: overshoot and return
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.max_position, here + v_before * v_before / (2 * a), 1.0);
  EXPECT_LE(r.max_velocity_jump, a * kDt * 1.0001);
  EXPECT_DOUBLE_EQ(p.position(), here + 10);
}

TEST(ServoProfile, FasterThanTheNewLimitSlowsDownFirst) {
  ServoProfile p;
  p.hold(0);
  const double a = 20 * kAccelUnit;
  p.plan_velocity_based(20000, 300 * kVelocityUnit, a);
  for (int i = 0; i < 10000; ++i) p.advance(kDt);
  ASSERT_NEAR(p.velocity(), 300 * kVelocityUnit, 1e-6);
  p.plan_velocity_based(20000, 100 * kVelocityUnit, a);
  const ProfileRun r = run_to_end(p, 30.0);
  EXPECT_LE(r.max_velocity_jump, a * kDt * 1.0001);
  EXPECT_DOUBLE_EQ(p.position(), 20000);
}

TEST(ServoProfile, VelocityControlRampsAndKeepsGoing) {
  ServoProfile p;
  p.hold(0);
  const double a = 5 * kAccelUnit;
  p.plan_velocity(100 * kVelocityUnit, a);
  EXPECT_TRUE(p.in_progress());
  const ProfileRun r = run_to_end(p);
  EXPECT_NEAR(r.time_s, 100 * kVelocityUnit / a, 2 * kDt);
  p.advance(1.0);
  EXPECT_DOUBLE_EQ(p.velocity(), 100 * kVelocityUnit);
  EXPECT_FALSE(p.in_progress());
}

TEST(ServoProfile, StepGoesStraightToTheGoal) {
  ServoProfile p;
  p.hold(10);
  p.step_to(900);
  EXPECT_EQ(p.type(), ProfileType::kStep);
  EXPECT_FALSE(p.in_progress());
  EXPECT_DOUBLE_EQ(p.position(), 900);
}

}  // namespace
}  // namespace armlab::sim
