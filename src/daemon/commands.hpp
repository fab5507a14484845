#pragma once
// Each topic's subcommands register themselves on the armlabd command line here. A command sets
// exit_code when it runs; main returns it.

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "armlab/camera/frame_source.hpp"
#include "armlab/cell/cell_config.hpp"
#include "armlab/core/config.hpp"
#include "armlab/planner/task_file.hpp"

namespace armlab::daemon {

// sysexits(3) codes systemd and scripts understand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 64;
inline constexpr int kExitCantCreate = 73;  // EX_CANTCREAT: an output folder or file cannot be made
inline constexpr int kExitDataError = 65;   // EX_DATAERR: an input file (a task) is wrong
inline constexpr int kExitConfig = 78;  // EX_CONFIG: systemd's RestartPreventExitStatus stops here

// Adds `--seed` to a command: a whole number 0 .. 2^64-1, unset when not given. A negative number,
// a fraction or one past 2^64-1 is a usage error naming the option, never wrapped or clamped.
inline CLI::Option* add_seed_option(CLI::App& cmd, std::optional<std::uint64_t>& seed,
                                    const std::string& help) {
  return cmd
      .add_option_function<std::string>(
          "--seed",
          [&seed](const std::string& text) {
            std::uint64_t value = 0;
            const char* end = text.data() + text.size();
            const auto [at, ec] = std::from_chars(text.data(), end, value);
            if (text.empty() || text.front() == '-' || ec != std::errc{} || at != end) {
              throw CLI::ValidationError(
                  "--seed",
                  "'" + text +
                      "' is not a seed: give a whole number from 0 to 18446744073709551615");
            }
            seed = value;
          },
          help)
      ->type_name("UINT64");
}

// The config directory: --config if given, else $ARMLABD_CONFIG_DIR, else /etc/armlabd if it
// exists, else the source tree's config/ (a developer's checkout).
std::filesystem::path config_dir(const std::string& option);

void add_config_commands(CLI::App& app, int& exit_code);
void add_kinematics_commands(CLI::App& app, int& exit_code);
void add_servo_commands(CLI::App& app, int& exit_code);
void add_scene_commands(CLI::App& app, int& exit_code);
void add_sim_commands(CLI::App& app, int& exit_code);
// `sim snapshot`, registered under `sim` by add_sim_commands (snapshot_commands.cpp).
void add_sim_snapshot_command(CLI::App& sim, int& exit_code);
// `sim run`, likewise (sim_run_command.cpp).
void add_sim_run_command(CLI::App& sim, int& exit_code);
void add_waypoint_commands(CLI::App& app, int& exit_code);
void add_eval_commands(CLI::App& app, int& exit_code);
// `detect` and `eval vision` (vision_commands.cpp); eval vision is registered by add_eval_commands.
void add_detect_command(CLI::App& app, int& exit_code);
void add_eval_vision_command(CLI::App& eval, int& exit_code);
void add_eval_task_command(CLI::App& eval, int& exit_code);
// `calibrate intrinsics` (calibrate_commands.cpp).
void add_calibrate_commands(CLI::App& app, int& exit_code);
void add_run_command(CLI::App& app, int& exit_code);
// `camera info` and `camera record` (camera_commands.cpp).
void add_camera_commands(CLI::App& app, int& exit_code);
// The RealSense source for `camera: realsense` (from `file`, armlabd.yaml); a ConfigError saying
// how to install librealsense2 when this build has none.
std::unique_ptr<camera::FrameSource> make_realsense_source(const cell::CameraSourceConfig& config,
                                                           const std::filesystem::path& file);
// Whether this build has the RealSense source.
bool realsense_built();
// `check-task` (task_commands.cpp).
void add_task_commands(CLI::App& app, int& exit_code);
// Checks one task file against the config in `dir` (check-config runs it on every task); problems
// go to `diagnostics`; returns a one-line summary.
std::string check_task_file(const std::filesystem::path& dir, const std::filesystem::path& task,
                            config::Diagnostics& diagnostics);
// The task FILE, or NAME in <dir>/tasks/, read and checked against the config in `dir`, for
// `command` to run. Nothing when it (or the config) has errors: each is printed with its
// file:line:column, then that `command` did not start.
std::optional<planner::TaskFile> read_checked_task(const std::filesystem::path& dir,
                                                   const std::string& file_or_name,
                                                   const std::string& command);

// What `sim run` and `eval task` run: the scene (`scene` as given; else the scene in <dir>/sim/ of
// the task's event at `level`, or the event's own scene; pick 'n stack without a task) and the
// task (`task` as given; else the scene's event's task file, none for pick 'n stack level 1, which
// runs built in). Nothing when the task has errors (each printed, as read_checked_task does);
// throws ArmlabError for a level no scene has, or a scene of another level than `level`.
struct SceneAndTask {
  std::string scene;
  std::optional<planner::TaskFile> task;
};
// The --scene, --task and --level options of `sim run` and `eval task`, as choose_scene_and_task
// reads them.
void add_scene_task_options(CLI::App& cmd, std::string& scene, std::string& task,
                            std::optional<int>& level);
std::optional<SceneAndTask> choose_scene_and_task(const std::filesystem::path& dir,
                                                  const std::string& scene, const std::string& task,
                                                  std::optional<int> level,
                                                  const std::string& command);

}  // namespace armlab::daemon
