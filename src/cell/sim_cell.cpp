#include "armlab/cell/sim_cell.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>

#include "armlab/cell/lockstep_arm.hpp"
#include "armlab/cell/realtime_arm.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "armlab/sim_camera/world_camera.hpp"

namespace armlab::cell {
namespace fs = std::filesystem;

namespace {

sim::WorldOptions world_options(const SimCellConfig& c) {
  sim::WorldOptions o;
  o.initial_joints_rad = c.robot.sleep_rad;  // where the arm rests when the power comes on
  return o;
}

sim::RenderOptions render_options(const SimCellConfig& c, const SimCellOptions& o) {
  sim::RenderOptions r;
  r.seed = c.scene.seed;
  r.sensor_noise = o.sensor_noise;
  return r;
}

// The cell's one view of its world and its one camera: frames on the camera's schedule for
// whoever reads camera(), and snapshots on request, through the same renderer. `hold` runs its
// argument with the world held still (realtime: the emulator's thread steps the world).
class WorldCamera final : public sim::RenderSceneProvider {
 public:
  using Hold = std::function<void(const std::function<void()>&)>;

  WorldCamera(const sim::World& world, const SimCellConfig& c, const SimCellOptions& o)
      : world_(world),
        config_(c),
        view_(world, c.board, c.scene),
        source_(c.camera, c.scene.T_world_camera, *this, render_options(c, o)) {}

  void set_hold(Hold hold) { hold_ = std::move(hold); }
  camera::FrameSource& source() { return source_; }

  void fill_render_scene(TimePoint now, sim::RenderScene& scene) override {
    held([&] { view_.fill_render_scene(now, scene); });
  }

  // Copies what the camera sees and the truth out of the world together (cheap, with the world
  // held), then renders without holding it.
  camera::Snapshot snapshot(TimePoint now) {
    camera::Snapshot s;
    held([&] {
      view_.fill_render_scene(now, snapshot_scene_);
      s.truth = sim::world_truth(world_, config_.scene);
      const auto q = world_.arm().joint_positions_rad;
      s.arm_joints_rad.assign(q.begin(), q.end());
    });
    source_.render(snapshot_scene_, now, s.frame);
    s.frame.sequence = ++snapshots_;
    return s;
  }

 private:
  void held(const std::function<void()>& f) {
    if (hold_)
      hold_(f);
    else
      f();
  }

  const sim::World& world_;
  const SimCellConfig& config_;
  sim::WorldRenderScene view_;
  sim::SimCameraSource source_;
  sim::RenderScene snapshot_scene_;
  std::uint64_t snapshots_ = 0;
  Hold hold_;
};

// ---- lockstep ----------------------------------------------------------------------------------

class LockstepSimCell final : public SimCell {
 public:
  LockstepSimCell(SimCellConfig config, const SimCellOptions& o)
      : SimCell(std::move(config)),
        world_(config_.robot, config_.scene, world_options(config_)),
        arm_(
            config_.robot, o.faults, 1.0 / o.stack.rate_hz,
            [this](const sim::ServoConfig& c) { return world_.servo_plant_handle(c.id); },
            [&o](control::ControllerConfig& cc) {
              if (o.stack.safety) cc.safety = *o.stack.safety;
              if (o.stack.configure) o.stack.configure(cc);
            }),
        camera_(world_, config_, o),
        period_(from_seconds(1.0 / o.stack.rate_hz)),
        rate_hz_(o.stack.rate_hz) {}

  TimePoint now() const override { return arm_.clock().now(); }
  void advance() override {
    arm_.step();           // the controller ticks at now, the servos latch their drive
    world_.step(period_);  // the physics moves under that drive
  }
  control::Controller& controller() override { return arm_.controller(); }
  camera::FrameSource& camera() override { return camera_.source(); }
  std::vector<sim::BlockState> blocks() override { return world_.blocks(); }
  sim::ArmTruth arm() override { return world_.arm(); }
  void guide_arm(const std::optional<kinematics::JointArray>& joints_rad) override {
    world_.set_hand(joints_rad);
  }
  camera::Snapshot snapshot() override { return camera_.snapshot(now()); }
  std::string stop() override { return arm_.stack().stop(); }
  std::string describe() const override {
    char line[80];
    std::snprintf(line, sizeof line, "lockstep at %.0f Hz on a virtual clock", rate_hz_);
    return line;
  }

 private:
  sim::World world_;
  LockstepArm arm_;
  WorldCamera camera_;
  Duration period_;
  double rate_hz_;
};

// ---- realtime ----------------------------------------------------------------------------------

class RealtimeSimCell final : public SimCell {
 public:
  RealtimeSimCell(SimCellConfig config, const SimCellOptions& o)
      : SimCell(std::move(config)),
        world_(config_.robot, config_.scene, world_options(config_)),
        camera_(world_, config_, o),
        rate_hz_(o.stack.rate_hz) {
    auto bus = std::make_unique<sim::ServoBus>(o.faults);
    sim::add_arm_servos(*bus, config_.robot, [this](const sim::ServoConfig& c) {
      return world_.servo_plant_handle(c.id);
    });
    sim::PtyServerOptions server_options;
    // The servos answer before the loop runs on, on time (their replies are due at set times).
    server_options.realtime_priority = 81;
    // The world holds still until the arm has started (the real arm rests on its sleep pose while
    // the servos are configured); from then on it moves in step with the servos.
    server_options.after_step = [this](Duration dt) {
      if (physics_on_.load(std::memory_order_acquire)) world_.step(dt);
    };
    server_ = std::make_unique<sim::PtyServer>(std::move(bus), clock_, server_options);
    camera_.set_hold([this](const std::function<void()>& f) {
      server_->with_bus([&](sim::ServoBus&) { f(); });
    });

    RealtimeArmOptions arm_options;
    arm_options.reply_margin = std::chrono::milliseconds(o.emulator_margin_ms);
    arm_options.on_started = [this] { physics_on_.store(true, std::memory_order_release); };
    arm_options.stack = o.stack;
    arm_ = std::make_unique<RealtimeArm>(config_.robot, server_->path(), arm_options);
  }

  ~RealtimeSimCell() override { (void)stop(); }

  TimePoint now() const override { return clock_.now(); }
  void advance() override { arm_->advance(); }
  control::Controller& controller() override { return arm_->controller(); }
  camera::FrameSource& camera() override { return camera_.source(); }
  std::vector<sim::BlockState> blocks() override {
    std::vector<sim::BlockState> out;
    server_->with_bus([&](sim::ServoBus&) { out = world_.blocks(); });
    return out;
  }
  sim::ArmTruth arm() override {
    sim::ArmTruth out;
    server_->with_bus([&](sim::ServoBus&) { out = world_.arm(); });
    return out;
  }
  void guide_arm(const std::optional<kinematics::JointArray>& joints_rad) override {
    server_->with_bus([&](sim::ServoBus&) { world_.set_hand(joints_rad); });
  }
  camera::Snapshot snapshot() override { return camera_.snapshot(now()); }
  std::optional<control::LoopReport> loop_report() const override {
    return arm_->stack().loop_report();
  }
  std::string stop() override {
    if (!report_.empty()) return report_;
    const std::string arm = arm_->stop();
    const sim::PtyStats pty = server_->stats();
    char line[200];
    std::snprintf(line, sizeof line,
                  "emulator: %llu reply bytes the client never read, %llu servo steps skipped\n",
                  static_cast<unsigned long long>(pty.bytes_dropped),
                  static_cast<unsigned long long>(pty.steps_skipped));
    report_ = arm + line;
    return report_;
  }
  std::string describe() const override {
    char line[200];
    std::snprintf(line, sizeof line, "realtime at %.0f Hz, servos on %s", rate_hz_,
                  server_->path().c_str());
    return line;
  }

 private:
  MonotonicClock clock_;
  sim::World world_;
  WorldCamera camera_;
  std::atomic<bool> physics_on_{false};
  std::unique_ptr<sim::PtyServer> server_;
  std::unique_ptr<RealtimeArm> arm_;
  std::string report_;
  double rate_hz_;
};

}  // namespace

std::unique_ptr<SimCell> make_lockstep_cell(SimCellConfig config, const SimCellOptions& options) {
  return std::make_unique<LockstepSimCell>(std::move(config), options);
}

std::unique_ptr<SimCell> make_realtime_cell(SimCellConfig config, const SimCellOptions& options) {
  return std::make_unique<RealtimeSimCell>(std::move(config), options);
}

fs::path find_scene(const fs::path& config_dir, const std::string& scene) {
  if (fs::exists(scene)) return scene;
  for (const fs::path& candidate :
       {config_dir / "sim" / scene, config_dir / "sim" / (scene + ".yaml")}) {
    if (fs::exists(candidate)) return candidate;
  }
  throw ArmlabError("no scene '" + scene + "': neither a file nor " +
                    (config_dir / "sim" / scene).string() + ".yaml (the scenes are the files in " +
                    (config_dir / "sim").string() + ")");
}

fs::path find_event_scene(const fs::path& config_dir, const std::string& event, int level) {
  const fs::path folder = config_dir / "sim";
  std::vector<fs::path> files;
  if (fs::is_directory(folder)) {
    for (const auto& entry : fs::directory_iterator(folder))
      if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<fs::path> found;
  std::vector<int> levels;
  for (const fs::path& file : files) {
    // A scene with errors is not a candidate (check-config reports it).
    config::Diagnostics diagnostics;
    sim::Scene scene;
    try {
      scene = sim::load_scene(file, std::nullopt, diagnostics);
    } catch (const ArmlabError&) {
      continue;
    }
    if (!diagnostics.empty() || scene.event != event) continue;
    levels.push_back(scene.level);
    if (scene.level == level) found.push_back(file);
  }
  // Beside the event's own scenes may be others of the same level (the accuracy scene): the one
  // named for the event, or for the event and level, is the event's.
  for (const fs::path& file : found) {
    const std::string stem = file.stem().string();
    if (found.size() == 1 || stem == event || stem == event + "_level" + std::to_string(level))
      return file;
  }
  if (found.size() > 1) {
    throw ArmlabError("two scenes in " + folder.string() + " are " + event + " level " +
                      std::to_string(level) + " (" + found[0].filename().string() + ", " +
                      found[1].filename().string() + "): name one with --scene");
  }
  std::string have;
  std::sort(levels.begin(), levels.end());
  for (int l : levels) have += (have.empty() ? "" : ", ") + std::to_string(l);
  throw ArmlabError(
      "no scene in " + folder.string() + " is " + event + " level " + std::to_string(level) +
      (have.empty() ? " (none is for " + event + ")" : " (its levels there: " + have + ")") +
      ": write one with `event: " + event + "` and `level: " + std::to_string(level) +
      "`, or name one with --scene");
}

SimCellConfig load_sim_cell_config(const fs::path& config_dir, const std::string& scene,
                                   std::optional<std::uint64_t> seed) {
  // Member by member: GCC 12 destroys the members already built twice when a later initialiser of
  // a braced aggregate throws (GCC bug 66139), which turned a config error into a double free.
  SimCellConfig c;
  c.robot = kinematics::load_robot_model(config_dir / "rx200.yaml");
  c.camera = camera::load_camera_config(config_dir / "camera.yaml");
  c.board = camera::load_board_config(config_dir / "board.yaml");
  config::Diagnostics diagnostics;
  c.scene = sim::load_scene(find_scene(config_dir, scene), seed, diagnostics);
  diagnostics.throw_if_any();
  return c;
}

}  // namespace armlab::cell
