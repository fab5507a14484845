#include "armlab/daemon/camera_view.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "armlab/daemon/run_record.hpp"

namespace armlab::daemon {

using nlohmann::json;

namespace {

constexpr double kGridStep_m = 0.05;
constexpr int kGridSamples = 16;  // points along each grid line: the lens bends them

// Pixels of world points, through the lens; a point behind the camera ends the polyline there.
json polyline(const camera::Intrinsics& k, const Transform& T_camera_world,
              const std::vector<Vec3>& points_world) {
  json out = json::array();
  for (const Vec3& p : points_world) {
    const std::optional<Eigen::Vector2d> px = k.project(T_camera_world * p);
    if (!px) break;
    out.push_back({std::round((*px).x() * 10.0) / 10.0, std::round((*px).y() * 10.0) / 10.0});
  }
  return out;
}

json grid(const camera::Intrinsics& k, const Transform& T_camera_world,
          const camera::BoardConfig& board) {
  json lines = json::array();
  const auto line = [&](const Vec3& a, const Vec3& b) {
    std::vector<Vec3> pts;
    for (int i = 0; i <= kGridSamples; ++i)
      pts.emplace_back(a + (b - a) * (i / double(kGridSamples)));
    lines.push_back(polyline(k, T_camera_world, pts));
  };
  for (double x = std::ceil(board.x_min_m / kGridStep_m) * kGridStep_m; x <= board.x_max_m + 1e-9;
       x += kGridStep_m) {
    line({x, board.y_min_m, 0.0}, {x, board.y_max_m, 0.0});
  }
  for (double y = std::ceil(board.y_min_m / kGridStep_m) * kGridStep_m; y <= board.y_max_m + 1e-9;
       y += kGridStep_m) {
    line({board.x_min_m, y, 0.0}, {board.x_max_m, y, 0.0});
  }
  return lines;
}

// A block as a box: its top square, then its bottom square, corners in the same order.
json block_outline(const camera::Intrinsics& k, const Transform& T_camera_world,
                   const vision::WorldBlock& b) {
  const double h = 0.5 * b.side_m;
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  std::vector<Vec3> pts;
  for (const double z : {0.0, -b.side_m}) {
    for (const auto& [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      const double dx = u * h, dy = v * h;
      pts.emplace_back(b.top_centre_world_m + Vec3(c * dx - s * dy, s * dx + c * dy, z));
    }
  }
  return polyline(k, T_camera_world, pts);
}

json arm_outline(const cv::Mat& mask) {
  json out = json::array();
  if (mask.empty()) return out;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  for (const auto& contour : contours) {
    std::vector<cv::Point> simple;
    cv::approxPolyDP(contour, simple, 2.0, true);
    json poly = json::array();
    for (const cv::Point& p : simple) poly.push_back({p.x, p.y});
    out.push_back(std::move(poly));
  }
  return out;
}

}  // namespace

std::shared_ptr<const CameraView> make_camera_view(const cell::CellVision& vision,
                                                   const camera::BoardConfig& board,
                                                   double time_s) {
  auto view = std::make_shared<CameraView>();
  view->look = vision.looks();
  camera::copy_frame(vision.frame(), view->frame);
  const camera::Frame& f = view->frame;
  const camera::Intrinsics& k = f.intrinsics;
  const vision::Perception& p = vision.perception();
  json o = {{"look", view->look},
            {"sequence", f.sequence},
            {"time_s", time_s},
            {"width", k.width_px},
            {"height", k.height_px}};
  json tags = json::array();
  const auto& calibration = p.calibration();
  const std::optional<Transform> T_camera_world =
      calibration ? std::optional(calibration->T_world_camera.inverse()) : std::nullopt;
  for (const vision::TagDetection& t : p.tags().tags) {
    json tag = {{"id", t.id}, {"corners_px", json::array()}};
    for (const auto& c : t.corners_px) tag["corners_px"].push_back({c.x(), c.y()});
    const camera::TagConfig* printed = board.find_tag(t.id);
    if (T_camera_world && printed) {
      const auto corners = camera::tag_corners_world(*printed);
      tag["reprojected_px"] =
          polyline(k, *T_camera_world, std::vector<Vec3>(corners.begin(), corners.end()));
    }
    tags.push_back(std::move(tag));
  }
  o["tags"] = std::move(tags);
  const auto& blocks = vision.world().blocks();
  json world = world_json(blocks, vision.colour_names());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    world[i]["confidence"] = blocks[i].confidence;
    if (T_camera_world) world[i]["outline_px"] = block_outline(k, *T_camera_world, blocks[i]);
  }
  o["blocks"] = std::move(world);
  o["arm_mask"] = arm_outline(p.arm_mask());
  if (calibration) {
    o["calibration"] = {{"reprojection_rms_px", calibration->reprojection_rms_px},
                        {"tags_used", calibration->tags_used}};
    o["grid"] = grid(k, *T_camera_world, board);
  } else {
    o["calibration"] = nullptr;
    o["grid"] = json::array();
  }
  // The board and the camera's pose, for the page's 3D view and for its clicks (a pixel's ray
  // met with the board).
  json printed = json::array();
  for (const camera::TagConfig& t : board.tags) {
    json corners = json::array();
    for (const Vec3& c : camera::tag_corners_world(t))
      corners.push_back({c.x() * 1e3, c.y() * 1e3});
    printed.push_back({{"id", t.id}, {"corners_mm", corners}});
  }
  o["board"] = {{"x_mm", {board.x_min_m * 1e3, board.x_max_m * 1e3}},
                {"y_mm", {board.y_min_m * 1e3, board.y_max_m * 1e3}},
                {"tags", printed}};
  if (calibration) {
    const Transform& T = calibration->T_world_camera;
    json rows = json::array();
    for (int r = 0; r < 3; ++r) {
      rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3) * 1e3});
    }
    o["camera"] = {{"fx", k.fx_px},
                   {"fy", k.fy_px},
                   {"cx", k.cx_px},
                   {"cy", k.cy_px},
                   {"world_from_camera_mm", rows}};
  } else {
    o["camera"] = nullptr;
  }
  view->overlay = std::move(o);
  return view;
}

std::string camera_jpeg(const camera::Frame& frame, bool depth, int quality) {
  cv::Mat image;
  if (!depth) {
    image = frame.color_bgr;
  } else if (!frame.depth_mm.empty()) {
    // Near is red, far is blue (the colour map's top and bottom), over the depths present; no
    // data stays black.
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(frame.depth_mm, &lo, &hi, nullptr, nullptr, frame.depth_mm > 0);
    const double span = std::max(hi - lo, 1.0);
    cv::Mat scaled;
    frame.depth_mm.convertTo(scaled, CV_8U, -255.0 / span, 255.0 * hi / span);
    cv::applyColorMap(scaled, image, cv::COLORMAP_JET);
    image.setTo(cv::Scalar(0, 0, 0), frame.depth_mm == 0);
  }
  if (image.empty()) return {};
  std::vector<unsigned char> bytes;
  cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
  return {bytes.begin(), bytes.end()};
}

}  // namespace armlab::daemon
