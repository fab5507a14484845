#pragma once
// The simulated bodies of a cell (cell.hpp), in the two ways design.md runs the same code:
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
// come back from them, and the camera renders the world as it is when a frame is due (camera())
// or a snapshot is asked for (one world view and one renderer per cell). SimTruth is what only a
// simulator knows: scoring, snapshots and the errors reported against the truth read it.
//
// Set-up throws (ConfigError, ArmlabError, arm::ArmStartupError when the emulated arm does not
// start).

#include <spdlog/logger.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/camera/snapshot.hpp"
#include "armlab/cell/cell.hpp"
#include "armlab/cell/control_stack.hpp"
#include "armlab/cell/sim_truth.hpp"
#include "armlab/control/safety.hpp"
#include "armlab/servo_emulator/faults.hpp"
#include "armlab/world/scene.hpp"

namespace armlab::cell {

struct SimCellConfig {
  kinematics::RobotModel robot;
  sim::Scene scene;
  camera::CameraConfig camera;
  camera::BoardConfig board;
};

struct SimCellOptions {
  // The control stack's rate and safety; in realtime also its scheduling, telemetry CSV, logger
  // and tick hook (tests throw from it mid-move).
  ControlStackOptions stack;
  sim::FaultConfig faults;
  bool sensor_noise = true;  // camera noise and depth holes (seeded with the scene's seed)
  int emulator_margin_ms =
      8;  // realtime: reply timeout slack for the emulator thread on a busy host
};

class SimCell : public Cell, public SimTruth {
 public:
  const SimCellConfig& config() const { return config_; }
  const kinematics::RobotModel& robot() const override { return config_.robot; }
  SimTruth* truth() override { return this; }

 protected:
  explicit SimCell(SimCellConfig config) : config_(std::move(config)) {}
  SimCellConfig config_;
};

std::unique_ptr<SimCell> make_lockstep_cell(SimCellConfig config,
                                            const SimCellOptions& options = {});
std::unique_ptr<SimCell> make_realtime_cell(SimCellConfig config,
                                            const SimCellOptions& options = {});

// A scene given as a path, or as a name in the config directory's sim/ folder ("pick_n_stack").
// Throws ArmlabError naming both places it looked.
std::filesystem::path find_scene(const std::filesystem::path& config_dir, const std::string& scene);

// The scene in <config_dir>/sim/ set up for `event` at `level` (its `event:` and `level:` keys).
// Throws ArmlabError when there is none, saying which levels there are, or when two are.
std::filesystem::path find_event_scene(const std::filesystem::path& config_dir,
                                       const std::string& event, int level);

// Loads config/rx200.yaml, camera.yaml, board.yaml and the scene (a path, or a name in the config
// directory's sim/ folder); `seed` overrides the scene's. Throws ConfigError on any mistake.
SimCellConfig load_sim_cell_config(const std::filesystem::path& config_dir,
                                   const std::string& scene,
                                   std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace armlab::cell
