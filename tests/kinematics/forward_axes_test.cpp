#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "armlab/kinematics/forward.hpp"
#include "model_fixture.hpp"

namespace armlab::kinematics {
namespace {

using test::random_joints;
using test::rx200;

// The product of exponentials straight from its definition, with Eigen's angle-axis rotations.
Transform pox_by_definition(const RobotModel& model, const JointArray& q) {
  Transform T = Transform::Identity();
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const Screw& s = model.pox.screws[i];
    const Mat3 R = Eigen::AngleAxisd(q[i], s.w).toRotationMatrix();
    T = T * make_transform(R, (Mat3::Identity() - R) * s.point());
  }
  return T * model.pox.M_base_wrist * translation(Vec3(model.tool_length_m, 0, 0));
}

void expect_same(const Transform& a, const Transform& b, const std::string& what) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-12) << what;
}

// fk_pox takes a shortcut for axes along +-x, +-y, +-z and the general path otherwise: every kind
// must agree with the definition.
TEST(ForwardKinematicsAxes, CoordinateNegatedAndTiltedAxesAllMatchTheDefinition) {
  RobotModel negated = rx200();
  for (Screw& s : negated.pox.screws) {
    s.w = -s.w;
    s.v = -s.v;
  }
  RobotModel tilted = rx200();
  const Vec3 w = Vec3(0.3, 1.0, -0.2).normalized();
  const Vec3 point(0.0, 0.0, 0.10457);
  tilted.pox.screws[1] = {w, -w.cross(point)};
  std::mt19937_64 rng(7);
  for (int n = 0; n < 200; ++n) {
    const JointArray q = random_joints(rx200(), rng);
    expect_same(fk_pox(rx200(), q), pox_by_definition(rx200(), q),
                "rx200 case " + std::to_string(n));
    expect_same(fk_pox(negated, q), pox_by_definition(negated, q),
                "negated case " + std::to_string(n));
    expect_same(fk_pox(tilted, q), pox_by_definition(tilted, q),
                "tilted case " + std::to_string(n));
  }
}

}  // namespace
}  // namespace armlab::kinematics
