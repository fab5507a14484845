// `armlabd detect DIR`: calibration and block detection on one snapshot folder, each block's error
// printed when the folder has a truth.json; how people check the camera on the real arm.
// `armlabd eval vision --scenes N --seed S`: the same on N random scenes made hard for vision
// (cell/vision_eval.hpp), with the figures issue 11 asks for.

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/camera/snapshot.hpp"
#include "armlab/cell/vision_eval.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/vision/perception.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::string> colour_names(const vision::BlockDetector& detector) {
  std::vector<std::string> names;
  for (const auto& c : detector.colours().classes()) names.push_back(c.name);
  return names;
}

double deg(double rad) {
  return rad * 180.0 / M_PI;
}

json block_json(const vision::DetectedBlock& b, const std::vector<std::string>& colours) {
  const Vec3& p = b.top_centre_world_m;
  return json{{"colour", b.colour >= 0 ? colours[b.colour] : "unknown"},
              {"size_mm", b.side_m * 1000.0},
              {"level", b.level},
              {"top_centre_mm", {p.x() * 1000.0, p.y() * 1000.0, p.z() * 1000.0}},
              {"yaw_deg", deg(b.yaw_rad)},
              {"confidence", b.confidence},
              {"pixel", {b.centre_px.x(), b.centre_px.y()}}};
}

struct DetectOptions {
  std::string dir;
  std::string config;
  bool json = false;
  bool trace = false;
};

int run_detect(const DetectOptions& o) {
  auto snapshot = camera::read_snapshot(o.dir);
  if (!snapshot) {
    std::cerr << "armlabd detect: " << snapshot.error().message << "\n";
    return kExitDataError;
  }
  const fs::path dir = config_dir(o.config);
  const kinematics::RobotModel robot = kinematics::load_robot_model(dir / "rx200.yaml");
  const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
  vision::PerceptionOptions perception_options;
  perception_options.blocks.trace = o.trace;
  vision::Perception perception(robot, board, perception_options);
  const camera::Frame& frame = snapshot->frame;
  auto calibration = perception.calibrate(frame);
  if (!calibration) {
    std::cerr << "armlabd detect: " << o.dir << ": " << calibration.error().message << "\n";
    return kExitFailure;
  }
  const auto start = std::chrono::steady_clock::now();
  const vision::BlockDetections& found = perception.detect(frame, snapshot->arm_joints_rad);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!found.problem.empty()) {
    std::cerr << "armlabd detect: " << o.dir << ": " << found.problem << "\n";
    return kExitFailure;
  }
  const auto colours = colour_names(perception.blocks());
  const bool has_truth = !snapshot->truth.blocks.empty();
  const auto truth = cell::visible_blocks(*snapshot);
  const auto matches = cell::match_blocks(truth, found, perception.blocks().colours().classes());
  std::vector<const cell::BlockMatch*> match_of(found.blocks.size(), nullptr);
  for (const auto& m : matches.matched) match_of[m.detection] = &m;

  if (o.json) {
    json blocks = json::array();
    for (std::size_t i = 0; i < found.blocks.size(); ++i) {
      json b = block_json(found.blocks[i], colours);
      if (const cell::BlockMatch* m = match_of[i]) {
        b["truth"] = truth[m->truth].name;
        b["position_error_mm"] = m->position_error_m * 1000.0;
        b["yaw_error_deg"] = deg(m->yaw_error_rad);
        b["colour_right"] = m->colour_right;
      }
      blocks.push_back(b);
    }
    json rejected = json::array();
    for (const auto& r : found.rejected) {
      rejected.push_back({{"centre_mm",
                           {r.centre_world_m.x() * 1000, r.centre_world_m.y() * 1000,
                            r.centre_world_m.z() * 1000}},
                          {"reason", r.reason}});
    }
    json out{{"snapshot", o.dir},
             {"calibration",
              {{"tags", calibration->tags_used}, {"rms_px", calibration->reprojection_rms_px}}},
             {"blocks", blocks},
             {"rejected", rejected},
             {"time_ms", ms}};
    if (has_truth) {
      json missed = json::array();
      for (int t : matches.missed) missed.push_back(truth[t].name);
      out["missed"] = missed;
      out["calibration"]["camera_position_error_mm"] =
          vision::pose_error(calibration->T_world_camera, snapshot->truth.T_world_camera)
              .position_m *
          1000.0;
    }
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }

  std::printf("%s: calibrated from %d tags (RMS %.2f px)", o.dir.c_str(), calibration->tags_used,
              calibration->reprojection_rms_px);
  if (has_truth) {
    std::printf(
        ", camera %.2f mm from the truth",
        vision::pose_error(calibration->T_world_camera, snapshot->truth.T_world_camera).position_m *
            1000.0);
  }
  std::printf("; %zu blocks in %.1f ms\n", found.blocks.size(), ms);
  std::printf("%3s %-7s %5s %5s %8s %8s %7s %7s %5s", "#", "colour", "size", "level", "x mm",
              "y mm", "z mm", "yaw deg", "conf");
  if (has_truth) std::printf("  %-8s %7s %7s %s", "truth", "err mm", "yaw err", "colour");
  std::printf("\n");
  for (std::size_t i = 0; i < found.blocks.size(); ++i) {
    const vision::DetectedBlock& b = found.blocks[i];
    const Vec3& p = b.top_centre_world_m;
    std::printf("%3zu %-7s %5.0f %5d %8.1f %8.1f %7.1f %7.1f %5.2f", i,
                b.colour >= 0 ? colours[b.colour].c_str() : "?", b.side_m * 1000.0, b.level,
                p.x() * 1000.0, p.y() * 1000.0, p.z() * 1000.0, deg(b.yaw_rad), b.confidence);
    if (const cell::BlockMatch* m = match_of[i]) {
      std::printf("  %-8s %7.2f %7.2f %s", truth[m->truth].name.c_str(),
                  m->position_error_m * 1000.0, deg(m->yaw_error_rad),
                  m->colour_right ? "right" : ("wrong: " + truth[m->truth].colour).c_str());
    } else if (has_truth) {
      std::printf("  %-8s", "(none: a false positive)");
    }
    std::printf("\n");
  }
  for (const auto& line : found.trace) std::printf("trace: %s\n", line.c_str());
  for (const auto& r : found.rejected) {
    std::printf("not a block at (%.0f, %.0f, %.0f) mm: %s\n", r.centre_world_m.x() * 1000.0,
                r.centre_world_m.y() * 1000.0, r.centre_world_m.z() * 1000.0, r.reason.c_str());
  }
  for (int t : matches.missed) {
    const auto& b = truth[t];
    std::printf("missed %s (%s, %.0f mm, level %d) at (%.1f, %.1f, %.1f) mm\n", b.name.c_str(),
                b.colour.c_str(), b.side_m * 1000.0, b.level, b.top_centre_m.x() * 1000.0,
                b.top_centre_m.y() * 1000.0, b.top_centre_m.z() * 1000.0);
  }
  return kExitOk;
}

struct EvalVisionOptions {
  int scenes = 20;
  std::optional<std::uint64_t> seed;
  std::string config;
  std::string heatmap;
  std::string snapshots;
  bool json = false;
  bool verbose = false;
  bool fit_colours = false;
};

// The seed report's Figure 11 over the board: mean position error in 50 mm cells, as a PNG (5 px a
// mm... 2 px a mm: 1000 x 650 mm is 2000 x 1300 px would be large; 0.5 px a mm is plenty).
void write_heatmap(const std::string& path, const camera::BoardConfig& board,
                   const std::vector<std::pair<Vec3, double>>& errors) {
  const double cell = 0.05;
  const int cols = static_cast<int>(std::ceil((board.x_max_m - board.x_min_m) / cell));
  const int rows = static_cast<int>(std::ceil((board.y_max_m - board.y_min_m) / cell));
  cv::Mat sum(rows, cols, CV_64FC1, cv::Scalar(0)), count(rows, cols, CV_64FC1, cv::Scalar(0));
  for (const auto& [p, e] : errors) {
    const int c = static_cast<int>((p.x() - board.x_min_m) / cell);
    const int r = rows - 1 - static_cast<int>((p.y() - board.y_min_m) / cell);
    if (c < 0 || c >= cols || r < 0 || r >= rows) continue;
    sum.at<double>(r, c) += e;
    count.at<double>(r, c) += 1.0;
  }
  const int scale = 24;
  cv::Mat grey(rows, cols, CV_8UC1, cv::Scalar(0));
  const double full_scale_mm = 6.0;  // the acceptance's maximum: red
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (count.at<double>(r, c) == 0.0) continue;
      const double mm = sum.at<double>(r, c) / count.at<double>(r, c);
      grey.at<std::uint8_t>(r, c) =
          static_cast<std::uint8_t>(std::clamp(mm / full_scale_mm, 0.0, 1.0) * 255.0);
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_JET);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (count.at<double>(r, c) == 0.0) colour.at<cv::Vec3b>(r, c) = cv::Vec3b(40, 40, 40);
    }
  }
  cv::Mat big;
  cv::resize(colour, big, cv::Size(cols * scale, rows * scale), 0, 0, cv::INTER_NEAREST);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (count.at<double>(r, c) == 0.0) continue;
      char text[16];
      std::snprintf(text, sizeof text, "%.1f", sum.at<double>(r, c) / count.at<double>(r, c));
      cv::putText(big, text, cv::Point(c * scale + 2, r * scale + scale - 8),
                  cv::FONT_HERSHEY_PLAIN, 0.7, cv::Scalar(255, 255, 255), 1);
    }
  }
  if (!cv::imwrite(path, big)) throw ArmlabError("cannot write the heat map " + path);
}

int run_eval_vision(const EvalVisionOptions& o) {
  const fs::path dir = config_dir(o.config);
  const kinematics::RobotModel robot = kinematics::load_robot_model(dir / "rx200.yaml");
  const camera::CameraConfig camera = camera::load_camera_config(dir / "camera.yaml");
  const camera::BoardConfig board = camera::load_board_config(dir / "board.yaml");
  vision::Perception perception(robot, board);
  const auto colours = colour_names(perception.blocks());
  cell::VisionScore score(colours);
  const std::uint64_t first = o.seed.value_or(1);
  std::vector<std::pair<Vec3, double>> errors;
  std::vector<std::string> refusals;
  // --fit-colours: every true colour's mean chromaticity and log brightness (over the board's).
  std::map<std::string, std::pair<std::array<double, 3>, int>> colour_logs;
  for (int i = 0; i < o.scenes; ++i) {
    const std::uint64_t seed = first + static_cast<std::uint64_t>(i);
    const sim::Scene scene = cell::random_vision_scene(seed, board);
    const camera::Snapshot snapshot = sim::take_scene_snapshot(robot, scene, camera, board);
    if (!o.snapshots.empty()) {
      const fs::path to = fs::path(o.snapshots) / ("seed_" + std::to_string(seed));
      if (const Status st = camera::write_snapshot(to, snapshot); !st) {
        std::cerr << "armlabd eval vision: " << st.error().message << "\n";
        return kExitCantCreate;
      }
    }
    auto calibration = perception.calibrate(snapshot.frame);
    if (!calibration) {
      refusals.push_back("seed " + std::to_string(seed) + ": " + calibration.error().message);
      continue;
    }
    const auto check =
        vision::check_tag_centres(*calibration, perception.tags(), board, snapshot.frame);
    score.add_calibration(
        vision::pose_error(calibration->T_world_camera, snapshot.truth.T_world_camera).position_m,
        check.max_xy_on_plane_m);
    const auto start = std::chrono::steady_clock::now();
    const vision::BlockDetections& found =
        perception.detect(snapshot.frame, snapshot.arm_joints_rad);
    score.add_frame_time(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
    const auto truth = cell::visible_blocks(snapshot);
    const auto matches = cell::match_blocks(truth, found, perception.blocks().colours().classes());
    score.add(truth, found, matches);
    for (const auto& m : matches.matched) {
      errors.emplace_back(truth[m.truth].top_centre_m, m.position_error_m * 1000.0);
      // Averaged in the classifier's own terms: each channel's share of the sum, and the sum's
      // log.
      auto& [sum, n] = colour_logs[truth[m.truth].colour];
      const auto& c = found.blocks[m.detection].colour_relative;
      const double total = std::max(1e-4, c[0] + c[1] + c[2]);
      sum[0] += c[0] / total;
      sum[1] += c[1] / total;
      sum[2] += std::log(total);
      ++n;
    }
    if (o.verbose) {
      for (const auto& m : matches.matched) {
        const auto& t = truth[m.truth];
        const auto& d = found.blocks[m.detection];
        if (m.position_error_m > 0.003 || !m.colour_right || !m.size_right || !m.level_right ||
            m.yaw_error_rad > 3.0 * M_PI / 180.0) {
          std::fprintf(stderr,
                       "seed %llu %s %s %.0fmm L%d: err %.1f mm yaw %.1f deg, seen %s %.0fmm "
                       "(measured %.1f) L%d, colour/board (%.3f, %.3f, %.3f)\n",
                       static_cast<unsigned long long>(seed), t.name.c_str(), t.colour.c_str(),
                       t.side_m * 1000, t.level, m.position_error_m * 1000, deg(m.yaw_error_rad),
                       d.colour >= 0 ? colours[d.colour].c_str() : "?", d.side_m * 1000,
                       d.measured_side_m * 1000, d.level, d.colour_relative[0],
                       d.colour_relative[1], d.colour_relative[2]);
        }
      }
      for (int t : matches.missed) {
        std::fprintf(stderr, "seed %llu missed %s %s %.0fmm L%d at (%.0f, %.0f)\n",
                     static_cast<unsigned long long>(seed), truth[t].name.c_str(),
                     truth[t].colour.c_str(), truth[t].side_m * 1000, truth[t].level,
                     truth[t].top_centre_m.x() * 1000, truth[t].top_centre_m.y() * 1000);
      }
      for (int d : matches.false_positives) {
        const auto& b = found.blocks[d];
        std::fprintf(stderr, "seed %llu false positive at (%.0f, %.0f, %.0f)\n",
                     static_cast<unsigned long long>(seed), b.top_centre_world_m.x() * 1000,
                     b.top_centre_world_m.y() * 1000, b.top_centre_world_m.z() * 1000);
      }
      for (const auto& r : found.rejected) {
        std::fprintf(stderr, "seed %llu rejected (%.0f, %.0f, %.0f): %s\n",
                     static_cast<unsigned long long>(seed), r.centre_world_m.x() * 1000,
                     r.centre_world_m.y() * 1000, r.centre_world_m.z() * 1000, r.reason.c_str());
      }
    }
    if (!o.json) {
      std::fprintf(stderr, "\rscene %d of %d", i + 1, o.scenes);
      std::fflush(stderr);
    }
  }
  if (!o.json) std::fprintf(stderr, "\n");
  json out = score.json(o.scenes);
  out["seed"] = first;
  out["calibration"]["refused"] = refusals.size();
  if (!o.heatmap.empty()) write_heatmap(o.heatmap, board, errors);
  if (o.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    const json& b = out["blocks"];
    std::printf("vision on %d random scenes (seeds %llu..%llu)\n", o.scenes,
                static_cast<unsigned long long>(first),
                static_cast<unsigned long long>(first + o.scenes - 1));
    std::printf("  blocks: %zu visible, %zu detected (%.2f %%), %zu false positives\n",
                b["truth"].get<std::size_t>(), b["detected"].get<std::size_t>(),
                100.0 * b["detection_rate"].get<double>(), b["false_positives"].get<std::size_t>());
    std::printf("  position error: mean %.2f mm, p95 %.2f mm, max %.2f mm\n",
                b["position_error_mm"]["mean"].get<double>(),
                b["position_error_mm"]["p95"].get<double>(),
                b["position_error_mm"]["max"].get<double>());
    std::printf("  yaw error: p95 %.2f deg, max %.2f deg\n",
                b["yaw_error_deg"]["p95"].get<double>(), b["yaw_error_deg"]["max"].get<double>());
    std::printf("  colour %.2f %%, size %.2f %%, level %.2f %%\n",
                100.0 * b["colour_accuracy"].get<double>(),
                100.0 * b["size_accuracy"].get<double>(),
                100.0 * b["level_accuracy"].get<double>());
    std::printf("  confusion (truth: detected): %s\n", b["confusion"].dump().c_str());
    const json& c = out["calibration"];
    std::printf(
        "  calibration: camera position error median %.2f mm, max %.2f mm; tag error max "
        "%.2f mm; %zu refused\n",
        c["camera_position_error_mm"]["median"].get<double>(),
        c["camera_position_error_mm"]["max"].get<double>(), c["tag_error_mm"]["max"].get<double>(),
        refusals.size());
    std::printf("  detection time: median %.2f ms, p95 %.2f ms a frame\n",
                out["time_ms_per_frame"]["median"].get<double>(),
                out["time_ms_per_frame"]["p95"].get<double>());
  }
  if (o.fit_colours) {
    std::printf("# colours fitted on %d scenes from seed %llu (relative to the board):\ncolours:\n",
                o.scenes, static_cast<unsigned long long>(first));
    for (const auto& name : colours) {
      const auto it = colour_logs.find(name);
      if (it == colour_logs.end() || it->second.second == 0) continue;
      const auto& [sum, n] = it->second;
      const double r = sum[0] / n, g = sum[1] / n, total = std::exp(sum[2] / n);
      std::printf("  %s: [%.4f, %.4f, %.4f]   # %d blocks\n", name.c_str(), r * total, g * total,
                  std::max(0.0, 1.0 - r - g) * total, n);
    }
  }
  for (const auto& r : refusals) std::fprintf(stderr, "calibration refused, %s\n", r.c_str());
  return refusals.empty() ? kExitOk : kExitFailure;
}

}  // namespace

void add_detect_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<DetectOptions>();
  auto* cmd = app.add_subcommand(
      "detect",
      "calibrate from the tags and detect the blocks in one snapshot folder (color.png, "
      "depth.png, intrinsics.yaml; with truth.json each block's error is printed)");
  cmd->add_option("DIR", options->dir, "the snapshot folder")->required();
  cmd->add_flag("--json", options->json, "print one JSON object");
  cmd->add_flag("--trace", options->trace,
                "also print every blob, height peak and face looked at (why a block was missed)");
  cmd->add_option("--config", options->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->callback([options, &exit_code] { exit_code = run_detect(*options); });
}

void add_eval_vision_command(CLI::App& eval, int& exit_code) {
  auto options = std::make_shared<EvalVisionOptions>();
  auto* cmd = eval.add_subcommand(
      "vision",
      "block detection and calibration on N random scenes (lighting, stacks, touching blocks, "
      "distractors, camera mount) against the truth");
  cmd->add_option("--scenes", options->scenes, "how many scenes (default 20)")
      ->check(CLI::Range(1, 100000));
  add_seed_option(*cmd, options->seed, "the first scene's seed (default 1); scene i is seed + i");
  cmd->add_flag("--json", options->json, "print one JSON object");
  cmd->add_option("--heatmap", options->heatmap,
                  "write the position error by 50 mm board cell as a PNG");
  cmd->add_flag("--verbose", options->verbose, "every miss, error and rejection on stderr");
  cmd->add_flag(
      "--fit-colours", options->fit_colours,
      "print each colour's mean measured colour relative to the board (the classifier's centres)");
  cmd->add_option("--snapshots", options->snapshots,
                  "write each scene's snapshot into DIR/seed_N (for armlabd detect)");
  cmd->add_option("--config", options->config,
                  "config directory (default: $ARMLABD_CONFIG_DIR, /etc/armlabd, config/)");
  cmd->callback([options, &exit_code] { exit_code = run_eval_vision(*options); });
}

}  // namespace armlab::daemon
