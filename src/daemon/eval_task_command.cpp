// `armlabd eval task`: the simulated cell doing its scene's event on N seeded scenes, in lockstep
// with the camera's noise on, as `armlabd sim run` does one: the camera calibrated from the tags,
// the task planned and checked from vision alone, the event scored from MuJoCo's truth at the end.
// Prints a row per seed (scored, points, simulated time, retries, what the task said) and a summary
// (how many fully scored within the lab's time limit, the simulated times' median and spread, the
// retries), or one JSON object. Judge on seeds not used in development: the runs are seed,
// seed+1...
//
// Pick 'n stack runs the built-in stacking; the other events run their task file (config/tasks/,
// or --task), checked before the first run.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <vector>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/cell/sim_run.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/world/scoring.hpp"
#include "blocked_signals.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

struct EvalTaskOptions {
  std::string config;
  std::string scene;  // empty: the task's event's (choose_scene_and_task)
  std::string task;   // empty: the scene's event's
  std::optional<int> level;
  int runs = 50;
  int jobs = 1;
  std::optional<std::uint64_t> seed;
  bool quick = false;
  bool json = false;
};

struct TaskRun {
  std::uint64_t seed = 0;
  bool scored = false;   // every point of the event, within the lab's limit
  bool task_ok = false;  // the task's own check (the stacks seen standing) agreed
  double points = 0.0;
  double max_points = 0.0;
  double sim_time_s = 0.0;
  std::size_t retries = 0;
  std::vector<double> landing_misses_m;  // each placed block's, seen before the next went on it
  std::string status;
};

// Why a run did not score, for --json's failures: the task's own words when it failed.
std::string failure_reason(const TaskRun& r, double limit_s) {
  if (!r.task_ok) return r.status;
  char text[96];
  if (r.points >= r.max_points) {
    std::snprintf(text, sizeof text, "the task finished, but after the lab's limit of %.0f s",
                  limit_s);
  } else {
    std::snprintf(text, sizeof text, "the task finished, but the score is %.0f of %.0f", r.points,
                  r.max_points);
  }
  return text;
}

std::vector<double> mm(const std::vector<double>& metres) {
  std::vector<double> out;
  out.reserve(metres.size());
  for (const double m : metres) out.push_back(m * 1e3);
  return out;
}

// Linear between the two nearest ranks (the median of an even count is the mean of the middle two).
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = p * static_cast<double>(v.size() - 1);
  const auto below = static_cast<std::size_t>(rank);
  const std::size_t above = std::min(below + 1, v.size() - 1);
  return v[below] + (rank - static_cast<double>(below)) * (v[above] - v[below]);
}

TaskRun run_one(const std::filesystem::path& config_dir, const std::string& scene,
                const planner::TaskFile* task, std::uint64_t seed, double limit_s,
                const std::function<bool()>& stop) {
  auto cell = cell::make_lockstep_cell(cell::load_sim_cell_config(config_dir, scene, seed));
  cell::SimRunOptions run;
  run.task = task;
  run.time_limit_s = limit_s;
  run.stop_requested = stop;
  const cell::SimRunResult result = cell::run_sim(*cell, run);
  TaskRun r;
  r.seed = seed;
  r.points = result.score.points;
  r.max_points = result.score.max_points;
  r.sim_time_s = result.sim_time_s;
  r.task_ok = result.task_ok;
  r.scored = result.score.success && result.sim_time_s <= limit_s + run.hold_s;
  r.retries = result.task_run ? result.task_run->retries.size() : result.stacking.retries.size();
  r.landing_misses_m =
      result.task_run ? result.task_run->landing_misses_m : result.stacking.landing_misses_m;
  r.status = result.task_ok ? "task done" : result.task_status;
  return r;
}

// Runs `runs` seeds from `first` on `jobs` threads (each run its own lockstep cell, so a run's
// result does not depend on which thread ran it); `row` is called in seed order, as soon as every
// earlier seed is done.
std::vector<TaskRun> run_all(int runs, int jobs, std::uint64_t first,
                             const std::function<TaskRun(std::uint64_t)>& run,
                             const std::function<bool()>& stop,
                             const std::function<void(const TaskRun&)>& row) {
  std::vector<std::optional<TaskRun>> slots(static_cast<std::size_t>(runs));
  std::atomic<int> next{0};
  std::mutex mutex;  // over slots and `printed`
  std::size_t printed = 0;
  const auto work = [&] {
    for (int i = next++; i < runs && !stop(); i = next++) {
      TaskRun r = run(first + static_cast<std::uint64_t>(i));
      const std::lock_guard lock(mutex);
      slots[static_cast<std::size_t>(i)] = std::move(r);
      while (printed < slots.size() && slots[printed]) row(*slots[printed++]);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < std::min(jobs, runs); ++j) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  std::vector<TaskRun> done;
  for (auto& slot : slots) {
    if (!slot) break;  // stopped: the runs before the first one not done
    done.push_back(std::move(*slot));
  }
  return done;
}

int run_eval_task(const EvalTaskOptions& o) {
  const std::filesystem::path config_dir = daemon::config_dir(o.config);
  const auto chosen =
      choose_scene_and_task(config_dir, o.scene, o.task, o.level, "armlabd eval task");
  if (!chosen) return kExitDataError;
  const cell::SimCellConfig probe = cell::load_sim_cell_config(config_dir, chosen->scene, o.seed);
  const auto event = sim::event_from_name(probe.scene.event);
  if (!event) {
    std::cerr << "armlabd eval task: scene " << chosen->scene << " names no event of the lab's ('"
              << probe.scene.event << "'): give it one in its event: key\n";
    return kExitUsage;
  }
  const planner::TaskFile* task = chosen->task ? &*chosen->task : nullptr;
  const double limit_s = sim::event_time_limit_s(*event);
  const int runs = o.quick ? 2 : o.runs;
  const std::uint64_t first = o.seed.value_or(probe.scene.seed);
  BlockedSignals stop_signals{SIGINT, SIGTERM};
  std::atomic<bool> stopped{false};
  const std::function<bool()> stop = [&] {
    if (!stopped && stop_signals.take() != 0) stopped = true;
    return stopped.load();
  };

  const std::string task_name = task ? task->name : std::string("pick_n_stack (built in)");
  if (!o.json) {
    std::printf(
        "eval task: %s on %s (level %d), %d scenes from seed %llu, lockstep, camera noise on, the "
        "lab's limit %.0f s, %d jobs\n"
        "%-8s %-7s %-7s %8s %7s  %s\n",
        task_name.c_str(), probe.scene.name.c_str(), probe.scene.level, runs,
        static_cast<unsigned long long>(first), limit_s, std::min(o.jobs, runs), "seed", "result",
        "points", "sim s", "retries", "status");
    std::fflush(stdout);
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const std::vector<TaskRun> done = run_all(
      runs, o.jobs, first,
      [&](std::uint64_t seed) {
        return run_one(config_dir, chosen->scene, task, seed, limit_s, stop);
      },
      stop,
      [&](const TaskRun& r) {
        if (o.json) return;
        std::printf("%-8llu %-7s %3.0f/%-3.0f %8.1f %7zu  %s\n",
                    static_cast<unsigned long long>(r.seed), r.scored ? "scored" : "MISSED",
                    r.points, r.max_points, r.sim_time_s, r.retries, r.status.c_str());
        std::fflush(stdout);
      });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  std::vector<double> times;
  std::vector<double> landings;  // every run's blocks placed on, mm
  double points_sum = 0.0;
  double points_min = done.empty() ? 0.0 : done.front().points;
  double points_max = points_min;
  std::size_t scored = 0;
  std::size_t retries = 0;
  std::size_t disagreed = 0;  // scored by the truth, yet the task's own last look said otherwise
  for (const TaskRun& r : done) {
    times.push_back(r.sim_time_s);
    points_sum += r.points;
    points_min = std::min(points_min, r.points);
    points_max = std::max(points_max, r.points);
    scored += r.scored ? 1 : 0;
    retries += r.retries;
    disagreed += r.scored != r.task_ok ? 1 : 0;
    for (const double m : mm(r.landing_misses_m)) landings.push_back(m);
  }
  const double median = percentile(times, 0.5);
  const double p90 = percentile(times, 0.9);
  const double max = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  if (o.json) {
    nlohmann::json out;
    out["task"] = task_name;
    out["scene"] = probe.scene.name;
    out["level"] = probe.scene.level;
    out["first_seed"] = first;
    out["scenes"] = done.size();
    out["succeeded"] = scored;
    out["success_rate"] =
        done.empty() ? 0.0 : static_cast<double>(scored) / static_cast<double>(done.size());
    out["points"] = {{"mean", done.empty() ? 0.0 : points_sum / static_cast<double>(done.size())},
                     {"min", points_min},
                     {"max", points_max}};
    out["time_limit_s"] = limit_s;
    out["time_s"] = {{"median", median}, {"p90", p90}, {"max", max}};
    out["retries"] = retries;
    out["landing_miss_mm"] = {{"blocks", landings.size()},
                              {"median", percentile(landings, 0.5)},
                              {"p90", percentile(landings, 0.9)}};
    out["failures"] = nlohmann::json::array();
    for (const TaskRun& r : done) {
      if (!r.scored)
        out["failures"].push_back({{"seed", r.seed}, {"reason", failure_reason(r, limit_s)}});
    }
    out["task_check_disagreed"] = disagreed;
    out["interrupted"] = stopped.load();
    for (const TaskRun& r : done) {
      out["per_run"].push_back({{"seed", r.seed},
                                {"scored", r.scored},
                                {"points", r.points},
                                {"max_points", r.max_points},
                                {"sim_time_s", r.sim_time_s},
                                {"retries", r.retries},
                                {"landing_misses_mm", mm(r.landing_misses_m)},
                                {"status", r.status}});
    }
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf(
        "summary: %zu of %zu fully scored within %.0f s (%.1f %%); simulated time median %.1f s, "
        "p90 %.1f s, max %.1f s; %zu grasps tried again; %zu runs where the task's own last look "
        "and the score disagree; %.0f s of wall time%s\n",
        scored, done.size(), limit_s,
        done.empty() ? 0.0 : 100.0 * static_cast<double>(scored) / static_cast<double>(done.size()),
        median, p90, max, retries, disagreed, wall_s, stopped ? " (interrupted)" : "");
    std::printf(
        "placing: %zu blocks seen where they came to rest before the next went on them, %.1f mm "
        "from their aim at the median, %.1f mm at p90\n",
        landings.size(), percentile(landings, 0.5), percentile(landings, 0.9));
  }
  return stopped ? kExitFailure : kExitOk;
}

}  // namespace

void add_eval_task_command(CLI::App& eval, int& exit_code) {
  auto options = std::make_shared<EvalTaskOptions>();
  auto* cmd = eval.add_subcommand(
      "task",
      "the scene's event on N seeded scenes, in lockstep with camera noise, from vision alone: "
      "how many score in full within the lab's time, and how long they take");
  cmd->add_option("task", options->task, "the task: as --task");
  add_scene_task_options(*cmd, options->scene, options->task, options->level);
  cmd->add_option("--scenes,--runs", options->runs, "how many seeded scenes (default 50)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--jobs", options->jobs,
                  "runs at once, each on its own thread (default 1; the results do not depend on "
                  "it)")
      ->check(CLI::Range(1, 64));
  add_seed_option(*cmd, options->seed,
                  "the first run's seed (default: the scene's); run i is seed + i");
  cmd->add_flag("--quick", options->quick, "2 runs (what CI runs, about half a minute)");
  cmd->add_flag("--json", options->json, "print one JSON object");
  cmd->add_option("--config", options->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->callback([options, &exit_code] { exit_code = run_eval_task(*options); });
}

}  // namespace armlab::daemon
