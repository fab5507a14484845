#include "armlab/daemon/sim_cell.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdio>
#include <thread>

#include "armlab/arm/serial_arm.hpp"
#include "armlab/control/control_loop.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/daemon/lockstep_arm.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "armlab/sim_camera/camera_renderer.hpp"
#include "armlab/sim_camera/world_camera.hpp"

namespace armlab::daemon {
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

// The scene's camera: renders a world into a snapshot with its truth.
class CellCamera {
 public:
  CellCamera(const sim::World& world, const SimCellConfig& c, const SimCellOptions& o)
      : view_(world, c.board, c.scene.lighting), renderer_(c.camera, render_options(c, o)) {}

  // Copies what the camera sees out of the world (cheap; the caller holds the world still).
  void capture(const sim::World& world, const sim::Scene& scene, TimePoint now) {
    view_.fill_render_scene(now, render_);
    truth_ = sim::world_truth(world, scene);
  }
  // Renders what capture() took (the expensive part, without holding the world).
  camera::Snapshot render(const sim::Scene& scene, TimePoint now) {
    camera::Snapshot s;
    renderer_.render(render_, scene.T_world_camera, now, s.frame);
    s.frame.sequence = ++sequence_;
    s.truth = truth_;
    return s;
  }

 private:
  sim::WorldRenderScene view_;
  sim::CameraRenderer renderer_;
  sim::RenderScene render_;
  camera::SnapshotTruth truth_;
  std::uint64_t sequence_ = 0;
};

std::string bus_line(const control::ControllerState& s) {
  char line[160];
  std::snprintf(line, sizeof line, "bus: %llu reads, %llu partial, %llu timeouts, %llu write errors",
                static_cast<unsigned long long>(s.bus.reads), static_cast<unsigned long long>(s.bus.partial),
                static_cast<unsigned long long>(s.bus.timeouts), static_cast<unsigned long long>(s.bus.write_errors));
  return line;
}

// ---- lockstep ----------------------------------------------------------------------------------

class LockstepSimCell final : public SimCell {
 public:
  LockstepSimCell(SimCellConfig config, const SimCellOptions& o)
      : SimCell(std::move(config)),
        world_(config_.robot, config_.scene, world_options(config_)),
        arm_(config_.robot, o.faults, 1.0 / o.control_rate_hz,
             [this](const sim::ServoConfig& c) { return world_.servo_plant_handle(c.id); }),
        camera_(world_, config_, o),
        view_(world_, config_.board, config_.scene.lighting),
        source_(config_.camera, config_.scene.T_world_camera, view_, render_options(config_, o)),
        period_(from_seconds(1.0 / o.control_rate_hz)),
        rate_hz_(o.control_rate_hz) {}

  TimePoint now() const override { return arm_.clock().now(); }
  void advance() override {
    arm_.step();           // the controller ticks at now, the servos latch their drive
    world_.step(period_);  // the physics moves under that drive
  }
  control::Controller& controller() override { return arm_.controller(); }
  std::vector<sim::BlockState> blocks() override { return world_.blocks(); }
  sim::ArmTruth arm() override { return world_.arm(); }
  camera::Snapshot snapshot() override {
    camera_.capture(world_, config_.scene, now());
    return camera_.render(config_.scene, now());
  }
  camera::FrameSource& camera() override { return source_; }
  std::string finish() override {
    const auto& s = arm_.controller().state();
    char line[160];
    std::snprintf(line, sizeof line, "lockstep: %llu control ticks, %.2f s simulated\n",
                  static_cast<unsigned long long>(s.ticks), to_seconds(now()));
    return line + bus_line(s) + "\n";
  }
  std::string describe() const override {
    char line[80];
    std::snprintf(line, sizeof line, "lockstep at %.0f Hz on a virtual clock", rate_hz_);
    return line;
  }

 private:
  sim::World world_;
  LockstepArm arm_;
  CellCamera camera_;
  sim::WorldRenderScene view_;
  sim::SimCameraSource source_;
  Duration period_;
  double rate_hz_;
};

// ---- realtime ----------------------------------------------------------------------------------

// The world as the camera thread sees it: copied out while the emulator's thread (which steps
// the world) is held off, so the render itself runs without holding anything.
class HeldWorldView final : public sim::RenderSceneProvider {
 public:
  HeldWorldView(const sim::World& world, const SimCellConfig& c) : view_(world, c.board, c.scene.lighting) {}
  void attach(sim::PtyServer& server) { server_ = &server; }
  void fill_render_scene(TimePoint now, sim::RenderScene& scene) override {
    server_->with_bus([&](sim::ServoBus&) { view_.fill_render_scene(now, scene); });
  }

 private:
  sim::WorldRenderScene view_;
  sim::PtyServer* server_ = nullptr;
};

class RealtimeSimCell final : public SimCell {
 public:
  RealtimeSimCell(SimCellConfig config, const SimCellOptions& o)
      : SimCell(std::move(config)),
        world_(config_.robot, config_.scene, world_options(config_)),
        camera_(world_, config_, o),
        view_(world_, config_),
        source_(config_.camera, config_.scene.T_world_camera, view_, render_options(config_, o)),
        period_(from_seconds(1.0 / o.control_rate_hz)),
        rate_hz_(o.control_rate_hz) {
    auto bus = std::make_unique<sim::ServoBus>(o.faults);
    sim::add_arm_servos(*bus, config_.robot,
                        [this](const sim::ServoConfig& c) { return world_.servo_plant_handle(c.id); });
    sim::PtyServerOptions server_options;
    // The world holds still until the arm has started (the real arm rests on its sleep pose while
    // the servos are configured); from then on it moves in step with the servos.
    // The servos answer before the loop runs on, on time (their replies are due at set times).
    server_options.realtime_priority = 81;
    server_options.after_step = [this](Duration dt) {
      if (physics_on_.load(std::memory_order_acquire)) world_.step(dt);
    };
    server_ = std::make_unique<sim::PtyServer>(std::move(bus), clock_, server_options);
    view_.attach(*server_);

    dynamixel::SerialOptions serial_options;
    serial_options.baud = static_cast<std::uint32_t>(config_.robot.bus.baud);
    serial_options.margin = std::chrono::milliseconds(o.emulator_margin_ms);
    serial_ = std::make_unique<arm::SerialArm>(config_.robot, server_->path(), clock_, serial_options);
    serial_->arm().start_or_throw(clock_.now());
    physics_on_.store(true, std::memory_order_release);

    control::ControllerConfig cc = control::ControllerConfig::from(config_.robot, serial_->arm().config());
    cc.rate_hz = o.control_rate_hz;
    controller_ = std::make_unique<control::Controller>(cc, serial_->arm());
    // Always: the loop posts its safety transitions to a ring; the writer's thread logs them.
    writer_ = std::make_unique<control::TelemetryWriter>(
        *controller_, o.telemetry_csv, o.logger ? o.logger : spdlog::default_logger(),
        config_.robot.joint_names());
    writer_->start();
    loop_ = std::make_unique<control::ControlLoop>(
        *controller_, control::ControlLoopOptions{o.control_rate_hz, o.realtime_scheduling, 80, o.control_tick_hook});
    loop_status_ = loop_->start();
    next_ = clock_.now();
  }

  ~RealtimeSimCell() override { (void)finish(); }

  TimePoint now() const override { return clock_.now(); }
  void advance() override {
    next_ += period_;
    const Duration wait = next_ - clock_.now();
    if (wait > Duration{0}) std::this_thread::sleep_for(wait);
    else next_ = clock_.now();  // fell behind (a snapshot, a slow plan): don't try to catch up
    if (loop_) loop_->rethrow_if_failed();
    else if (failed_) std::rethrow_exception(failed_);
  }
  control::Controller& controller() override { return *controller_; }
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
  camera::Snapshot snapshot() override {
    const TimePoint t = now();
    server_->with_bus([&](sim::ServoBus&) { camera_.capture(world_, config_.scene, t); });
    return camera_.render(config_.scene, t);
  }
  camera::FrameSource& camera() override { return source_; }
  std::string finish() override {
    if (!loop_) return report_;
    const control::ControllerState s = controller_->state();
    loop_->stop();
    if (writer_) {
      writer_->stop();
      writer_->drain();
    }
    (void)serial_->arm().set_torque(false);
    failed_ = loop_->error();
    const std::string failure =
        loop_->failed() ? "control loop stopped by an exception (" + loop_->failure() +
                              "): the arm was e-stopped and braked to rest, then torque off\n"
                        : "";
    const sim::PtyStats pty = server_->stats();
    char line[200];
    std::snprintf(line, sizeof line, "emulator: %llu reply bytes the client never read, %llu servo steps skipped\n",
                  static_cast<unsigned long long>(pty.bytes_dropped), static_cast<unsigned long long>(pty.steps_skipped));
    report_ = "realtime: control loop " + loop_status_ + "\n" + failure + loop_->report().table() + bus_line(s) + "\n" +
              line;
    loop_.reset();
    return report_;
  }
  std::string describe() const override {
    char line[200];
    std::snprintf(line, sizeof line, "realtime at %.0f Hz, servos on %s", rate_hz_, server_->path().c_str());
    return line;
  }

 private:
  MonotonicClock clock_;
  sim::World world_;
  CellCamera camera_;
  HeldWorldView view_;
  sim::SimCameraSource source_;
  std::atomic<bool> physics_on_{false};
  std::unique_ptr<sim::PtyServer> server_;
  std::unique_ptr<arm::SerialArm> serial_;
  std::unique_ptr<control::Controller> controller_;
  std::unique_ptr<control::TelemetryWriter> writer_;
  std::unique_ptr<control::ControlLoop> loop_;
  std::string loop_status_;
  std::string report_;
  std::exception_ptr failed_;  // the loop's exception, kept once finish() has let the loop go
  Duration period_;
  double rate_hz_;
  TimePoint next_{0};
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
  for (const fs::path& candidate : {config_dir / "sim" / scene, config_dir / "sim" / (scene + ".yaml")}) {
    if (fs::exists(candidate)) return candidate;
  }
  throw ArmlabError("no scene '" + scene + "': neither a file nor " + (config_dir / "sim" / scene).string() +
                    ".yaml (the scenes are the files in " + (config_dir / "sim").string() + ")");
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

}  // namespace armlab::daemon
