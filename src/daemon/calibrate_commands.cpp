// `armlabd calibrate intrinsics DIR`: the camera's intrinsics and lens distortion from pictures of
// a printed checkerboard (vision/intrinsics_calibration.hpp). Prints a row per picture (used with
// its reprojection RMS, or skipped with the reason) and the result, and writes a camera.yaml
// (DIR/camera.yaml unless --out says otherwise) with the model and frame rate of the config's
// camera.yaml. Exits 65 when the folder cannot give a calibration, 73 when the file cannot be
// written, 64 for bad options.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "armlab/camera/camera_config.hpp"
#include "armlab/core/units.hpp"
#include "armlab/vision/intrinsics_calibration.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

namespace fs = std::filesystem;

struct CalibrateIntrinsicsOptions {
  std::string dir;
  std::string out;
  int cols = vision::CheckerboardOptions{}.inner_corners_x;
  int rows = vision::CheckerboardOptions{}.inner_corners_y;
  std::string square = "25 mm";
  bool fit_k3 = false;
  std::string config;
};

int run_calibrate_intrinsics(const CalibrateIntrinsicsOptions& o) {
  const char* who = "armlabd calibrate intrinsics: ";
  const auto square = parse_quantity(o.square, Quantity::kLength);
  vision::CheckerboardOptions board;
  board.inner_corners_x = o.cols;
  board.inner_corners_y = o.rows;
  board.square_m = square ? *square : 0.0;
  board.fit_k3 = o.fit_k3;
  if (!square) {
    std::cerr << who << "--square " << o.square << ": " << square.error().message << "\n";
    return kExitUsage;
  }
  try {
    board.validate();
  } catch (const ArmlabError& e) {
    std::cerr << who << e.what() << "\n";
    return kExitUsage;
  }
  // The model name and frame rate of the camera being calibrated, from its current camera.yaml.
  const camera::CameraConfig current =
      camera::load_camera_config(config_dir(o.config) / "camera.yaml");

  const auto cal = vision::calibrate_intrinsics_folder(o.dir, board);
  if (!cal) {
    std::cerr << who << cal.error().message << "\n";
    return kExitDataError;
  }
  std::printf("%-32s %s\n", "picture", "corner RMS px");
  for (const auto& v : cal->views)
    std::printf("%-32s %.3f\n", v.name.c_str(), v.reprojection_rms_px);
  for (const auto& s : cal->skipped) std::printf("skipped %s\n", s.c_str());
  const auto& k = cal->intrinsics;
  const auto& d = k.distortion;
  std::printf(
      "%dx%d from %zu pictures: fx %.2f, fy %.2f, cx %.2f, cy %.2f px; distortion k1 %.5f, k2 "
      "%.5f, p1 %.5f, p2 %.5f, k3 %.5f; RMS reprojection error %.3f px\n",
      k.width_px, k.height_px, cal->views.size(), k.fx_px, k.fy_px, k.cx_px, k.cy_px, d.k1, d.k2,
      d.p1, d.p2, d.k3, cal->reprojection_rms_px);

  const fs::path out = o.out.empty() ? fs::path(o.dir) / "camera.yaml" : fs::path(o.out);
  std::ofstream file(out);
  file << vision::camera_yaml(*cal, current.model, current.frame_rate_hz);
  file.close();
  if (!file) {
    std::cerr << who << "cannot write " << out.string() << "; give a writable file with --out\n";
    return kExitCantCreate;
  }
  std::printf("wrote %s (copy its lines over config/camera.yaml's to use it)\n",
              out.string().c_str());
  return kExitOk;
}

}  // namespace

void add_calibrate_commands(CLI::App& app, int& exit_code) {
  auto* calibrate = app.add_subcommand("calibrate", "calibrate the camera");
  calibrate->require_subcommand(1);
  auto o = std::make_shared<CalibrateIntrinsicsOptions>();
  auto* intrinsics = calibrate->add_subcommand(
      "intrinsics",
      "the camera's intrinsics and lens distortion from pictures of a printed checkerboard "
      "(OpenCV), written as a camera.yaml with its RMS reprojection error");
  intrinsics->add_option("DIR", o->dir, "folder of checkerboard pictures (.png, .jpg, .bmp)")
      ->required();
  intrinsics->add_option("--cols", o->cols, "inner corners along a row of the board (default 9)");
  intrinsics->add_option("--rows", o->rows, "inner corners along a column (default 6)");
  intrinsics->add_option("--square", o->square, "side of a square, e.g. '25 mm' (default)");
  intrinsics->add_flag("--fit-k3", o->fit_k3, "also fit k3 (wide lenses, many pictures)");
  intrinsics->add_option("--out", o->out, "the camera.yaml to write (default DIR/camera.yaml)");
  intrinsics->add_option("--config", o->config,
                         "config directory whose camera.yaml gives the model and frame rate");
  intrinsics->callback([o, &exit_code] { exit_code = run_calibrate_intrinsics(*o); });
}

}  // namespace armlab::daemon
