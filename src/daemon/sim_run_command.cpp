// `armlabd sim run --scene S`: the simulated cell doing its scene's job end to end. The control
// stack is the real one (controller, arm layer, Protocol 2.0 bus, emulated X430 servos driving the
// MuJoCo arm); the blocks are stacked with the planner's pick-and-place motions, planned and
// checked from what the camera sees; the scene's event scorer reads MuJoCo's ground truth
// afterwards and prints its table. Lockstep by default (as fast as the CPU allows, the same result
// every run); --realtime runs the control loop as a thread on the monotonic clock with the servos
// behind a pty. --frames writes an image sequence of the run (one snapshot directory per frame,
// which the replay camera source plays back); SIGUSR1 writes one snapshot of the cell as it is
// (`kill -USR1 <pid>`), into the --frames or --telemetry folder. Ctrl-C or SIGTERM stops the task
// (the arm brakes and holds) and still prints the score.

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/cell/sim_run.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/daemon/run_record.hpp"
#include "armlab/world/scoring.hpp"
#include "blocked_signals.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

namespace {

struct RunCommandOptions {
  std::string config;
  std::string scene;  // empty: the task's event's (choose_scene_and_task)
  std::optional<int> level;
  std::optional<std::uint64_t> seed;
  bool realtime = false;
  std::string motion = "stack";
  std::string task;  // a task file or name; empty: the scene's event (pick 'n stack: built in)
  std::string time_limit = "600 s";
  std::string hold = "5 s";
  std::string frames;
  std::string frame_period = "0.5 s";
  std::string json;
  std::string telemetry = "runs";
  std::string state = "runs";  // the result record goes to <state>/results.jsonl
  bool no_noise = false;
};

std::optional<double> seconds_option(const char* name, const std::string& text) {
  const auto value = parse_quantity(text, Quantity::kTime);
  if (!value || *value <= 0.0) {
    std::cerr << "armlabd sim run: " << name << " " << text << ": "
              << (value ? "must be more than 0 s" : value.error().message) << "\n";
    return std::nullopt;
  }
  return *value;
}

// Makes `dir` (and its parents) and checks it takes files, so a run never finds out halfway that
// its frames have nowhere to go. Empty when fine, else what went wrong.
std::string prepare_output_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return ec.message();
  if (!fs::is_directory(dir, ec)) return "it is not a folder";
  if (::access(dir.c_str(), W_OK | X_OK) != 0) return std::strerror(errno);
  return {};
}

int run_command(const RunCommandOptions& o) {
  const auto limit = seconds_option("--time-limit", o.time_limit);
  const auto hold = seconds_option("--hold", o.hold);
  const auto frame_period = seconds_option("--frame-period", o.frame_period);
  if (!limit || !hold || !frame_period) return kExitUsage;
  for (const auto& [option, dir] :
       {std::pair{"--frames", o.frames}, std::pair{"--telemetry", o.realtime ? o.telemetry : ""},
        std::pair{"--state", o.state}}) {
    if (dir.empty()) continue;
    if (const std::string why = prepare_output_folder(dir); !why.empty()) {
      std::cerr << "armlabd sim run: " << option << " " << dir << ": cannot write there: " << why
                << "; choose a folder you may write to\n";
      return kExitCantCreate;
    }
  }
  // The task is checked before the cell starts: a wrong one moves nothing.
  const auto chosen = choose_scene_and_task(
      config_dir(o.config), o.scene, o.motion == "stack" ? o.task : "", o.level, "armlabd sim run");
  if (!chosen) return kExitDataError;
  cell::SimCellConfig config =
      cell::load_sim_cell_config(config_dir(o.config), chosen->scene, o.seed);
  std::optional<planner::TaskFile> task;
  if (o.motion == "stack") task = chosen->task;

  cell::SimCellOptions cell_options;
  cell_options.sensor_noise = !o.no_noise;
  if (o.realtime) {
    cell_options.stack.telemetry_csv =
        fs::path(o.telemetry) / ("sim_run_" + config.scene.name + ".csv");
  }
  BlockedSignals usr1{SIGUSR1};
  BlockedSignals stop{SIGINT, SIGTERM};
  const std::string scene_name = config.scene.name;
  const std::uint64_t scene_seed = config.scene.seed;
  auto cell = o.realtime ? cell::make_realtime_cell(std::move(config), cell_options)
                         : cell::make_lockstep_cell(std::move(config), cell_options);
  std::printf("armlabd sim run: scene %s (seed %llu), %s\n", scene_name.c_str(),
              static_cast<unsigned long long>(scene_seed), cell->describe().c_str());

  cell::SimRunOptions run;
  run.time_limit_s = *limit;
  run.hold_s = o.motion == "hold" ? *hold : 1.0;
  run.stack = o.motion == "stack";
  if (task) run.task = &*task;
  if (!o.frames.empty()) {
    run.frames_dir = o.frames;
    run.frame_period_s = *frame_period;
  }
  run.snapshot_dir = o.frames.empty() ? fs::path(o.telemetry) : fs::path(o.frames);
  run.snapshot_requested = [&usr1] { return usr1.take() != 0; };
  run.stop_requested = [&stop] { return stop.take() != 0; };
  run.progress = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  RunRecordInfo record;
  record.task = !run.stack ? "hold" : task ? task->name : "pick_n_stack";
  record.scene = scene_name;
  record.seed = scene_seed;
  record.mode = o.realtime ? "realtime" : "lockstep";
  record.started_at = utc_now_iso8601();
  const fs::path records = fs::path(o.state) / "results.jsonl";
  const auto keep = [&records](const nlohmann::json& line) {
    if (const Status st = append_record(records, line); !st)
      std::cerr << "armlabd sim run: the result record is lost: " << st.error().message << "\n";
  };
  std::optional<cell::SimRunResult> finished;
  try {
    finished = cell::run_sim(*cell, run);
  } catch (const std::exception& e) {
    keep(failed_run_record(record, e.what()));
    throw;
  }
  const cell::SimRunResult& result = *finished;
  keep(run_record(record, result));

  std::printf("\n%s\n%s", sim::format_table(result.score).c_str(), cell->stop().c_str());
  if (result.task_run) {
    const cell::TaskRunResult& t = *result.task_run;
    std::printf("task %s: %zu steps done, %zu blocks moved, %zu looks\n", task->name.c_str(),
                t.steps_done, t.blocks_moved, result.looks);
    if (t.stack_limit > 0)
      std::printf(
          "the arm's limit for the stack: %d blocks straight down; %d with the fingers level "
          "(rx200.yaml's geometry; level placing is not built yet)\n",
          t.stack_limit, t.level_stack_limit);
    std::printf("retries: %zu\n", t.retries.size());
    for (const std::string& why : t.retries) std::printf("  %s\n", why.c_str());
    std::printf("skipped: %zu\n", t.skipped.size());
    for (const std::string& why : t.skipped) std::printf("  %s\n", why.c_str());
  } else if (run.stack && result.looks > 0) {
    // What the stacking went by: the camera alone (the truth only scores the table above).
    std::printf(
        "vision: %zu frames looked at; %zu blocks placed, %zu of them on a block not seen since it "
        "was put; %zu of %zu stacks seen standing at the end\n",
        result.looks, result.stacking.blocks_placed, result.stacking.placed_unseen,
        result.stacking.stacks_seen_standing, result.stacking.stacks_planned);
    std::printf("retries: %zu%s\n", result.stacking.retries.size(),
                result.stacking.retries.empty() ? "" : " (each picked again from a fresh look)");
    for (const std::string& why : result.stacking.retries) std::printf("  %s\n", why.c_str());
  }
  std::printf(
      "summary: %s; %s, %.0f of %.0f points; %.1f s simulated in %.1f s of wall time (%.1fx)%s\n",
      result.task_ok ? "task done" : ("task FAILED: " + result.task_status).c_str(),
      result.score.success ? "event succeeded" : "event not met", result.score.points,
      result.score.max_points, result.sim_time_s, result.wall_time_s,
      result.wall_time_s > 0 ? result.sim_time_s / result.wall_time_s : 0.0,
      result.frames_written
          ? (", " + std::to_string(result.frames_written) + " frames in " + o.frames).c_str()
          : "");
  std::fflush(stdout);
  if (!o.json.empty()) {
    std::ofstream out(o.json);
    out << sim::to_json(result.score).dump(2) << "\n";
    if (!out) {
      std::cerr << "armlabd sim run: cannot write " << o.json << "\n";
      return kExitFailure;
    }
  }
  return result.task_ok ? kExitOk : kExitFailure;
}

}  // namespace

void add_sim_run_command(CLI::App& sim, int& exit_code) {
  auto o = std::make_shared<RunCommandOptions>();
  CLI::App* cmd = sim.add_subcommand(
      "run", "run the simulated cell: the arm stacks the scene's blocks, then the event is scored");
  add_scene_task_options(*cmd, o->scene, o->task, o->level);
  add_seed_option(*cmd, o->seed,
                  "seed for random block placement and sensor noise (default: the scene's)");
  cmd->add_flag(
      "--realtime", o->realtime,
      "threads on the real clock, the servos behind a pty (default: lockstep on a virtual clock)");
  cmd->add_option("--motion", o->motion,
                  "stack (stack the large blocks 3 high on tags) or hold (keep still)")
      ->check(CLI::IsMember({"stack", "hold"}));
  cmd->add_option("--hold", o->hold, "with --motion hold: how long, e.g. '5 s'");
  cmd->add_option("--time-limit", o->time_limit,
                  "give up after this much simulated time (default '600 s')");
  cmd->add_option("--frames", o->frames,
                  "write an image sequence here: one snapshot folder per frame");
  cmd->add_option("--frame-period", o->frame_period,
                  "time between frames of --frames (default '0.5 s')");
  cmd->add_option("--json", o->json, "also write the score as JSON to this file");
  cmd->add_option("--telemetry", o->telemetry,
                  "with --realtime: folder for the control telemetry CSV (default runs/)");
  cmd->add_option("--state", o->state,
                  "folder of the result records: each run appends one JSON line to "
                  "results.jsonl there (default runs/)");
  cmd->add_flag("--no-noise", o->no_noise, "exact colour and depth in the frames");
  cmd->add_option("--config", o->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->callback([o, &exit_code] { exit_code = run_command(*o); });
}

}  // namespace armlab::daemon
