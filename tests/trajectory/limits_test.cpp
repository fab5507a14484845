#include "armlab/trajectory/limits.hpp"

#include <gtest/gtest.h>

#include "support/property.hpp"
#include "trajectory/fixtures.hpp"

namespace armlab::trajectory {
namespace {

TEST(Limits, TheTestFixtureMatchesTheLimitsInConfigRx200) {
  const kinematics::RobotModel model =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  const JointLimitsArray from_config = limits_of(model);
  const JointLimitsArray fixture = testing::rx200_limits();
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_NEAR(from_config[i].min_rad, fixture[i].min_rad, 1e-12) << i;
    EXPECT_NEAR(from_config[i].max_rad, fixture[i].max_rad, 1e-12) << i;
    EXPECT_EQ(from_config[i].velocity_rad_s, fixture[i].velocity_rad_s) << i;
    EXPECT_EQ(from_config[i].acceleration_rad_s2, fixture[i].acceleration_rad_s2) << i;
    EXPECT_EQ(from_config[i].jerk_rad_s3, fixture[i].jerk_rad_s3) << i;
  }
  EXPECT_TRUE(limits_ok(from_config));
  EXPECT_TRUE(validate(from_config).ok());
}

TEST(Limits, ValidateNamesTheJointTheFieldAndTheValue) {
  JointLimitsArray limits = testing::rx200_limits();
  limits[2].acceleration_rad_s2 = -1.0;
  EXPECT_FALSE(limits_ok(limits));
  const Status s = validate(limits);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("joint 2"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("acceleration_rad_s2"), std::string::npos);
  EXPECT_NE(s.error().message.find("-1"), std::string::npos);
  limits = testing::rx200_limits();
  limits[0].min_rad = 4.0;
  EXPECT_NE(validate(limits).error().message.find("min_rad"), std::string::npos);
}

}  // namespace
}  // namespace armlab::trajectory
