#include "armlab/arm/serial_arm.hpp"

#include <utility>

namespace armlab::arm {

struct SerialArm::Parts {
  Parts(const kinematics::RobotModel& model, const std::string& path, const Clock& clock,
        dynamixel::SerialOptions options)
      : port(path, with_baud(std::move(options), model), clock),
        bus(port),
        arm(bus, arm_config_from(model)) {}

  static dynamixel::SerialOptions with_baud(dynamixel::SerialOptions o,
                                            const kinematics::RobotModel& model) {
    o.baud = static_cast<std::uint32_t>(model.bus.baud);
    return o;
  }

  dynamixel::SerialTransport port;
  dynamixel::Bus bus;
  Arm arm;
};

SerialArm::SerialArm(const kinematics::RobotModel& model, const std::string& port_path,
                     const Clock& clock, dynamixel::SerialOptions options)
    : parts_(std::make_unique<Parts>(model, port_path, clock, std::move(options))) {}

SerialArm::~SerialArm() = default;

Arm& SerialArm::arm() {
  return parts_->arm;
}
dynamixel::Bus& SerialArm::bus() {
  return parts_->bus;
}
dynamixel::SerialTransport& SerialArm::port() {
  return parts_->port;
}

}  // namespace armlab::arm
