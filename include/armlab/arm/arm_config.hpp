#pragma once
// The arm's servos as the hardware layer needs them, taken from the RobotModel
// (config/rx200.yaml): which ID drives which joint, the shoulder's shadow, models, directions,
// offsets, limits, and the gripper. A plain value, built and validated once at start-up.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armlab/arm/conversions.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::arm {

using kinematics::JointArray;
using kinematics::kNumJoints;

enum class ServoRole : std::uint8_t { kJoint, kShadow, kGripper };

// One servo on the bus.
struct ServoSpec {
  std::string name;  // "elbow", "shoulder shadow", "gripper"
  ServoRole role = ServoRole::kJoint;
  int joint = -1;  // joint index for joint and shadow servos
  std::uint8_t id = 0;
  dynamixel::Model model = dynamixel::Model::kXm430W350;
  bool reverse = false;             // Drive Mode bit 0
  std::uint8_t secondary_id = 255;  // the primary's ID for a shadow, else 255 (off)
  dynamixel::OperatingMode mode = dynamixel::OperatingMode::kPosition;
  std::int32_t min_position_counts = 0;  // Min/Max Position Limit registers
  std::int32_t max_position_counts = 4095;
  std::uint32_t profile_velocity = 0;  // registers (0.229 rpm, 214.577 rev/min^2)
  std::uint32_t profile_acceleration = 0;
  std::optional<std::uint16_t> pwm_limit;  // PWM Limit register, when it must be set
};

struct JointConfig {
  std::string name;
  std::uint8_t id = 0;  // the primary servo; goals go here (a shadow follows by Secondary ID)
  dynamixel::Model model = dynamixel::Model::kXm430W350;
  JointMapping mapping;
  double min_rad = 0.0;
  double max_rad = 0.0;
};

struct GripperConfig {
  std::uint8_t id = 0;
  dynamixel::Model model = dynamixel::Model::kXl430W250;
  GripperGeometry geometry;
  std::uint16_t grasp_pwm = 250;       // of 885: the most the gripper ever pushes with
  double stall_velocity_rad_s = 0.05;  // slower than this while closing = stopped
  double stall_time_s = 0.1;           // for this long = stalled
};

// The gripper's linkage as the robot model describes it.
GripperGeometry gripper_geometry(const kinematics::GripperSpec& spec);

struct ArmConfig {
  std::array<JointConfig, kNumJoints> joints{};
  GripperConfig gripper;
  // Every servo in the order the start-up enables torque: base to tip, a shadow before its
  // primary, the gripper last.
  std::vector<ServoSpec> servos;
  std::uint32_t baud = 1'000'000;
  std::uint8_t return_delay_time = 0;  // register value (2 us units)
  // The servos' own profile (registers from the joint limits) smooths every goal again and makes
  // the servo trail a goal the control loop already smoothed; off (0) when the loop streams.
  bool use_servo_profile = false;

  const ServoSpec* servo(std::uint8_t id) const;
};

// Builds the arm's servo map from the robot model. Throws ConfigError (naming the joint and the
// field) on an unknown model, a repeated ID, an ID out of range, a direction other than +-1, or a
// model that cannot run the mode it needs.
ArmConfig arm_config_from(const kinematics::RobotModel& model);

}  // namespace armlab::arm
