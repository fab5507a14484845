#include "armlab/kinematics/inverse.hpp"

#include <gtest/gtest.h>

#include "armlab/kinematics/forward.hpp"
#include "model_fixture.hpp"

namespace armlab::kinematics {
namespace {

using test::random_joints;
using test::rx200;

// Approach pitch of a pose as IK defines it: below horizontal, pointing away from the waist axis.
double pitch_of(const Transform& T) {
  const Vec3 d = T.linear() * Vec3::UnitX();
  const Vec3 p = T.translation();
  const Vec3 radial = Vec3(p.x(), p.y(), 0).normalized();
  return std::atan2(-d.z(), d.dot(radial));
}

double joint_distance(const JointArray& a, const JointArray& b) {
  double m = 0;
  for (std::size_t i = 0; i < kNumJoints; ++i) m = std::max(m, std::abs(wrap_angle(a[i] - b[i])));
  return m;
}

TEST(InverseKinematics, HomePoseHasTheZeroSolutionForwardElbowUp) {
  const IkSolutions s = solve_ik(rx200(), {Vec3(0.408575, 0, 0.30457), 0.0, 0.0});
  const IkSolution& up = s.solutions[0];
  ASSERT_TRUE(up.valid());
  EXPECT_TRUE(up.forward);
  EXPECT_TRUE(up.elbow_up);
  EXPECT_LT(joint_distance(up.q_rad, {0, 0, 0, 0, 0}), 1e-12);
}

TEST(InverseKinematics, RoundTripRecoversTheJointsAmongTheSolutions) {
  const auto& m = rx200();
  const auto seed = armlab::testing::property_seed();
  std::mt19937_64 rng(seed);
  const auto n = armlab::testing::property_count(10000);
  std::uint64_t tested = 0;
  double worst = 0.0;
  while (tested < n) {
    const JointArray q = random_joints(m, rng);
    const Transform T = fk_pox(m, q);
    const Vec3 p = T.translation();
    // Away from the singular poses: the tool on the waist axis, or the elbow nearly straight.
    const double elbow_bend =
        std::abs(std::sin(q[kElbow] + m.chain.upper_angle_rad - m.chain.fore_angle_rad));
    if (std::hypot(p.x(), p.y()) < 1e-3 || elbow_bend < 1e-3) continue;
    ++tested;
    const bool forward = std::abs(wrap_angle(q[kWaist] - std::atan2(p.y(), p.x()))) < 1e-6;
    const IkTarget target{p, pitch_of(T),
                          forward ? q[kWristRotate] : wrap_angle(q[kWristRotate] - kPi)};
    const IkSolutions sols = solve_ik(m, target);
    double best = 1e9;
    for (const auto& s : sols.solutions) {
      if (s.reachable) best = std::min(best, joint_distance(s.q_rad, q));
    }
    worst = std::max(worst, best);
    ASSERT_LT(best, 1e-9) << "seed " << seed << ", case " << tested;
  }
  RecordProperty("worst_joint_error_rad", std::to_string(worst));
}

TEST(InverseKinematics, EverySolutionLandsOnTheTargetWithTheRequestedApproach) {
  const auto& m = rx200();
  const auto seed = armlab::testing::property_seed() + 7;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(-0.45, 0.45), z(-0.05, 0.45), psi(-kPi / 2, kPi / 2),
      yaw(-kPi, kPi);
  const auto n = armlab::testing::property_count(10000);
  std::uint64_t solutions = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const IkTarget target{Vec3(x(rng), x(rng), z(rng)), psi(rng), yaw(rng)};
    for (const auto& s : solve_ik(m, target).solutions) {
      if (!s.reachable) continue;
      ++solutions;
      const Transform T = fk_pox(m, s.q_rad);
      ASSERT_LT((T.translation() - target.position_m).norm(), 1e-9)
          << "seed " << seed << " case " << k;
      ASSERT_NEAR(wrap_angle(pitch_of(T) - target.psi_rad), 0.0, 1e-9);
      // Forward and backward solutions hold the gripper the same way in space.
      const Transform T_forward =
          fk_pox(m, solve_ik(m, target).solutions[s.elbow_up ? 0 : 1].q_rad);
      if (solve_ik(m, target).solutions[0].reachable) {
        ASSERT_LT((T.linear() - T_forward.linear()).norm(), 1e-9);
      }
    }
  }
  EXPECT_GT(solutions, n);  // most targets in that box have at least two
}

TEST(InverseKinematics, UnreachableTargetIsReportedAsSuch) {
  const IkSolutions s = solve_ik(rx200(), {Vec3(0.8, 0, 0.1), kPi / 2, 0});
  EXPECT_EQ(s.valid_count(), 0);
  for (const auto& sol : s.solutions) EXPECT_FALSE(sol.reachable);
  auto chosen = choose_solution(rx200(), {Vec3(0.8, 0, 0.1), kPi / 2, 0}, s, rx200().home_rad);
  ASSERT_FALSE(chosen.ok());
  EXPECT_NE(chosen.error().message.find("(800.0, 0.0, 100.0) mm"), std::string::npos)
      << chosen.error().message;
  EXPECT_NE(chosen.error().message.find("out of reach"), std::string::npos);
}

TEST(InverseKinematics, ChoiceNamesTheJointThatBlocksEachSolution) {
  // Straight down just in front of the shoulder: reachable, but every solution breaks a limit.
  const IkTarget t{Vec3(0.02, 0, 0.30), kPi / 2, 0};
  const IkSolutions s = solve_ik(rx200(), t);
  auto chosen = choose_solution(rx200(), t, s, rx200().home_rad);
  ASSERT_FALSE(chosen.ok());
  EXPECT_NE(chosen.error().message.find(
                "forward elbow-up: wrist_angle at 147.1 deg is beyond its max 123.0 deg"),
            std::string::npos)
      << chosen.error().message;
  EXPECT_EQ(s.valid_count(), 0);
  for (const auto& sol : s.solutions) EXPECT_TRUE(sol.reachable);
}

TEST(InverseKinematics, ChoicePrefersElbowUpThenTheNearestSolution) {
  const auto& m = rx200();
  const IkTarget t{Vec3(0.25, 0.05, 0.05), kPi / 2, 0.3};
  const IkSolutions s = solve_ik(m, t);
  auto chosen = choose_solution(m, t, s, m.home_rad);
  ASSERT_TRUE(chosen.ok()) << chosen.error().message;
  EXPECT_TRUE(chosen->elbow_up);
  EXPECT_TRUE(chosen->forward);
  EXPECT_NEAR(chosen->q_rad[kWristRotate], 0.3, 1e-12);
}

TEST(SolveReachable, KeepsThePreferredApproachWhenItWorks) {
  auto r = solve_reachable(rx200(), Vec3(0.2, 0.1, 0.02), kPi / 2, 0, rx200().home_rad);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_DOUBLE_EQ(r->psi_rad, kPi / 2);
}

TEST(SolveReachable, TiltsTowardHorizontalAtTheEdgeOfTheBoard) {
  const auto& m = rx200();
  const Vec3 far(0.42, 0.0, 0.02);  // too far for a vertical grasp
  EXPECT_EQ(solve_ik(m, {far, kPi / 2, 0}).valid_count(), 0);
  auto r = solve_reachable(m, far, kPi / 2, 0, m.home_rad);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->psi_rad, kPi / 2);
  EXPECT_GT(r->psi_rad, 0.0);
  EXPECT_TRUE(r->solution.valid());
  EXPECT_LT((fk_pox(m, r->solution.q_rad).translation() - far).norm(), 1e-9);
  // It is the steepest approach that works: one degree steeper does not.
  EXPECT_EQ(solve_ik(m, {far, r->psi_rad + deg_to_rad(1.0), 0}).valid_count(), 0);
}

TEST(SolveReachable, ExplainsWhenNothingReaches) {
  auto r = solve_reachable(rx200(), Vec3(0.9, 0.0, 0.0), kPi / 2, 0, rx200().home_rad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("No approach angle"), std::string::npos);
}

}  // namespace
}  // namespace armlab::kinematics
