#include "armlab/vision/intrinsics_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "armlab/core/errors.hpp"

namespace armlab::vision {
namespace {

namespace fs = std::filesystem;

std::string fixed(double value, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::string board_name(const CheckerboardOptions& o) {
  return std::to_string(o.inner_corners_x) + "x" + std::to_string(o.inner_corners_y);
}

std::string size_name(const cv::Size& s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

std::vector<cv::Point3f> board_points(const CheckerboardOptions& o) {
  std::vector<cv::Point3f> points;
  for (int y = 0; y < o.inner_corners_y; ++y) {
    for (int x = 0; x < o.inner_corners_x; ++x) {
      points.emplace_back(static_cast<float>(x * o.square_m), static_cast<float>(y * o.square_m),
                          0.0f);
    }
  }
  return points;
}

}  // namespace

void CheckerboardOptions::validate() const {
  auto fail = [](const std::string& field, double value, const std::string& limit) {
    throw ArmlabError("checkerboard option " + field + " = " + fixed(value, 4) + ": " + limit);
  };
  if (inner_corners_x < 3 || inner_corners_x > 50)
    fail("inner_corners_x", inner_corners_x, "must be 3..50 inner corners");
  if (inner_corners_y < 3 || inner_corners_y > 50)
    fail("inner_corners_y", inner_corners_y, "must be 3..50 inner corners");
  if (inner_corners_x == inner_corners_y) {
    fail("inner_corners_y", inner_corners_y,
         "must differ from inner_corners_x (a square board's corner order is ambiguous)");
  }
  if (!(square_m > 0.0 && square_m < 1.0)) fail("square_m", square_m, "must be 0..1 m");
  if (min_views < 3) fail("min_views", min_views, "must be 3 or more");
}

std::vector<Eigen::Vector2d> find_checkerboard(const cv::Mat& image,
                                               const CheckerboardOptions& options) {
  cv::Mat grey;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.type() == CV_8UC1) {
    grey = image;
  } else {
    return {};
  }
  const cv::Size pattern(options.inner_corners_x, options.inner_corners_y);
  std::vector<cv::Point2f> corners;
  const bool found = cv::findChessboardCorners(
      grey, pattern, corners,
      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!found) return {};
  cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  std::vector<Eigen::Vector2d> out;
  out.reserve(corners.size());
  for (const auto& c : corners) out.emplace_back(c.x, c.y);
  return out;
}

Result<IntrinsicsCalibration> calibrate_views(std::vector<CheckerboardView> views, int width_px,
                                              int height_px, const CheckerboardOptions& options) {
  options.validate();
  const std::string what = "intrinsics calibration: ";
  if (static_cast<int>(views.size()) < options.min_views) {
    std::string names;
    for (const auto& v : views) names += (names.empty() ? "" : ", ") + v.name;
    return make_error(what + "the " + board_name(options) + " board was found in " +
                      std::to_string(views.size()) + " picture(s)" +
                      (names.empty() ? "" : " (" + names + ")") + "; at least " +
                      std::to_string(options.min_views) +
                      " are needed. Take more pictures of the whole board, tilted different ways "
                      "and reaching into the image's corners");
  }
  const std::size_t corners = static_cast<std::size_t>(options.inner_corners_x) *
                              static_cast<std::size_t>(options.inner_corners_y);
  const std::vector<cv::Point3f> board = board_points(options);
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& v : views) {
    if (v.corners_px.size() != corners) {
      return make_error(what + v.name + ": " + std::to_string(v.corners_px.size()) +
                        " corners, but a " + board_name(options) + " board has " +
                        std::to_string(corners));
    }
    object.push_back(board);
    auto& points = image.emplace_back();
    for (const auto& c : v.corners_px) {
      points.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
    }
  }
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0.0;
  try {
    rms = cv::calibrateCamera(object, image, cv::Size(width_px, height_px), K, dist, rvecs, tvecs,
                              options.fit_k3 ? 0 : cv::CALIB_FIX_K3);
  } catch (const cv::Exception& e) {
    return make_error(what + "OpenCV's calibrateCamera failed on " + std::to_string(views.size()) +
                      " views (" + e.what() + ")");
  }
  if (!std::isfinite(rms)) return make_error(what + "calibrateCamera did not converge");

  IntrinsicsCalibration cal;
  cal.reprojection_rms_px = rms;
  auto& k = cal.intrinsics;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = K.at<double>(0, 0);
  k.fy_px = K.at<double>(1, 1);
  k.cx_px = K.at<double>(0, 2);
  k.cy_px = K.at<double>(1, 2);
  const auto d = [&](int i) {
    return i < static_cast<int>(dist.total()) ? dist.at<double>(i) : 0.0;
  };
  k.distortion = camera::Distortion{d(0), d(1), d(2), d(3), d(4)};
  for (std::size_t i = 0; i < views.size(); ++i) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(board, rvecs[i], tvecs[i], K, dist, projected);
    double sum_sq = 0.0;
    for (std::size_t c = 0; c < projected.size(); ++c) {
      const double du = projected[c].x - image[i][c].x, dv = projected[c].y - image[i][c].y;
      sum_sq += du * du + dv * dv;
    }
    views[i].reprojection_rms_px = std::sqrt(sum_sq / static_cast<double>(projected.size()));
  }
  cal.views = std::move(views);
  return cal;
}

Result<IntrinsicsCalibration> calibrate_intrinsics_folder(const fs::path& dir,
                                                          const CheckerboardOptions& options) {
  options.validate();
  const std::string what = "intrinsics calibration: ";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return make_error(what + dir.string() +
                      ": no such folder; give the folder holding the checkerboard pictures");
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && is_image(entry.path())) files.push_back(entry.path());
  }
  if (ec) return make_error(what + dir.string() + ": cannot be listed (" + ec.message() + ")");
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    return make_error(what + dir.string() +
                      " holds no images (.png, .jpg, .jpeg or .bmp); put the checkerboard "
                      "pictures there");
  }

  std::vector<CheckerboardView> views;
  std::vector<std::string> skipped;
  cv::Size size;
  std::string first;
  for (const fs::path& file : files) {
    const std::string name = file.filename().string();
    const cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      return make_error(what + file.string() +
                        ": cannot be read as an image (corrupt, empty or not an image); replace "
                        "or remove it");
    }
    if (first.empty()) {
      size = image.size();
      first = name;
    } else if (image.size() != size) {
      std::string message = what + file.string();
      message += " is " + size_name(image.size());
      message += " but " + first;
      message += " is " + size_name(size);
      message +=
          "; every picture must come from the same camera mode. Remove the pictures of the other "
          "size";
      return make_error(std::move(message));
    }
    std::vector<Eigen::Vector2d> corners = find_checkerboard(image, options);
    if (corners.empty()) {
      skipped.push_back(name + ": no " + board_name(options) + " board found whole");
      continue;
    }
    views.push_back(CheckerboardView{name, std::move(corners), 0.0});
  }
  if (views.empty()) {
    return make_error(what + "no " + board_name(options) +
                      " checkerboard (inner corners) in any of the " +
                      std::to_string(files.size()) + " pictures in " + dir.string() +
                      "; check the inner-corner counts (a board of 10x7 squares has 9x6 inner "
                      "corners) and that the whole board is in each picture");
  }
  auto result = calibrate_views(std::move(views), size.width, size.height, options);
  if (!result) return result;
  IntrinsicsCalibration cal = std::move(result).value();
  cal.skipped = std::move(skipped);
  return cal;
}

std::string camera_yaml(const IntrinsicsCalibration& c, const std::string& model,
                        double frame_rate_hz) {
  const auto& k = c.intrinsics;
  const auto& d = k.distortion;
  std::string s;
  s += "# Calibrated by armlabd calibrate intrinsics from " + std::to_string(c.views.size()) +
       " checkerboard pictures: RMS reprojection error " + fixed(c.reprojection_rms_px, 3) +
       " px.\n";
  s += "# Pixel (u, v) has its centre at image coordinates (u, v) (OpenCV's convention).\n";
  s += "model: " + model + "\n";
  s += "width: " + std::to_string(k.width_px) + "\n";
  s += "height: " + std::to_string(k.height_px) + "\n";
  s += "intrinsics: {fx: " + fixed(k.fx_px, 4) + ", fy: " + fixed(k.fy_px, 4) +
       ", cx: " + fixed(k.cx_px, 4) + ", cy: " + fixed(k.cy_px, 4) + "}\n";
  s += "distortion: {k1: " + fixed(d.k1, 6) + ", k2: " + fixed(d.k2, 6) +
       ", p1: " + fixed(d.p1, 6) + ", p2: " + fixed(d.p2, 6) + ", k3: " + fixed(d.k3, 6) + "}\n";
  s += "frame_rate: " + fixed(frame_rate_hz, 1) + " Hz\n";
  return s;
}

}  // namespace armlab::vision
