// The simulated RX200: its geometry matches the robot model's kinematics, its servos hold and move
// it, a blocked joint shows following error and rising torque, and it picks a block up by friction.

#include <gtest/gtest.h>

#include <cmath>

#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/world/world.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

using kinematics::JointArray;
using kinematics::kNumJoints;
using kinematics::RobotModel;
using std::chrono::milliseconds;

const RobotModel& robot() {
  static const RobotModel model =
      kinematics::load_robot_model(testing::source_path("config/rx200.yaml"));
  return model;
}

// Drives the world's servo plants the way the arm module drives servos: joint angles through each
// servo's direction, Drive Mode and zero offset.
class ArmDriver {
 public:
  explicit ArmDriver(World& world) : world_(world) {}

  void command(const JointArray& q_rad, double effort = 1.0) {
    for (std::size_t j = 0; j < kNumJoints; ++j) {
      const auto& joint = robot().joints[j];
      const double servo_angle = joint.direction * (q_rad[j] - joint.zero_offset_rad);
      send(joint.servo, servo_angle, effort);
      if (joint.shadow) send(*joint.shadow, servo_angle, effort);
    }
  }
  // Teach mode: every joint's servo torque off (the gripper's stays as it was).
  void limp() {
    for (const auto& joint : robot().joints) {
      world_.servo_plant(joint.servo.id).step({0.0, 0.0, 1.0, false}, 0.01);
      if (joint.shadow) world_.servo_plant(joint.shadow->id).step({0.0, 0.0, 1.0, false}, 0.01);
    }
  }
  // The gripper servo's horn angle for a finger position (each finger from the centre).
  void grip(double horn_rad, double effort) {
    world_.servo_plant(robot().gripper.servo.id).step({horn_rad, 0.0, effort, true}, 0.01);
  }
  // Joint angle the servo on joint j reports.
  double reported(std::size_t j) const {
    const auto& joint = robot().joints[j];
    const double servo = world_.servo_plant(joint.servo.id).state().position_rad;
    return joint.direction * (joint.servo.reverse ? -servo : servo) + joint.zero_offset_rad;
  }
  PlantState state(int id) const { return world_.servo_plant(id).state(); }

  // Moves linearly in joint space to q over `seconds`, stepping the world at 100 Hz.
  void move(const JointArray& from, const JointArray& to, double seconds, double effort = 1.0) {
    const int n = static_cast<int>(seconds * 100.0);
    for (int i = 1; i <= n; ++i) {
      JointArray q;
      for (std::size_t j = 0; j < kNumJoints; ++j) q[j] = from[j] + (to[j] - from[j]) * i / n;
      command(q, effort);
      world_.step(milliseconds(10));
    }
  }
  void hold(const JointArray& q, double seconds, double effort = 1.0) {
    move(q, q, seconds, effort);
  }

 private:
  void send(const kinematics::ServoRef& servo, double servo_angle, double effort) {
    // The register angle (after Drive Mode) is the servo angle; the plant takes the shaft angle.
    const double shaft = servo.reverse ? -servo_angle : servo_angle;
    world_.servo_plant(servo.id).step({shaft, 0.0, effort, true}, 0.01);
  }
  World& world_;
};

JointArray ik_top_down(const Vec3& tool_world, double wrist_rotate = 0.0) {
  const Vec3 tool_base = robot().T_world_base.inverse() * tool_world;
  auto solved =
      kinematics::solve_reachable(robot(), tool_base, kPi / 2, wrist_rotate, JointArray{});
  EXPECT_TRUE(solved.ok());
  EXPECT_NEAR(solved->psi_rad, kPi / 2, 1e-9);
  return solved->solution.q_rad;
}

Scene empty_scene() {
  return Scene{};
}

TEST(Arm, TheMuJoCoArmHasTheRobotModelsKinematics) {
  // With the physics not yet stepped, the tool pose is pure kinematics: it must equal PoX FK.
  std::uint64_t seed = testing::property_seed();
  const auto count = testing::property_count(20);
  for (std::uint64_t k = 0; k < count; ++k) {
    JointArray q;
    for (std::size_t j = 0; j < kNumJoints; ++j) {
      seed = seed * 6364136223846793005ull + 1442695040888963407ull;
      const double u = static_cast<double>(seed >> 11) * 0x1.0p-53;
      const auto& lim = robot().joints[j].limits;
      q[j] = lim.min_rad + u * (lim.max_rad - lim.min_rad);
    }
    WorldOptions options;
    options.initial_joints_rad = q;
    const World world(robot(), empty_scene(), options);
    const Transform expected = robot().T_world_base * kinematics::fk_pox(robot(), q);
    const Transform actual = world.arm().T_world_tool;
    EXPECT_LT((expected.translation() - actual.translation()).norm(), 1e-9) << "case " << k;
    EXPECT_LT((expected.rotation() - actual.rotation()).norm(), 1e-9) << "case " << k;
  }
}

TEST(Arm, HiddenLinkAndZeroOffsetsMoveTheTrueToolAwayFromTheModel) {
  Scene scene;
  scene.arm_differences.link_length_offset_m = {0, 0.002, 0, 0, 0};
  scene.arm_differences.joint_zero_offset_rad = {0, 0, 0, 0, 0};
  WorldOptions options;  // all-zero joints: the upper arm points up and slightly forward
  const World longer(robot(), scene, options);
  const World plain(robot(), Scene{}, options);
  const Vec3 d = longer.arm().T_world_tool.translation() - plain.arm().T_world_tool.translation();
  EXPECT_NEAR(d.norm(), 0.002, 1e-9);
  EXPECT_NEAR(d.z(), 0.002 * 0.2 / std::hypot(0.2, 0.05), 1e-9);
}

TEST(Arm, ServosHoldAPoseAndReportWhereTheJointIs) {
  const JointArray q = ik_top_down(Vec3(0.0, 0.25, 0.1));
  WorldOptions options;
  options.initial_joints_rad = q;
  World world(robot(), empty_scene(), options);
  ArmDriver arm(world);
  arm.hold(q, 1.0);
  const auto truth = world.arm();
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(arm.reported(j), truth.joint_positions_rad[j], 1e-9) << "joint " << j;
    // A proportional servo loop sags under gravity, but only by a few degrees.
    EXPECT_NEAR(truth.joint_positions_rad[j], q[j], 0.06) << "joint " << j;
    EXPECT_LT(std::abs(truth.joint_velocities_rad_s[j]), 1e-3) << "joint " << j;
  }
  // The shoulder carries the arm: both its servos pull, the shadow mirrored.
  const auto main = arm.state(robot().joints[1].servo.id);
  const auto shadow = arm.state(robot().joints[1].shadow->id);
  EXPECT_GT(std::abs(main.torque_nm), 0.2);
  EXPECT_NEAR(main.torque_nm, -shadow.torque_nm, 1e-9);
  EXPECT_NEAR(main.position_rad, -shadow.position_rad, 1e-12);
}

TEST(Arm, ALimpArmFallsUnderGravity) {
  const JointArray q = ik_top_down(Vec3(0.0, 0.25, 0.15));
  WorldOptions options;
  options.initial_joints_rad = q;
  World world(robot(), empty_scene(), options);
  for (int i = 0; i < 50; ++i) world.step(milliseconds(10));
  EXPECT_GT(std::abs(world.arm().joint_positions_rad[1] - q[1]), 0.05);
}

TEST(Arm, AJointBlockedByTheBoardShowsFollowingErrorAndRisingTorque) {
  const JointArray above = ik_top_down(Vec3(0.0, 0.25, 0.06));
  const JointArray below = ik_top_down(Vec3(0.0, 0.25, -0.04));
  WorldOptions options;
  options.initial_joints_rad = above;
  World world(robot(), empty_scene(), options);
  ArmDriver arm(world);
  arm.hold(above, 0.5);
  const double free_torque = std::abs(arm.state(robot().joints[1].servo.id).torque_nm);
  arm.move(above, below, 1.0);
  arm.hold(below, 0.5);
  // The fingers are on the board: the tool is stopped above it and the servos strain.
  EXPECT_GT(world.arm().T_world_tool.translation().z(), -0.002);
  double worst_error = 0.0;
  for (std::size_t j = 1; j < 4; ++j)
    worst_error = std::max(worst_error, std::abs(arm.reported(j) - below[j]));
  EXPECT_GT(worst_error, 0.05);
  const double pressing_torque = std::abs(arm.state(robot().joints[1].servo.id).torque_nm);
  EXPECT_GT(pressing_torque, free_torque + 0.5);
}

// A large red block on the board at (0, 250) mm, the arm above it.
struct GraspScene {
  Scene scene;
  JointArray above, grasp, lifted;
  GraspScene() {
    scene.blocks.push_back({BlockColour::kRed, BlockSize::kLarge,
                            translation(Vec3(0.0, 0.25, kLargeBlockSide_m / 2))});
    const double grasp_z = kLargeBlockSide_m / 2 + 0.005;
    above = ik_top_down(Vec3(0.0, 0.25, grasp_z + 0.08));
    grasp = ik_top_down(Vec3(0.0, 0.25, grasp_z));
    lifted = ik_top_down(Vec3(0.0, 0.25, grasp_z + 0.10));
  }
};

double grasp_effort() {
  return robot().gripper.grasp_pwm / 885.0;
}

// From `above`, fingers open: down to `grasp`, and the fingers close on the block (toward their
// mechanical stop; the block stops them first).
void close_on_block(World& world, ArmDriver& arm, const GraspScene& s) {
  const auto& g = robot().gripper;
  const double open =
      std::asin((g.finger_max_m * g.finger_max_m + g.horn_radius_m * g.horn_radius_m -
                 g.link_length_m * g.link_length_m) /
                (2 * g.finger_max_m * g.horn_radius_m));
  arm.grip(open, grasp_effort());
  arm.hold(s.above, 0.5);
  arm.move(s.above, s.grasp, 1.0);
  arm.hold(s.grasp, 0.3);
  for (int i = 0; i < 80; ++i) {
    arm.grip(-1.0, grasp_effort());
    arm.command(s.grasp);
    world.step(milliseconds(10));
  }
}

TEST(Arm, AGraspedBlockLiftedTenCentimetresStaysInTheGripper) {
  const GraspScene s;
  const JointArray& grasp = s.grasp;
  const JointArray& lifted = s.lifted;
  WorldOptions options;
  options.initial_joints_rad = s.above;
  World world(robot(), s.scene, options);
  ArmDriver arm(world);
  const auto& g = robot().gripper;
  close_on_block(world, arm, s);
  const double finger_on_block = world.arm().finger_m;
  // Each pad's grip face stands pad_m in from the finger (config/rx200.yaml: finger_pad).
  EXPECT_NEAR(finger_on_block, kLargeBlockSide_m / 2 + g.pad_m, 0.002);
  const auto gripper = arm.state(g.servo.id);
  EXPECT_GT(gripper.position_rad, -0.5) << "the block holds the horn back from its goal";
  EXPECT_GT(std::abs(gripper.torque_nm), 0.3);

  const double start_z = world.block(0).T_world_block.translation().z();
  const Vec3 in_hand =
      world.arm().T_world_tool.inverse() * world.block(0).T_world_block.translation();
  for (int i = 0; i < 150; ++i) {
    JointArray q;
    for (std::size_t j = 0; j < kNumJoints; ++j)
      q[j] = grasp[j] + (lifted[j] - grasp[j]) * (i + 1) / 150.0;
    arm.grip(-1.0, grasp_effort());
    arm.command(q);
    world.step(milliseconds(10));
  }
  for (int i = 0; i < 100; ++i) {
    arm.grip(-1.0, grasp_effort());
    arm.command(lifted);
    world.step(milliseconds(10));
  }
  const Vec3 block = world.block(0).T_world_block.translation();
  EXPECT_GT(block.z() - start_z, 0.09);
  // Held by friction: the block has not slipped in the fingers.
  const Vec3 still = world.arm().T_world_tool.inverse() * block;
  EXPECT_LT((still - in_hand).norm(), 0.003);
  EXPECT_NEAR(world.arm().finger_m, kLargeBlockSide_m / 2 + g.pad_m, 0.002);
}

// Teach mode's stand-in for a person: a hand that takes the arm where it is told, smoothly (all the
// joints together, speeding up and slowing down as a person's arm does), so a block held in the
// fingers comes along; a hand that jerked the joints would shake it out.
TEST(Arm, AHandCarriesAGraspedBlockUpAndAcrossWithoutLosingIt) {
  const GraspScene s;
  WorldOptions options;
  options.initial_joints_rad = s.above;
  World world(robot(), s.scene, options);
  ArmDriver arm(world);
  close_on_block(world, arm, s);
  const Vec3 in_hand =
      world.arm().T_world_tool.inverse() * world.block(0).T_world_block.translation();
  arm.limp();
  // Up, then across to 120 mm to the left and 80 mm nearer, with the waist turning.
  const double z = kLargeBlockSide_m / 2 + 0.005 + 0.05;
  const JointArray targets[] = {ik_top_down(Vec3(0.0, 0.25, z)), ik_top_down(Vec3(-0.12, 0.17, z))};
  for (const JointArray& target : targets) {
    world.set_hand(target);
    JointArray previous = world.arm().joint_positions_rad;
    double previous_speed = 0.0;
    double worst_speed_jump = 0.0;
    for (int i = 0; i < 400; ++i) {  // 4 s
      arm.grip(-1.0, grasp_effort());
      world.step(milliseconds(10));
      const JointArray q = world.arm().joint_positions_rad;
      double speed = 0.0;
      for (std::size_t j = 0; j < kNumJoints; ++j)
        speed = std::max(speed, std::abs(q[j] - previous[j]) / 0.01);
      worst_speed_jump = std::max(worst_speed_jump, std::abs(speed - previous_speed));
      previous = q;
      previous_speed = speed;
    }
    for (std::size_t j = 0; j < kNumJoints; ++j)
      EXPECT_NEAR(world.arm().joint_positions_rad[j], target[j], 1e-3) << "joint " << j;
    // No joint's speed changes by more than the hand's acceleration allows in 10 ms (plus slack).
    EXPECT_LT(worst_speed_jump, World::kHandAcceleration_rad_s2 * 0.01 * 3.0);
  }
  const Vec3 block = world.block(0).T_world_block.translation();
  const Vec3 still = world.arm().T_world_tool.inverse() * block;
  EXPECT_LT((still - in_hand).norm(), 0.005) << block.transpose();
  EXPECT_GT(block.z(), kLargeBlockSide_m / 2 + 0.04);
}

}  // namespace
}  // namespace armlab::sim

namespace armlab::sim {
namespace {

TEST(Arm, RenderPrimitivesFollowTheBlocksAndTheArm) {
  Scene scene;
  scene.blocks.push_back(
      {BlockColour::kBlue, BlockSize::kSmall,
       make_transform(rotation_rpy(0, 0, 0.3), Vec3(0.1, 0.3, kSmallBlockSide_m / 2))});
  World world(robot(), scene, WorldOptions{});
  RenderScene render;
  render.primitives.push_back({});  // appended to, not replaced
  world.append_render_primitives(render);
  // The block, then the arm's base, four link capsules, palm, bar and two finger pads.
  ASSERT_EQ(render.primitives.size(), 1u + 1u + 9u);
  const RenderPrimitive& block = render.primitives[1];
  EXPECT_EQ(block.shape, RenderShape::kBox);
  EXPECT_TRUE(block.T_world_geom.isApprox(world.block(0).T_world_block, 1e-12));
  EXPECT_NEAR(block.half_size_m.x(), kSmallBlockSide_m / 2, 1e-12);
  EXPECT_GT(block.albedo.b, block.albedo.r);
  // The arm moves in the picture: after it falls limp for a while, its link poses have changed.
  const Transform before = render.primitives.back().T_world_geom;
  for (int i = 0; i < 30; ++i) world.step(milliseconds(10));
  render.clear();
  world.append_render_primitives(render);
  EXPECT_FALSE(render.primitives.back().T_world_geom.isApprox(before, 1e-6));
}

}  // namespace
}  // namespace armlab::sim

namespace armlab::sim {
namespace {

TEST(Arm, HiddenZeroOffsetsAndBacklashSitBetweenWhatTheServosReportAndTheTrueJoints) {
  Scene scene;
  scene.arm_differences.joint_zero_offset_rad = {0.004, -0.006, 0, 0, 0};
  scene.arm_differences.backlash_rad = {0, 0, 0.01, 0, 0};
  const JointArray q = ik_top_down(Vec3(0.0, 0.25, 0.1));
  WorldOptions options;
  options.initial_joints_rad = q;
  World world(robot(), scene, options);
  ArmDriver arm(world);
  arm.hold(q, 1.0);
  const auto truth = world.arm();
  EXPECT_NEAR(truth.joint_positions_rad[0] - arm.reported(0), 0.004, 1e-9);
  EXPECT_NEAR(truth.joint_positions_rad[1] - arm.reported(1), -0.006, 1e-9);
  // Gravity holds the elbow against one side of its play: the servo is half the play away.
  EXPECT_NEAR(std::abs(truth.joint_positions_rad[2] - arm.reported(2)), 0.005, 1e-9);
  EXPECT_NEAR(arm.reported(3), truth.joint_positions_rad[3], 1e-9);
}

}  // namespace
}  // namespace armlab::sim
