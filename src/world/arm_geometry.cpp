#include "world/arm_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/core/errors.hpp"
#include "armlab/core/units.hpp"

namespace armlab::sim {
namespace {

Vec3 nearest_on_axis(const Vec3& axis, const Vec3& axis_point, const Vec3& p) {
  return axis_point + axis * axis.dot(p - axis_point);
}

// Throws ArmlabError naming the model and the known ones.
ServoModelSpec spec_of(const kinematics::ServoRef& servo) {
  const auto model = dynamixel::model_from_name(servo.model);
  if (!model) {
    throw ArmlabError("sim: servo ID " + std::to_string(servo.id) + " is a '" + servo.model +
                      "', which the simulator does not model (XM430-W350, XL430-W250); fix its "
                      "model in the robot config");
  }
  return model_spec(*model);
}

}  // namespace

double GripperLinkage::finger_from_horn(double t_rad) const {
  const double c = horn_radius_m * std::cos(t_rad);
  return horn_radius_m * std::sin(t_rad) +
         std::sqrt(std::max(0.0, link_length_m * link_length_m - c * c));
}

double GripperLinkage::horn_from_finger(double finger_m) const {
  // From f - r sin t = sqrt(l^2 - r^2 cos^2 t): sin t = (f^2 + r^2 - l^2) / (2 f r).
  const double r = horn_radius_m;
  const double s =
      (finger_m * finger_m + r * r - link_length_m * link_length_m) / (2.0 * finger_m * r);
  return std::asin(std::clamp(s, -1.0, 1.0));
}

double GripperLinkage::dfinger_dhorn(double t_rad) const {
  const double r = horn_radius_m;
  const double c = std::cos(t_rad);
  const double root = std::sqrt(std::max(1e-12, link_length_m * link_length_m - r * r * c * c));
  return r * c + r * r * c * std::sin(t_rad) / root;
}

ArmGeometry make_arm_geometry(const kinematics::RobotModel& robot,
                              const ArmDifferences& differences, const ArmShapes& shapes) {
  ArmGeometry g;
  g.T_world_base = robot.T_world_base;
  g.shapes = shapes;
  g.masses = robot.masses;

  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const auto& screw = robot.pox.screws[j];
    const double norm = screw.w.norm();
    if (norm < 1e-9)
      throw ArmlabError("sim: joint '" + robot.joints[j].name + "' has a zero screw axis");
    g.axis_base[j] = screw.w / norm;
    const Vec3 on_axis = screw.point() / (norm * norm);
    g.point_base_m[j] =
        j == 0 ? on_axis : nearest_on_axis(g.axis_base[j], on_axis, g.point_base_m[j - 1]);
    g.min_rad[j] = robot.joints[j].limits.min_rad;
    g.max_rad[j] = robot.joints[j].limits.max_rad;
    g.joint_names[j] = robot.joints[j].name;
  }
  g.point_base_m[0] += g.axis_base[0] * shapes.waist_height_m;
  g.point_base_m[4] += g.axis_base[4] * shapes.wrist_rotate_offset_m;
  g.tool_point_base_m = (robot.pox.M_base_wrist * robot.T_wrist_tool()).translation();

  // Hidden link length differences: each lengthens one link along its own direction and carries
  // everything beyond it along.
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const Vec3 end = i + 1 < kNumJoints ? g.point_base_m[i + 1] : g.tool_point_base_m;
    const Vec3 link = end - g.point_base_m[i];
    if (link.norm() < 1e-6) {
      std::ostringstream msg;
      msg << "sim: the link after joint '" << robot.joints[i].name
          << "' has no length; check the screw axes and tool_length in the robot config";
      throw ArmlabError(msg.str());
    }
    const Vec3 shift = link.normalized() * differences.link_length_offset_m[i];
    for (std::size_t k = i + 1; k < kNumJoints; ++k) g.point_base_m[k] += shift;
    g.tool_point_base_m += shift;
  }

  g.gripper.horn_radius_m = robot.gripper.horn_radius_m;
  g.gripper.link_length_m = robot.gripper.link_length_m;
  g.gripper.finger_min_m = robot.gripper.finger_min_m;
  g.gripper.finger_max_m = robot.gripper.finger_max_m;
  g.gripper.pad_m = robot.gripper.pad_m;
  if (g.gripper.horn_radius_m <= 0.0 || g.gripper.link_length_m <= g.gripper.horn_radius_m ||
      g.gripper.finger_max_m <= g.gripper.finger_min_m) {
    throw ArmlabError(
        "sim: the gripper linkage needs 0 < horn_radius < link_length and finger_min < finger_max");
  }

  g.armature_kg_m2.fill(0.0);
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const auto& joint = robot.joints[j];
    const double zero = joint.zero_offset_rad + differences.joint_zero_offset_rad[j];
    const auto mount = [&](const kinematics::ServoRef& servo) {
      ServoMount m;
      m.id = servo.id;
      m.joint = static_cast<int>(j);
      m.sign = joint.direction * (servo.reverse ? -1.0 : 1.0);
      m.zero_rad = zero;
      m.backlash_rad = differences.backlash_rad[j];
      m.spec = spec_of(servo);
      g.armature_kg_m2[j] += m.spec.output_inertia_kg_m2;
      g.servos.push_back(m);
    };
    mount(joint.servo);
    if (joint.shadow) mount(*joint.shadow);
  }
  ServoMount grip;
  grip.id = robot.gripper.servo.id;
  grip.sign = robot.gripper.servo.reverse ? -1.0 : 1.0;
  grip.spec = spec_of(robot.gripper.servo);
  g.servos.push_back(grip);
  const double mid =
      g.gripper.dfinger_dhorn(0.5 * (g.gripper.horn_min_rad() + g.gripper.horn_max_rad()));
  g.finger_armature_kg = grip.spec.output_inertia_kg_m2 / (2.0 * mid * mid);
  return g;
}

}  // namespace armlab::sim
