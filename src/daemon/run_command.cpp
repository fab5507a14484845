// `armlabd run`: the daemon. Starts the cell that <config>/armlabd.yaml chooses (cell: sim, MuJoCo
// behind emulated servos on a pty; cell: hardware, the real arm on its serial port and a camera
// source; the same control stack either way), serves the control socket that
// armlabctl talks to, tells systemd when it is ready and pings its watchdog only while the control
// loop is ticking, and turns SIGTERM or Ctrl-C into a controlled stop: the arm brakes to rest, lies
// down at its sleep pose, the torque goes off, the socket file goes away, exit 0. SIGUSR1 writes a
// snapshot of the cell (as in `sim run`); SIGHUP is logged and ignored until reload exists.
//
// Logs go to journald when systemd runs it (JOURNAL_STREAM set), to the console otherwise.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <thread>

#include "armlab/camera/replay_source.hpp"
#include "armlab/camera/snapshot.hpp"
#include "armlab/cell/cell_config.hpp"
#include "armlab/cell/hardware_cell.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/cell/sim_cell.hpp"
#include "armlab/cell/snapshots.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/core/paths.hpp"
#include "armlab/daemon/control_server.hpp"
#include "armlab/daemon/request_handler.hpp"
#include "blocked_signals.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

struct RunOptions {
  std::string config;
  // Each set one overrides armlabd.yaml.
  std::optional<std::string> scene;
  std::optional<std::uint64_t> seed;
  std::string socket;
  std::string port;  // the hardware cell on this port (the camera from armlabd.yaml's hardware:)
  std::string snapshots;
  std::size_t max_clients = ControlServerOptions{}.max_clients;
  std::optional<bool> realtime_scheduling;
};

std::shared_ptr<spdlog::logger> make_logger() {
  std::shared_ptr<spdlog::logger> logger;
  if (std::getenv("JOURNAL_STREAM")) {
    logger = std::make_shared<spdlog::logger>(
        "armlabd", std::make_shared<spdlog::sinks::systemd_sink_mt>("armlabd"));
  } else {
    logger = std::make_shared<spdlog::logger>(
        "armlabd", std::make_shared<spdlog::sinks::stdout_color_sink_mt>());
  }
  spdlog::set_default_logger(logger);
  return logger;
}

// SIGUSR1, as in `sim run`: the running cell as the camera sees it, with the ground truth, into
// dir/snapshot_NNN. Returns the count written so far.
std::size_t write_signal_snapshot(cell::Cell& cell, const std::filesystem::path& dir,
                                  std::size_t written, spdlog::logger& log) {
  const Result<std::filesystem::path> to = cell::write_numbered_snapshot(cell, dir, written);
  if (!to) {
    log.error("SIGUSR1: snapshot failed: {} (--snapshots chooses the folder)", to.error().message);
    return written;
  }
  log.info("SIGUSR1: snapshot written to {}", to->string());
  return written + 1;
}

// armlabd.yaml with the command line's overrides.
cell::CellConfig daemon_config(const RunOptions& o, const std::filesystem::path& dir) {
  cell::CellConfig c = cell::load_cell_config_in(dir);
  if (o.scene) {
    c.cell = cell::CellKind::kSim;
    c.sim.scene_file = cell::find_scene(dir, *o.scene);
  }
  if (o.seed) c.sim.seed = o.seed;
  if (!o.port.empty()) {
    if (!c.hardware) {
      throw ConfigError(
          {{(c.file.empty() ? dir / "armlabd.yaml" : c.file).string(), 0, 0, "hardware",
            "--port " + o.port +
                " runs the real arm, whose camera comes from the hardware: section "
                "of armlabd.yaml, and there is none: add one (docs/config.md)"}});
    }
    c.cell = cell::CellKind::kHardware;
    c.hardware->port = o.port;
  }
  if (!o.socket.empty()) c.socket = o.socket;
  if (o.realtime_scheduling) c.control.realtime_scheduling = *o.realtime_scheduling;
  return c;
}

cell::ControlStackOptions stack_options(const cell::CellConfig& c,
                                        const std::shared_ptr<spdlog::logger>& log) {
  cell::ControlStackOptions s;
  s.rate_hz = c.control.rate_hz;
  s.realtime_scheduling = c.control.realtime_scheduling;
  s.safety = c.safety;
  s.logger = log;
  return s;
}

// The body armlabd.yaml chose, started: the arm holding where it lay, the control loop ticking.
std::unique_ptr<cell::Cell> start_cell(const cell::CellConfig& c, const std::filesystem::path& dir,
                                       const std::shared_ptr<spdlog::logger>& log) {
  const cell::ControlStackOptions stack = stack_options(c, log);
  if (c.cell == cell::CellKind::kSim) {
    cell::SimCellConfig sim =
        cell::load_sim_cell_config(dir, c.sim.scene_file.string(), c.sim.seed);
    log->info("the simulated cell: scene {} (seed {})", sim.scene.name, sim.scene.seed);
    cell::SimCellOptions options;
    options.stack = stack;
    return cell::make_realtime_cell(std::move(sim), options);
  }
  const cell::HardwareBodyConfig& hw = *c.hardware;
  const kinematics::RobotModel robot = kinematics::load_robot_model(dir / "rx200.yaml");
  std::unique_ptr<camera::FrameSource> source;
  if (hw.camera.source == cell::CameraSourceKind::kRealSense) {
    throw ConfigError(
        {{c.file.string(), 0, 0, "hardware.camera.source",
          "realsense: the RealSense frame source is not built yet; use source: replay with "
          "dir: a folder of snapshots (`armlabd sim snapshot` writes them)"}});
  }
  camera::ReplayOptions replay;
  replay.rate_hz = hw.camera.frame_rate_hz;
  replay.loop = hw.camera.loop;
  replay.start = MonotonicClock().now();  // the cell's clock: frames from now on
  source = std::make_unique<camera::ReplaySource>(hw.camera.replay_dir, replay);
  log->info("the real arm on {}, camera: replay of {} ({} Hz{})", hw.port,
            hw.camera.replay_dir.string(), hw.camera.frame_rate_hz,
            hw.camera.loop ? ", looping" : "");
  cell::HardwareCellOptions options;
  options.port = hw.port;
  options.stack = stack;
  options.reply_margin = from_seconds(hw.reply_margin_s);
  return cell::make_hardware_cell(robot, std::move(source), options);
}

int run_daemon(const RunOptions& o) {
  auto log = make_logger();
  const std::filesystem::path dir = config_dir(o.config);
  const cell::CellConfig config = daemon_config(o, dir);
  const std::filesystem::path socket_path =
      config.socket.empty() ? default_socket_path() : config.socket;
  const std::filesystem::path snapshots =
      !o.snapshots.empty()
          ? std::filesystem::path(o.snapshots)
          : (config.state_dir.empty() ? cell::default_state_dir() : config.state_dir);
  log->info("config: {}", cell::describe(config));

  BlockedSignals signals{SIGTERM, SIGINT, SIGHUP, SIGUSR1};
  ControlServerOptions server_options;
  server_options.max_clients = o.max_clients;
  // First: a second daemon, or something else at the path, stops it before it touches the arm.
  ControlServer server(socket_path, server_options);
  std::unique_ptr<cell::Cell> cell = start_cell(config, dir, log);
  RequestHandler handler(*cell);
  // Ready means the control loop has published its first state: before it, status would answer
  // with the empty state (disabled, 0 ticks) although the arm is holding.
  for (int waited_ms = 0; cell->controller().state().ticks == 0; ++waited_ms) {
    if (waited_ms >= 2000)
      throw ArmlabError("the control loop did not tick within 2 s of starting");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  log->info("running: {}; control socket {}", cell->describe(), socket_path.string());

  std::uint64_t watchdog_us = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_us) > 0;
  sd_notifyf(0, "READY=1\nSTATUS=%s, socket %s", cell->describe().c_str(), socket_path.c_str());
  auto last_ping = std::chrono::steady_clock::now();
  int signal = 0;
  std::size_t written = 0;
  const auto handle = [&](const Request& r, SteadyTime received) {
    return handler.handle(r, received);
  };
  while (signal == 0) {
    if (server.poll(std::chrono::milliseconds(20), handle, signals.fd())) {
      for (int s = signals.take(); s != 0 && signal == 0; s = signals.take()) {
        if (s == SIGUSR1) {
          written = write_signal_snapshot(*cell, snapshots, written, *log);
        } else if (s == SIGHUP) {
          log->warn(
              "SIGHUP: reloading the config is not supported yet; ignored (restart the daemon to "
              "apply changes)");
        } else {
          signal = s;
        }
      }
    }
    // Ping only while the control loop is alive: a stuck loop lets systemd restart the daemon.
    const auto now = std::chrono::steady_clock::now();
    if (watchdog && now - last_ping > std::chrono::microseconds(watchdog_us / 4)) {
      if (handler.control_alive(std::chrono::milliseconds(200))) {
        sd_notify(0, "WATCHDOG=1");
        last_ping = now;
      } else {
        log->error("the control loop has not ticked for 200 ms: not pinging the watchdog");
      }
    }
  }
  log->info(
      "{}: stopping: the arm brakes to rest, goes to its sleep pose, then the torque goes off",
      strsignal(signal));
  sd_notify(0, "STOPPING=1");
  (void)cell::brake_to_rest(*cell, handler.command_ids().take(), 2.0);
  // Torque off drops the arm where it is: lay it down at its sleep pose first (within systemd's
  // 10 s stop timeout), unless it is in a fault or e-stop, where it holds until the torque goes.
  Request park_request;
  park_request.command = Request::Command::kPose;
  park_request.pose = Request::Pose::kSleep;
  const nlohmann::json park = handler.handle(park_request);
  if (park.value("ok", false)) {
    const TimePoint until = cell->now() + from_seconds(park.value("duration_s", 0.0) + 2.0);
    const std::string failed =
        cell::wait_for_move(*cell, park.value("id", 0U), until, {}, [&] { cell->advance(); });
    if (failed.empty())
      log->info("at the sleep pose");
    else
      log->warn("the arm did not reach its sleep pose: {}", failed);
  } else {
    log->warn("not going to the sleep pose: {}", park.value("error", ""));
  }
  const std::string report = cell->stop();
  log->info("stopped\n{}", report);
  return kExitOk;
}

}  // namespace

void add_run_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand(
      "run", "run the daemon: the cell, the control socket (armlabctl), systemd notify");
  cmd->add_option("--scene", o->scene,
                  "run the simulated cell on this scene (a name in <config>/sim/ or a file)");
  add_seed_option(*cmd, o->seed, "seed for the scene's random blocks (default: the scene's)");
  cmd->add_option(
      "--socket", o->socket,
      "control socket path (default: $ARMLABD_SOCKET, $RUNTIME_DIRECTORY, /run/armlabd, /tmp)");
  cmd->add_option(
      "--port", o->port,
      "run the real arm on this serial port (its camera from armlabd.yaml's hardware:)");
  cmd->add_option(
      "--snapshots", o->snapshots,
      "folder for the snapshots SIGUSR1 writes (snapshot_NNN; default: armlabd.yaml's state_dir)");
  cmd->add_option("--max-clients", o->max_clients,
                  "control socket clients served at once (the rest are refused)")
      ->check(CLI::Range(1, 4096));
  cmd->add_flag("--realtime,!--no-realtime", o->realtime_scheduling,
                "try SCHED_FIFO and mlockall for the control thread (default: armlabd.yaml's "
                "control.realtime)");
  cmd->add_option("--config", o->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->callback([o, &exit_code] { exit_code = run_daemon(*o); });
}

}  // namespace armlab::daemon
