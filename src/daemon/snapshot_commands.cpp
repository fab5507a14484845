// `armlabd sim snapshot --scene S --out DIR`: builds the simulated cell of a scene file (MuJoCo
// world: board, blocks, arm), renders what the scene's camera sees and writes the snapshot layout
// of armlab/camera/snapshot.hpp (color.png, depth.png, intrinsics.yaml, truth.json), which the
// replay camera source reads back and people can open.

#include <iostream>
#include <memory>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;

namespace {

struct SnapshotOptions {
  std::string config;
  std::string scene;
  std::string out;
  std::string settle = "0 s";
  std::optional<std::uint64_t> seed;
  bool no_noise = false;
};

int run_snapshot(const SnapshotOptions& o) {
  const auto settle = parse_quantity(o.settle, Quantity::kTime);
  if (!settle || *settle < 0.0) {
    std::cerr << "armlabd sim snapshot: --settle " << o.settle << ": "
              << (settle ? "must be 0 s or more" : settle.error().message) << "\n";
    return kExitUsage;
  }
  const fs::path dir = config_dir(o.config);
  const kinematics::RobotModel robot = kinematics::load_robot_model(dir / "rx200.yaml");
  const camera::CameraConfig camera = camera::load_camera_config(dir / "camera.yaml");
  const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
  const fs::path scene_path = cell::find_scene(dir, o.scene);
  config::Diagnostics diag;
  const sim::Scene scene = sim::load_scene(scene_path, o.seed, diag);
  diag.throw_if_any();

  sim::SceneSnapshotOptions options;
  options.settle = from_seconds(*settle);
  options.sensor_noise = !o.no_noise;
  const camera::Snapshot snapshot = sim::take_scene_snapshot(robot, scene, camera, board, options);
  if (const Status st = camera::write_snapshot(o.out, snapshot); !st) {
    std::cerr << "armlabd sim snapshot: " << st.error().message << "\n";
    return kExitFailure;
  }
  std::cout << "wrote " << o.out << ": " << camera.intrinsics.width_px << "x"
            << camera.intrinsics.height_px
            << " color.png and depth.png, intrinsics.yaml, truth.json with "
            << snapshot.truth.blocks.size() << " blocks (scene " << scene.name << ", seed "
            << scene.seed << ", t = " << to_seconds(snapshot.frame.time) << " s)\n"
            << "  light and camera: " << sim::describe_appearance(scene.lighting, scene.depth_error)
            << "\n";
  return kExitOk;
}

}  // namespace

void add_sim_snapshot_command(CLI::App& sim, int& exit_code) {
  auto options = std::make_shared<SnapshotOptions>();
  CLI::App* snap = sim.add_subcommand(
      "snapshot",
      "render a scene's camera view into DIR: color.png, depth.png, intrinsics.yaml, truth.json");
  snap->add_option("--scene", options->scene,
                   "scene file, or its name in <config>/sim/ (e.g. pick_n_sort)")
      ->required();
  snap->add_option("--out", options->out,
                   "directory to write the snapshot into (created if missing)")
      ->required();
  add_seed_option(*snap, options->seed,
                  "seed for random block placement and sensor noise (default: the scene's)");
  snap->add_option(
      "--settle", options->settle,
      "physics time to run before the picture, e.g. '0.5 s' (no servos drive the arm: it sags)");
  snap->add_flag("--no-noise", options->no_noise,
                 "exact colour and depth: no sensor noise, no depth holes");
  snap->add_option("--config", options->config,
                   "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  snap->callback([options, &exit_code] { exit_code = run_snapshot(*options); });
}

}  // namespace armlab::daemon
