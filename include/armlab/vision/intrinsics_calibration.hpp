#pragma once
// The camera's intrinsics from pictures of a printed checkerboard (`armlabd calibrate
// intrinsics DIR`): OpenCV's findChessboardCorners and cornerSubPix in each picture, then
// calibrateCamera over every picture the board was found in (fx, fy, cx, cy and Brown-Conrady
// k1, k2, p1, p2, k3 by default), and a camera.yaml holding the result and its RMS reprojection
// error.
//
// Units and conventions: pixels with frame.hpp's convention (the centre of pixel (u, v) is at
// (u, v), which is OpenCV's), the board's square in metres. Set-up time only: allocates, not
// realtime-safe. Never throws for bad input (a folder, an image, too few views): a value with a
// message naming the file and the reason; validate() throws ArmlabError for bad options.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "armlab/camera/frame.hpp"
#include "armlab/core/result.hpp"
#include "opencv2/core.hpp"

namespace armlab::vision {

struct CheckerboardOptions {
  int inner_corners_x = 9;  // corners where four squares meet, along a row
  int inner_corners_y = 6;  // and along a column
  double square_m = 0.025;
  int min_views = 4;  // pictures with the board found, at the least
  // k3 (the sixth-order radial term) is only worth fitting with a wide lens and many views.
  bool fit_k3 = false;

  // Throws ArmlabError naming the field and the value.
  void validate() const;
};

// One picture the board was found in: its inner corners, row by row from the corner OpenCV
// starts at.
struct CheckerboardView {
  std::string name;  // the image's file name (or a caller's label)
  std::vector<Eigen::Vector2d> corners_px;
  double reprojection_rms_px = 0.0;  // with the calibrated camera (filled by calibrate_views)
};

struct IntrinsicsCalibration {
  camera::Intrinsics intrinsics;
  double reprojection_rms_px = 0.0;     // over every corner of every view used
  std::vector<CheckerboardView> views;  // the views used
  std::vector<std::string> skipped;     // "file: reason" for pictures not used
};

// The board's inner corners in `image` (8-bit grey or BGR), refined to a tenth of a pixel, or
// an empty vector when the board is not found whole.
std::vector<Eigen::Vector2d> find_checkerboard(const cv::Mat& image,
                                               const CheckerboardOptions& options);

// calibrateCamera on views of the board seen in images of width x height pixels. Refused with
// the reason when there are fewer than min_views or a view has the wrong number of corners.
Result<IntrinsicsCalibration> calibrate_views(std::vector<CheckerboardView> views, int width_px,
                                              int height_px,
                                              const CheckerboardOptions& options = {});

// Every .png, .jpg, .jpeg and .bmp in `dir` (sorted by name), the board found in each, then
// calibrate_views. Refused, naming the file and the reason: a missing folder or one without
// images, an image that cannot be read, images of different sizes, no board in any picture or in
// fewer than min_views. Pictures without the board are skipped and listed in the result.
Result<IntrinsicsCalibration> calibrate_intrinsics_folder(const std::filesystem::path& dir,
                                                          const CheckerboardOptions& options = {});

// A camera.yaml (config/camera.yaml's keys: model, width, height, intrinsics, distortion,
// frame_rate) for the calibration, the RMS error and the views used in its opening comment.
std::string camera_yaml(const IntrinsicsCalibration& calibration, const std::string& model,
                        double frame_rate_hz);

}  // namespace armlab::vision
