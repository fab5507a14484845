// `armlabd run`: the daemon. Starts the cell that <config>/armlabd.yaml chooses (cell: sim, MuJoCo
// behind emulated servos on a pty; cell: hardware, the real arm on its serial port and a camera
// source; the same control stack either way), serves the control socket that
// armlabctl talks to, tells systemd when it is ready and pings its watchdog only while the control
// loop is ticking, and turns SIGTERM or Ctrl-C into a controlled stop: the arm brakes to rest, lies
// down at its sleep pose, the torque goes off, the socket file goes away, exit 0. SIGUSR1 writes a
// snapshot of the cell (as in `sim run`); SIGHUP reloads what can change while it runs (the state
// folder; the task files, which are read when a task starts, are checked and their errors logged)
// and says what needs a restart. The planner thread (daemon/task_service.hpp) runs the tasks the
// socket's task_run starts.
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
#include "armlab/daemon/task_files.hpp"
#include "armlab/daemon/task_service.hpp"
#include "blocked_signals.hpp"
#include "commands.hpp"
#include "web_bridge.hpp"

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
  std::string task_time_limit = "600 s";
  std::string web;  // "off", or ADDRESS:PORT (overrides armlabd.yaml's web:)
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

// Where results, telemetry and snapshots go: armlabd.yaml's state_dir, else the default.
std::filesystem::path state_dir_of(const cell::CellConfig& c) {
  return c.state_dir.empty() ? cell::default_state_dir() : c.state_dir;
}

// armlabd.yaml with the command line's overrides.
cell::CellConfig daemon_config(const RunOptions& o, const std::filesystem::path& dir) {
  cell::CellConfig c = cell::load_cell_config_in(dir);
  if (o.web == "off") {
    c.web.enabled = false;
  } else if (!o.web.empty()) {
    const std::size_t colon = o.web.rfind(':');
    unsigned port = 0;
    const char* digits = colon == std::string::npos ? nullptr : o.web.c_str() + colon + 1;
    if (digits == nullptr || std::sscanf(digits, "%u", &port) != 1 || port > 65535) {
      throw CLI::ValidationError("--web", o.web + ": give off, or ADDRESS:PORT (127.0.0.1:8080)");
    }
    c.web.enabled = true;
    c.web.address = o.web.substr(0, colon);
    c.web.port = port;
  }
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
// `tasks` learns the scene (for the records) and the mode.
std::unique_ptr<cell::Cell> start_cell(const cell::CellConfig& c, const std::filesystem::path& dir,
                                       const std::shared_ptr<spdlog::logger>& log,
                                       TaskServiceConfig& tasks) {
  const cell::ControlStackOptions stack = stack_options(c, log);
  if (c.cell == cell::CellKind::kSim) {
    cell::SimCellConfig sim =
        cell::load_sim_cell_config(dir, c.sim.scene_file.string(), c.sim.seed);
    log->info("the simulated cell: scene {} (seed {})", sim.scene.name, sim.scene.seed);
    tasks.scene = sim.scene.name;
    tasks.seed = sim.scene.seed;
    tasks.mode = "realtime";
    cell::SimCellOptions options;
    options.stack = stack;
    return cell::make_realtime_cell(std::move(sim), options);
  }
  const cell::HardwareBodyConfig& hw = *c.hardware;
  const kinematics::RobotModel robot = kinematics::load_robot_model(dir / "rx200.yaml");
  std::unique_ptr<camera::FrameSource> source;
  if (hw.camera.source == cell::CameraSourceKind::kRealSense) {
    source = make_realsense_source(hw.camera, c.file);
    log->info("the real arm on {}, camera: RealSense {}x{} at {} Hz", hw.port, hw.camera.width_px,
              hw.camera.height_px, hw.camera.frame_rate_hz);
  } else {
    camera::ReplayOptions replay;
    replay.rate_hz = hw.camera.frame_rate_hz;
    replay.loop = hw.camera.loop;
    replay.start = MonotonicClock().now();  // the cell's clock: frames from now on
    source = std::make_unique<camera::ReplaySource>(hw.camera.replay_dir, replay);
    log->info("the real arm on {}, camera: replay of {} ({} Hz{})", hw.port,
              hw.camera.replay_dir.string(), hw.camera.frame_rate_hz,
              hw.camera.loop ? ", looping" : "");
  }
  tasks.mode = "hardware";
  cell::HardwareCellOptions options;
  options.port = hw.port;
  options.stack = stack;
  options.reply_margin = from_seconds(hw.reply_margin_s);
  return cell::make_hardware_cell(robot, std::move(source), options);
}

// SIGHUP: armlabd.yaml read again. A file with errors changes nothing (and says why); the state
// folder changes at once; the task files are read when a task starts, so they are only checked
// here; anything else that changed needs a restart, and the log says so.
void reload(const RunOptions& o, const std::filesystem::path& dir, cell::CellConfig& running,
            TaskService& tasks, spdlog::logger& log) {
  cell::CellConfig next;
  try {
    next = daemon_config(o, dir);
  } catch (const std::exception& e) {
    log.error("SIGHUP: the config has errors, so the running one stays:\n{}", e.what());
    return;
  }
  if (next.state_dir != running.state_dir) {
    const std::filesystem::path state = state_dir_of(next);
    tasks.set_state_dir(state);
    log.info("SIGHUP: results now go to {}", (state / "results.jsonl").string());
  }
  cell::CellConfig compared = next;
  compared.state_dir = running.state_dir;
  if (cell::describe(compared) != cell::describe(running) ||
      compared.socket_group != running.socket_group) {
    log.warn(
        "SIGHUP: the cell, control, safety or socket settings changed; they apply at the next "
        "restart (systemctl restart armlabd): now {}",
        cell::describe(next));
  }
  std::size_t bad = 0;
  const std::vector<std::string> names = shipped_tasks(dir);
  for (const std::string& name : names) {
    config::Diagnostics diagnostics;
    if (!load_checked_task(dir, resolve_task(dir, name), diagnostics)) {
      ++bad;
      std::string lines;
      for (const auto& d : diagnostics.items()) lines += "\n" + d.str();
      log.error("SIGHUP: task {} has errors (it will be refused until fixed):{}", name, lines);
    }
  }
  log.info("SIGHUP: reloaded {}; {} task files in {}, {} with errors",
           next.file.empty() ? std::string("the built-in defaults") : next.file.string(),
           names.size(), (dir / "tasks").string(), bad);
  running.state_dir = next.state_dir;
}

int run_daemon(const RunOptions& o) {
  auto log = make_logger();
  const std::filesystem::path dir = config_dir(o.config);
  cell::CellConfig config = daemon_config(o, dir);
  const auto time_limit = parse_quantity(o.task_time_limit, Quantity::kTime);
  if (!time_limit || *time_limit <= 0.0) {
    throw CLI::ValidationError("--time-limit", o.task_time_limit + ": give a time, e.g. '600 s'");
  }
  const std::filesystem::path socket_path =
      config.socket.empty() ? default_socket_path() : config.socket;
  const std::filesystem::path snapshots =
      !o.snapshots.empty() ? std::filesystem::path(o.snapshots) : state_dir_of(config);
  log->info("config: {}", cell::describe(config));

  BlockedSignals signals{SIGTERM, SIGINT, SIGHUP, SIGUSR1};
  ControlServerOptions server_options;
  server_options.max_clients = o.max_clients;
  server_options.group = config.socket_gid;
  // First: a second daemon, or something else at the path, stops it before it touches the arm.
  ControlServer server(socket_path, server_options);
  TaskServiceConfig task_config;
  task_config.config_dir = dir;
  task_config.state_dir = state_dir_of(config);
  task_config.time_limit_s = *time_limit;
  const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
  std::unique_ptr<cell::Cell> cell = start_cell(config, dir, log, task_config);
  TaskService tasks(*cell, board, task_config);  // (destroyed first: a task ends before the cell)
  RequestHandler handler(*cell, &tasks);
  // The page can be lost without the arm: a port held by another program is logged, not fatal.
  std::unique_ptr<WebBridge> web;
  try {
    web = std::make_unique<WebBridge>(config.web, *cell, handler, tasks, log);
  } catch (const ArmlabError& e) {
    log->error("{}; the daemon runs without the page", e.what());
  }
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
  const auto handle = [&](const Request& r, SteadyTime received, const Requester& by) {
    if (moves_the_arm(r.command)) {
      log->info("{} from uid {} (pid {})", describe_move(r), by.uid, by.pid);
    }
    return handler.handle(r, received, by);
  };
  while (signal == 0) {
    if (server.poll(std::chrono::milliseconds(20), handle, signals.fd())) {
      for (int s = signals.take(); s != 0 && signal == 0; s = signals.take()) {
        if (s == SIGUSR1) {
          written = write_signal_snapshot(*cell, snapshots, written, *log);
        } else if (s == SIGHUP) {
          reload(o, dir, config, tasks, *log);
        } else {
          signal = s;
        }
      }
    }
    if (web) web->step();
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
  web.reset();  // no more moves from the page
  if (tasks.cancel()) log->info("the running task is cancelled");
  tasks.wait();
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
  // Two callbacks, not a flag on the optional: CLI11 2.1 sets an optional<bool> flag to false
  // when it is not given, and the config's control.realtime was then never used.
  cmd->add_flag_callback(
      "--realtime", [o] { o->realtime_scheduling = true; },
      "try SCHED_FIFO and mlockall for the control thread (default: armlabd.yaml's "
      "control.realtime)");
  cmd->add_flag_callback(
      "--no-realtime", [o] { o->realtime_scheduling = false; },
      "run the control thread at normal priority, whatever armlabd.yaml's control.realtime says");
  cmd->add_option("--config", o->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->add_option("--web", o->web,
                  "the web page and /metrics: 'off', or ADDRESS:PORT (PORT 0: any free one; "
                  "default: armlabd.yaml's web:)");
  cmd->add_option("--time-limit", o->task_time_limit,
                  "a task still running after this long is stopped (default '600 s')");
  cmd->callback([o, &exit_code] { exit_code = run_daemon(*o); });
}

}  // namespace armlab::daemon
