#include "armlab/kinematics/robot_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "model_fixture.hpp"

namespace armlab::kinematics {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Loads rx200.yaml with one textual edit and returns the diagnostics.
std::vector<std::string> diagnostics_after_edit(const std::string& from, const std::string& to) {
  std::string text = read_text(armlab::testing::source_path("config/rx200.yaml"));
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "fixture text not found: " << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  config::Diagnostics diag;
  auto doc = config::Document::parse(text, "rx200.yaml", diag);
  config::Map root = doc.root();
  (void)read_robot_model(root);
  std::vector<std::string> out;
  for (const auto& d : diag.items()) out.push_back(d.str());
  return out;
}

TEST(RobotModel, ASleepPoseOutsideTheJointLimitsIsReportedAtTheJoint) {
  const auto errors =
      diagnostics_after_edit("sleep: [0, -1.80, 1.55, 0.8, 0]", "sleep: [0, -1.90, 1.55, 0.8, 0]");
  ASSERT_EQ(errors.size(), 1u) << ::testing::PrintToString(errors);
  const std::string text = read_text(armlab::testing::source_path("config/rx200.yaml"));
  const std::size_t at = text.find("sleep: [0, -1.80");
  const int line = static_cast<int>(std::count(
                       text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n')) +
                   1;
  EXPECT_EQ(
      errors[0],
      "rx200.yaml:" + std::to_string(line) +
          ":14: poses.sleep[1]: shoulder -108.9 deg is below its min -108.0 deg "
          "(joints[1].limits); move the pose inside the limits, or widen them if the arm really "
          "reaches it");
}

TEST(RobotModel, EveryNamedPoseIsCheckedAgainstEveryJointsLimits) {
  const auto errors = diagnostics_after_edit(
      "home: [0, 0, 0, 0, 0]\n  sleep: [0, -1.80, 1.55, 0.8, 0]",
      "home: [0, 0, 100 deg, 0, 0]\n  sleep: [0, -1.80, 1.55, 0.8, 190 deg]");
  ASSERT_EQ(errors.size(), 2u) << ::testing::PrintToString(errors);
  EXPECT_NE(errors[0].find("poses.home[2]: elbow 100.0 deg is above its max 93.0 deg"),
            std::string::npos)
      << errors[0];
  EXPECT_NE(errors[1].find("poses.sleep[4]: wrist_rotate 190.0 deg is above its max 180.0 deg"),
            std::string::npos)
      << errors[1];
}

TEST(RobotModel, TheLookPoseIsCheckedAgainstTheLimitsToo) {
  const auto errors = diagnostics_after_edit("look: [1.5708, -1.80, 1.55, 0.8, 0]",
                                             "look: [1.5708, -2.5, 1.55, 0.8, 0]");
  ASSERT_EQ(errors.size(), 1u) << ::testing::PrintToString(errors);
  EXPECT_NE(errors[0].find("poses.look[1]: shoulder -143.2 deg is below its min -108.0 deg"),
            std::string::npos)
      << errors[0];
}

// Loads rx200.yaml with `line` taken out (it must be there).
RobotModel model_without(const std::string& line) {
  std::string text = read_text(armlab::testing::source_path("config/rx200.yaml"));
  const auto at = text.find(line);
  EXPECT_NE(at, std::string::npos) << "fixture text not found: " << line;
  if (at != std::string::npos) text.erase(at, line.size());
  config::Diagnostics diag;
  auto doc = config::Document::parse(text, "rx200.yaml", diag);
  config::Map root = doc.root();
  RobotModel m = read_robot_model(root);
  EXPECT_TRUE(diag.items().empty());
  return m;
}

TEST(RobotModel, WithoutALookPoseTheCameraLooksFromSleep) {
  const RobotModel without = model_without("  look: [1.5708, -1.80, 1.55, 0.8, 0]\n");
  EXPECT_EQ(without.look_rad, without.sleep_rad);
  const RobotModel shipped = load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  EXPECT_NEAR(shipped.look_rad[kWaist], 1.5708, 1e-12);
}

TEST(RobotModel, ShippedConfigLoadsWithoutDiagnostics) {
  config::Diagnostics diag;
  const RobotModel m = load_robot_model(armlab::testing::source_path("config/rx200.yaml"), diag);
  for (const auto& d : diag.items()) ADD_FAILURE() << d.str();
  EXPECT_EQ(m.joints[kShoulder].servo.id, 2);
  ASSERT_TRUE(m.joints[kShoulder].shadow.has_value());
  EXPECT_EQ(m.joints[kShoulder].shadow->id, 3);
  EXPECT_TRUE(m.joints[kShoulder].shadow->reverse);
  EXPECT_TRUE(m.joints[kElbow].servo.reverse);
  EXPECT_EQ(m.gripper.servo.id, 7);
  EXPECT_NEAR(m.tool_length_m, 0.158575, 1e-12);
  EXPECT_NEAR(m.joints[kShoulder].limits.velocity_rad_s, 1.0, 1e-12);
  EXPECT_NEAR(m.chain.shoulder_z_m, 0.10457, 1e-12);
  EXPECT_NEAR(m.chain.upper_length_m, 0.20615528128088303, 1e-12);
  EXPECT_NEAR(m.sleep_rad[kShoulder], -1.80, 1e-12);
}

TEST(RobotModel, ADhTableThatDisagreesWithPoxIsAConfigErrorAtTheTable) {
  auto errors = diagnostics_after_edit("{a: 0.2, alpha: 0, d: 0,", "{a: 0.21, alpha: 0, d: 0,");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("rx200.yaml:"), std::string::npos);
  EXPECT_NE(errors[0].find("kinematics.dh: the DH table and the PoX model disagree"),
            std::string::npos);
}

TEST(RobotModel, UnknownJointKeyIsSuggested) {
  auto errors = diagnostics_after_edit("    zero_offset: 0 rad\n    limits: {min: -1.8850",
                                       "    zero_ofset: 0 rad\n    limits: {min: -1.8850");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(
                "joints[1].zero_ofset: unknown key 'zero_ofset' (did you mean 'zero_offset'?)"),
            std::string::npos);
}

TEST(RobotModel, DuplicateServoIdsAreRefused) {
  auto errors = diagnostics_after_edit("servo: {id: 4,", "servo: {id: 5,");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("servo ID 5 is used twice"), std::string::npos);
}

TEST(RobotModel, WrongServoModelListsTheKnownOnes) {
  auto errors = diagnostics_after_edit("servo: {id: 4, model: XM430-W350",
                                       "servo: {id: 4, model: XM430-W250");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("joints[2].servo.model: 'XM430-W250' is not one of"), std::string::npos);
}

TEST(RobotModel, InvertedLimitsAreRefused) {
  auto errors = diagnostics_after_edit("limits: {min: -1.8850, max: 1.6232",
                                       "limits: {min: 1.8850, max: 1.6232");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("joints[2].limits: min must be below max"), std::string::npos);
}

TEST(RobotModel, UnitsAreCheckedPerQuantity) {
  auto errors = diagnostics_after_edit("tool_length: 158.575 mm", "tool_length: 158.575 deg");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("tool_length: unit 'deg' does not fit here"), std::string::npos);
}

TEST(RobotModel, NonRx200StructureIsRefusedWithTheReason) {
  auto errors = diagnostics_after_edit("- [0, 1, 0, -0.30457, 0, 0.25]", "- [0, 0, 1, 0, 0, 0]");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("joints 2-4 must turn about +y"), std::string::npos);
}

}  // namespace
}  // namespace armlab::kinematics
