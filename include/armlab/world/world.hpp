#pragma once
// The simulated workcell's physics: MuJoCo 2.2.2 with the board as a plane (world frame = board
// surface, z up), the blocks and distractors as free bodies, and the RX200 built from its robot
// model (links as primitive shapes with the link masses, hinge joints on the PoX axes, the two
// fingers on slide joints coupled to each other and driven through the horn-and-link geometry).
//
// Each servo on the arm is a ServoPlant (servo_plant(id)): its step() latches the servo's profile
// output, effort limit and loop gains; World::step() then advances the physics, running every
// servo's position loop (the command's P/I/D gains, drive clipped to the effort limit, torque
// falling with speed like a DC motor, the scene's backlash) at each physics step. So in lockstep
// the order is: servos step (latch), then the world steps; what a servo reads back is the state
// after the previous world step. Position, velocity and torque come back from the joint, so a joint
// blocked by a block or the board shows as following error and rising torque. The shoulder's two
// servos (ID 2 and its shadow) each add their torque to the one joint.
//
// Lockstep: step(dt) runs whole physics steps (2 ms by default); the remainder carries over to the
// next call, so any control rate works and the same inputs give the same state, bit for bit.
//
// Threading: not thread-safe; one thread calls step() and the accessors. Construction loads the
// model (allocates, may throw ArmlabError/ConfigError); step() and the accessors that return
// values by value without vectors do not allocate.

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "armlab/core/clock.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/servo_plant.hpp"
#include "armlab/world/blocks.hpp"
#include "armlab/world/render_scene.hpp"
#include "armlab/world/scene.hpp"

namespace armlab::sim {

struct WorldOptions {
  Duration timestep{2'000'000};  // physics step: 2 ms
  // The arm's true joint angles at the start (the servos start limp: enable torque first).
  kinematics::JointArray initial_joints_rad{};
  // Each finger's distance from the centre at the start; 0 means fully open.
  double initial_finger_m = 0.0;
};

// The arm's true state, as MuJoCo has it (not what the servos report).
struct ArmTruth {
  kinematics::JointArray joint_positions_rad{};
  kinematics::JointArray joint_velocities_rad_s{};
  kinematics::JointArray joint_torques_nm{};  // what the motors apply to each joint
  double finger_m = 0.0;                      // each finger's distance from the centre
  Transform T_world_tool = Transform::Identity();
};

class World {
 public:
  // Board and blocks only (no arm).
  explicit World(const std::vector<BlockState>& blocks, const WorldOptions& options = {});
  // The scene's blocks and distractors, no arm.
  explicit World(const Scene& scene, const WorldOptions& options = {});
  // The scene's blocks, its distractors and the arm, with the scene's hidden arm differences.
  World(const kinematics::RobotModel& robot, const Scene& scene, const WorldOptions& options = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Advances the simulation by dt (whole physics steps; the rest carries over). Realtime-safe.
  void step(Duration dt);
  // Simulated time since construction, in whole physics steps.
  Duration time() const;
  Duration timestep() const;

  std::size_t block_count() const;
  // Ground truth of one block (index as in the scene). Realtime-safe.
  BlockState block(std::size_t index) const;
  std::vector<BlockState> blocks() const;
  // The linear speed of a block's centre, m/s (for "has it settled").
  double block_speed_m_s(std::size_t index) const;

  // Ground truth of one distractor (index as in the scene). Realtime-safe.
  std::size_t distractor_count() const;
  DistractorState distractor(std::size_t index) const;

  bool has_arm() const;
  ArmTruth arm() const;
  // A person's hand on the arm (what teach mode's human does in the simulator): every physics step
  // it puts the joints where its grip is, the grip moving from where the arm was toward
  // `joints_rad` along a straight line in joint space, all joints arriving together, the largest
  // move at no more than kHandSpeed and kHandAcceleration; nothing lets go. Firmer than any
  // motor: use it with the joints limp (teach mode). Realtime-safe.
  void set_hand(const std::optional<kinematics::JointArray>& joints_rad);
  static constexpr double kHandSpeed_rad_s = 0.8;
  static constexpr double kHandAcceleration_rad_s2 = 1.5;

  // The servo plant of a servo ID on the arm (the shadow and the gripper included).
  // Throws ArmlabError for an ID the arm does not have. The reference lives as long as the world.
  ServoPlant& servo_plant(int servo_id);
  // The same plant as something an X430Servo can own (it forwards to the world's plant). It must
  // not outlive the world.
  std::unique_ptr<ServoPlant> servo_plant_handle(int servo_id);
  std::vector<int> servo_ids() const;

  // Appends a render primitive for every geom (board, blocks, arm) at its current pose.
  // Allocates only if `out` has to grow.
  void append_render_primitives(RenderScene& out) const;

  // The MJCF text the world was built from (for inspection and debugging).
  const std::string& mjcf() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::sim
