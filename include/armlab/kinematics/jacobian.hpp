#pragma once
// Space Jacobian: column i is joint i's screw axis carried to the current configuration, so that
// the spatial twist [w; v] = J(q) qdot. Realtime-safe.

#include <Eigen/Core>

#include "armlab/kinematics/robot_model.hpp"

namespace armlab::kinematics {

using Jacobian = Eigen::Matrix<double, 6, static_cast<int>(kNumJoints)>;

Jacobian space_jacobian(const RobotModel& model, const JointArray& q_rad);

// Linear velocity (m/s, base frame) of the tool point for joint rates qdot.
Vec3 tool_point_velocity(const RobotModel& model, const JointArray& q_rad,
                         const JointArray& qdot_rad_s);

}  // namespace armlab::kinematics
