#include "armlab/vision/calibration_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "armlab/core/units.hpp"
#include "armlab/vision/projection.hpp"

namespace armlab::vision {
namespace {

// The frame's colour and intrinsics, its depth left out (cv::Mat copies share the pixels).
camera::Frame without_depth(const camera::Frame& frame) {
  camera::Frame f;
  f.color_bgr = frame.color_bgr;
  f.intrinsics = frame.intrinsics;
  f.time = frame.time;
  f.sequence = frame.sequence;
  return f;
}

}  // namespace

PoseError pose_error(const Transform& estimate, const Transform& truth) {
  const Eigen::AngleAxisd delta(Mat3(truth.linear().transpose() * estimate.linear()));
  return PoseError{(estimate.translation() - truth.translation()).norm(), std::abs(delta.angle())};
}

TagCentreCheck check_tag_centres(const ExtrinsicCalibration& calibration,
                                 const TagDetections& detections, const camera::BoardConfig& board,
                                 const camera::Frame& frame, int depth_window_px) {
  TagCentreCheck check;
  for (const TagFit& fit : calibration.tags) {
    const TagDetection* d = detections.find(fit.id);
    const camera::TagConfig* tag = board.find_tag(fit.id);
    if (d == nullptr || tag == nullptr) continue;
    const Vec3 centre = tag->T_world_tag.translation();
    TagCentreError e;
    e.id = fit.id;
    const auto on_plane = pixel_to_world_plane(d->centre_px.x(), d->centre_px.y(), centre.z(),
                                               frame.intrinsics, calibration.T_world_camera);
    if (on_plane) {
      e.on_plane_m = *on_plane - centre;
      check.max_xy_on_plane_m = std::max(check.max_xy_on_plane_m, e.on_plane_m.head<2>().norm());
    }
    if (!frame.depth_mm.empty()) {
      const auto depth =
          median_depth_mm(frame.depth_mm, d->centre_px.x(), d->centre_px.y(), depth_window_px);
      const auto p = depth ? pixel_to_world(d->centre_px.x(), d->centre_px.y(), *depth,
                                            frame.intrinsics, calibration.T_world_camera)
                           : std::nullopt;
      if (p) {
        e.with_depth_m = *p - centre;
        check.max_xy_with_depth_m =
            std::max(check.max_xy_with_depth_m, e.with_depth_m->head<2>().norm());
        check.max_z_with_depth_m =
            std::max(check.max_z_with_depth_m, std::abs(e.with_depth_m->z()));
      }
    }
    check.tags.push_back(e);
  }
  return check;
}

std::optional<Eigen::Vector2d> tag_centre_px(const TagDetection& detection,
                                             const camera::Intrinsics& k) {
  std::array<Vec3, 4> h;
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector2d n =
        k.normalised(detection.corners_px[c].x(), detection.corners_px[c].y());
    h[c] = Vec3(n.x(), n.y(), 1.0);
  }
  // In homogeneous coordinates the line through two points and the meeting point of two lines are
  // both cross products.
  const Vec3 centre = h[0].cross(h[2]).cross(h[1].cross(h[3]));
  if (!(std::abs(centre.z()) > 1e-12)) return std::nullopt;
  return k.pixel({centre.x() / centre.z(), centre.y() / centre.z()});
}

namespace {

// Both overloads: `frame` (when given) lends the fits its colour image for the grid lines.
LeaveOneOutCheck left_out(const TagDetections& detections, const camera::BoardConfig& board,
                          const camera::Intrinsics& intrinsics, const camera::Frame* frame,
                          const CalibrationOptions& options) {
  LeaveOneOutCheck check;
  // The full fit needed min_tags with this tag among them; the rest may be one fewer.
  CalibrationOptions rest_options = options;
  rest_options.min_tags = std::max(1, options.min_tags - 1);
  rest_options.min_tags_with_grid = std::max(1, options.min_tags_with_grid - 1);
  TagDetections rest = detections;
  for (const TagDetection& left_out : detections.tags) {
    rest.tags.clear();
    for (const TagDetection& d : detections.tags) {
      if (d.id != left_out.id) rest.tags.push_back(d);
    }
    LeftOutTag tag;
    tag.id = left_out.id;
    const camera::TagConfig* config = board.find_tag(left_out.id);
    // The pose alone: the depth check is the full calibration's.
    auto fit = frame != nullptr
                   ? calibrate_extrinsics(rest, board, without_depth(*frame), rest_options)
                   : calibrate_extrinsics(rest, board, intrinsics, rest_options);
    const auto centre = tag_centre_px(left_out, intrinsics);
    if (!fit) {
      tag.refusal = fit.error().message;
      ++check.refused;
    } else if (config == nullptr || !centre) {
      tag.refusal = "the left-out tag's corners give no centre";
      ++check.refused;
    } else {
      const Vec3 truth = config->T_world_tag.translation();
      const auto seen = pixel_to_world_plane(centre->x(), centre->y(), truth.z(), intrinsics,
                                             fit->T_world_camera);
      if (seen) {
        tag.centre_error_m = *seen - truth;
        check.max_xy_m = std::max(check.max_xy_m, tag.centre_error_m->head<2>().norm());
      } else {
        tag.refusal = "the left-out tag's centre ray misses its plane";
        ++check.refused;
      }
    }
    check.tags.push_back(std::move(tag));
  }
  return check;
}

}  // namespace

LeaveOneOutCheck check_tags_left_out(const TagDetections& detections,
                                     const camera::BoardConfig& board,
                                     const camera::Intrinsics& intrinsics,
                                     const CalibrationOptions& options) {
  return left_out(detections, board, intrinsics, nullptr, options);
}

LeaveOneOutCheck check_tags_left_out(const TagDetections& detections,
                                     const camera::BoardConfig& board, const camera::Frame& frame,
                                     const CalibrationOptions& options) {
  return left_out(detections, board, frame.intrinsics, &frame, options);
}

Transform random_camera_mount(std::uint64_t seed, const camera::BoardConfig& board) {
  std::mt19937_64 rng(seed);
  // Uniform in [lo, hi) from the engine's bits (std::uniform_real_distribution differs between
  // standard libraries; mt19937_64's output does not).
  auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  };
  const double height = uniform(0.95, 1.05);
  const double tilt = deg_to_rad(uniform(2.0, 8.0));
  const double tilt_direction = uniform(-kPi, kPi);
  const double yaw = deg_to_rad(uniform(-10.0, 10.0));
  Vec3 aim = Vec3::Zero();
  for (const auto& tag : board.tags) aim += tag.T_world_tag.translation();
  if (!board.tags.empty()) aim /= static_cast<double>(board.tags.size());
  aim += Vec3(uniform(-0.03, 0.03), uniform(-0.03, 0.03), 0.0);
  aim.z() = 0.0;
  const Mat3 R =
      (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) *
       Eigen::AngleAxisd(tilt, Vec3(std::cos(tilt_direction), std::sin(tilt_direction), 0.0)) *
       Eigen::AngleAxisd(kPi, Vec3::UnitX()))
          .toRotationMatrix();
  const Vec3 axis = R.col(2);
  return make_transform(R, aim - axis * (height / -axis.z()));
}

}  // namespace armlab::vision
