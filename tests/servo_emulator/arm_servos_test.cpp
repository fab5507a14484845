#include "armlab/servo_emulator/arm_servos.hpp"

#include <gtest/gtest.h>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "armlab/servo_emulator/motor_plant.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;
namespace reg = dynamixel::reg;

kinematics::RobotModel rx200() {
  return kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
}

TEST(ArmServos, TheRx200HasSevenServosWithTheShoulderShadowOnId3) {
  const std::vector<ServoConfig> configs = arm_servo_configs(rx200());
  ASSERT_EQ(configs.size(), 7u);
  const std::array<std::uint8_t, 7> ids{1, 2, 3, 4, 5, 6, 7};
  const std::array<Model, 7> models{Model::kXl430W250, Model::kXm430W350, Model::kXm430W350,
                                    Model::kXm430W350, Model::kXl430W250, Model::kXl430W250,
                                    Model::kXl430W250};
  const std::array<bool, 7> reversed{false, false, true, true, true, false, false};
  for (std::size_t i = 0; i < configs.size(); ++i) {
    EXPECT_EQ(configs[i].id, ids[i]);
    EXPECT_EQ(configs[i].model, models[i]) << "ID " << int(ids[i]);
    EXPECT_EQ((configs[i].drive_mode & dxl::kDriveReverse) != 0, reversed[i])
        << "ID " << int(ids[i]);
    EXPECT_EQ(configs[i].baud_rate, 3) << "1 Mbps";
    EXPECT_EQ(configs[i].secondary_id, ids[i] == 3 ? 2 : 255);
    EXPECT_EQ(configs[i].return_delay_time, 250) << "factory value: the start-up sets 0";
  }
}

TEST(ArmServos, TheShoulderPairTurnsTogetherOnWritesToId2) {
  VirtualClock clock;
  dxl::MemoryLink link(clock, 1'000'000);
  ServoBus bus;
  add_arm_servos(bus, rx200());
  MemoryServoLink serve(bus, link.device);
  dxl::Bus host(link.host);
  std::array<std::uint8_t, 8> ids{};
  std::array<dxl::PingReply, 8> replies{};
  EXPECT_EQ(host.ping_all(ids, replies), 7u);
  ASSERT_TRUE(host.write_value(2, reg::kTorqueEnable, 1, 1).ok());
  ASSERT_TRUE(host.write_value(2, reg::kGoalPosition, 4, 2048 + 300).ok());
  for (int i = 0; i < 1000; ++i) serve.step(0.001);
  const double shoulder = bus.servo(2)->plant().state().position_rad;
  const double shadow = bus.servo(3)->plant().state().position_rad;
  EXPECT_NEAR(shoulder, 300 / kCountsPerRad, 0.01);
  EXPECT_NEAR(shadow, -shoulder, 0.01);  // mounted mirrored, reversed in Drive Mode
  EXPECT_EQ(bus.servo(3)->value(reg::kPresentPosition), bus.servo(2)->value(reg::kPresentPosition));
}

TEST(ArmServos, APlantFactoryGivesServosTheirPlants) {
  MotorPlantConfig blocked = MotorPlantConfig::for_model(Model::kXl430W250);
  blocked.stop_min_rad = -0.2;
  MotorPlant gripper_plant(blocked);
  ServoBus bus;
  add_arm_servos(bus, rx200(), [&](const ServoConfig& c) -> std::unique_ptr<ServoPlant> {
    return c.id == 7 ? borrow_plant(gripper_plant) : nullptr;
  });
  std::array<std::uint8_t, 2> pwm{};
  dxl::put_u16(pwm.data(), static_cast<std::uint16_t>(-400));
  ASSERT_EQ(bus.servo(7)->write(reg::kOperatingMode, std::array<std::uint8_t, 1>{16}),
            ServoError::kNone);
  ASSERT_EQ(bus.servo(7)->write(reg::kTorqueEnable, std::array<std::uint8_t, 1>{1}),
            ServoError::kNone);
  ASSERT_EQ(bus.servo(7)->write(reg::kGoalPwm, pwm), ServoError::kNone);
  for (int i = 0; i < 500; ++i) bus.step(0.001);
  EXPECT_DOUBLE_EQ(gripper_plant.state().position_rad,
                   -0.2);  // the borrowed plant moved, to its stop
}

}  // namespace
}  // namespace armlab::sim
