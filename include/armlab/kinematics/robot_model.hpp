#pragma once
// The arm as config/rx200.yaml describes it: joints and their servos, limits, gripper geometry,
// tool length, the kinematic model in product-of-exponentials and DH form, and where the base sits
// on the board. Loaded and validated once at start-up; a plain value afterwards.

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

#include "armlab/core/config.hpp"
#include "armlab/core/frames.hpp"

namespace armlab::kinematics {

inline constexpr std::size_t kNumJoints = 5;
using JointArray = std::array<double, kNumJoints>;

enum JointIndex : std::size_t {
  kWaist = 0,
  kShoulder = 1,
  kElbow = 2,
  kWristAngle = 3,
  kWristRotate = 4
};

struct JointLimits {
  double min_rad = 0.0;
  double max_rad = 0.0;
  double velocity_rad_s = 0.0;
  double acceleration_rad_s2 = 0.0;
  double jerk_rad_s3 = 0.0;
};

struct ServoRef {
  int id = 0;
  std::string model;     // "XM430-W350" or "XL430-W250"
  bool reverse = false;  // Drive Mode bit 0
};

struct JointSpec {
  std::string name;
  ServoRef servo;
  std::optional<ServoRef> shadow;  // a second servo on the same joint (Secondary ID = servo.id)
  int direction = 1;               // joint angle = direction * servo angle + zero_offset_rad
  double zero_offset_rad = 0.0;
  JointLimits limits;
};

struct GripperSpec {
  ServoRef servo;
  double horn_radius_m = 0.0;
  double link_length_m = 0.0;
  double finger_min_m = 0.0;  // each finger from the centre
  double finger_max_m = 0.0;
  // Each finger's grip face stands this far in from the finger's position: the pads a lab fits
  // (bare fingers close to 30 mm, less than the lab's 25 mm small blocks).
  double pad_m = 0.0;
  int grasp_pwm = 0;  // of 885
  double stall_velocity_rad_s = 0.0;
};

// Space-frame screw axis [w; v], v = -w x q for a point q on the axis.
struct Screw {
  Vec3 w = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  // The point of the axis nearest the origin.
  Vec3 point() const { return w.cross(v); }
};

struct PoxModel {
  Transform M_base_wrist = Transform::Identity();  // wrist frame at all-zero joints
  std::array<Screw, kNumJoints> screws{};
};

struct DhRow {
  double a_m = 0.0;
  double alpha_rad = 0.0;
  double d_m = 0.0;
  double theta_offset_rad = 0.0;  // theta_i = q_i + theta_offset_rad
};

struct DhModel {
  std::array<DhRow, kNumJoints> rows{};
  Transform T_dh_wrist = Transform::Identity();
};

struct BusSpec {
  int baud = 1000000;
  double return_delay_s = 0.0;
};

struct LinkMasses {
  double base_kg = 0, shoulder_kg = 0, upper_arm_kg = 0, forearm_kg = 0, wrist_kg = 0,
         gripper_kg = 0, gripper_bar_kg = 0, finger_kg = 0;
};

// Planar geometry of the shoulder-elbow-wrist chain in the arm's vertical plane, derived from the
// PoX axes; the analytic IK works on it. r is along the arm's forward direction, z up.
struct PlanarChain {
  double shoulder_z_m = 0.0;
  double upper_length_m = 0.0;   // shoulder axis to elbow axis
  double upper_angle_rad = 0.0;  // its angle above horizontal at zero joints
  double fore_length_m = 0.0;    // elbow axis to wrist-angle axis
  double fore_angle_rad = 0.0;   // its angle above horizontal at zero joints
};

struct RobotModel {
  std::string name;
  BusSpec bus;
  std::array<JointSpec, kNumJoints> joints{};
  GripperSpec gripper;
  double tool_length_m = 0.0;  // wrist-angle axis to the tool point
  PoxModel pox;
  DhModel dh;
  PlanarChain chain;
  Transform T_world_base = Transform::Identity();
  JointArray home_rad{};
  JointArray sleep_rad{};
  // A second pose the camera looks at the board from (poses.look; sleep when not given): the
  // arm hides other parts of the board there than at sleep.
  JointArray look_rad{};
  LinkMasses masses;

  Transform T_wrist_tool() const { return translation(Vec3(tool_length_m, 0.0, 0.0)); }
  // Whether q is inside every joint's [min, max].
  bool within_limits(const JointArray& q_rad) const;
  // The joints' names, base to tip (for logs, telemetry headers and messages).
  std::array<std::string, kNumJoints> joint_names() const;
};

// Reads a robot model from an rx200.yaml-shaped mapping, adding a diagnostic for every problem
// (including PoX and DH that disagree, and geometry the analytic IK cannot solve).
RobotModel read_robot_model(config::Map& root);
// Loads a file; problems go to `diagnostics`.
RobotModel load_robot_model(const std::filesystem::path& path, config::Diagnostics& diagnostics);
// Loads a file; throws ConfigError listing every problem.
RobotModel load_robot_model(const std::filesystem::path& path);

}  // namespace armlab::kinematics
