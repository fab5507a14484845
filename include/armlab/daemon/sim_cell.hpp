#pragma once
// The simulated workcell as one thing to drive, in the two ways design.md runs the same code:
//
//   lockstep  one thread: each advance() ticks the controller (sync read, safety, trajectory,
//             sync write over an in-memory link), steps the emulated servos, then the MuJoCo
//             world, on a virtual clock, as fast as the CPU allows. Same scene and seed, same
//             result, bit for bit.
//   realtime  threads: the control loop at its rate on CLOCK_MONOTONIC, talking through libserial
//             to the emulated servos behind a pty; the emulator's thread steps the MuJoCo world
//             after every servo step. advance() sleeps one control period.
//
// In both, the servos' profile output drives MuJoCo's joints and Present Position/Velocity/Current
// come back from them, and the camera renders the world as it is when asked (snapshot()). What
// drives a cell (a task, the demo) sees only SimCell, so it runs unchanged in either mode.
//
// Set-up throws (ConfigError, ArmlabError, arm::ArmStartupError when the emulated arm does not
// start). One thread drives a cell; the realtime cell's own threads are internal.

#include <spdlog/logger.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/camera/frame_source.hpp"
#include "armlab/camera/snapshot.hpp"
#include "armlab/control/controller.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/faults.hpp"
#include "armlab/world/scene.hpp"
#include "armlab/world/world.hpp"

namespace armlab::daemon {

struct SimCellConfig {
  kinematics::RobotModel robot;
  sim::Scene scene;
  camera::CameraConfig camera;
  camera::BoardConfig board;
};

struct SimCellOptions {
  double control_rate_hz = 200.0;
  sim::FaultConfig faults;
  bool sensor_noise = true;  // camera noise and depth holes (seeded with the scene's seed)
  // Realtime only.
  bool realtime_scheduling = false;   // SCHED_FIFO and mlockall for the control thread, if allowed
  int emulator_margin_ms = 8;         // reply timeout slack for the emulator thread on a busy host
  std::filesystem::path telemetry_csv;  // the control loop's telemetry (empty: none)
  // Where the control loop's events (every safety transition with its reason, joint, value and
  // limit; refusals; torque) become log lines, on a writer thread (null: spdlog's default logger).
  std::shared_ptr<spdlog::logger> logger;
  // Called on the control thread after every tick (tests throw from it mid-move). Empty: none.
  std::function<void()> control_tick_hook;
};

class SimCell {
 public:
  virtual ~SimCell() = default;

  virtual TimePoint now() const = 0;
  // One control period on: lockstep steps everything; realtime sleeps until the next period.
  // Realtime: once an exception has stopped the control loop (which e-stops and brakes the arm
  // to rest first), rethrows it, here and on every later call; finish() reports it.
  virtual void advance() = 0;
  virtual control::Controller& controller() = 0;

  // Ground truth, as MuJoCo has it now.
  virtual std::vector<sim::BlockState> blocks() = 0;
  virtual sim::ArmTruth arm() = 0;
  // What the scene's camera sees now, with the ground truth (renders one frame: a few ms).
  virtual camera::Snapshot snapshot() = 0;
  // The scene's camera as the vision thread reads it, like the RealSense: grab(now) gives a new
  // frame every 1/frame_rate of the cell's clock (config/camera.yaml), rendered from the world as
  // it is then. Lockstep: call it between advance()s; realtime: from one thread of your own.
  virtual camera::FrameSource& camera() = 0;

  // Stops the threads (realtime; idempotent) and returns a few lines on how the run went: ticks,
  // loop timing, bus and emulator counters.
  virtual std::string finish() = 0;
  // "lockstep at 200 Hz" or "realtime at 200 Hz, servos on /dev/pts/N".
  virtual std::string describe() const = 0;

  const SimCellConfig& config() const { return config_; }

 protected:
  explicit SimCell(SimCellConfig config) : config_(std::move(config)) {}
  SimCellConfig config_;
};

std::unique_ptr<SimCell> make_lockstep_cell(SimCellConfig config, const SimCellOptions& options = {});
std::unique_ptr<SimCell> make_realtime_cell(SimCellConfig config, const SimCellOptions& options = {});

// A scene given as a path, or as a name in the config directory's sim/ folder ("pick_n_stack").
// Throws ArmlabError naming both places it looked.
std::filesystem::path find_scene(const std::filesystem::path& config_dir, const std::string& scene);

// Loads config/rx200.yaml, camera.yaml, board.yaml and the scene (a path, or a name in the config
// directory's sim/ folder); `seed` overrides the scene's. Throws ConfigError on any mistake.
SimCellConfig load_sim_cell_config(const std::filesystem::path& config_dir, const std::string& scene,
                                   std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace armlab::daemon
