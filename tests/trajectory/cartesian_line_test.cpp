#include "armlab/trajectory/cartesian_line.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "armlab/core/units.hpp"
#include "armlab/kinematics/forward.hpp"
#include "support/property.hpp"
#include "trajectory_check.hpp"

namespace armlab::trajectory {
namespace {

using kinematics::RobotModel;

const RobotModel& rx200() {
  static const RobotModel model =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  return model;
}

// Joints putting the tool at p with approach pitch psi (vertical grasp by default).
JointArray pose(const Vec3& p, double psi = kPi / 2) {
  kinematics::IkTarget target;
  target.position_m = p;
  target.psi_rad = psi;
  const auto chosen =
      kinematics::choose_solution(rx200(), target, kinematics::solve_ik(rx200(), target), {});
  EXPECT_TRUE(chosen.ok()) << (chosen.ok() ? "" : chosen.error().message);
  return chosen.ok() ? chosen.value().q_rad : JointArray{};
}

Vec3 tool_point(const JointArray& q) {
  return kinematics::fk_pox(rx200(), q).translation();
}

double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double u = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (a + u * d)).norm();
}

TEST(CartesianLine, AVerticalApproachFollowsTheLineAtHeldOrientationWithinTheJointLimits) {
  CartesianLineInput in;
  in.start_rad = pose({0.25, 0.05, 0.12});
  in.goal_position_m = point_along_tool_axis(rx200(), in.start_rad, 0.05);
  const Vec3 a = tool_point(in.start_rad);
  EXPECT_NEAR(in.goal_position_m.z(), a.z() - 0.05, 1e-9)
      << "a vertical grasp approaches straight down";
  Trajectory traj;
  CartesianLineReport report;
  ASSERT_EQ(plan_cartesian_line(rx200(), in, traj, &report), PlanResult::kOk);
  EXPECT_EQ(traj.kind, ProfileKind::kCartesianLine);
  EXPECT_NEAR(report.length_m, 0.05, 1e-9);
  EXPECT_GE(report.checked_points, 50);
  EXPECT_GE(traj.duration_s, 0.05 / in.limits.speed_m_s);
  EXPECT_DOUBLE_EQ(report.time_scale, 1.0);
  EXPECT_EQ(traj.start_state().position_rad, in.start_rad);
  EXPECT_EQ(traj.start_state().velocity_rad_s, JointArray{});
  EXPECT_LT((tool_point(traj.end_state().position_rad) - in.goal_position_m).norm(), 1e-9);
  EXPECT_TRUE(testing::respects_limits(traj, limits_of(rx200())));
  EXPECT_LT(testing::largest_step(traj, /*accel=*/false), 1e-9);
  // Densely: on the line, moving forward only, pitch held at 90 deg.
  double progress = 0.0;
  JointState s;
  for (double t = 0.0; t <= traj.duration_s; t += 0.002) {
    traj.sample(t, s);
    const Vec3 p = tool_point(s.position_rad);
    ASSERT_LT(distance_to_segment(p, a, in.goal_position_m), in.path_tolerance_m) << "t " << t;
    const double along = (p - a).dot((in.goal_position_m - a).normalized());
    ASSERT_GE(along, progress - 1e-7) << "t " << t;
    progress = along;
    ASSERT_NEAR(s.position_rad[1] + s.position_rad[2] + s.position_rad[3], kPi / 2, 1e-3)
        << "t " << t;
  }
  EXPECT_LT(report.max_path_error_m, 1e-5);
}

TEST(CartesianLine, ARetreatGoesBackUpTheToolAxis) {
  CartesianLineInput in;
  in.start_rad = pose({0.2, -0.1, 0.05});
  in.goal_position_m = point_along_tool_axis(rx200(), in.start_rad, -0.08);
  Trajectory traj;
  ASSERT_EQ(plan_cartesian_line(rx200(), in, traj), PlanResult::kOk);
  EXPECT_NEAR(tool_point(traj.end_state().position_rad).z(), tool_point(in.start_rad).z() + 0.08,
              1e-9);
  EXPECT_TRUE(testing::respects_limits(traj, limits_of(rx200())));
}

TEST(CartesianLine, AFastLineIsSlowedDownUniformlyToTheJointLimits) {
  CartesianLineInput in;
  in.start_rad = pose({0.15, -0.12, 0.1});
  in.goal_position_m = {0.15, 0.12, 0.1};
  in.limits = {1.0, 10.0, 200.0};  // the waist would need about 6 rad/s close to the base
  Trajectory traj;
  CartesianLineReport report;
  ASSERT_EQ(plan_cartesian_line(rx200(), in, traj, &report), PlanResult::kOk);
  EXPECT_GT(report.time_scale, 1.2);
  EXPECT_TRUE(testing::respects_limits(traj, limits_of(rx200())));
  // Some joint actually reaches one of its limits (the slow-down is no larger than needed).
  double worst = 0.0;
  const JointLimitsArray limits = limits_of(rx200());
  JointState s;
  for (double t = 0.0; t <= traj.duration_s; t += 0.0005) {
    traj.sample(t, s);
    for (std::size_t i = 0; i < kJoints; ++i) {
      const JointLimits& l = limits[i];
      worst = std::max({worst, std::fabs(s.velocity_rad_s[i]) / l.velocity_rad_s,
                        std::fabs(s.acceleration_rad_s2[i]) / l.acceleration_rad_s2});
    }
  }
  EXPECT_GT(worst, 0.95);
  EXPECT_LT(report.max_path_error_m, in.path_tolerance_m);
}

TEST(CartesianLine, AnUnreachableLineIsRefusedBeforeAnythingMovesAndSaysWhere) {
  CartesianLineInput in;
  in.start_rad = pose({0.25, 0.0, 0.12});
  in.goal_position_m = {0.75, 0.0, 0.12};
  Trajectory traj;
  traj.kind = ProfileKind::kJerkLimited;  // whatever was there is cleared
  CartesianLineReport report;
  EXPECT_EQ(plan_cartesian_line(rx200(), in, traj, &report), PlanResult::kErrorUnreachable);
  EXPECT_TRUE(traj.empty());
  EXPECT_GT(report.fail_distance_m, 0.05);
  EXPECT_LT(report.fail_distance_m, 0.5);
}

TEST(CartesianLine, ALineIntoAJointLimitIsRefusedNamingTheJoint) {
  // A vertical grasp pulled in towards the base at 25 cm height: the wrist angle runs out of range
  // about 5 cm along (the rest of the line is still reachable).
  CartesianLineInput in;
  in.start_rad = pose({0.15, 0.0, 0.25});
  in.goal_position_m = {0.02, 0.0, 0.25};
  Trajectory traj;
  CartesianLineReport report;
  EXPECT_EQ(plan_cartesian_line(rx200(), in, traj, &report), PlanResult::kErrorPositionLimit);
  EXPECT_EQ(report.fail_joint, static_cast<int>(kinematics::kWristAngle));
  EXPECT_GT(report.fail_distance_m, 0.03);
  EXPECT_LT(report.fail_distance_m, 0.08);
  EXPECT_TRUE(traj.empty());
  // The part of the line before that point plans fine.
  in.goal_position_m = {0.15 - 0.9 * report.fail_distance_m, 0.0, 0.25};
  EXPECT_EQ(plan_cartesian_line(rx200(), in, traj, &report), PlanResult::kOk);
}

TEST(CartesianLine, PassingOverTheWaistAxisIsAJointJump) {
  // Sideways just in front of the waist axis: the waist would have to swing through ~180 deg.
  CartesianLineInput in;
  in.start_rad = pose({0.004, -0.1, 0.15});
  in.goal_position_m = {0.004, 0.1, 0.15};
  Trajectory traj;
  CartesianLineReport report;
  EXPECT_EQ(plan_cartesian_line(rx200(), in, traj, &report), PlanResult::kErrorJointJump);
  EXPECT_NEAR(report.fail_distance_m, 0.1, 0.01);
}

TEST(CartesianLine, BadInputIsNamed) {
  CartesianLineInput in;
  in.start_rad = pose({0.25, 0.0, 0.12});
  in.goal_position_m = tool_point(in.start_rad) + Vec3(0, 0, 0.01);
  in.check_step_m = 0.0;
  Trajectory traj;
  EXPECT_EQ(plan_cartesian_line(rx200(), in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_NE(in.validate().error().message.find("check_step_m"), std::string::npos);
  in.check_step_m = 0.001;
  EXPECT_TRUE(in.validate().ok());
  in.goal_position_m = tool_point(in.start_rad);  // no length
  EXPECT_EQ(plan_cartesian_line(rx200(), in, traj), PlanResult::kErrorInvalidInput);
}

TEST(CartesianLineProperty, RandomApproachesAndRetreatsEitherPlanOnTheLineOrSayWhyNot) {
  const std::uint64_t seed = armlab::testing::property_seed();
  const std::uint64_t count = armlab::testing::property_count(10000) / 50 + 1;
  std::mt19937_64 rng(seed + 3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const JointLimitsArray limits = limits_of(rx200());
  int planned = 0;
  Trajectory traj;
  for (std::uint64_t n = 0; n < count; ++n) {
    // Grasps over the board in front of the arm, vertical or tilted, approached or left along the
    // tool axis by 1 to 10 cm.
    const double r = 0.12 + 0.2 * unit(rng);
    const double heading = (unit(rng) - 0.5) * 2.0;
    const Vec3 p(r * std::cos(heading), r * std::sin(heading), 0.02 + 0.15 * unit(rng));
    kinematics::IkTarget target;
    target.position_m = p;
    target.psi_rad = kPi / 2 - 0.6 * unit(rng);
    const auto chosen =
        kinematics::choose_solution(rx200(), target, kinematics::solve_ik(rx200(), target), {});
    if (!chosen.ok()) continue;
    CartesianLineInput in;
    in.start_rad = chosen.value().q_rad;
    in.goal_position_m = point_along_tool_axis(
        rx200(), in.start_rad, (unit(rng) < 0.5 ? -1 : 1) * (0.01 + 0.09 * unit(rng)));
    CartesianLineReport report;
    const PlanResult result = plan_cartesian_line(rx200(), in, traj, &report);
    if (result != PlanResult::kOk) {
      ASSERT_TRUE(result == PlanResult::kErrorUnreachable ||
                  result == PlanResult::kErrorPositionLimit ||
                  result == PlanResult::kErrorJointJump)
          << "case " << n << " seed " << seed << ": " << to_string(result);
      ASSERT_GT(report.fail_distance_m, 0.0) << "case " << n;
      ASSERT_TRUE(traj.empty());
      continue;
    }
    ++planned;
    ASSERT_TRUE(testing::respects_limits(traj, limits)) << "case " << n << " seed " << seed;
    ASSERT_LE(report.max_path_error_m, in.path_tolerance_m) << "case " << n;
    ASSERT_LT((tool_point(traj.end_state().position_rad) - in.goal_position_m).norm(), 1e-9)
        << "case " << n;
  }
  EXPECT_GT(planned, static_cast<int>(count) / 2) << "most approaches over the board should plan";
}

}  // namespace
}  // namespace armlab::trajectory
