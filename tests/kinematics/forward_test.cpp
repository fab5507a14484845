#include "armlab/kinematics/forward.hpp"

#include <gtest/gtest.h>

#include "armlab/kinematics/jacobian.hpp"
#include "model_fixture.hpp"

namespace armlab::kinematics {
namespace {

using test::random_joints;
using test::rx200;

void expect_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR((a - b).norm(), 0.0, tol)
      << "got " << a.transpose() << ", expected " << b.transpose();
}

TEST(ForwardKinematics, VendorHomePose) {
  const Transform T = fk_pox(rx200(), {0, 0, 0, 0, 0});
  expect_near(T.translation(), Vec3(0.408575, 0, 0.30457), 1e-12);
  EXPECT_TRUE(T.linear().isIdentity(1e-12));
  expect_near(fk_dh(rx200(), {0, 0, 0, 0, 0}).translation(), Vec3(0.408575, 0, 0.30457), 1e-12);
}

// Poses worked out by hand from the axis table in facts/rx200.md.
TEST(ForwardKinematics, WaistQuarterTurnPointsTheArmAlongY) {
  const Transform T = fk_pox(rx200(), {kPi / 2, 0, 0, 0, 0});
  expect_near(T.translation(), Vec3(0, 0.408575, 0.30457), 1e-12);
  expect_near(T.linear() * Vec3::UnitX(), Vec3::UnitY(), 1e-12);
}

TEST(ForwardKinematics, ShoulderQuarterTurnTipsTheArmForwardAndDown) {
  // Everything beyond the shoulder turns 90 deg about the shoulder axis (0, 0, 0.10457):
  // the tool, 0.408575 forward and 0.2 up from it, ends 0.2 forward and 0.408575 down.
  const Transform T = fk_pox(rx200(), {0, kPi / 2, 0, 0, 0});
  expect_near(T.translation(), Vec3(0.2, 0, 0.10457 - 0.408575), 1e-12);
  expect_near(T.linear() * Vec3::UnitX(), -Vec3::UnitZ(), 1e-12);
}

TEST(ForwardKinematics, ElbowRaisedQuarterTurnPointsTheForearmUp) {
  // Elbow axis at (0.05, 0, 0.30457); the tool is 0.358575 beyond it.
  const Transform T = fk_pox(rx200(), {0, 0, -kPi / 2, 0, 0});
  expect_near(T.translation(), Vec3(0.05, 0, 0.30457 + 0.358575), 1e-12);
  expect_near(T.linear() * Vec3::UnitX(), Vec3::UnitZ(), 1e-12);
}

TEST(ForwardKinematics, WristRotateSpinsAboutTheToolAxisOnly) {
  const Transform T = fk_pox(rx200(), {0, 0, 0, 0, kPi / 2});
  expect_near(T.translation(), Vec3(0.408575, 0, 0.30457), 1e-12);
  expect_near(T.linear() * Vec3::UnitY(), Vec3::UnitZ(), 1e-12);
}

TEST(ForwardKinematics, PoxAndDhDescribeTheSameArm) {
  const auto& m = rx200();
  std::mt19937_64 rng(armlab::testing::property_seed());
  const auto n = armlab::testing::property_count(10000);
  double worst_p = 0, worst_r = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const JointArray q = random_joints(m, rng);
    const Transform a = fk_pox(m, q), b = fk_dh(m, q);
    worst_p = std::max(worst_p, (a.translation() - b.translation()).norm());
    worst_r = std::max(worst_r, Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle());
  }
  EXPECT_LT(worst_p, 1e-9) << "seed " << armlab::testing::property_seed();
  EXPECT_LT(worst_r, 1e-9) << "seed " << armlab::testing::property_seed();
}

TEST(ForwardKinematics, JointFramesOfBothFormsLieOnTheSameAxes) {
  const auto& m = rx200();
  std::mt19937_64 rng(armlab::testing::property_seed() + 1);
  for (int k = 0; k < 1000; ++k) {
    const JointArray q = random_joints(m, rng);
    const FkFrames pox = fk_pox_frames(m, q), dh = fk_dh_frames(m, q);
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      // PoX joint frames keep the base orientation at zero, so the axis is R w; DH's axis is its z.
      const Vec3 axis = pox.T_base_joint[i].linear() * m.pox.screws[i].w;
      const Vec3 dh_axis = dh.T_base_joint[i].linear() * Vec3::UnitZ();
      ASSERT_LT((axis - dh_axis).norm(), 1e-9) << "joint " << i;
      const Vec3 offset = dh.T_base_joint[i].translation() - pox.T_base_joint[i].translation();
      ASSERT_LT(offset.cross(axis).norm(), 1e-9) << "joint " << i << ": DH origin off the PoX axis";
    }
    ASSERT_LT((pox.T_base_tool.translation() - fk_pox(m, q).translation()).norm(), 1e-12);
    ASSERT_LT((dh.T_base_wrist.translation() - pox.T_base_wrist.translation()).norm(), 1e-9);
  }
}

TEST(Jacobian, MatchesFiniteDifferencesOfForwardKinematics) {
  const auto& m = rx200();
  std::mt19937_64 rng(armlab::testing::property_seed() + 2);
  constexpr double kStep_rad = 1e-6;
  for (int k = 0; k < 200; ++k) {
    const JointArray q = random_joints(m, rng);
    const Jacobian J = space_jacobian(m, q);
    const Transform T = fk_pox(m, q);
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      JointArray qp = q, qm = q;
      qp[i] += kStep_rad;
      qm[i] -= kStep_rad;
      const Transform Tp = fk_pox(m, qp), Tm = fk_pox(m, qm);
      const Mat3 dR = (Tp.linear() - Tm.linear()) / (2 * kStep_rad);
      const Mat3 W = dR * T.linear().transpose();  // [w]
      const Vec3 w(W(2, 1), W(0, 2), W(1, 0));
      const Vec3 pdot = (Tp.translation() - Tm.translation()) / (2 * kStep_rad);
      const Vec3 v = pdot - w.cross(T.translation());  // spatial linear part
      ASSERT_LT((J.col(static_cast<int>(i)).head<3>() - w).norm(), 1e-7);
      ASSERT_LT((J.col(static_cast<int>(i)).tail<3>() - v).norm(), 1e-7);
    }
  }
}

TEST(Jacobian, ToolPointVelocityMatchesFiniteDifferences) {
  const auto& m = rx200();
  const JointArray q{0.3, -0.2, 0.5, 0.9, 0.1}, qdot{0.5, -1.0, 0.7, 0.2, 2.0};
  constexpr double kStep_s = 1e-6;
  JointArray qp = q, qm = q;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    qp[i] += kStep_s * qdot[i];
    qm[i] -= kStep_s * qdot[i];
  }
  const Vec3 expected = (fk_pox(m, qp).translation() - fk_pox(m, qm).translation()) / (2 * kStep_s);
  EXPECT_LT((tool_point_velocity(m, q, qdot) - expected).norm(), 1e-7);
}

}  // namespace
}  // namespace armlab::kinematics
