// `armlabd waypoints`: the seed report's Table III waypoints through the real control stack: the
// fixed-rate control thread streaming setpoints over a serial port to the servos. Without --port
// the servos are the X430 emulator on a pseudo-terminal, so the whole path (libserial, Protocol
// 2.0, sync read/write, the emulator's own profile and motors) is the one the arm runs. Prints the
// loop's timing, how closely the servos followed, and whether any limit was exceeded; writes the
// telemetry CSV that scripts/plot_run turns into plots.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include "armlab/cell/realtime_arm.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/trajectory/seed_profile.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

using control::ControlCommand;
using control::Controller;
using kinematics::JointArray;
using kinematics::kNumJoints;

// Table III of the seed report (rad).
const std::array<JointArray, 5> kSeedWaypoints{{{-kPi / 4, -0.5, 0, kPi / 2, 0},
                                                {0, 0, 0, 0, 0},
                                                {kPi / 8, -0.5, 0, 0, kPi / 2},
                                                {kPi / 4, 0.5, 0, kPi / 2, 0},
                                                {0, 0, 0, 0, 0}}};

struct WaypointOptions {
  std::string config;
  std::string port;  // empty: the emulator on a pty
  std::vector<std::string> profiles{"seed", "jerk"};
  double duration_s = 0.0;  // 0: one pass per profile
  double rate_hz = 200.0;
  double seed_velocity_rad_s = 1.0;
  std::string telemetry_dir = "runs";
  bool realtime = true;
  int emulator_margin_ms = 8;
};

// Over every telemetry record of a run: how fast and hard the goals moved against the limits,
// and how far the servos were behind them.
struct RunSummary {
  std::array<std::string, kNumJoints> names{};
  std::array<kinematics::JointLimits, kNumJoints> limits{};
  JointArray max_velocity{}, max_acceleration{}, max_following{};
  std::uint64_t records = 0;

  void add(const control::TelemetryRecord& r) {
    ++records;
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      max_velocity[i] = std::max(max_velocity[i], std::abs(r.commanded_velocity_rad_s[i]));
      max_acceleration[i] =
          std::max(max_acceleration[i], std::abs(r.commanded_acceleration_rad_s2[i]));
      max_following[i] =
          std::max(max_following[i], std::abs(r.commanded_rad[i] - r.measured_rad[i]));
    }
  }
  // Table; returns false if a commanded velocity or acceleration exceeded its limit by > 1 %.
  bool print() const {
    bool ok = true;
    std::printf("%-13s %14s %14s %18s %18s %16s\n", "joint", "max vel deg/s", "limit deg/s",
                "max acc deg/s^2", "limit deg/s^2", "max follow deg");
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      const bool v_ok = max_velocity[i] <= limits[i].velocity_rad_s * 1.01;
      const bool a_ok = max_acceleration[i] <= limits[i].acceleration_rad_s2 * 1.01;
      ok = ok && v_ok && a_ok;
      std::printf("%-13s %14.1f %14.1f %18.1f %18.1f %16.2f%s\n", names[i].c_str(),
                  rad_to_deg(max_velocity[i]), rad_to_deg(limits[i].velocity_rad_s),
                  rad_to_deg(max_acceleration[i]), rad_to_deg(limits[i].acceleration_rad_s2),
                  rad_to_deg(max_following[i]), (v_ok && a_ok) ? "" : "   LIMIT EXCEEDED");
    }
    return ok;
  }
};

cell::ControlStackOptions stack_options(
    const WaypointOptions& o, const std::filesystem::path& csv,
    const std::shared_ptr<spdlog::logger>& logger,
    std::function<void(const control::TelemetryRecord&)> observer) {
  cell::ControlStackOptions s;
  s.rate_hz = o.rate_hz;
  s.realtime_scheduling = o.realtime;
  s.telemetry_csv = csv;
  s.logger = logger;
  s.telemetry_observer = std::move(observer);
  return s;
}

bool wait_for(Controller& c, const std::function<bool(const control::ControllerState&)>& done,
              double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    const auto& s = c.state();
    if (done(s)) return true;
    if (control::needs_reset(s.safety)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// Plans one leg from the goal the controller holds now.
bool plan_leg(const std::string& profile, const trajectory::JointState& from, const JointArray& to,
              const trajectory::JointLimitsArray& limits, double seed_velocity,
              trajectory::Trajectory& out) {
  trajectory::PlanResult r;
  if (profile == "seed") {
    trajectory::SeedProfileInput in;
    in.start_rad = from.position_rad;
    in.target_rad = to;
    in.max_velocity_rad_s = seed_velocity;
    in.limits = limits;
    r = trajectory::plan_seed_profile(in, out);
  } else {
    trajectory::JerkLimitedInput in;
    in.current = from;
    in.target_position_rad = to;
    in.limits = limits;
    r = trajectory::plan_jerk_limited(in, out);
  }
  if (r != trajectory::PlanResult::kOk)
    std::cerr << "armlabd waypoints: planning failed: " << trajectory::to_string(r) << "\n";
  return r == trajectory::PlanResult::kOk;
}

int run_profile(const std::string& profile, const WaypointOptions& o,
                const kinematics::RobotModel& model, cell::RealtimeArm& arm,
                const std::shared_ptr<spdlog::logger>& logger) {
  RunSummary summary;
  const trajectory::JointLimitsArray limits = trajectory::limits_of(model);
  summary.names = model.joint_names();
  summary.limits = limits;
  const std::filesystem::path csv =
      std::filesystem::path(o.telemetry_dir) / ("waypoints_" + profile + ".csv");
  // Each profile its own controller and telemetry file, on the arm that started once.
  arm.restart_stack(stack_options(
      o, csv, logger, [&summary](const control::TelemetryRecord& r) { summary.add(r); }));
  Controller* controller = &arm.controller();
  const Clock& clock = arm.clock();
  std::printf("profile %s: control loop at %.0f Hz\n", profile.c_str(), o.rate_hz);

  bool ok = wait_for(
      *controller, [](const auto& s) { return s.safety == control::SafetyState::kIdle; }, 2.0);
  const auto started = std::chrono::steady_clock::now();
  std::uint32_t id = 0;
  int passes = 0;
  while (ok) {
    for (const auto& wp : kSeedWaypoints) {
      ControlCommand c;
      c.kind = ControlCommand::Kind::kMove;
      c.id = ++id;
      c.issued_at = clock.now();
      if (!plan_leg(profile, controller->state().commanded, wp, limits, o.seed_velocity_rad_s,
                    c.trajectory)) {
        ok = false;
        break;
      }
      const double duration = c.trajectory.duration_s;
      if (!controller->submit(c)) {
        ok = false;
        break;
      }
      ok = wait_for(
          *controller, [&](const auto& s) { return s.finished_move_id == c.id; }, duration + 2.0);
      if (!ok) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the servos settle
      const auto& s = controller->state();
      double err = 0;
      for (std::size_t i = 0; i < kNumJoints; ++i)
        err = std::max(err, std::abs(s.measured.position_rad[i] - wp[i]));
      std::printf("  waypoint %u reached in %.2f s, settled within %.2f deg\n", (c.id - 1) % 5 + 1,
                  duration, rad_to_deg(err));
    }
    ++passes;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (elapsed >= o.duration_s) break;
  }
  const auto final_state = controller->state();
  const std::string report = arm.stack().stop();
  if (!ok) {
    std::printf(
        "profile %s: STOPPED in %s: %s\n", profile.c_str(), control::to_string(final_state.safety),
        control::TelemetryWriter::describe(final_state.last_transition, summary.names).c_str());
  }
  std::printf("profile %s: %d pass(es) of the seed's 5 waypoints, %llu ticks\n%s", profile.c_str(),
              passes, static_cast<unsigned long long>(summary.records), report.c_str());
  const bool within = summary.print();
  std::printf("telemetry: %s (plot it with scripts/plot_run %s)\n\n", csv.c_str(), csv.c_str());
  return ok && within ? kExitOk : kExitFailure;
}

int run_waypoints(const WaypointOptions& o) {
  const auto model = kinematics::load_robot_model(config_dir(o.config) / "rx200.yaml");
  auto logger = spdlog::stdout_color_mt("waypoints");
  MonotonicClock emulator_clock;
  std::unique_ptr<sim::PtyServer> emulator;
  std::string port = o.port;
  if (port.empty()) {
    auto bus = std::make_unique<sim::ServoBus>();
    sim::add_arm_servos(*bus, model);
    emulator = std::make_unique<sim::PtyServer>(std::move(bus), emulator_clock);
    port = emulator->path();
    std::printf("emulated RX200 servos on %s\n", port.c_str());
  }
  // The emulator is an ordinary thread on a shared machine, not a servo with its own MCU: allow it
  // the scheduling slack of a loaded host on top of the wire time.
  cell::RealtimeArmOptions arm_options;
  arm_options.stack = stack_options(o, {}, logger, {});
  if (emulator) arm_options.reply_margin = std::chrono::milliseconds(o.emulator_margin_ms);
  cell::RealtimeArm arm(model, port, arm_options);
  std::printf("%s\n", arm.startup_report().str().c_str());
  int code = kExitOk;
  for (const auto& profile : o.profiles) {
    if (run_profile(profile, o, model, arm, logger) != kExitOk) code = kExitFailure;
  }
  (void)arm.stop();  // torque off
  return code;
}

}  // namespace

void add_waypoint_commands(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<WaypointOptions>();
  auto* cmd = app.add_subcommand(
      "waypoints",
      "Run the seed report's waypoints through the control loop (emulated arm unless --port)");
  cmd->add_option("--port", o->port,
                  "serial port of a real arm (default: emulated servos on a pty)");
  cmd->add_option("--profile", o->profiles, "seed, jerk or both (default both)")
      ->check(CLI::IsMember({"seed", "jerk"}));
  cmd->add_option("--duration", o->duration_s,
                  "repeat the waypoints for this many seconds per profile (default one pass)");
  cmd->add_option("--rate", o->rate_hz, "control rate in Hz (default 200)")
      ->check(CLI::Range(10.0, 1000.0));
  cmd->add_option("--seed-velocity", o->seed_velocity_rad_s,
                  "the seed profile's joint speed, rad/s (default 1)");
  cmd->add_option("--telemetry", o->telemetry_dir,
                  "folder for the telemetry CSV files (default runs/)");
  cmd->add_flag("--realtime,!--no-realtime", o->realtime,
                "try SCHED_FIFO and mlockall (default on)");
  cmd->add_option("--emulator-margin", o->emulator_margin_ms,
                  "reply timeout slack for the emulated servos, ms (default 8)");
  cmd->add_option("--config", o->config, "config directory");
  cmd->callback([o, &exit_code] { exit_code = run_waypoints(*o); });
}

}  // namespace armlab::daemon
