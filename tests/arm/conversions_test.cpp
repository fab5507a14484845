// Unit conversions, the servo map built from config/rx200.yaml, and the gripper stall check.

#include "armlab/arm/conversions.hpp"

#include <gtest/gtest.h>

#include "armlab/arm/arm.hpp"
#include "armlab/arm/arm_config.hpp"
#include "armlab/core/errors.hpp"
#include "support/property.hpp"

namespace armlab::arm {
namespace {

using namespace std::chrono_literals;

TEST(Conversions, Count2048IsZeroAndATurnIs4096) {
  const JointMapping plain{};
  EXPECT_DOUBLE_EQ(joint_rad_from_counts(plain, 2048), 0.0);
  EXPECT_NEAR(joint_rad_from_counts(plain, 3072), kPi / 2, 1e-12);
  EXPECT_EQ(counts_from_joint_rad(plain, -kPi / 2), 1024);
  EXPECT_EQ(counts_from_joint_rad(plain, kPi), 4096);
}

TEST(Conversions, DirectionAndZeroOffsetApply) {
  const JointMapping m{-1, 0.25};
  EXPECT_NEAR(joint_rad_from_counts(m, 2048), 0.25, 1e-12);
  EXPECT_NEAR(joint_rad_from_counts(m, 3072), 0.25 - kPi / 2, 1e-12);
  EXPECT_EQ(counts_from_joint_rad(m, 0.25 - kPi / 2), 3072);
  EXPECT_NEAR(joint_velocity_from_units(m, 100), -100 * 0.229 * 2 * kPi / 60, 1e-12);
}

TEST(Conversions, RoundTripWithinHalfACount) {
  const JointMapping m{-1, 0.1};
  for (double q = -3.0; q <= 3.0; q += 0.0137) {
    EXPECT_NEAR(joint_rad_from_counts(m, counts_from_joint_rad(m, q)), q, kRadPerCount / 2 + 1e-12);
  }
}

TEST(Conversions, EffortIsTorqueFromCurrentOrLoad) {
  const JointMapping m{};
  // 2.3 A (855 units of 2.69 mA) is the XM430-W350's stall: 4.1 N m.
  EXPECT_NEAR(effort_nm_from_units(dynamixel::Model::kXm430W350, m, 855), 4.1, 0.01);
  // 100 % load on the XL430-W250 is its 1.5 N m stall torque.
  EXPECT_NEAR(effort_nm_from_units(dynamixel::Model::kXl430W250, m, -1000), -1.5, 1e-12);
}

TEST(Conversions, ProfileRegistersRoundUp) {
  EXPECT_EQ(velocity_units_from_rad_s(3.14), 131u);  // the vendor's Velocity Limit, about pi rad/s
  EXPECT_EQ(velocity_units_from_rad_s(0.0), 0u);
  EXPECT_GE(accel_units_from_rad_s2(5.0) * kRadPerS2PerAccelUnit, 5.0);
}

TEST(GripperGeometryTest, TheHornAndLinkFormula) {
  const GripperGeometry g{};  // r 14 mm, l 24 mm
  EXPECT_NEAR(finger_from_servo_rad(g, 0.0), std::sqrt(0.024 * 0.024 - 0.014 * 0.014), 1e-12);
  EXPECT_NEAR(finger_from_servo_rad(g, kPi / 2), 0.038, 1e-12);
  EXPECT_NEAR(finger_from_servo_rad(g, -kPi / 2), 0.010, 1e-12);
  for (double f = 0.015; f <= 0.037; f += 0.001) {
    EXPECT_NEAR(finger_from_servo_rad(g, servo_rad_from_finger(g, f)), f, 1e-9);
  }
  // The derivative matches a finite difference.
  const double t = 0.3;
  const double h = 1e-6;
  EXPECT_NEAR(finger_rate_per_rad(g, t),
              (finger_from_servo_rad(g, t + h) - finger_from_servo_rad(g, t - h)) / (2 * h), 1e-6);
}

class Rx200Config : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
    config_ = arm_config_from(model_);
  }
  kinematics::RobotModel model_;
  ArmConfig config_;
};

TEST_F(Rx200Config, MapsJointsShadowAndGripper) {
  ASSERT_EQ(config_.servos.size(), 7u);
  std::vector<int> order;
  for (const ServoSpec& s : config_.servos) order.push_back(s.id);
  EXPECT_EQ(order, (std::vector<int>{1, 3, 2, 4, 5, 6, 7}));  // shadow before its primary
  const ServoSpec* shadow = config_.servo(3);
  ASSERT_NE(shadow, nullptr);
  EXPECT_EQ(shadow->role, ServoRole::kShadow);
  EXPECT_EQ(shadow->secondary_id, 2);
  EXPECT_TRUE(shadow->reverse);
  EXPECT_EQ(config_.servo(2)->secondary_id, 255);
  EXPECT_TRUE(config_.servo(4)->reverse);
  EXPECT_EQ(config_.servo(1)->model, dynamixel::Model::kXl430W250);
  EXPECT_EQ(config_.servo(4)->model, dynamixel::Model::kXm430W350);
  EXPECT_EQ(config_.return_delay_time, 0);
  EXPECT_EQ(config_.baud, 1'000'000u);
}

TEST_F(Rx200Config, PositionLimitsMatchTheVendorCounts) {
  // facts/rx200.md: shoulder 819..3333, elbow 819..3106, wrist angle 910..3447.
  EXPECT_NEAR(config_.servo(2)->min_position_counts, 819, 1);
  EXPECT_NEAR(config_.servo(2)->max_position_counts, 3333, 1);
  EXPECT_NEAR(config_.servo(4)->min_position_counts, 819, 1);
  EXPECT_NEAR(config_.servo(4)->max_position_counts, 3106, 1);
  EXPECT_NEAR(config_.servo(5)->min_position_counts, 910, 1);
  EXPECT_NEAR(config_.servo(5)->max_position_counts, 3447, 1);
  EXPECT_EQ(config_.servo(1)->min_position_counts, 0);
  EXPECT_EQ(config_.servo(1)->max_position_counts, 4095);
}

TEST_F(Rx200Config, TheGripperIsLimitedToTheFingersRangeAndTheGraspPwm) {
  const ServoSpec* g = config_.servo(7);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->role, ServoRole::kGripper);
  ASSERT_TRUE(g->pwm_limit.has_value());
  EXPECT_EQ(*g->pwm_limit, 250);
  const GripperGeometry& geo = config_.gripper.geometry;
  EXPECT_NEAR(finger_from_servo_rad(geo, servo_rad_from_counts(g->min_position_counts)),
              geo.finger_min_m, 5e-5);
  EXPECT_NEAR(finger_from_servo_rad(geo, servo_rad_from_counts(g->max_position_counts)),
              geo.finger_max_m, 5e-5);
}

TEST_F(Rx200Config, BadServoEntriesAreConfigErrorsNamingTheField) {
  model_.joints[2].servo.model = "XM540-W270";
  model_.joints[4].servo.id = 2;
  try {
    (void)arm_config_from(model_);
    FAIL() << "accepted a bad model";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.diagnostics().size(), 2u);
    EXPECT_EQ(e.diagnostics()[0].key_path, "joints[2].servo.model");
    EXPECT_NE(e.diagnostics()[0].message.find("XM540-W270"), std::string::npos);
    EXPECT_NE(e.diagnostics()[1].message.find("ID 2"), std::string::npos);
  }
}

class Monitor : public ::testing::Test {
 protected:
  GripperConfig config_{};
  GripperMonitor monitor_{config_};
  ArmState state_{};
  ArmCommand command_{};
  TimePoint t_{0};

  GripperStatus at(double finger_m, double velocity_rad_s, Duration dt = 20ms) {
    t_ += dt;
    state_.gripper_position_rad = servo_rad_from_finger(config_.geometry, finger_m);
    state_.gripper_velocity_rad_s = velocity_rad_s;
    return monitor_.update(command_, state_, t_);
  }
};

TEST_F(Monitor, ClosingOnABlockIsHoldingOnlyAfterTheStallTime) {
  command_.gripper_mode = GripperMode::kEffort;
  command_.gripper_effort = 1.0;
  EXPECT_EQ(at(0.037, 0.0), GripperStatus::kMoving);  // just commanded: still at rest
  EXPECT_EQ(at(0.030, -2.0), GripperStatus::kMoving);
  EXPECT_EQ(at(0.020, 0.01), GripperStatus::kMoving);  // stopped on a 40 mm block ...
  EXPECT_EQ(at(0.020, 0.0, 50ms), GripperStatus::kMoving);
  EXPECT_EQ(at(0.020, 0.0, 120ms), GripperStatus::kHolding);  // ... for 0.1 s
  EXPECT_EQ(at(0.020, -1.0), GripperStatus::kMoving);         // slipped
}

TEST_F(Monitor, FingersStoppedOnASmallBlockHoldWhileTheVelocityReadingChatters) {
  command_.gripper_mode = GripperMode::kEffort;
  command_.gripper_effort = 1.0;
  EXPECT_EQ(at(0.037, 0.0), GripperStatus::kMoving);
  EXPECT_EQ(at(0.025, -1.8), GripperStatus::kMoving);
  // On a 25 mm block with pads: the fingers stay within 0.3 mm, the reading swings +-0.24 rad/s.
  const double chatter[] = {0.24, -0.26, 0.14, -0.14, 0.22, -0.05, 0.24};
  GripperStatus status = GripperStatus::kMoving;
  for (int i = 0; i < 12; ++i) status = at(0.0169 + (i % 2) * 0.0003, chatter[i % 7]);
  EXPECT_EQ(status, GripperStatus::kHolding);
  // Plainly moving (faster than ten times the stall speed) is not held, however steady.
  EXPECT_EQ(at(0.0169, -1.0), GripperStatus::kMoving);
}

TEST_F(Monitor, ClosingOnNothingEndsClosed) {
  command_.gripper_mode = GripperMode::kEffort;
  command_.gripper_effort = 0.5;
  EXPECT_EQ(at(0.0152, 0.0, 500ms), GripperStatus::kClosed);
}

TEST_F(Monitor, OpeningAndPositionGoals) {
  command_.gripper_mode = GripperMode::kEffort;
  command_.gripper_effort = -1.0;
  EXPECT_EQ(at(0.0368, 0.0), GripperStatus::kOpen);
  command_.gripper_mode = GripperMode::kPosition;
  command_.gripper_position_rad = servo_rad_from_finger(config_.geometry, 0.025);
  EXPECT_EQ(at(0.030, -1.0), GripperStatus::kMoving);
  EXPECT_EQ(at(0.0252, 0.0), GripperStatus::kAtGoal);
  EXPECT_EQ(at(0.028, 0.0, 300ms), GripperStatus::kBlocked);  // pushed off its goal and stuck
  state_.gripper_stale = true;
  EXPECT_EQ(at(0.028, 0.0), GripperStatus::kUnknown);
  state_.gripper_stale = false;
  command_.gripper_mode = GripperMode::kEffort;
  command_.gripper_effort = 0.0;
  EXPECT_EQ(at(0.028, 0.0), GripperStatus::kIdle);
}

}  // namespace
}  // namespace armlab::arm
