#include "armlab/arm/arm_config.hpp"

#include <algorithm>
#include <cmath>

#include "armlab/core/errors.hpp"
#include "armlab/dynamixel/protocol.hpp"

namespace armlab::arm {
namespace {

using dynamixel::Model;
using dynamixel::OperatingMode;

class Checker {
 public:
  void fail(const std::string& key_path, const std::string& message) {
    diagnostics_.push_back(ConfigDiagnostic{"robot model", 0, 0, key_path, message});
  }
  void throw_if_failed() {
    if (!diagnostics_.empty()) throw ConfigError(diagnostics_);
  }

  Model model(const std::string& key, const std::string& name) {
    const auto m = dynamixel::model_from_name(name);
    if (!m) {
      fail(key, "unknown servo model '" + name + "': use XM430-W350 or XL430-W250");
      return Model::kXm430W350;
    }
    return *m;
  }
  std::uint8_t id(const std::string& key, int id) {
    if (id < 0 || id > dynamixel::kMaxServoId) {
      fail(key, "servo ID " + std::to_string(id) + " is outside 0..252");
      return 0;
    }
    return static_cast<std::uint8_t>(id);
  }

 private:
  std::vector<ConfigDiagnostic> diagnostics_;
};

std::int32_t clamp_counts(std::int32_t c) {
  return std::clamp<std::int32_t>(c, 0, 4095);
}

}  // namespace

const ServoSpec* ArmConfig::servo(std::uint8_t id) const {
  for (const ServoSpec& s : servos) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

GripperGeometry gripper_geometry(const kinematics::GripperSpec& spec) {
  return GripperGeometry{spec.horn_radius_m, spec.link_length_m, spec.finger_min_m,
                         spec.finger_max_m};
}

ArmConfig arm_config_from(const kinematics::RobotModel& model) {
  Checker check;
  ArmConfig config;
  config.baud = static_cast<std::uint32_t>(model.bus.baud);
  if (!dynamixel::baud_register(config.baud)) {
    check.fail("bus.baud", std::to_string(model.bus.baud) +
                               " is not an X430 baud rate (9600, 57600, 115200, 1000000, 2000000, "
                               "3000000, 4000000, 4500000)");
  }
  const double delay_units = std::round(model.bus.return_delay_s / 2e-6);
  if (delay_units < 0 || delay_units > 254) {
    check.fail("bus.return_delay", "must be 0 .. 508 us (2 us steps)");
  }
  config.return_delay_time = static_cast<std::uint8_t>(std::clamp(delay_units, 0.0, 254.0));

  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const kinematics::JointSpec& js = model.joints[j];
    const std::string key = "joints[" + std::to_string(j) + "]";
    JointConfig& jc = config.joints[j];
    jc.name = js.name;
    jc.id = check.id(key + ".servo.id", js.servo.id);
    jc.model = check.model(key + ".servo.model", js.servo.model);
    if (js.direction != 1 && js.direction != -1) {
      check.fail(key + ".direction", "must be 1 or -1, not " + std::to_string(js.direction));
    }
    jc.mapping = JointMapping{js.direction == -1 ? -1 : 1, js.zero_offset_rad};
    jc.min_rad = js.limits.min_rad;
    jc.max_rad = js.limits.max_rad;

    ServoSpec primary;
    primary.name = js.name;
    primary.role = ServoRole::kJoint;
    primary.joint = static_cast<int>(j);
    primary.id = jc.id;
    primary.model = jc.model;
    primary.reverse = js.servo.reverse;
    primary.mode = OperatingMode::kPosition;
    const std::int32_t a = counts_from_joint_rad(jc.mapping, jc.min_rad);
    const std::int32_t b = counts_from_joint_rad(jc.mapping, jc.max_rad);
    primary.min_position_counts = clamp_counts(std::min(a, b));
    primary.max_position_counts = clamp_counts(std::max(a, b));
    primary.profile_velocity = velocity_units_from_rad_s(js.limits.velocity_rad_s);
    primary.profile_acceleration = accel_units_from_rad_s2(js.limits.acceleration_rad_s2);

    if (js.shadow) {
      ServoSpec shadow = primary;
      shadow.name = js.name + " shadow";
      shadow.role = ServoRole::kShadow;
      shadow.id = check.id(key + ".servo.shadow.id", js.shadow->id);
      shadow.model = check.model(key + ".servo.shadow.model",
                                 js.shadow->model.empty() ? js.servo.model : js.shadow->model);
      shadow.reverse = js.shadow->reverse;
      shadow.secondary_id = jc.id;
      config.servos.push_back(shadow);  // a shadow takes torque before its primary
    }
    config.servos.push_back(primary);
  }

  GripperConfig& g = config.gripper;
  g.id = check.id("gripper.servo.id", model.gripper.servo.id);
  g.model = check.model("gripper.servo.model", model.gripper.servo.model);
  g.geometry = gripper_geometry(model.gripper);
  if (model.gripper.grasp_pwm <= 0 || model.gripper.grasp_pwm > 885) {
    check.fail("gripper.grasp_pwm",
               "must be 1 .. 885, not " + std::to_string(model.gripper.grasp_pwm));
  }
  g.grasp_pwm = static_cast<std::uint16_t>(std::clamp(model.gripper.grasp_pwm, 1, 885));
  g.stall_velocity_rad_s = model.gripper.stall_velocity_rad_s;

  ServoSpec gripper;
  gripper.name = "gripper";
  gripper.role = ServoRole::kGripper;
  gripper.id = g.id;
  gripper.model = g.model;
  gripper.reverse = model.gripper.servo.reverse;
  // Position mode with the grasp PWM as the servo's own PWM Limit: the force is capped by the
  // servo, and the goal rides in the joints' sync write. Position limits: the fingers' range.
  gripper.mode = OperatingMode::kPosition;
  gripper.pwm_limit = g.grasp_pwm;
  const std::int32_t closed =
      counts_from_servo_rad(servo_rad_from_finger(g.geometry, g.geometry.finger_min_m));
  const std::int32_t open =
      counts_from_servo_rad(servo_rad_from_finger(g.geometry, g.geometry.finger_max_m));
  gripper.min_position_counts = clamp_counts(std::min(closed, open));
  gripper.max_position_counts = clamp_counts(std::max(closed, open));
  if (!(g.geometry.finger_min_m < g.geometry.finger_max_m)) {
    check.fail("gripper.finger_min", "must be below gripper.finger_max");
  }
  config.servos.push_back(gripper);

  for (std::size_t i = 0; i < config.servos.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (config.servos[i].id == config.servos[k].id) {
        check.fail("servo ids", "ID " + std::to_string(config.servos[i].id) + " is used by both " +
                                    config.servos[k].name + " and " + config.servos[i].name);
      }
    }
  }
  check.throw_if_failed();
  return config;
}

}  // namespace armlab::arm
