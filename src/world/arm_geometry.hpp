#pragma once
// The simulated arm's physical layout, derived from the robot model (config/rx200.yaml) plus the
// scene's hidden differences: where each joint axis sits at all-zero joints, the tool point, the
// gripper linkage, the link masses and the servo behind each joint. Internal to module world.
//
// A point along a joint axis is not kinematics (any point on the axis gives the same motion); the
// housing offsets below (waist height, wrist-rotate offset) place the links where the real ones
// are (facts/rx200.md's table of axis positions).

#include <array>
#include <optional>
#include <string>

#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/x430_model.hpp"
#include "armlab/world/scene.hpp"

namespace armlab::sim {

using kinematics::kNumJoints;

// One servo on a joint: shaft angle = sign * (true joint angle - zero_rad).
struct ServoMount {
  int id = 0;
  int joint = -1;         // 0..4, or -1 for the gripper
  double sign = 1.0;      // direction and Drive Mode reversal together
  double zero_rad = 0.0;  // the true joint angle where the shaft is at 0 (count 2048)
  double backlash_rad = 0.0;
  ServoModelSpec spec;  // stall torque, no-load speed and rotor inertia of its model
};

struct GripperLinkage {
  double horn_radius_m = 0.0;
  double link_length_m = 0.0;
  double finger_min_m = 0.0;
  double finger_max_m = 0.0;
  double pad_m = 0.0;  // each grip face this far in from the finger's position
  // finger = r sin(t) + sqrt(l^2 - (r cos t)^2), each finger from the centre, t the horn angle.
  double finger_from_horn(double t_rad) const;
  double horn_from_finger(double finger_m) const;
  double dfinger_dhorn(double t_rad) const;
  double horn_min_rad() const { return horn_from_finger(finger_min_m); }
  double horn_max_rad() const { return horn_from_finger(finger_max_m); }
};

// Link shapes (collision and drawing); sizes in m. Not in the robot config: they do not change the
// kinematics, only what the links bump into.
struct ArmShapes {
  double waist_height_m = 0.06566;       // waist housing top above the base plate
  double wrist_rotate_offset_m = 0.065;  // wrist-angle axis to the wrist-rotate housing
  double base_radius_m = 0.05;
  std::array<double, kNumJoints> link_radius_m{0.035, 0.022, 0.02, 0.02, 0.0};
  double palm_length_m = 0.045;
  double palm_half_width_m = 0.03;
  double palm_half_height_m = 0.02;
  double bar_half_thickness_m = 0.006;
  double bar_half_height_m = 0.012;
  double pad_length_m = 0.03;      // along the approach axis
  double pad_thickness_m = 0.008;  // along the closing axis
  double pad_half_height_m = 0.012;
  double tip_past_tool_m = 0.005;  // finger tips reach this far past the tool point
};

struct ArmGeometry {
  Transform T_world_base = Transform::Identity();
  std::array<Vec3, kNumJoints> axis_base{};     // unit axes at all-zero joints
  std::array<Vec3, kNumJoints> point_base_m{};  // where each joint's link starts
  Vec3 tool_point_base_m = Vec3::Zero();
  std::array<double, kNumJoints> min_rad{};
  std::array<double, kNumJoints> max_rad{};
  // The servos' rotors seen through their gears, summed over the servos of each joint.
  std::array<double, kNumJoints> armature_kg_m2{};
  GripperLinkage gripper;
  double finger_armature_kg = 0.0;  // the gripper servo's rotor seen at each finger
  kinematics::LinkMasses masses;
  ArmShapes shapes;
  std::vector<ServoMount> servos;  // every servo, the shadow and the gripper included
  std::array<std::string, kNumJoints> joint_names{};
};

// Throws ArmlabError if a servo model is unknown or the geometry is degenerate.
ArmGeometry make_arm_geometry(const kinematics::RobotModel& robot,
                              const ArmDifferences& differences, const ArmShapes& shapes = {});

}  // namespace armlab::sim
