// The servo emulator (X430Servo) driving the MuJoCo arm: goals written to the emulated control
// tables move the simulated joints, Present Position comes back from MuJoCo, a block is picked up
// by the gripper in PWM mode, and pushing into the board or squeezing a block at full PWM trips
// the emulated overload.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "armlab/dynamixel/control_table.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/x430_servo.hpp"
#include "armlab/world/world.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

namespace reg = dynamixel::reg;
using kinematics::JointArray;
using kinematics::kNumJoints;
using kinematics::RobotModel;

constexpr Duration kTick{5'000'000};  // 200 Hz, the control rate

const RobotModel& robot() {
  static const RobotModel model =
      kinematics::load_robot_model(testing::source_path("config/rx200.yaml"));
  return model;
}

JointArray top_down(const Vec3& tool_world) {
  const Vec3 tool_base = robot().T_world_base.inverse() * tool_world;
  auto solved = kinematics::solve_reachable(robot(), tool_base, kPi / 2, 0.0, JointArray{});
  EXPECT_TRUE(solved.ok());
  return solved->solution.q_rad;
}

// The seven emulated servos on the world's plants, stepped in lockstep with the world.
class EmulatedArm {
 public:
  explicit EmulatedArm(World& world) : world_(world) {
    for (const auto& joint : robot().joints) {
      add(joint.servo, 255);
      if (joint.shadow) add(*joint.shadow, static_cast<std::uint8_t>(joint.servo.id));
    }
    add(robot().gripper.servo, 255);
    for (auto& s : servos_) {
      write(*s, reg::kProfileVelocity, 60, 4);  // about 1.4 rad/s
      write(*s, reg::kProfileAcceleration, 20, 4);
    }
  }

  X430Servo& servo(int id) {
    for (auto& s : servos_) {
      if (s->id() == id) return *s;
    }
    ADD_FAILURE() << "no servo " << id;
    return *servos_.front();
  }

  static void write(X430Servo& s, std::uint16_t address, std::int64_t value, int bytes) {
    std::uint8_t data[4];
    for (int i = 0; i < bytes; ++i)
      data[i] = static_cast<std::uint8_t>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xFF);
    ASSERT_EQ(
        s.write(address, std::span<const std::uint8_t>(data, static_cast<std::size_t>(bytes))),
        ServoError::kNone)
        << "servo " << int(s.id()) << " address " << address;
  }

  void torque(bool on) {
    for (auto& s : servos_) write(*s, reg::kTorqueEnable, on ? 1 : 0, 1);
  }

  // Goal Position for every arm joint; the shadow gets what its primary gets (Secondary ID).
  void goal(const JointArray& q) {
    for (const auto& joint : robot().joints) {
      const double register_rad =
          joint.direction * (q[&joint - robot().joints.data()] - joint.zero_offset_rad);
      const auto counts =
          static_cast<std::int64_t>(std::llround(2048.0 + register_rad * kCountsPerRad));
      write(servo(joint.servo.id), reg::kGoalPosition, counts, 4);
      if (joint.shadow) write(servo(joint.shadow->id), reg::kGoalPosition, counts, 4);
    }
  }

  // The joint angle a servo's Present Position gives.
  double present_joint(std::size_t j) {
    const auto& joint = robot().joints[j];
    const double register_rad =
        (static_cast<double>(servo(joint.servo.id).value(reg::kPresentPosition)) - 2048.0) /
        kCountsPerRad;
    return joint.direction * register_rad + joint.zero_offset_rad;
  }

  void run(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / to_seconds(kTick)));
    for (int i = 0; i < n; ++i) {
      for (auto& s : servos_) s->step(to_seconds(kTick));
      world_.step(kTick);
    }
  }

  // Runs until some servo latches a hardware error, at most `seconds`; returns that servo's ID.
  int run_until_alert(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / to_seconds(kTick)));
    for (int i = 0; i < n; ++i) {
      run(to_seconds(kTick));
      for (auto& s : servos_) {
        if (s->alert()) return s->id();
      }
    }
    return -1;
  }

 private:
  void add(const kinematics::ServoRef& ref, std::uint8_t secondary) {
    ServoConfig config;
    config.model = *dynamixel::model_from_name(ref.model);
    config.id = static_cast<std::uint8_t>(ref.id);
    config.drive_mode = ref.reverse ? dynamixel::kDriveReverse : 0;
    config.secondary_id = secondary;
    servos_.push_back(std::make_unique<X430Servo>(config, world_.servo_plant_handle(ref.id)));
  }

  World& world_;
  std::vector<std::unique_ptr<X430Servo>> servos_;
};

Scene one_block() {
  Scene scene;
  scene.blocks.push_back({BlockColour::kGreen, BlockSize::kLarge,
                          translation(Vec3(0.0, 0.25, kLargeBlockSide_m / 2))});
  return scene;
}

TEST(EmulatedArm, GoalPositionsMoveTheSimulatedJointsAndPresentPositionReportsThem) {
  const JointArray start = top_down(Vec3(0.0, 0.25, 0.15));
  const JointArray target = top_down(Vec3(0.12, 0.22, 0.08));
  WorldOptions options;
  options.initial_joints_rad = start;
  World world(robot(), Scene{}, options);
  EmulatedArm arm(world);
  arm.torque(true);
  arm.goal(target);
  arm.run(3.0);
  const auto truth = world.arm();
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(arm.present_joint(j), truth.joint_positions_rad[j], 1.0 / kCountsPerRad)
        << "joint " << j;
    EXPECT_NEAR(truth.joint_positions_rad[j], target[j], 0.06) << "joint " << j;
  }
  const Vec3 tool = truth.T_world_tool.translation();
  EXPECT_LT((tool - Vec3(0.12, 0.22, 0.08)).norm(), 0.03);
}

void open_gripper_then_close_in_pwm_mode(EmulatedArm& arm, int goal_pwm) {
  X430Servo& gripper = arm.servo(robot().gripper.servo.id);
  EmulatedArm::write(gripper, reg::kTorqueEnable, 0, 1);
  EmulatedArm::write(gripper, reg::kOperatingMode, 16, 1);  // PWM, as the vendor runs the gripper
  EmulatedArm::write(gripper, reg::kTorqueEnable, 1, 1);
  EmulatedArm::write(gripper, reg::kGoalPwm, -goal_pwm, 2);
}

constexpr double kGraspZ =
    kLargeBlockSide_m / 2 + 0.005;  // the tool point a little above the centre

WorldOptions tool_at(double z) {
  WorldOptions options;
  options.initial_joints_rad = top_down(Vec3(0.0, 0.25, z));
  return options;
}

// The arm over one block with its tool `height` above the grasp point, the servos holding.
struct BlockUnderArm {
  explicit BlockUnderArm(double height)
      : world(robot(), one_block(), tool_at(kGraspZ + height)), arm(world) {
    arm.torque(true);
  }
  World world;
  EmulatedArm arm;
};

TEST(EmulatedArm, TheGripperInPwmModePicksABlockAndHoldsItLiftedTenCentimetres) {
  BlockUnderArm rig(0.08);
  World& world = rig.world;
  EmulatedArm& arm = rig.arm;
  arm.goal(top_down(Vec3(0.0, 0.25, kGraspZ)));
  arm.run(2.0);
  open_gripper_then_close_in_pwm_mode(arm, robot().gripper.grasp_pwm);
  arm.run(1.0);
  EXPECT_NEAR(world.arm().finger_m, kLargeBlockSide_m / 2 + robot().gripper.pad_m, 0.002)
      << "the fingers stop on the block";
  const double before = world.block(0).T_world_block.translation().z();
  const Vec3 in_hand =
      world.arm().T_world_tool.inverse() * world.block(0).T_world_block.translation();
  arm.goal(top_down(Vec3(0.0, 0.25, kGraspZ + 0.10)));
  arm.run(2.5);
  EXPECT_GT(world.block(0).T_world_block.translation().z() - before, 0.09);
  // Held by friction: the block has not slipped in the fingers.
  const Vec3 still =
      world.arm().T_world_tool.inverse() * world.block(0).T_world_block.translation();
  EXPECT_LT((still - in_hand).norm(), 0.003);
  EXPECT_FALSE(arm.servo(robot().gripper.servo.id).alert())
      << "250 of 885 holds without overloading";
}

TEST(EmulatedArm, SqueezingABlockAtFullPwmOverloadsTheGripperServo) {
  BlockUnderArm rig(0.0);
  EmulatedArm& arm = rig.arm;
  open_gripper_then_close_in_pwm_mode(arm, 885);
  const int tripped = arm.run_until_alert(6.0);
  EXPECT_EQ(tripped, robot().gripper.servo.id);
  EXPECT_TRUE(arm.servo(robot().gripper.servo.id).hardware_error() & dynamixel::kHwOverload);
  EXPECT_FALSE(arm.servo(robot().gripper.servo.id).torque_enabled());
}

TEST(EmulatedArm, PressingABlockIntoTheBoardTripsOverload) {
  BlockUnderArm rig(0.0);
  World& world = rig.world;
  EmulatedArm& arm = rig.arm;
  open_gripper_then_close_in_pwm_mode(arm, robot().gripper.grasp_pwm);
  arm.run(1.0);
  ASSERT_NEAR(world.arm().finger_m, kLargeBlockSide_m / 2 + robot().gripper.pad_m, 0.002)
      << "the block is in the gripper";
  // Push it 10 cm down into the board: the joints are blocked and the servos strain.
  arm.goal(top_down(Vec3(0.0, 0.25, kGraspZ - 0.10)));
  // (Blocked downward, the position loops slide the tool forward along the board as well,
  // dragging the held block with it: the joints settle where their springs pull least.)
  const int tripped = arm.run_until_alert(8.0);
  ASSERT_NE(tripped, -1) << "no servo overloaded";
  EXPECT_TRUE(arm.servo(tripped).hardware_error() & dynamixel::kHwOverload);
  EXPECT_FALSE(arm.servo(tripped).torque_enabled()) << "a latched overload cuts the torque";
  EXPECT_NE(tripped, robot().gripper.servo.id);
  // The block is still in the gripper, pressed onto the board, not through it.
  EXPECT_NEAR(world.block(0).T_world_block.translation().z(), kLargeBlockSide_m / 2, 0.002);
  EXPECT_NEAR(world.arm().finger_m, kLargeBlockSide_m / 2 + robot().gripper.pad_m, 0.002);
}

}  // namespace
}  // namespace armlab::sim

namespace armlab::sim {
namespace {

// Lockstep: servos, then physics, on one virtual timeline. Two runs of the same pick end with the
// same block pose and the same joint angles, bit for bit.
TEST(EmulatedArm, TwoLockstepRunsOfTheSamePickEndIdentically) {
  std::vector<Transform> block_ends;
  std::vector<JointArray> joint_ends;
  for (int run = 0; run < 2; ++run) {
    BlockUnderArm rig(0.05);
    rig.arm.goal(top_down(Vec3(0.0, 0.25, kGraspZ)));
    rig.arm.run(1.5);
    open_gripper_then_close_in_pwm_mode(rig.arm, robot().gripper.grasp_pwm);
    rig.arm.run(0.8);
    rig.arm.goal(top_down(Vec3(0.1, 0.2, kGraspZ + 0.05)));
    rig.arm.run(1.5);
    block_ends.push_back(rig.world.block(0).T_world_block);
    joint_ends.push_back(rig.world.arm().joint_positions_rad);
  }
  EXPECT_TRUE(block_ends[0].matrix() == block_ends[1].matrix());
  EXPECT_EQ(joint_ends[0], joint_ends[1]);
  EXPECT_GT(block_ends[0].translation().z(), kLargeBlockSide_m) << "the block was carried";
}

}  // namespace
}  // namespace armlab::sim
