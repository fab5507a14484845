#include "armlab/daemon/task_files.hpp"

#include <algorithm>

#include "armlab/camera/board.hpp"
#include "armlab/core/errors.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

fs::path resolve_task(const fs::path& dir, const std::string& file_or_name) {
  std::error_code ec;
  if (fs::is_regular_file(file_or_name, ec)) return file_or_name;
  fs::path named = dir / "tasks" / file_or_name;
  if (fs::is_regular_file(named, ec)) return named;
  if (named.extension() != ".yaml") return fs::path(named).concat(".yaml");
  return named;
}

std::vector<std::string> shipped_tasks(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir / "tasks", ec)) {
    if (entry.path().extension() == ".yaml" && entry.is_regular_file(ec))
      names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

void load_task_setting(const fs::path& dir, TaskSetting& setting,
                       config::Diagnostics& diagnostics) {
  setting.robot = kinematics::load_robot_model(dir / "rx200.yaml", diagnostics);
  try {
    const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
    for (const auto& t : board.tags)
      setting.context.tags.push_back({t.id, t.T_world_tag.translation()});
  } catch (const ConfigError& e) {
    for (const auto& d : e.diagnostics()) diagnostics.add(d);
  }
  setting.context.board_regions =
      planner::load_board_regions(dir / "board.yaml", setting.context.tags, diagnostics);
  setting.context.robot = &setting.robot;
}

std::optional<planner::TaskFile> load_checked_task(const fs::path& dir, const fs::path& path,
                                                   config::Diagnostics& diagnostics,
                                                   bool* config_broken) {
  TaskSetting setting;
  load_task_setting(dir, setting, diagnostics);
  if (config_broken) *config_broken = !diagnostics.empty();
  if (!diagnostics.empty()) return std::nullopt;
  planner::TaskFile task = planner::load_task_file(path, setting.context, diagnostics);
  if (!diagnostics.empty()) return std::nullopt;
  return task;
}

}  // namespace armlab::daemon
