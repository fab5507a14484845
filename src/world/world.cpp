#include "armlab/world/world.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "armlab/core/errors.hpp"
#include "armlab/world/palette.hpp"
#include "world/arm_geometry.hpp"
#include "world/mjcf_builder.hpp"

namespace armlab::sim {
namespace {

// A joint in the hand's grip: about 2,000 times the shoulder's own inertia, so gravity and a
// held block move it by nothing between two physics steps.
constexpr double kHeldArmature_kg_m2 = 100.0;

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

std::unique_ptr<mjModel, ModelDeleter> load_from_memory(const std::string& xml) {
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* name = "workcell.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw ArmlabError("sim: MuJoCo's virtual file system refused the model file");
  }
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* model = mj_loadXML(name, vfs.get(), error, sizeof(error));
  if (model == nullptr) {
    throw ArmlabError(std::string("sim: MuJoCo could not load the generated workcell model: ") +
                      error);
  }
  return std::unique_ptr<mjModel, ModelDeleter>(model);
}

int require_id(const mjModel* m, int type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw ArmlabError("sim: the generated model has no '" + name + "'");
  return id;
}

// The linkage's m/rad never falls this low inside the fingers' travel; the floor keeps a finger
// pushed past its stop from dividing by zero.
constexpr double kMinLinkageRatio = 1e-4;

double deadzone(double e, double half_gap) {
  if (e > half_gap) return e - half_gap;
  if (e < -half_gap) return e + half_gap;
  return 0.0;
}

}  // namespace

class MujocoServoPlant;

struct World::Impl {
  std::string xml;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  std::optional<ArmGeometry> arm;
  std::int64_t timestep_ns = 0;
  std::int64_t pending_ns = 0;
  std::int64_t steps = 0;

  std::vector<BlockState> initial_blocks;  // colour and size of each block
  std::vector<int> block_qpos;             // qpos address of each block's free joint
  std::vector<int> block_dof;
  std::vector<DistractorState> initial_distractors;
  std::vector<int> distractor_qpos;
  std::array<int, kNumJoints> joint_qpos{};
  std::array<int, kNumJoints> joint_dof{};
  std::array<int, kNumJoints> joint_actuator{};
  bool hand = false;  // set_hand(): a person's grip on the arm
  bool hand_took_hold = false;
  bool hand_retarget = false;
  kinematics::JointArray hand_target{};
  kinematics::JointArray hand_grip{};   // where the grip is now, on the line start -> target
  kinematics::JointArray hand_start{};  // where the grip was when it was last told where to go
  double hand_along_rad = 0.0;          // how far along that line (its largest joint's share)
  double hand_speed_rad_s = 0.0;
  kinematics::JointArray hand_free_armature{};  // each joint's armature before the hand held it
  int finger_qpos = -1;
  int finger_dof = -1;
  int finger_actuator[2] = {-1, -1};
  int tool_site = -1;
  int board_geom = -1;
  std::vector<std::unique_ptr<MujocoServoPlant>> plants;

  void build(const std::vector<BlockState>& blocks, const std::vector<DistractorState>& distractors,
             const WorldOptions& options);
  void control();
};

// One servo driving its joint (or the gripper's fingers). step() latches the command; the world's
// physics steps apply it.
class MujocoServoPlant final : public ServoPlant {
 public:
  MujocoServoPlant(World::Impl& world, ServoMount mount) : world_(world), mount_(mount) {}

  void step(const PlantCommand& command, double /*dt_s*/) override { command_ = command; }

  PlantState state() const override {
    const mjData* d = world_.data.get();
    PlantState s;
    if (mount_.joint >= 0) {
      const double q = d->qpos[world_.joint_qpos[mount_.joint]];
      const double qd = d->qvel[world_.joint_dof[mount_.joint]];
      // The shaft sits where its loop put it inside the play, at the edge that carries the load.
      const double half = mount_.backlash_rad / 2.0;
      const double shaft_q = half > 0.0 ? std::clamp(target_joint(), q - half, q + half) : q;
      s.position_rad = mount_.sign * (shaft_q - mount_.zero_rad);
      s.velocity_rad_s = mount_.sign * qd;
    } else {
      const auto& g = world_.arm->gripper;
      const double f = d->qpos[world_.finger_qpos];
      const double t = g.horn_from_finger(f);
      s.position_rad = mount_.sign * t;
      s.velocity_rad_s =
          mount_.sign * d->qvel[world_.finger_dof] / std::max(kMinLinkageRatio, g.dfinger_dhorn(t));
    }
    s.torque_nm = torque_nm_;
    return s;
  }

  // Adds this servo's torque (or the fingers' forces) to the actuator controls for one physics
  // step.
  void apply(mjData* d, double h) {
    if (mount_.joint >= 0) {
      const double q = d->qpos[world_.joint_qpos[mount_.joint]];
      const double qd = d->qvel[world_.joint_dof[mount_.joint]];
      const double e = deadzone(target_joint() - q, mount_.backlash_rad / 2.0);
      // Inside the play the shaft turns freely with its target and passes no torque to the link.
      const bool engaged = mount_.backlash_rad <= 0.0 || e != 0.0;
      torque_nm_ = engaged ? motor_torque(mount_.sign * e, mount_.sign * qd, h) : 0.0;
      d->ctrl[world_.joint_actuator[mount_.joint]] += mount_.sign * torque_nm_;
    } else {
      const auto& g = world_.arm->gripper;
      const double f = d->qpos[world_.finger_qpos];
      const double t = g.horn_from_finger(f);
      const double dfdt = std::max(kMinLinkageRatio, g.dfinger_dhorn(t));
      const double shaft = mount_.sign * t;
      torque_nm_ = motor_torque(command_.position_rad - shaft,
                                mount_.sign * d->qvel[world_.finger_dof] / dfdt, h);
      // Virtual work: the horn torque spreads over the two fingers moving together.
      const double force = mount_.sign * torque_nm_ / (2.0 * dfdt);
      d->ctrl[world_.finger_actuator[0]] += force;
      d->ctrl[world_.finger_actuator[1]] += force;
    }
  }

  const ServoMount& mount() const { return mount_; }

 private:
  double target_joint() const { return mount_.zero_rad + mount_.sign * command_.position_rad; }

  // The servo's position loop (gains from its registers, via the command) sets a drive fraction,
  // clipped to the effort limit; back-EMF takes torque away with speed, and the current limit
  // caps it at stall torque. Called once per physics step of `h` seconds.
  double motor_torque(double shaft_error_rad, double shaft_velocity_rad_s, double h) {
    if (!command_.torque_enabled) {
      integral_rad_s_ = 0.0;
      return 0.0;
    }
    integral_rad_s_ += shaft_error_rad * h;
    if (command_.ki_per_rad_s > 0.0) {
      const double windup =
          1.0 / command_.ki_per_rad_s;  // the integral alone asks at most full drive
      integral_rad_s_ = std::clamp(integral_rad_s_, -windup, windup);
    }
    const double limit = std::clamp(command_.effort_limit, 0.0, 1.0);
    const double raw = command_.kp_per_rad * shaft_error_rad +
                       command_.ki_per_rad_s * integral_rad_s_ +
                       command_.kd_per_rad_per_s * (command_.velocity_rad_s - shaft_velocity_rad_s);
    const double drive = std::clamp(raw, -limit, limit);
    const auto& spec = mount_.spec;
    const double torque =
        spec.stall_torque_nm * (drive - shaft_velocity_rad_s / spec.no_load_speed_rad_s);
    return std::clamp(torque, -spec.stall_torque_nm, spec.stall_torque_nm);
  }

  World::Impl& world_;
  ServoMount mount_;
  PlantCommand command_;
  double torque_nm_ = 0.0;
  double integral_rad_s_ = 0.0;
};

void World::Impl::build(const std::vector<BlockState>& blocks,
                        const std::vector<DistractorState>& distractors,
                        const WorldOptions& options) {
  if (options.timestep.count() <= 0)
    throw ArmlabError("sim: the physics timestep must be positive");
  timestep_ns = options.timestep.count();
  PhysicsParams physics;
  physics.timestep_s = to_seconds(options.timestep);
  initial_blocks = blocks;
  initial_distractors = distractors;
  xml = build_mjcf(arm, blocks, distractors, physics);
  model = load_from_memory(xml);
  data.reset(mj_makeData(model.get()));
  if (!data) throw ArmlabError("sim: MuJoCo could not allocate the simulation data");
  const mjModel* m = model.get();

  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const int body = require_id(m, mjOBJ_BODY, block_body_name(i));
    const int joint = m->body_jntadr[body];
    block_qpos.push_back(m->jnt_qposadr[joint]);
    block_dof.push_back(m->jnt_dofadr[joint]);
  }
  for (std::size_t i = 0; i < distractors.size(); ++i) {
    const int body = require_id(m, mjOBJ_BODY, distractor_body_name(i));
    distractor_qpos.push_back(m->jnt_qposadr[m->body_jntadr[body]]);
  }
  board_geom = require_id(m, mjOBJ_GEOM, "board");
  if (arm) {
    for (std::size_t j = 0; j < kNumJoints; ++j) {
      const int joint = require_id(m, mjOBJ_JOINT, arm->joint_names[j]);
      joint_qpos[j] = m->jnt_qposadr[joint];
      joint_dof[j] = m->jnt_dofadr[joint];
      joint_actuator[j] = require_id(m, mjOBJ_ACTUATOR, joint_actuator_name(arm->joint_names[j]));
      data->qpos[joint_qpos[j]] = options.initial_joints_rad[j];
    }
    const int left = require_id(m, mjOBJ_JOINT, kFingerLeft);
    const int right = require_id(m, mjOBJ_JOINT, kFingerRight);
    finger_qpos = m->jnt_qposadr[left];
    finger_dof = m->jnt_dofadr[left];
    finger_actuator[0] = require_id(m, mjOBJ_ACTUATOR, joint_actuator_name(kFingerLeft));
    finger_actuator[1] = require_id(m, mjOBJ_ACTUATOR, joint_actuator_name(kFingerRight));
    const double finger = options.initial_finger_m > 0.0
                              ? std::clamp(options.initial_finger_m, arm->gripper.finger_min_m,
                                           arm->gripper.finger_max_m)
                              : arm->gripper.finger_max_m;
    data->qpos[finger_qpos] = finger;
    data->qpos[m->jnt_qposadr[right]] = finger;
    tool_site = require_id(m, mjOBJ_SITE, kToolSite);
    for (const auto& mount : arm->servos)
      plants.push_back(std::make_unique<MujocoServoPlant>(*this, mount));
  }
  mj_forward(m, data.get());
}

void World::Impl::control() {
  mjData* d = data.get();
  for (int i = 0; i < model->nu; ++i) d->ctrl[i] = 0.0;
  const double h = static_cast<double>(timestep_ns) * 1e-9;
  for (auto& plant : plants) plant->apply(d, h);
  if (hand && arm) {
    // A firm grip: the joints go where the hand takes them, whatever the motors or the load
    // (a spring stiff enough to hold the arm still would ring at the wrist's small inertia). It
    // moves them together along a straight line in joint space, speeding up and slowing down at
    // kHandAcceleration, as a person's arm does: a block in the fingers comes along.
    if (!hand_took_hold) {
      // Held, the joints answer no force within a step: the arm neither sags nor gives against
      // a block between the steps that put it where the hand is (it would shake the block out).
      for (std::size_t j = 0; j < kNumJoints; ++j) {
        hand_grip[j] = d->qpos[joint_qpos[j]];
        hand_free_armature[j] = model->dof_armature[joint_dof[j]];
        model->dof_armature[joint_dof[j]] = kHeldArmature_kg_m2;
      }
      hand_speed_rad_s = 0.0;
      hand_retarget = true;
    }
    if (hand_retarget) {
      hand_start = hand_grip;
      hand_along_rad = 0.0;
      hand_retarget = false;
    }
    double length = 0.0;
    for (std::size_t j = 0; j < kNumJoints; ++j)
      length = std::max(length, std::abs(hand_target[j] - hand_start[j]));
    const double a = World::kHandAcceleration_rad_s2;
    const double left = length - hand_along_rad;
    hand_speed_rad_s = std::min({World::kHandSpeed_rad_s, hand_speed_rad_s + a * h,
                                 std::sqrt(2.0 * a * std::max(left, 0.0))});
    hand_along_rad = std::min(length, hand_along_rad + hand_speed_rad_s * h);
    if (hand_along_rad >= length) hand_speed_rad_s = 0.0;
    const double share = length > 0.0 ? hand_along_rad / length : 1.0;
    for (std::size_t j = 0; j < kNumJoints; ++j) {
      const double q = hand_start[j] + (hand_target[j] - hand_start[j]) * share;
      d->qvel[joint_dof[j]] = (q - hand_grip[j]) / h;
      hand_grip[j] = q;
      d->qpos[joint_qpos[j]] = q;
    }
    hand_took_hold = true;
  }
}

void World::set_hand(const std::optional<kinematics::JointArray>& joints_rad) {
  Impl& w = *impl_;
  if (!joints_rad) {
    if (w.hand_took_hold) {
      for (std::size_t j = 0; j < kNumJoints; ++j)
        w.model->dof_armature[w.joint_dof[j]] = w.hand_free_armature[j];
    }
    w.hand = false;
    w.hand_took_hold = false;
    return;
  }
  w.hand_target = *joints_rad;
  w.hand_retarget = true;  // (a new line from where the grip is; its speed carries on)
  w.hand = true;
}

World::World(const std::vector<BlockState>& blocks, const WorldOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->build(blocks, {}, options);
}

World::World(const Scene& scene, const WorldOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->build(scene.blocks, scene.distractors, options);
}

World::World(const kinematics::RobotModel& robot, const Scene& scene, const WorldOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->arm = make_arm_geometry(robot, scene.arm_differences);
  impl_->build(scene.blocks, scene.distractors, options);
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::step(Duration dt) {
  Impl& w = *impl_;
  w.pending_ns += dt.count();
  bool stepped = false;
  while (w.pending_ns >= w.timestep_ns) {
    w.control();
    mj_step(w.model.get(), w.data.get());
    w.pending_ns -= w.timestep_ns;
    ++w.steps;
    stepped = true;
  }
  // mj_step leaves body poses one step behind the integrated positions; bring them up to date so
  // the tool pose and the render primitives match the joint and block state.
  if (stepped) mj_kinematics(w.model.get(), w.data.get());
}

Duration World::time() const {
  return Duration{impl_->steps * impl_->timestep_ns};
}
Duration World::timestep() const {
  return Duration{impl_->timestep_ns};
}

std::size_t World::block_count() const {
  return impl_->block_qpos.size();
}

namespace {
// A free joint's qpos: position, then the quaternion (w, x, y, z).
Transform free_body_pose(const mjtNum* q) {
  return make_transform(Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix(),
                        Vec3(q[0], q[1], q[2]));
}
}  // namespace

BlockState World::block(std::size_t index) const {
  const Impl& w = *impl_;
  BlockState b = w.initial_blocks.at(index);
  b.T_world_block = free_body_pose(w.data->qpos + w.block_qpos[index]);
  return b;
}

std::size_t World::distractor_count() const {
  return impl_->distractor_qpos.size();
}

DistractorState World::distractor(std::size_t index) const {
  const Impl& w = *impl_;
  DistractorState d = w.initial_distractors.at(index);
  d.T_world_object = free_body_pose(w.data->qpos + w.distractor_qpos[index]);
  return d;
}

std::vector<BlockState> World::blocks() const {
  std::vector<BlockState> out;
  out.reserve(block_count());
  for (std::size_t i = 0; i < block_count(); ++i) out.push_back(block(i));
  return out;
}

double World::block_speed_m_s(std::size_t index) const {
  const mjtNum* v = impl_->data->qvel + impl_->block_dof.at(index);
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

bool World::has_arm() const {
  return impl_->arm.has_value();
}

ArmTruth World::arm() const {
  const Impl& w = *impl_;
  ArmTruth t;
  if (!w.arm) return t;
  const mjData* d = w.data.get();
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    t.joint_positions_rad[j] = d->qpos[w.joint_qpos[j]];
    t.joint_velocities_rad_s[j] = d->qvel[w.joint_dof[j]];
    t.joint_torques_nm[j] = d->ctrl[w.joint_actuator[j]];
  }
  t.finger_m = d->qpos[w.finger_qpos];
  const mjtNum* p = d->site_xpos + 3 * w.tool_site;
  const mjtNum* R = d->site_xmat + 9 * w.tool_site;
  Mat3 rot;
  rot << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  t.T_world_tool = make_transform(rot, Vec3(p[0], p[1], p[2]));
  return t;
}

ServoPlant& World::servo_plant(int servo_id) {
  for (auto& plant : impl_->plants) {
    if (plant->mount().id == servo_id) return *plant;
  }
  throw ArmlabError("sim: the simulated arm has no servo with ID " + std::to_string(servo_id) +
                    "; its servos are the ones in the robot config");
}

namespace {
// What a servo emulator owns: a plant that forwards to the world's (which the world keeps).
class PlantHandle final : public ServoPlant {
 public:
  explicit PlantHandle(ServoPlant& plant) : plant_(plant) {}
  void step(const PlantCommand& command, double dt_s) override { plant_.step(command, dt_s); }
  PlantState state() const override { return plant_.state(); }

 private:
  ServoPlant& plant_;
};
}  // namespace

std::unique_ptr<ServoPlant> World::servo_plant_handle(int servo_id) {
  return std::make_unique<PlantHandle>(servo_plant(servo_id));
}

std::vector<int> World::servo_ids() const {
  std::vector<int> ids;
  for (const auto& plant : impl_->plants) ids.push_back(plant->mount().id);
  return ids;
}

const std::string& World::mjcf() const {
  return impl_->xml;
}

void World::append_render_primitives(RenderScene& out) const {
  const mjModel* m = impl_->model.get();
  const mjData* d = impl_->data.get();
  for (int g = 0; g < m->ngeom; ++g) {
    if (g == impl_->board_geom) continue;  // the board scene draws the board with its tags
    RenderPrimitive p;
    switch (m->geom_type[g]) {
      case mjGEOM_BOX:
        p.shape = RenderShape::kBox;
        break;
      case mjGEOM_CYLINDER:
        p.shape = RenderShape::kCylinder;
        break;
      case mjGEOM_SPHERE:
        p.shape = RenderShape::kSphere;
        break;
      case mjGEOM_CAPSULE:
        p.shape = RenderShape::kCapsule;
        break;
      case mjGEOM_PLANE:
        p.shape = RenderShape::kPlane;
        break;
      default:
        continue;
    }
    const mjtNum* pos = d->geom_xpos + 3 * g;
    const mjtNum* R = d->geom_xmat + 9 * g;
    Mat3 rot;
    rot << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    p.T_world_geom = make_transform(rot, Vec3(pos[0], pos[1], pos[2]));
    p.half_size_m = Vec3(m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]);
    const float* rgba = m->geom_rgba + 4 * g;
    p.albedo = {rgba[0], rgba[1], rgba[2]};
    p.specular = kPaintSpecular;  // painted blocks, the arm's plastic and anodised links
    out.primitives.push_back(p);
  }
}

}  // namespace armlab::sim
