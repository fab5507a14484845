// `armlabd check-config [dir]`: validates every config file and prints what it loaded or every
// error it found.

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <sstream>

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/cell/cell_config.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/world/scene.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

fs::path config_dir(const std::string& option) {
  if (!option.empty()) return option;
  if (const char* env = std::getenv("ARMLABD_CONFIG_DIR"); env && *env) return env;
  if (fs::exists("/etc/armlabd/rx200.yaml")) return "/etc/armlabd";
  return fs::path(ARMLAB_SOURCE_DIR) / "config";
}

namespace {

// One known config file: how to check it and what to say when it is fine.
struct ConfigFileCheck {
  std::string file;  // relative to the config dir
  bool required;
  std::function<std::string(const fs::path&, config::Diagnostics&)> check;
  std::string when_absent;  // optional files: what an absent one means (empty: say nothing)
};

std::string check_robot(const fs::path& path, config::Diagnostics& diag) {
  const auto model = kinematics::load_robot_model(path, diag);
  std::ostringstream s;
  s << model.name << ": " << kinematics::kNumJoints << " joints (";
  for (std::size_t i = 0; i < kinematics::kNumJoints; ++i) {
    s << (i ? ", " : "") << model.joints[i].name << " id " << model.joints[i].servo.id;
    if (model.joints[i].shadow) s << "+" << model.joints[i].shadow->id;
  }
  s << "), gripper id " << model.gripper.servo.id << ", tool " << model.tool_length_m * 1e3
    << " mm, PoX and DH agree";
  return s.str();
}

// Reads a file with a reader of its top-level mapping; keys the reader did not ask for are errors.
template <class Read>
auto read_document(const fs::path& path, config::Diagnostics& diag, Read read) {
  auto doc = config::Document::load_file(path, diag);
  config::Map root = doc.root();
  auto value = read(root);
  root.finish();
  return value;
}

std::string check_camera(const fs::path& path, config::Diagnostics& diag) {
  const auto c = read_document(path, diag, camera::read_camera_config);
  if (diag.empty()) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      for (const auto& d : e.diagnostics()) diag.add(d);
    }
  }
  std::ostringstream s;
  s << c.model << ", " << c.intrinsics.width_px << "x" << c.intrinsics.height_px << " at "
    << c.frame_rate_hz << " Hz, fx " << c.intrinsics.fx_px;
  return s.str();
}

std::string check_board(const fs::path& path, config::Diagnostics& diag) {
  const auto b = read_document(path, diag, camera::read_board_config);
  std::ostringstream s;
  s << b.tags.size() << " " << b.tag_family << " tags, board x " << b.x_min_m * 1e3 << " to "
    << b.x_max_m * 1e3 << " mm, y " << b.y_min_m * 1e3 << " to " << b.y_max_m * 1e3 << " mm";
  return s.str();
}

std::string check_scene(const fs::path& path, config::Diagnostics& diag) {
  const auto scene = sim::load_scene(path, std::nullopt, diag);
  std::ostringstream s;
  s << (scene.event.empty() ? "no event" : scene.event) << ", " << scene.blocks.size() << " blocks";
  if (!scene.distractors.empty()) s << ", " << scene.distractors.size() << " distractors";
  s << ", seed " << scene.seed;
  return s.str();
}

std::string check_daemon(const fs::path& path, config::Diagnostics& diag) {
  const cell::CellConfig c = cell::load_cell_config(path, diag);
  if (diag.empty()) {
    for (const auto& d : cell::check_paths(c)) diag.add(d);
  }
  return cell::describe(c);
}

// Every config file there is: the fixed ones, then each scene under sim/.
std::vector<ConfigFileCheck> known_files(const fs::path& dir) {
  std::vector<ConfigFileCheck> files{
      {"armlabd.yaml", false, check_daemon,
       "absent: armlabd run uses the built-in defaults (cell: sim)"},
      {"rx200.yaml", true, check_robot, ""},
      {"camera.yaml", true, check_camera, ""},
      {"board.yaml", true, check_board, ""},
  };
  std::vector<std::string> scenes;
  if (fs::is_directory(dir / "sim")) {
    for (const auto& e : fs::directory_iterator(dir / "sim")) {
      if (e.path().extension() == ".yaml") scenes.push_back("sim/" + e.path().filename().string());
    }
  }
  std::sort(scenes.begin(), scenes.end());
  for (const auto& name : scenes) files.push_back({name, false, check_scene, ""});
  std::vector<std::string> tasks;
  if (fs::is_directory(dir / "tasks")) {
    for (const auto& e : fs::directory_iterator(dir / "tasks")) {
      if (e.path().extension() == ".yaml") tasks.push_back("tasks/" + e.path().filename().string());
    }
  }
  std::sort(tasks.begin(), tasks.end());
  const auto check_task = [dir](const fs::path& path, config::Diagnostics& diag) {
    return check_task_file(dir, path, diag);
  };
  for (const auto& name : tasks) files.push_back({name, false, check_task, ""});
  return files;
}

int check_config(const fs::path& dir) {
  std::cout << "checking " << dir.string() << "\n";
  int errors = 0;
  for (const auto& f : known_files(dir)) {
    const fs::path path = dir / f.file;
    if (!fs::exists(path)) {
      if (f.required) {
        std::cout << "  " << f.file << ": MISSING (required)\n";
        ++errors;
      } else if (!f.when_absent.empty()) {
        std::cout << "  " << f.file << ": " << f.when_absent << "\n";
      }
      continue;
    }
    config::Diagnostics diag;
    const std::string summary = f.check(path, diag);
    if (diag.empty()) {
      std::cout << "  " << f.file << ": ok: " << summary << "\n";
    } else {
      std::cout << "  " << f.file << ": " << diag.size() << " error(s)\n";
      for (const auto& d : diag.items()) std::cerr << d.str() << "\n";
      errors += static_cast<int>(diag.size());
    }
  }
  if (errors) {
    std::cout << errors << " error(s); nothing was changed. Fix them and run check-config again.\n";
    return kExitConfig;
  }
  std::cout << "config ok\n";
  return kExitOk;
}

}  // namespace

void add_config_commands(CLI::App& app, int& exit_code) {
  auto* cmd =
      app.add_subcommand("check-config", "Validate every config file and print what was loaded");
  auto dir = std::make_shared<std::string>();
  cmd->add_option(
      "dir", *dir,
      "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, or the source tree's)");
  cmd->callback([dir, &exit_code] { exit_code = check_config(config_dir(*dir)); });
}

}  // namespace armlab::daemon
