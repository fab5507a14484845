// The arm layer against the servo emulator (servo_emulator) in lockstep on the in-memory link: the
// servos start as they leave the factory, and the start-up, the state read, the goal write, the
// shadow, the gripper and the hardware-error path all go through real Protocol 2.0 traffic.

#include <gtest/gtest.h>

#include <memory>

#include "armlab/arm/arm.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "support/property.hpp"

namespace armlab::arm {
namespace {

using namespace std::chrono_literals;
namespace dx = dynamixel;
namespace reg = dynamixel::reg;

class EmulatedArm : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  }
  // Builds the emulated bus (after the test edited the servo configs) and the arm on it.
  void build(const std::function<void(std::vector<sim::ServoConfig>&)>& edit = {},
             bool servo_profile = false) {
    auto configs = sim::arm_servo_configs(model_);
    if (edit) edit(configs);
    bus_ = std::make_unique<sim::ServoBus>();
    for (const sim::ServoConfig& c : configs) bus_->add(c);
    emulator_ = std::make_unique<sim::MemoryServoLink>(*bus_, link_.device);
    host_ = std::make_unique<dx::Bus>(link_.host);
    ArmConfig config = arm_config_from(model_);
    config.use_servo_profile = servo_profile;
    arm_ = std::make_unique<Arm>(*host_, std::move(config));
  }
  // Lockstep: the servos move dt at a time; the arm reads and writes every tick.
  void run(const ArmCommand& command, Duration duration, Duration dt = 5ms) {
    for (Duration t{0}; t < duration; t += dt) {
      emulator_->step(to_seconds(dt));
      clock_.advance(dt);
      (void)arm_->read_state(clock_.now(), state_);
      ASSERT_EQ(arm_->write_command(command), IoResult::kOk);
    }
  }
  sim::X430Servo& servo(std::uint8_t id) { return *bus_->servo(id); }

  kinematics::RobotModel model_;
  VirtualClock clock_;
  dx::MemoryLink link_{clock_, 1'000'000};
  std::unique_ptr<sim::ServoBus> bus_;
  std::unique_ptr<sim::MemoryServoLink> emulator_;
  std::unique_ptr<dx::Bus> host_;
  std::unique_ptr<Arm> arm_;
  ArmState state_{};
};

TEST_F(EmulatedArm, StartsFactoryServosAndWritesEepromOnlyWhenItDiffers) {
  build();
  const StartupReport first = arm_->start(clock_.now());
  ASSERT_TRUE(first.ok) << first.str();
  EXPECT_GT(first.eeprom_writes, 7);  // at least Return Delay Time on all seven
  EXPECT_EQ(first.torque_order,
            (std::vector<std::string>{"waist", "shoulder shadow", "shoulder", "elbow",
                                      "wrist_angle", "wrist_rotate", "gripper"}));
  for (std::uint8_t id = 1; id <= 7; ++id) {
    EXPECT_EQ(servo(id).value(reg::kReturnDelayTime), 0) << int(id);
    EXPECT_TRUE(servo(id).torque_enabled()) << int(id);
  }
  EXPECT_EQ(servo(3).secondary_id(), 2);
  EXPECT_EQ(servo(3).value(reg::kDriveMode) & dx::kDriveReverse, 1);
  EXPECT_EQ(servo(2).value(reg::kDriveMode) & dx::kDriveReverse, 0);
  EXPECT_EQ(servo(4).value(reg::kDriveMode) & dx::kDriveReverse, 1);
  EXPECT_EQ(servo(2).value(reg::kMinPositionLimit), arm_->config().servo(2)->min_position_counts);
  EXPECT_EQ(servo(7).value(reg::kPwmLimit), 250);
  EXPECT_EQ(servo(1).value(reg::kProfileVelocity), 0);  // the loop streams smoothed goals
  for (std::size_t j = 0; j < kNumJoints; ++j) EXPECT_FALSE(first.state.stale[j]);

  // A second start finds everything set: no EEPROM write, torque never dropped.
  const StartupReport again = arm_->start(clock_.now());
  ASSERT_TRUE(again.ok) << again.str();
  EXPECT_EQ(again.eeprom_writes, 0) << again.str();
  for (const ServoReport& s : again.servos) {
    for (const std::string& c : s.changes) EXPECT_EQ(c.find("torque off"), std::string::npos) << c;
  }
}

// The factory servos on a bus that loses and garbles replies, and the arm on it.
struct FaultyBus {
  explicit FaultyBus(const kinematics::RobotModel& model, const sim::FaultConfig& faults)
      : servos(faults) {
    for (const sim::ServoConfig& c : sim::arm_servo_configs(model)) servos.add(c);
  }
  VirtualClock clock;
  dx::MemoryLink link{clock, 1'000'000};
  sim::ServoBus servos;
  sim::MemoryServoLink emulator{servos, link.device};
  dx::Bus host{link.host};
};

// A lost or garbled reply is not a broken arm: start-up asks again, transaction by transaction.
TEST_F(EmulatedArm, StartsOverABusThatDropsAndCorruptsRepliesWhateverTheSeed) {
  const std::uint64_t seed = armlab::testing::property_seed(1);
  const std::uint64_t count = armlab::testing::property_count(10);
  int started = 0;
  for (std::uint64_t k = 0; k < count; ++k) {
    sim::FaultConfig faults;
    faults.seed = seed + k;
    faults.drop_reply_fraction = 0.01;
    faults.corrupt_byte_fraction = 0.001;
    FaultyBus bus(model_, faults);
    Arm arm(bus.host, arm_config_from(model_));
    const StartupReport report = arm.start(bus.clock.now());
    EXPECT_TRUE(report.ok) << "fault seed " << faults.seed << "\n" << report.str();
    started += report.ok ? 1 : 0;
    for (std::uint8_t id = 1; id <= 7; ++id) {
      EXPECT_TRUE(bus.servos.servo(id)->torque_enabled())
          << "fault seed " << faults.seed << ", ID " << int(id);
      EXPECT_EQ(bus.servos.servo(id)->value(reg::kReturnDelayTime), 0)
          << "fault seed " << faults.seed;
    }
  }
  RecordProperty("started", std::to_string(started) + " of " + std::to_string(count));
}

TEST_F(EmulatedArm, TheServosOwnProfileComesFromTheJointLimitsWhenAskedFor) {
  build({}, true);
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  EXPECT_EQ(servo(1).value(reg::kProfileVelocity), 131);  // 3.14 rad/s
  EXPECT_EQ(servo(2).value(reg::kProfileVelocity), arm_->config().servo(2)->profile_velocity);
  EXPECT_EQ(servo(4).value(reg::kProfileAcceleration),
            arm_->config().servo(4)->profile_acceleration);
  EXPECT_EQ(servo(7).value(reg::kProfileVelocity), 0);  // the gripper steps to its goal
}

TEST_F(EmulatedArm, RefusesAMissingServoNamingItAndWritesNothing) {
  build([](auto& configs) { std::erase_if(configs, [](const auto& c) { return c.id == 4; }); });
  const StartupReport report = arm_->start(clock_.now());
  EXPECT_FALSE(report.ok);
  const std::string problems = report.problems();
  EXPECT_NE(problems.find("elbow (ID 4, XM430-W350) does not answer"), std::string::npos)
      << problems;
  EXPECT_NE(problems.find("Baud Rate"), std::string::npos);
  EXPECT_EQ(report.eeprom_writes, 0);
  EXPECT_EQ(servo(1).value(reg::kReturnDelayTime), 250);  // untouched
  EXPECT_THROW((void)arm_->start_or_throw(clock_.now()), ArmStartupError);
}

TEST_F(EmulatedArm, RefusesAServoAtTheWrongBaudRate) {
  build([](auto& configs) {
    for (auto& c : configs) {
      if (c.id == 6) c.baud_rate = 1;  // left at the factory 57600
    }
  });
  const StartupReport report = arm_->start(clock_.now());
  EXPECT_FALSE(report.ok);
  EXPECT_NE(report.problems().find("wrist_rotate (ID 6"), std::string::npos) << report.str();
}

TEST_F(EmulatedArm, RefusesAWrongModelNamingBoth) {
  build([](auto& configs) {
    for (auto& c : configs) {
      if (c.id == 4) c.model = dx::Model::kXl430W250;
    }
  });
  const StartupReport report = arm_->start(clock_.now());
  EXPECT_FALSE(report.ok);
  const std::string problems = report.problems();
  EXPECT_NE(problems.find("elbow (ID 4) is a XL430-W250 (model number 1060)"), std::string::npos)
      << problems;
  EXPECT_NE(problems.find("config says XM430-W350"), std::string::npos);
  EXPECT_FALSE(servo(1).torque_enabled());
}

TEST_F(EmulatedArm, GoalsMoveTheJointsAndTheShadowFollows) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  ArmCommand command;
  command.position_rad = {0.4, -0.3, 0.5, -0.6, 0.2};
  command.gripper_mode = GripperMode::kPosition;
  command.gripper_position_rad = arm_->gripper_rad_for_finger(0.025);
  run(command, 3s);
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(state_.position_rad[j], command.position_rad[j], 0.02) << "joint " << j;
    EXPECT_FALSE(state_.stale[j]);
  }
  EXPECT_NEAR(arm_->finger_for_gripper_rad(state_.gripper_position_rad), 0.025, 0.001);
  // The shadow took the shoulder's goal through its Secondary ID and moved with it.
  EXPECT_EQ(servo(3).value(reg::kGoalPosition), servo(2).value(reg::kGoalPosition));
  EXPECT_NEAR(servo(3).value(reg::kPresentPosition), servo(2).value(reg::kPresentPosition), 25);
  // The elbow is reversed in its Drive Mode: the joint still reads as commanded (checked above).
  EXPECT_LT(servo(2).value(reg::kGoalPosition), 2048);
}

TEST_F(EmulatedArm, GoalsBeyondTheLimitsAreClampedAndNonFiniteOnesHold) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  ArmCommand command;
  command.position_rad = {0.0, 5.0, 0.0, 0.0, 0.0};
  run(command, 1s);
  EXPECT_EQ(servo(2).value(reg::kGoalPosition), arm_->config().servo(2)->max_position_counts);
  command.position_rad[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(arm_->write_command(command), IoResult::kPartial);
}

TEST_F(EmulatedArm, TheGripperClosesOnNothingAtItsPwmLimit) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  GripperMonitor monitor(arm_->config().gripper);
  ArmCommand command;
  command.gripper_mode = GripperMode::kEffort;
  command.gripper_effort = 1.0;
  GripperStatus status = GripperStatus::kUnknown;
  for (int i = 0; i < 600 && status != GripperStatus::kClosed; ++i) {
    run(command, 5ms);
    status = monitor.update(command, state_, clock_.now());
  }
  EXPECT_EQ(status, GripperStatus::kClosed);
  EXPECT_EQ(servo(7).hardware_error(), 0);
  command.gripper_effort = -1.0;
  for (int i = 0; i < 600 && status != GripperStatus::kOpen; ++i) {
    run(command, 5ms);
    status = monitor.update(command, state_, clock_.now());
  }
  EXPECT_EQ(status, GripperStatus::kOpen);
}

TEST_F(EmulatedArm, AHardwareErrorIsFlaggedRebootedAndTorqueComesBack) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  servo(4).inject_hardware_error(dx::kHwOverload);
  ASSERT_EQ(arm_->read_state(clock_.now(), state_), IoResult::kOk);
  EXPECT_TRUE(state_.alert[kinematics::kElbow]);
  EXPECT_FALSE(state_.alert[kinematics::kShoulder]);
  EXPECT_FALSE(servo(4).torque_enabled());

  EXPECT_EQ(arm_->reboot_alerted(), IoResult::kOk);
  EXPECT_EQ(servo(4).hardware_error(), 0);
  ASSERT_EQ(arm_->read_state(clock_.now(), state_), IoResult::kOk);
  EXPECT_FALSE(state_.alert[kinematics::kElbow]);
  EXPECT_EQ(arm_->set_torque(true), IoResult::kOk);
  EXPECT_TRUE(servo(4).torque_enabled());
}

TEST_F(EmulatedArm, AShadowFaultShowsOnItsJoint) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  servo(3).inject_hardware_error(dx::kHwOverload);
  ASSERT_EQ(arm_->read_state(clock_.now(), state_), IoResult::kOk);
  EXPECT_TRUE(state_.alert[kinematics::kShoulder]);
}

TEST_F(EmulatedArm, TorqueOffAndOnInOneWriteEach) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  const auto before = host_->stats().transactions;
  EXPECT_EQ(arm_->set_torque(false), IoResult::kOk);
  EXPECT_EQ(host_->stats().transactions, before + 1);
  for (std::uint8_t id = 1; id <= 7; ++id) EXPECT_FALSE(servo(id).torque_enabled()) << int(id);
  EXPECT_EQ(arm_->set_torque(true), IoResult::kOk);
  for (std::uint8_t id = 1; id <= 7; ++id) EXPECT_TRUE(servo(id).torque_enabled()) << int(id);
}

TEST_F(EmulatedArm, AServoThatStopsAnsweringIsStaleNotMadeUp) {
  build();
  ASSERT_TRUE(arm_->start(clock_.now()).ok);
  ASSERT_EQ(arm_->read_state(clock_.now(), state_), IoResult::kOk);
  const double before = state_.position_rad[kinematics::kWristRotate];
  // Status Return Level 0: the servo answers pings only, so the state read misses it.
  (void)host_->write_value(6, reg::kStatusReturnLevel, 1, 0);
  ASSERT_EQ(servo(6).status_return_level(), 0);
  EXPECT_EQ(arm_->read_state(clock_.now(), state_), IoResult::kPartial);
  EXPECT_TRUE(state_.stale[kinematics::kWristRotate]);
  EXPECT_FALSE(state_.stale[kinematics::kWaist]);
  EXPECT_EQ(state_.position_rad[kinematics::kWristRotate], before);
}

}  // namespace
}  // namespace armlab::arm
