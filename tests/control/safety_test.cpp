#include "armlab/control/safety.hpp"

#include <gtest/gtest.h>

#include "armlab/control/telemetry_writer.hpp"
#include "support/property.hpp"

namespace armlab::control {
namespace {

const kinematics::RobotModel& model() {
  static const auto m =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  return m;
}

std::array<kinematics::JointLimits, kNumJoints> limits() {
  std::array<kinematics::JointLimits, kNumJoints> l{};
  for (std::size_t i = 0; i < kNumJoints; ++i) l[i] = model().joints[i].limits;
  return l;
}

struct Fixture {
  SafetyConfig config;
  SafetyMonitor monitor{config, limits()};
  arm::ArmState state;
  JointArray commanded{};
  JointArray commanded_velocity{};
  Violation check(arm::IoResult io = arm::IoResult::kOk, double dt = 0.005, bool following = true) {
    return monitor.check(state, io, commanded, commanded_velocity, dt, following);
  }
};

TEST(SafetyMonitor, AHealthyReadingPasses) {
  Fixture f;
  EXPECT_FALSE(f.check());
}

TEST(SafetyMonitor, PositionBeyondTheLimitPlusMarginNamesJointValueAndLimit) {
  Fixture f;
  f.state.position_rad[2] = model().joints[2].limits.max_rad + 0.03;  // inside the margin
  f.commanded[2] = f.state.position_rad[2];
  EXPECT_FALSE(f.check());
  f.state.position_rad[2] = model().joints[2].limits.max_rad + 0.05;
  f.commanded[2] = f.state.position_rad[2];
  const Violation v = f.check();
  EXPECT_EQ(v.reason, Reason::kJointLimit);
  EXPECT_EQ(v.joint, 2);
  EXPECT_DOUBLE_EQ(v.limit, model().joints[2].limits.max_rad);
}

TEST(SafetyMonitor, FollowingErrorNeedsToLastBeforeItTrips) {
  Fixture f;
  f.commanded[1] = 0.3;  // measured stays at 0: 0.3 rad behind
  for (int i = 0; i < 29; ++i) ASSERT_FALSE(f.check()) << "tick " << i;  // 29 x 5 ms < 150 ms
  const Violation v = f.check();
  EXPECT_EQ(v.reason, Reason::kFollowingError);
  EXPECT_EQ(v.joint, 1);
  EXPECT_NEAR(v.value, 0.3, 1e-12);
}

TEST(SafetyMonitor, AMovingGoalMayBeTrailedByTheServosLag) {
  Fixture f;
  f.commanded[1] = 0.3;
  f.commanded_velocity[1] = 2.0;  // allowed: 0.15 + 0.1 s x 2 rad/s = 0.35 rad
  for (int i = 0; i < 100; ++i) ASSERT_FALSE(f.check()) << "tick " << i;
  f.commanded[1] = 0.4;
  for (int i = 0; i < 29; ++i) ASSERT_FALSE(f.check()) << "tick " << i;
  EXPECT_EQ(f.check().reason, Reason::kFollowingError);
}

TEST(SafetyMonitor, FollowingErrorIsNotJudgedWhileBraking) {
  Fixture f;
  f.commanded[1] = 0.3;
  for (int i = 0; i < 100; ++i)
    ASSERT_FALSE(f.check(arm::IoResult::kOk, 0.005, /*following=*/false));
}

TEST(SafetyMonitor, VelocityAboveTheLimitWithMarginTrips) {
  Fixture f;
  f.state.velocity_rad_s[1] = -1.3;  // shoulder limit 1 rad/s, margin 25 %
  const Violation v = f.check();
  EXPECT_EQ(v.reason, Reason::kVelocityLimit);
  EXPECT_EQ(v.joint, 1);
}

TEST(SafetyMonitor, AlertBitIsAHardwareErrorAtOnce) {
  Fixture f;
  f.state.alert[3] = true;
  const Violation v = f.check();
  EXPECT_EQ(v.reason, Reason::kHardwareError);
  EXPECT_EQ(v.joint, 3);
}

TEST(SafetyMonitor, ConsecutiveBusFailuresTripAndASuccessResetsTheCount) {
  Fixture f;
  f.state.stale[4] = true;
  for (int i = 0; i < 4; ++i) ASSERT_FALSE(f.check(arm::IoResult::kPartial));
  f.state.stale[4] = false;
  EXPECT_FALSE(f.check());  // one good read resets the count
  for (int i = 0; i < 4; ++i) ASSERT_FALSE(f.check(arm::IoResult::kTimeout));
  const Violation v = f.check(arm::IoResult::kTimeout);
  EXPECT_EQ(v.reason, Reason::kBusFailure);
}

TEST(SafetyMonitor, StaleJointsAreNotJudgedOnOldValues) {
  Fixture f;
  f.state.stale[0] = true;
  f.state.position_rad[0] = 100.0;  // garbage that must not be read as a limit violation
  EXPECT_FALSE(f.check(arm::IoResult::kPartial));
}

TEST(SafetyMonitor, GoalsBeyondTheLimitsAreCaught) {
  Fixture f;
  JointArray goal{};
  EXPECT_FALSE(f.monitor.check_goal(goal));
  goal[3] = model().joints[3].limits.min_rad - 0.01;
  EXPECT_EQ(f.monitor.check_goal(goal).reason, Reason::kCommandLimit);
}

TEST(SafetyConfig, ReadsUnitsAndRejectsUnknownPolicies) {
  config::Diagnostics diag;
  auto doc = config::Document::parse("following_error: 10 deg\nfault_policy: torque_of\n",
                                     "armlabd.yaml", diag);
  config::Map m = doc.root();
  const SafetyConfig c = SafetyConfig::read(m);
  EXPECT_NEAR(c.following_error_rad, deg_to_rad(10), 1e-12);
  ASSERT_EQ(diag.size(), 1u);
  EXPECT_NE(diag.items()[0].str().find("did you mean 'torque_off'?"), std::string::npos);
}

TEST(TelemetryWriter, DescribesATransitionForPeople) {
  Transition t;
  t.from = SafetyState::kMoving;
  t.to = SafetyState::kFault;
  t.cause = {Reason::kFollowingError, 2, deg_to_rad(12.5), deg_to_rad(8.6)};
  const std::array<std::string, kNumJoints> names{"waist", "shoulder", "elbow", "wrist_angle",
                                                  "wrist_rotate"};
  EXPECT_EQ(TelemetryWriter::describe(t, names),
            "moving -> fault: following error: joint not where it was commanded (blocked?) (elbow "
            "12.5 deg, limit 8.6 deg)");
}

}  // namespace
}  // namespace armlab::control
