// `armlabd run`: the daemon. Starts the cell (today the simulated one: MuJoCo behind emulated
// servos on a pty, the control loop as a realtime thread), serves the control socket that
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

#include "armlab/camera/snapshot.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/core/paths.hpp"
#include "armlab/cell/motion.hpp"
#include "armlab/cell/sim_cell.hpp"
#include "armlab/cell/snapshots.hpp"
#include "armlab/daemon/control_server.hpp"
#include "armlab/daemon/request_handler.hpp"
#include "blocked_signals.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

struct RunOptions {
  std::string config;
  std::string scene = "pick_n_stack";
  std::optional<std::uint64_t> seed;
  std::string socket;
  std::string port;
  std::string snapshots = "runs";
  std::size_t max_clients = ControlServerOptions{}.max_clients;
  bool realtime_scheduling = true;
};

std::shared_ptr<spdlog::logger> make_logger() {
  std::shared_ptr<spdlog::logger> logger;
  if (std::getenv("JOURNAL_STREAM")) {
    logger = std::make_shared<spdlog::logger>("armlabd", std::make_shared<spdlog::sinks::systemd_sink_mt>("armlabd"));
  } else {
    logger = std::make_shared<spdlog::logger>("armlabd", std::make_shared<spdlog::sinks::stdout_color_sink_mt>());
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

int run_daemon(const RunOptions& o) {
  auto log = make_logger();
  if (!o.port.empty()) {
    std::cerr << "armlabd run: --port " << o.port
              << ": the daemon drives the simulated cell only so far (the camera and vision of the real cell are "
                 "not wired yet); for the real arm use `armlabd waypoints --port " << o.port << "` or `armlabd servo`\n";
    return kExitUsage;
  }
  cell::SimCellConfig config = cell::load_sim_cell_config(config_dir(o.config), o.scene, o.seed);
  const std::filesystem::path socket_path = o.socket.empty() ? default_socket_path() : std::filesystem::path(o.socket);

  BlockedSignals signals{SIGTERM, SIGINT, SIGHUP, SIGUSR1};
  ControlServerOptions server_options;
  server_options.max_clients = o.max_clients;
  // First: a second daemon, or something else at the path, stops it before it touches the arm.
  ControlServer server(socket_path, server_options);
  cell::SimCellOptions cell_options;
  cell_options.realtime_scheduling = o.realtime_scheduling;
  const std::string scene = config.scene.name;
  const std::uint64_t seed = config.scene.seed;
  std::unique_ptr<cell::Cell> cell = cell::make_realtime_cell(std::move(config), cell_options);
  RequestHandler handler(*cell);
  // Ready means the control loop has published its first state: before it, status would answer
  // with the empty state (disabled, 0 ticks) although the arm is holding.
  for (int waited_ms = 0; cell->controller().state().ticks == 0; ++waited_ms) {
    if (waited_ms >= 2000) throw ArmlabError("the control loop did not tick within 2 s of starting");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  log->info("running: scene {} (seed {}), {}; control socket {}", scene, seed,
            cell->describe(), socket_path.string());

  std::uint64_t watchdog_us = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_us) > 0;
  sd_notifyf(0, "READY=1\nSTATUS=running the simulated cell, socket %s", socket_path.c_str());
  auto last_ping = std::chrono::steady_clock::now();
  int signal = 0;
  std::size_t snapshots = 0;
  const auto handle = [&](const Request& r, SteadyTime received) {
    return handler.handle(r, received);
  };
  while (signal == 0) {
    if (server.poll(std::chrono::milliseconds(20), handle, signals.fd())) {
      for (int s = signals.take(); s != 0 && signal == 0; s = signals.take()) {
        if (s == SIGUSR1) {
          snapshots = write_signal_snapshot(*cell, o.snapshots, snapshots, *log);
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
  log->info("{}: stopping: the arm brakes to rest, goes to its sleep pose, then the torque goes off", strsignal(signal));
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
    const std::string failed = cell::wait_for_move(*cell, park.value("id", 0U), until, {}, [&] { cell->advance(); });
    if (failed.empty()) log->info("at the sleep pose");
    else log->warn("the arm did not reach its sleep pose: {}", failed);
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
  auto* cmd = app.add_subcommand("run", "run the daemon: the cell, the control socket (armlabctl), systemd notify");
  cmd->add_option("--scene", o->scene, "the simulated cell's scene (a name in <config>/sim/ or a file)");
  add_seed_option(*cmd, o->seed, "seed for the scene's random blocks (default: the scene's)");
  cmd->add_option("--socket", o->socket, "control socket path (default: $ARMLABD_SOCKET, $RUNTIME_DIRECTORY, /run/armlabd, /tmp)");
  cmd->add_option("--port", o->port, "serial port of a real arm (not yet: the daemon runs the simulated cell)");
  cmd->add_option("--snapshots", o->snapshots,
                  "folder for the snapshots SIGUSR1 writes (snapshot_NNN)");
  cmd->add_option("--max-clients", o->max_clients,
                  "control socket clients served at once (the rest are refused)")
      ->check(CLI::Range(1, 4096));
  cmd->add_flag("--realtime,!--no-realtime", o->realtime_scheduling, "try SCHED_FIFO and mlockall for the control thread");
  cmd->add_option("--config", o->config, "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->callback([o, &exit_code] { exit_code = run_daemon(*o); });
}

}  // namespace armlab::daemon
