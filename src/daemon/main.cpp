// armlabd: one binary for the arm cell: the daemon, the simulator and the tools people use at
// the arm. Subcommands are registered per topic (see commands.hpp).

#include <cstdio>
#include <iostream>

#include "armlab/camera/opencv_setup.hpp"
#include "armlab/core/errors.hpp"
#include "commands.hpp"

namespace {

int run(int argc, char** argv) {
  CLI::App app{"armlabd: runs the ReactorX-200 arm cell (hardware or simulated)"};
  app.require_subcommand(1);
  int exit_code = armlab::daemon::kExitOk;
  armlab::daemon::add_config_commands(app, exit_code);
  armlab::daemon::add_kinematics_commands(app, exit_code);
  armlab::daemon::add_servo_commands(app, exit_code);
  armlab::daemon::add_scene_commands(app, exit_code);
  armlab::daemon::add_sim_commands(app, exit_code);
  armlab::daemon::add_waypoint_commands(app, exit_code);
  armlab::daemon::add_eval_commands(app, exit_code);
  armlab::daemon::add_detect_command(app, exit_code);
  armlab::daemon::add_calibrate_commands(app, exit_code);
  armlab::daemon::add_run_command(app, exit_code);
  armlab::daemon::add_camera_commands(app, exit_code);
  armlab::daemon::add_task_commands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : armlab::daemon::kExitUsage;
  } catch (const armlab::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return armlab::daemon::kExitConfig;
  } catch (const armlab::ArmlabError& e) {
    std::cerr << "armlabd: " << e.what() << "\n";
    return armlab::daemon::kExitFailure;
  } catch (const std::exception& e) {
    // Anything else is a defect, but it still ends with a message and an exit code, not an abort.
    std::cerr << "armlabd: internal error: " << e.what()
              << " (please report it with the command line)\n";
    return armlab::daemon::kExitFailure;
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    armlab::camera::set_up_opencv();
    return run(argc, argv);
  } catch (...) {  // a failure outside the command (registering, printing the error): no abort
    std::fputs("armlabd: internal error before or after the command ran\n", stderr);
    return armlab::daemon::kExitFailure;
  }
}
