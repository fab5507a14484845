#include "armlab/kinematics/jacobian.hpp"

#include "armlab/kinematics/forward.hpp"
#include "rigid.hpp"

namespace armlab::kinematics {

Jacobian space_jacobian(const RobotModel& model, const JointArray& q_rad) {
  Jacobian J;
  detail::Rigid T;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const Screw& s = model.pox.screws[i];
    // The adjoint of the motion so far carries screw i to the current configuration.
    const Vec3 w = T.R * s.w;
    J.col(static_cast<int>(i)) << w, T.p.cross(w) + T.R * s.v;
    T.then_screw(s, q_rad[i]);
  }
  return J;
}

Vec3 tool_point_velocity(const RobotModel& model, const JointArray& q_rad,
                         const JointArray& qdot_rad_s) {
  const Jacobian J = space_jacobian(model, q_rad);
  const Eigen::Matrix<double, 6, 1> twist =
      J * Eigen::Map<const Eigen::Matrix<double, 5, 1>>(qdot_rad_s.data());
  const Vec3 p = fk_pox(model, q_rad).translation();
  // A spatial twist moves the point p at v + w x p.
  return twist.tail<3>() + twist.head<3>().cross(p);
}

}  // namespace armlab::kinematics
