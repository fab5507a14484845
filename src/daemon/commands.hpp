#pragma once
// Each topic's subcommands register themselves on the armlabd command line here. A command sets
// exit_code when it runs; main returns it.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>

namespace armlab::daemon {

// sysexits(3) codes systemd and scripts understand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 64;
inline constexpr int kExitConfig = 78;  // EX_CONFIG: systemd's RestartPreventExitStatus stops here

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
void add_run_command(CLI::App& app, int& exit_code);

}  // namespace armlab::daemon
