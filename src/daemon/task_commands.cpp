// `armlabd check-task FILE|NAME`: reads a task file as the planner would run it and prints the plan
// (repeats unrolled, each fixed target's IK solution and clearance) or every error, each with the
// file's name. Exit 0, or 65 (EX_DATAERR) when the task is wrong; nothing moves either way.

#include <iostream>

#include "armlab/camera/board.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/planner/task_file.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

namespace {

// The board's tags and regions and the arm, from the config directory. Problems in those files
// are reported as theirs (a task cannot be checked against a broken board).
struct LoadedContext {
  kinematics::RobotModel robot;
  planner::TaskContext context;
};

LoadedContext load_context(const fs::path& dir, config::Diagnostics& diag) {
  LoadedContext c;
  c.robot = kinematics::load_robot_model(dir / "rx200.yaml", diag);
  try {
    const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
    for (const auto& t : board.tags) c.context.tags.push_back({t.id, t.T_world_tag.translation()});
  } catch (const ConfigError& e) {
    for (const auto& d : e.diagnostics()) diag.add(d);
  }
  c.context.board_regions = planner::load_board_regions(dir / "board.yaml", c.context.tags, diag);
  return c;
}

// FILE as given if it names a file, else NAME (with or without .yaml) under <config>/tasks/.
fs::path resolve_task(const fs::path& dir, const std::string& file_or_name) {
  std::error_code ec;
  if (fs::is_regular_file(file_or_name, ec)) return file_or_name;
  fs::path named = dir / "tasks" / file_or_name;
  if (fs::is_regular_file(named, ec)) return named;
  if (named.extension() != ".yaml") return fs::path(named).concat(".yaml");
  return named;
}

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
  const LoadedContext loaded = load_context(dir, diag);
  if (!diag.empty()) {
    for (const auto& d : diag.items()) std::cerr << d.str() << "\n";
    std::cerr << path.string() << ": not checked: the config in " << dir.string()
              << " has errors (run armlabd check-config)\n";
    return {kExitConfig, std::nullopt};
  }
  planner::TaskContext context = loaded.context;
  context.robot = &loaded.robot;
  planner::TaskFile task = planner::load_task_file(path, context, diag);
  if (!diag.empty()) {
    for (const auto& d : diag.items()) std::cerr << d.str() << "\n";
    std::cerr << path.string() << ": " << diag.size() << " error(s); " << refusal << "\n";
    return {kExitDataError, std::nullopt};
  }
  return {kExitOk, std::move(task)};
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
  LoadedContext loaded = load_context(dir, diagnostics);
  if (!diagnostics.empty()) return "not checked: the board or arm config has errors";
  loaded.context.robot = &loaded.robot;
  const planner::TaskFile t = planner::load_task_file(task, loaded.context, diagnostics);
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
