#pragma once
// Task files as the daemon finds and checks them: FILE, or NAME in <config>/tasks/, read against
// the board and the arm of a config directory (planner/task_file.hpp does the reading). Used by
// `armlabd check-task`, `sim run --task`, `eval task` and the control socket's task_run alike, so a
// task is refused the same way wherever it is run. Not realtime.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armlab/core/config.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::daemon {

// FILE as given if it names a file, else NAME (with or without .yaml) under <dir>/tasks/.
std::filesystem::path resolve_task(const std::filesystem::path& dir,
                                   const std::string& file_or_name);

// The shipped tasks: the names of the .yaml files in <dir>/tasks/, sorted.
std::vector<std::string> shipped_tasks(const std::filesystem::path& dir);

// What a task is checked against: the arm (rx200.yaml) and the board's tags and regions.
struct TaskSetting {
  kinematics::RobotModel robot;
  planner::TaskContext context;  // its robot points at `robot`: keep the setting where it is
};
// Problems in those files go to `diagnostics` as theirs (a task cannot be checked against a
// broken board).
void load_task_setting(const std::filesystem::path& dir, TaskSetting& setting,
                       config::Diagnostics& diagnostics);

// The task at `path` checked against the config in `dir`; nothing when it or the config is wrong,
// every problem in `diagnostics` (with its file:line:column). `config_broken` says which.
std::optional<planner::TaskFile> load_checked_task(const std::filesystem::path& dir,
                                                   const std::filesystem::path& path,
                                                   config::Diagnostics& diagnostics,
                                                   bool* config_broken = nullptr);

}  // namespace armlab::daemon
