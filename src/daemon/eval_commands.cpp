// `armlabd eval calibration`: how well the camera calibrates from the board's AprilTags on the
// simulated cell. For every scene of <config>/sim/ (or those given), its own camera mount and N
// seeded random mounts about 1 m up (vision::random_camera_mount), each rendered with its blocks
// and arm (sim::take_scene_snapshot), detected, calibrated and compared with the true camera pose.
// Prints a row per frame (mm, degrees, px) and a summary line, then each board tag missing from a
// frame with its cause (from the noise-free depth through the true pose); exits 1 when any frame
// is refused.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/core/units.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/vision/projection.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

namespace fs = std::filesystem;

struct EvalCalibrationOptions {
  std::string config;
  std::vector<std::string> scenes;
  int seeds = 5;
  std::uint64_t first_seed = 1;
  std::string missing_dir;  // where frames with a board tag missing are written, if set
  bool quick = false;
  std::string solver = "auto";
  bool no_refine = false;
  double quad_decimate = 1.0;
  int bits_corrected = vision::TagDetectorOptions{}.max_bits_corrected;
  int min_tags = vision::CalibrationOptions{}.min_tags;
  bool no_grid = false;
  bool no_shadow_retry = false;
};

// Why a board tag is missing from a frame, from the truth: the scene's own doing (out of the view,
// covered) or the detector's (in view and uncovered, yet not found).
enum class MissingCause { kOutOfView, kBlock, kDistractor, kArm, kNotDetected };

const char* cause_name(MissingCause cause) {
  switch (cause) {
    case MissingCause::kOutOfView:
      return "out of view (image edge)";
    case MissingCause::kBlock:
      return "covered by a block";
    case MissingCause::kDistractor:
      return "covered by a distractor";
    case MissingCause::kArm:
      return "covered by the arm";
    case MissingCause::kNotDetected:
      return "in view, uncovered, not detected";
  }
  return "?";
}

struct MissingTag {
  int id = -1;
  MissingCause cause = MissingCause::kNotDetected;
  double covered_fraction = 0.0;  // of the printed tag's cells
  int covered_inner = 0;          // covered cells of the border square and inside (5 x 5)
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
  std::vector<MissingTag> missing;  // board tags the detector did not return, and why
  double brightness = 1.0;          // the scene's light, for frames with a tag missing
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

bool inside_block(const Vec3& p_world, const camera::BlockTruth& block, double margin_m) {
  const Vec3 p = block.T_world_block.inverse() * p_world;
  return (p.cwiseAbs().array() <= 0.5 * block.size_m + margin_m).all();
}

// Samples the printed tag (9 x 9 cells of a fifth of its size each, and one ring of its white
// paper) through the true camera pose in the noise-free depth: a sample outside the image puts
// the tag out of view; a cell of the print whose depth stands more than 3 mm in front of the
// paper is covered, by a block when the point seen lies in a block's box, by a distractor near
// one, else by the arm.
MissingTag diagnose_missing(const camera::TagConfig& tag, const camera::Snapshot& exact,
                            const sim::Scene& scene) {
  MissingTag m;
  m.id = tag.id;
  const camera::Intrinsics& k = exact.frame.intrinsics;
  const Transform& T = exact.truth.T_world_camera;
  const double cell = tag.size_m / 5.0;
  constexpr int kHalf = 5;  // cells -4..4 of the print, and the paper around it
  int samples = 0, covered = 0, blocks = 0, distractors = 0;
  bool out_of_view = false;
  for (int i = -kHalf; i <= kHalf; ++i) {
    for (int j = -kHalf; j <= kHalf; ++j) {
      const Vec3 p = tag.T_world_tag * Vec3(i * cell, j * cell, 0.0);
      const auto px = vision::world_to_pixel(p, k, T);
      if (!px || !vision::in_image(*px, k)) {
        out_of_view = true;
        continue;
      }
      const int u = static_cast<int>(std::lround(px->x()));
      const int v = static_cast<int>(std::lround(px->y()));
      const double depth = exact.frame.depth_mm.at<std::uint16_t>(v, u);
      // The paper beyond the print only has to be in view: the decoder reads the 9 x 9 cells.
      if (std::abs(i) == kHalf || std::abs(j) == kHalf) continue;
      ++samples;
      if (!(depth > 0.0) || depth > vision::world_depth_mm(p, T) - 3.0) continue;
      ++covered;
      m.covered_inner += (std::abs(i) <= 2 && std::abs(j) <= 2) ? 1 : 0;
      const auto seen = vision::pixel_to_world(px->x(), px->y(), depth, k, T);
      if (!seen) continue;
      bool on_block = false;
      for (const auto& b : exact.truth.blocks) on_block = on_block || inside_block(*seen, b, 0.003);
      bool near_distractor = false;
      for (const auto& d : scene.distractors) {
        near_distractor =
            near_distractor || (d.T_world_object.translation() - *seen).head<2>().norm() < 0.06;
      }
      blocks += on_block ? 1 : 0;
      distractors += (!on_block && near_distractor) ? 1 : 0;
    }
  }
  m.covered_fraction = samples > 0 ? static_cast<double>(covered) / samples : 0.0;
  if (out_of_view) {
    m.cause = MissingCause::kOutOfView;
  } else if (covered > 0) {
    m.cause = blocks > 0        ? MissingCause::kBlock
              : distractors > 0 ? MissingCause::kDistractor
                                : MissingCause::kArm;
  }
  return m;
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

// Every board tag missing from a frame with its cause, then the counts.
void print_missing(const std::vector<Row>& rows) {
  std::map<MissingCause, int> counts;
  int frames = 0;
  for (const Row& r : rows) {
    frames += r.missing.empty() ? 0 : 1;
    for (const MissingTag& m : r.missing) {
      ++counts[m.cause];
      const std::string where =
          r.random_mount ? r.scene + " seed " + std::to_string(r.seed) : r.scene;
      std::printf(
          "missing %s: tag %d %s (%.0f %% of its cells covered, %d of the border square's 25; "
          "brightness %.2f)\n",
          where.c_str(), m.id, cause_name(m.cause), 100.0 * m.covered_fraction, m.covered_inner,
          r.brightness);
    }
  }
  std::printf("missing tags: %d frames;", frames);
  for (const auto& [cause, n] : counts) std::printf(" %s %d;", cause_name(cause), n);
  std::printf("\n");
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
  options.min_tags = o.min_tags;
  if (o.no_grid) options.grid.pitch_m = 0.0;
  vision::TagDetectorOptions detector_options;
  detector_options.quad_decimate = o.quad_decimate;
  detector_options.max_bits_corrected = o.bits_corrected;
  detector_options.shadow_retry = !o.no_shadow_retry;
  vision::TagDetector detector(board, detector_options);
  vision::TagDetections found;
  const int seeds = o.quick ? 0 : o.seeds;

  std::printf("%-20s %5s %-7s %8s %8s %7s %5s %8s %8s %8s  %s\n", "scene", "seed", "mount",
              "pos mm", "rot deg", "RMS px", "tags", "tag xy", "tag z", "left out", "result");
  std::vector<Row> rows;
  for (const fs::path& file : files) {
    for (int i = 0; i <= seeds; ++i) {
      config::Diagnostics diag;
      const auto seed = static_cast<std::uint64_t>(i == 0 ? 0 : o.first_seed + i - 1);
      sim::Scene scene =
          sim::load_scene(file, i == 0 ? std::nullopt : std::optional<std::uint64_t>(seed), diag);
      diag.throw_if_any();
      if (i > 0) scene.T_world_camera = vision::random_camera_mount(seed, board);
      const camera::Snapshot snap = sim::take_scene_snapshot(robot, scene, camera, board);
      detector.detect(snap.frame, found);
      Row row{file.stem().string(), seed, i > 0, std::nullopt, "", {}, {}, {}, {}};
      if (found.tags.size() < board.tags.size()) {
        sim::SceneSnapshotOptions exact_options;
        exact_options.sensor_noise = false;
        const camera::Snapshot exact =
            sim::take_scene_snapshot(robot, scene, camera, board, exact_options);
        for (const auto& tag : board.tags) {
          if (found.find(tag.id) == nullptr)
            row.missing.push_back(diagnose_missing(tag, exact, scene));
        }
        row.brightness = scene.lighting.brightness;
        if (!o.missing_dir.empty()) {
          const std::string name = row.scene + (i > 0 ? "_" + std::to_string(seed) : "");
          const Status written = camera::write_snapshot(fs::path(o.missing_dir) / name, snap);
          if (!written) std::cerr << written.error().message << "\n";
        }
      }
      auto cal = vision::calibrate_extrinsics(found, board, snap.frame, options);
      if (cal) {
        row.error = vision::pose_error(cal->T_world_camera, snap.truth.T_world_camera);
        row.tags =
            vision::check_tag_centres(*cal, found, board, snap.frame, options.depth_window_px);
        row.left_out = vision::check_tags_left_out(found, board, snap.frame, options);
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
  print_missing(rows);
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
  cal->add_option("--seed", options->first_seed,
                  "the first random mount's seed; the others follow it (default 1)");
  cal->add_option("--write-missing", options->missing_dir,
                  "write each frame with a board tag missing into DIR/<scene>_<seed> (a snapshot "
                  "folder, as armlabd detect reads)");
  cal->add_option("--solver", options->solver,
                  "PnP start: auto (IPPE on a flat board), ippe, sqpnp, iterative");
  cal->add_flag("--no-refine", options->no_refine, "skip the Levenberg-Marquardt refinement");
  cal->add_option("--quad-decimate", options->quad_decimate,
                  "find the tags' quads on an image this many times smaller (default 1)")
      ->check(CLI::Range(1.0, 4.0));
  cal->add_option("--bits-corrected", options->bits_corrected,
                  "bits the tag decoder may correct (default 2)")
      ->check(CLI::Range(0, 3));
  cal->add_option("--min-tags", options->min_tags,
                  "fewer board tags seen refuse a frame, unless the grid lines fix the pose "
                  "(default 3)")
      ->check(CLI::Range(1, 64));
  cal->add_flag("--no-grid", options->no_grid,
                "the tags alone: the board's grid lines do not refine the pose");
  cal->add_flag("--no-shadow-retry", options->no_shadow_retry,
                "no second tag detection on the image with its shadows divided out");
  cal->add_option("--config", options->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cal->callback([options, &exit_code] { exit_code = run_eval_calibration(*options); });
  add_eval_vision_command(*eval, exit_code);
  add_eval_task_command(*eval, exit_code);
}

}  // namespace armlab::daemon
