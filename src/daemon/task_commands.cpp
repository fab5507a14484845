// `armlabd check-task FILE|NAME`: reads a task file as the planner would run it and prints the plan
// (repeats unrolled, each fixed target's IK solution and clearance) or every error, each with the
// file's name. Exit 0, or 65 (EX_DATAERR) when the task is wrong; nothing moves either way.

#include <iostream>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/daemon/task_files.hpp"
#include "armlab/world/scene.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

namespace {

std::string summary(const planner::TaskFile& task, std::size_t planned) {
  std::string s = task.name.empty() ? std::string("(unnamed)") : task.name;
  if (!task.event.empty()) s += ", event " + task.event;
  if (!task.levels.empty()) {
    s += ", levels";
    for (std::size_t i = 0; i < task.levels.size(); ++i)
      s += (i ? ", " : " ") + std::to_string(task.levels[i]);
  }
  return s + ", " + std::to_string(planned) + " steps";
}

// FILE|NAME read and checked against the config in `dir`, every problem printed: kExitOk with the
// task, kExitConfig (the board or arm config is broken) or kExitDataError (the task is wrong,
// `refusal` said after its errors).
struct ReadTask {
  int exit_code = kExitOk;
  std::optional<planner::TaskFile> task;
};
ReadTask read_task(const fs::path& dir, const fs::path& path, const std::string& refusal) {
  config::Diagnostics diag;
  bool config_broken = false;
  std::optional<planner::TaskFile> task = load_checked_task(dir, path, diag, &config_broken);
  if (task) return {kExitOk, std::move(task)};
  for (const auto& d : diag.items()) std::cerr << d.str() << "\n";
  if (config_broken) {
    std::cerr << path.string() << ": not checked: the config in " << dir.string()
              << " has errors (run armlabd check-config)\n";
    return {kExitConfig, std::nullopt};
  }
  std::cerr << path.string() << ": " << diag.size() << " error(s); " << refusal << "\n";
  return {kExitDataError, std::nullopt};
}

}  // namespace

std::optional<planner::TaskFile> read_checked_task(const fs::path& dir,
                                                   const std::string& file_or_name,
                                                   const std::string& command) {
  const fs::path path = resolve_task(dir, file_or_name);
  return read_task(dir, path,
                   command + " did not start and nothing moved. Fix them (armlabd check-task " +
                       path.string() + ") and run it again.")
      .task;
}

void add_scene_task_options(CLI::App& cmd, std::string& scene, std::string& task,
                            std::optional<int>& level) {
  cmd.add_option("--scene", scene,
                 "scene file, or its name in <config>/sim/ (default: the task's event's scene at "
                 "--level, or its own; pick_n_stack without a task)");
  cmd.add_option("--task", task,
                 "task file, or its name in <config>/tasks/ (default: the scene's event's; pick 'n "
                 "stack level 1 runs built in)");
  cmd.add_option_function<int>(
         "--level", [&level](int value) { level = value; },
         "the event's level, 1 to 3 (facts/armlab.md): the scene in <config>/sim/ whose event: "
         "and level: keys say so")
      ->check(CLI::Range(1, 3));
}

std::optional<SceneAndTask> choose_scene_and_task(const fs::path& dir, const std::string& scene,
                                                  const std::string& task, std::optional<int> level,
                                                  const std::string& command) {
  SceneAndTask chosen;
  if (!task.empty()) {
    chosen.task = read_checked_task(dir, task, command);
    if (!chosen.task) return std::nullopt;
  }
  const std::string event =
      chosen.task && !chosen.task->event.empty() ? chosen.task->event : "pick_n_stack";
  if (!scene.empty()) {
    chosen.scene = scene;
  } else if (level) {
    chosen.scene = cell::find_event_scene(dir, event, *level).string();
  } else {
    chosen.scene = event;
  }
  config::Diagnostics diagnostics;
  const sim::Scene read = sim::load_scene(cell::find_scene(dir, chosen.scene), 1, diagnostics);
  diagnostics.throw_if_any();
  if (level && read.level != *level) {
    throw ArmlabError("scene " + chosen.scene + " is " + read.event + " level " +
                      std::to_string(read.level) + ", not level " + std::to_string(*level) +
                      ": drop --scene to run the event's level " + std::to_string(*level) +
                      " scene, or drop --level");
  }
  // The built-in stacking takes large blocks standing on the board: pick 'n stack's level 1.
  const bool built_in = read.event == "pick_n_stack" && read.level == 1;
  if (!chosen.task && !built_in && !read.event.empty()) {
    chosen.task = read_checked_task(dir, read.event, command);
    if (!chosen.task) return std::nullopt;
  }
  return chosen;
}

namespace {

int check_task(const std::string& config, const std::string& file_or_name) {
  const fs::path dir = config_dir(config);
  const fs::path path = resolve_task(dir, file_or_name);
  ReadTask read = read_task(dir, path, "the task was not run. Fix them and run check-task again.");
  if (!read.task) return read.exit_code;
  const planner::TaskFile& task = *read.task;
  const auto plan = planner::expand(task);
  std::cout << path.string() << ": ok: " << summary(task, plan.size()) << "\n";
  for (const auto& step : plan) std::cout << "  " << planner::describe(step) << "\n";
  return kExitOk;
}

}  // namespace

std::string check_task_file(const fs::path& dir, const fs::path& task,
                            config::Diagnostics& diagnostics) {
  TaskSetting setting;
  load_task_setting(dir, setting, diagnostics);
  if (!diagnostics.empty()) return "not checked: the board or arm config has errors";
  const planner::TaskFile t = planner::load_task_file(task, setting.context, diagnostics);
  return summary(t, planner::expand(t).size());
}

void add_task_commands(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "check-task",
      "Check a task file (FILE, or NAME in <config>/tasks/) and print the plan it would run");
  auto file = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>();
  cmd->add_option("task", *file, "a task file, or the name of one in <config>/tasks/")->required();
  cmd->add_option(
      "--config", *config,
      "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, the source tree's)");
  cmd->callback([&exit_code, file, config] { exit_code = check_task(*config, *file); });
}

}  // namespace armlab::daemon
