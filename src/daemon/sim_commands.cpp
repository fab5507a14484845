// `armlabd sim servos`: the emulated arm's seven servos on a pseudo-terminal. Prints the tty path
// and serves until SIGINT or SIGTERM, so anyone can point a Dynamixel client (this project's
// `armlabd servo scan --port PATH`, the vendor SDK, a script) at it.

#include <signal.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "armlab/core/clock.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/faults.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "blocked_signals.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

struct SimServosOptions {
  std::string config;
  std::string faults;
  std::string link;
  bool wire_time = true;
};

int run_sim_servos(const SimServosOptions& o) {
  const Result<sim::FaultConfig> faults = sim::parse_faults(o.faults);
  if (!faults) {
    std::cerr << "armlabd: " << faults.error().message << "\n";
    return kExitUsage;
  }
  const kinematics::RobotModel model =
      kinematics::load_robot_model(config_dir(o.config) / "rx200.yaml");
  auto bus = std::make_unique<sim::ServoBus>(*faults);
  sim::add_arm_servos(*bus, model);

  BlockedSignals stop_signals{SIGINT, SIGTERM};  // before the server thread starts

  MonotonicClock clock;
  sim::PtyServerOptions options;
  options.link_path = o.link;
  options.timing.wire_time = o.wire_time;
  sim::PtyServer server(std::move(bus), clock, options);

  std::printf("%s\n", server.path().c_str());
  if (!o.link.empty()) std::printf("  (a link to %s)\n", server.device_path().c_str());
  server.with_bus([&](sim::ServoBus& b) {
    for (std::size_t i = 0; i < b.size(); ++i) {
      sim::X430Servo& s = b.at(i);
      std::printf(
          "  ID %3d  %s  %7u baud%s%s\n", s.id(),
          std::string(dynamixel::model_name(s.model())).c_str(), s.baud_bps(),
          (s.value(dynamixel::reg::kDriveMode) & dynamixel::kDriveReverse) ? "  reversed" : "",
          s.secondary_id() != 255 ? ("  shadow of ID " + std::to_string(s.secondary_id())).c_str()
                                  : "");
    }
  });
  std::printf("  faults: %s\n  Ctrl-C or SIGTERM stops.\n", faults->describe().c_str());
  std::fflush(stdout);

  (void)stop_signals.wait();
  server.with_bus([](sim::ServoBus& b) {
    const sim::BusStats& s = b.stats();
    std::printf(
        "stopped: %llu instructions, %llu bad frames, %llu replies (%llu dropped, %llu corrupted, "
        "%llu delayed by faults)\n",
        static_cast<unsigned long long>(s.instructions),
        static_cast<unsigned long long>(s.bad_frames), static_cast<unsigned long long>(s.replies),
        static_cast<unsigned long long>(s.replies_dropped),
        static_cast<unsigned long long>(s.replies_corrupted),
        static_cast<unsigned long long>(s.replies_delayed));
  });
  return kExitOk;
}

}  // namespace

void add_sim_commands(CLI::App& app, int& exit_code) {
  CLI::App* sim = app.add_subcommand("sim", "the simulator's parts on their own");
  sim->require_subcommand(1);
  auto opts = std::make_shared<SimServosOptions>();
  CLI::App* servos =
      sim->add_subcommand("servos", "serve the emulated arm's servos on a pty until stopped");
  servos->add_option("--config", opts->config, "config directory holding rx200.yaml");
  servos->add_option(
      "--faults", opts->faults,
      "faults to inject, e.g. drop=1%,corrupt=1%,delay=2%:5ms,hwerror=7:overload@3s,"
      "unplug=10s:2s,seed=7. drop and corrupt are per reply (corrupt flips one bit of "
      "the reply); corrupt_byte=P flips each reply byte with chance P, "
      "corrupt_requests=P each instruction byte");
  servos->add_option("--link", opts->link,
                     "also make this path a symlink to the pty (kept across unplugs)");
  servos->add_flag(
      "--wire-time,!--no-wire-time", opts->wire_time,
      "hold each reply for the time a real line would take (default on; --no-wire-time "
      "answers as soon as the Return Delay Time allows)");
  servos->callback([opts, &exit_code] { exit_code = run_sim_servos(*opts); });
  add_sim_snapshot_command(*sim, exit_code);
  add_sim_run_command(*sim, exit_code);
}

}  // namespace armlab::daemon
