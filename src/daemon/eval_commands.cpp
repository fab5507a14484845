// `armlabd eval calibration`: how well the camera calibrates from the board's AprilTags on the
// simulated cell. For every scene of <config>/sim/ (or those given), its own camera mount and N
// seeded random mounts about 1 m up (vision::random_camera_mount), each rendered with its blocks
// and arm (sim::take_scene_snapshot), detected, calibrated and compared with the true camera pose.
// Prints a row per frame (mm, degrees, px) and a summary line; exits 1 when any frame is refused.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/core/units.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

namespace fs = std::filesystem;

struct EvalCalibrationOptions {
  std::string config;
  std::vector<std::string> scenes;
  int seeds = 5;
  bool quick = false;
  std::string solver = "auto";
  bool no_refine = false;
  double quad_decimate = 1.0;
};

struct Row {
  std::string scene;
  std::uint64_t seed = 0;
  bool random_mount = false;
  std::optional<vision::ExtrinsicCalibration> calibration;
  std::string refusal;
  vision::PoseError error;
  vision::TagCentreCheck tags;
  vision::LeaveOneOutCheck left_out;
};

std::vector<fs::path> scene_files(const fs::path& dir, const std::vector<std::string>& names) {
  std::vector<fs::path> files;
  if (!names.empty()) {
    for (const auto& name : names) files.push_back(cell::find_scene(dir, name));
    return files;
  }
  for (const auto& entry : fs::directory_iterator(dir / "sim")) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double largest(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

void print_row(const Row& r, std::size_t board_tags) {
  const std::string seed = r.random_mount ? std::to_string(r.seed) : "-";
  const char* mount = r.random_mount ? "random" : "scene";
  if (!r.calibration) {
    std::printf("%-20s %5s %-7s %8s %8s %7s %5s %8s %8s %8s  refused\n", r.scene.c_str(),
                seed.c_str(), mount, "-", "-", "-", "-", "-", "-", "-");
    return;
  }
  const auto& c = *r.calibration;
  std::printf("%-20s %5s %-7s %8.2f %8.3f %7.3f %3d/%zu %8.2f %8.2f %8.2f  ok\n", r.scene.c_str(),
              seed.c_str(), mount, r.error.position_m * 1e3, rad_to_deg(r.error.rotation_rad),
              c.reprojection_rms_px, c.tags_used, board_tags, r.tags.max_xy_with_depth_m * 1e3,
              r.tags.max_z_with_depth_m * 1e3, r.left_out.max_xy_m * 1e3);
}

void print_summary(const std::vector<Row>& rows, std::size_t board_tags) {
  std::vector<double> position, rotation, rms, tag_xy, tag_z, left_out;
  // Frames with a board tag hidden fit each left-out tag on the remaining ones (two of the lab's
  // four), which fixes the pose far less well: their figures apart.
  std::vector<double> position_all, position_hidden, left_out_all, left_out_hidden;
  int left_out_tags = 0, left_out_refused = 0;
  for (const Row& r : rows) {
    if (!r.calibration) continue;
    position.push_back(r.error.position_m * 1e3);
    rotation.push_back(rad_to_deg(r.error.rotation_rad));
    rms.push_back(r.calibration->reprojection_rms_px);
    tag_xy.push_back(r.tags.max_xy_with_depth_m * 1e3);
    tag_z.push_back(r.tags.max_z_with_depth_m * 1e3);
    left_out.push_back(r.left_out.max_xy_m * 1e3);
    left_out_tags += static_cast<int>(r.left_out.tags.size());
    left_out_refused += r.left_out.refused;
    const bool all = static_cast<std::size_t>(r.calibration->tags_used) == board_tags;
    (all ? position_all : position_hidden).push_back(r.error.position_m * 1e3);
    (all ? left_out_all : left_out_hidden).push_back(r.left_out.max_xy_m * 1e3);
  }
  std::printf(
      "summary: %zu of %zu frames calibrated; position error median %.2f mm, max %.2f mm; rotation "
      "error median "
      "%.3f deg, max %.3f deg; reprojection RMS median %.3f px, max %.3f px; tag centres back in "
      "the world max "
      "%.2f mm x/y, %.2f mm z (the seed report: 7 mm x/y, 3 mm z)\n",
      position.size(), rows.size(), median(position), largest(position), median(rotation),
      largest(rotation), median(rms), largest(rms), largest(tag_xy), largest(tag_z));
  std::printf(
      "left out: each tag's centre on the board through a fit on the other tags, %d tags (%d "
      "without a pose); worst tag per frame median %.2f mm, max %.2f mm\n",
      left_out_tags, left_out_refused, median(left_out), largest(left_out));
  std::printf(
      "with all %zu tags seen (%zu frames): position error max %.2f mm, left out max %.2f mm; with "
      "a tag hidden (%zu frames): position error max %.2f mm, left out max %.2f mm\n",
      board_tags, position_all.size(), largest(position_all), largest(left_out_all),
      position_hidden.size(), largest(position_hidden), largest(left_out_hidden));
}

std::optional<vision::PnpSolver> solver_from_name(const std::string& name) {
  if (name == "auto") return vision::PnpSolver::kAuto;
  if (name == "ippe") return vision::PnpSolver::kIppe;
  if (name == "sqpnp") return vision::PnpSolver::kSqpnp;
  if (name == "iterative") return vision::PnpSolver::kIterative;
  return std::nullopt;
}

int run_eval_calibration(const EvalCalibrationOptions& o) {
  const auto solver = solver_from_name(o.solver);
  if (!solver) {
    std::cerr << "armlabd eval calibration: --solver " << o.solver
              << ": use auto, ippe, sqpnp or iterative\n";
    return kExitUsage;
  }
  const fs::path dir = config_dir(o.config);
  const kinematics::RobotModel robot = kinematics::load_robot_model(dir / "rx200.yaml");
  const camera::CameraConfig camera = camera::load_camera_config(dir / "camera.yaml");
  const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
  const std::vector<fs::path> files = scene_files(dir, o.scenes);
  vision::CalibrationOptions options;
  options.solver = *solver;
  options.refine_lm = !o.no_refine;
  vision::TagDetectorOptions detector_options;
  detector_options.quad_decimate = o.quad_decimate;
  vision::TagDetector detector(board, detector_options);
  vision::TagDetections found;
  const int seeds = o.quick ? 0 : o.seeds;

  std::printf("%-20s %5s %-7s %8s %8s %7s %5s %8s %8s %8s  %s\n", "scene", "seed", "mount",
              "pos mm", "rot deg", "RMS px", "tags", "tag xy", "tag z", "left out", "result");
  std::vector<Row> rows;
  for (const fs::path& file : files) {
    for (int i = 0; i <= seeds; ++i) {
      config::Diagnostics diag;
      const auto seed = static_cast<std::uint64_t>(i);
      sim::Scene scene =
          sim::load_scene(file, i == 0 ? std::nullopt : std::optional<std::uint64_t>(seed), diag);
      diag.throw_if_any();
      if (i > 0) scene.T_world_camera = vision::random_camera_mount(seed, board);
      const camera::Snapshot snap = sim::take_scene_snapshot(robot, scene, camera, board);
      detector.detect(snap.frame, found);
      Row row{file.stem().string(), seed, i > 0, std::nullopt, "", {}, {}, {}};
      auto cal = vision::calibrate_extrinsics(found, board, snap.frame, options);
      if (cal) {
        row.error = vision::pose_error(cal->T_world_camera, snap.truth.T_world_camera);
        row.tags =
            vision::check_tag_centres(*cal, found, board, snap.frame, options.depth_window_px);
        row.left_out = vision::check_tags_left_out(found, board, snap.frame.intrinsics, options);
        row.calibration = std::move(cal).value();
      } else {
        row.refusal = cal.error().message;
      }
      print_row(row, board.tags.size());
      std::fflush(stdout);
      rows.push_back(std::move(row));
    }
  }
  print_summary(rows, board.tags.size());
  bool refused = false;
  for (const Row& r : rows) {
    if (r.calibration) continue;
    refused = true;
    const std::string where =
        r.random_mount ? r.scene + " seed " + std::to_string(r.seed) : r.scene;
    std::printf("refused %s: %s\n", where.c_str(), r.refusal.c_str());
  }
  return refused ? kExitFailure : kExitOk;
}

}  // namespace

void add_eval_commands(CLI::App& app, int& exit_code) {
  auto* eval = app.add_subcommand("eval", "evaluations on the simulated cell, printed as tables");
  eval->require_subcommand(1);
  auto options = std::make_shared<EvalCalibrationOptions>();
  auto* cal = eval->add_subcommand("calibration",
                                   "camera calibration from the board's AprilTags against the true "
                                   "camera pose, per scene and seed");
  cal->add_flag("--quick", options->quick,
                "each scene's own camera mount only (what CI runs, a few seconds)");
  cal->add_option("--scenes", options->scenes,
                  "scene files or names in <config>/sim/ (default: every scene there)");
  cal->add_option("--seeds", options->seeds,
                  "seeded random camera mounts per scene, besides its own (default 5)")
      ->check(CLI::Range(0, 1000));
  cal->add_option("--solver", options->solver,
                  "PnP start: auto (IPPE on a flat board), ippe, sqpnp, iterative");
  cal->add_flag("--no-refine", options->no_refine, "skip the Levenberg-Marquardt refinement");
  cal->add_option("--quad-decimate", options->quad_decimate,
                  "find the tags' quads on an image this many times smaller (default 1)")
      ->check(CLI::Range(1.0, 4.0));
  cal->add_option("--config", options->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cal->callback([options, &exit_code] { exit_code = run_eval_calibration(*options); });
  add_eval_vision_command(*eval, exit_code);
}

}  // namespace armlab::daemon
