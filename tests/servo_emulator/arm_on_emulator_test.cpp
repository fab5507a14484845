// The arm's hardware layer (module arm) starting up and running against the emulated RX200 in
// lockstep: the whole path from joint angles to servo registers and back, with no hardware.
#include <gtest/gtest.h>

#include <cmath>

#include "armlab/arm/arm.hpp"
#include "armlab/arm/arm_config.hpp"
#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;
namespace reg = dynamixel::reg;

struct EmulatedArm {
  explicit EmulatedArm(const std::function<void(std::vector<ServoConfig>&)>& tweak = {})
      : model(kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"))) {
    std::vector<ServoConfig> configs = arm_servo_configs(model);
    if (tweak) tweak(configs);
    for (const ServoConfig& c : configs) bus.add(c);
  }
  kinematics::RobotModel model;
  VirtualClock clock;
  dxl::MemoryLink link{clock, 1'000'000};
  ServoBus bus;
  MemoryServoLink serve{bus, link.device};
  dxl::Bus host{link.host};
  void run(double seconds) {
    for (int i = 0; i < static_cast<int>(std::lround(seconds * 1000)); ++i) {
      clock.advance(std::chrono::milliseconds(1));
      serve.step(0.001);
    }
  }
};

TEST(ArmOnEmulator, StartsUpConfiguresTheServosAndFollowsGoals) {
  EmulatedArm e;
  arm::Arm robot(e.host, arm::arm_config_from(e.model));
  const arm::StartupReport report = robot.start(e.clock.now());
  ASSERT_TRUE(report.ok) << report.str();
  for (std::uint8_t id = 1; id <= 7; ++id) {
    EXPECT_EQ(e.bus.servo(id)->value(reg::kReturnDelayTime), 0) << "ID " << int(id);
    EXPECT_TRUE(e.bus.servo(id)->torque_enabled()) << "ID " << int(id);
  }
  arm::ArmCommand command;
  command.position_rad = {0.3, -0.2, 0.4, 0.5, -0.6};
  command.gripper_position_rad = robot.gripper_rad_for_finger(0.03);
  ASSERT_EQ(robot.write_command(command), arm::IoResult::kOk);
  e.run(3.0);
  arm::ArmState state;
  ASSERT_EQ(robot.read_state(e.clock.now(), state), arm::IoResult::kOk);
  for (std::size_t j = 0; j < kinematics::kNumJoints; ++j) {
    EXPECT_NEAR(state.position_rad[j], command.position_rad[j], 0.01) << e.model.joints[j].name;
    EXPECT_FALSE(state.stale[j]);
  }
  // The shoulder's shadow turned with it, mirrored.
  EXPECT_NEAR(e.bus.servo(3)->plant().state().position_rad,
              -e.bus.servo(2)->plant().state().position_rad, 0.01);
}

TEST(ArmOnEmulator, RefusesAWrongModelAndNamesIt) {
  EmulatedArm e([](std::vector<ServoConfig>& configs) {
    for (ServoConfig& c : configs) {
      if (c.id == 4) c.model = Model::kXl430W250;  // an XL where the elbow's XM should be
    }
  });
  arm::Arm robot(e.host, arm::arm_config_from(e.model));
  const arm::StartupReport report = robot.start(e.clock.now());
  EXPECT_FALSE(report.ok);
  EXPECT_NE(report.problems().find('4'), std::string::npos) << report.problems();
  EXPECT_NE(report.problems().find("XL430-W250"), std::string::npos) << report.problems();
  EXPECT_FALSE(e.bus.servo(1)->torque_enabled());
}

TEST(ArmOnEmulator, RefusesAMissingServoAndNamesIt) {
  EmulatedArm e([](std::vector<ServoConfig>& configs) {
    for (ServoConfig& c : configs) {
      if (c.id == 6) c.baud_rate = 1;  // left at the factory 57600
    }
  });
  arm::Arm robot(e.host, arm::arm_config_from(e.model));
  const arm::StartupReport report = robot.start(e.clock.now());
  EXPECT_FALSE(report.ok);
  EXPECT_NE(report.problems().find('6'), std::string::npos) << report.problems();
}

}  // namespace
}  // namespace armlab::sim
