#pragma once
// One camera frame: 8-bit colour in BGR order (OpenCV's native order, so cv::imwrite and the
// OpenCV colour conversions take it as is) and depth aligned to it pixel for pixel (uint16, mm,
// 0 = no data, as the RealSense delivers it), with the intrinsics of the colour stream (pinhole
// plus Brown-Conrady lens distortion) and the time the frame was taken.
//
// Pixel convention (OpenCV's): the centre of pixel (column u, row v) is at image coordinates
// (u, v); a camera-frame point (x, y, z) (optical frame: x right, y down, z forward, metres) has
// normalised coordinates (x / z, y / z), which the lens distorts (Distortion::distort) and the
// pinhole maps to (fx xd + cx, fy yd + cy). Depth is z (along the optical axis), not the range.

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "armlab/core/clock.hpp"
#include "armlab/core/frames.hpp"

namespace armlab::camera {

// Brown-Conrady lens distortion with OpenCV's coefficients and order (k1, k2, p1, p2, k3), on
// normalised image coordinates. All zero is a pinhole. Inline and allocation-free: the vision
// thread undistorts pixel by pixel.
struct Distortion {
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  double k3 = 0.0;

  bool any() const noexcept {
    return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0 || k3 != 0.0;
  }

  // Ideal (pinhole) normalised coordinates to where the lens puts them.
  Eigen::Vector2d distort(const Eigen::Vector2d& ideal) const noexcept {
    double radial = 0.0;
    const Eigen::Vector2d tangential = terms(ideal, radial);
    return ideal * radial + tangential;
  }

  // The inverse of distort(): a fixed-point iteration (OpenCV's undistortPoints scheme), which
  // converges to well under 1e-6 for the few per cent of distortion a camera lens has.
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const noexcept {
    if (!any()) return distorted;
    Eigen::Vector2d ideal = distorted;
    for (int i = 0; i < 20; ++i) {
      double radial = 0.0;
      const Eigen::Vector2d tangential = terms(ideal, radial);
      ideal = (distorted - tangential) / radial;
    }
    return ideal;
  }

 private:
  // The radial factor (out) and the tangential shift at a point.
  Eigen::Vector2d terms(const Eigen::Vector2d& p, double& radial) const noexcept {
    const double x = p.x();
    const double y = p.y();
    const double r2 = x * x + y * y;
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    return {2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x), p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
  }
};

struct Intrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  Distortion distortion;

  // Pixel coordinates of a camera-frame point (through the lens), or nothing if it is not in front
  // of the camera.
  std::optional<Eigen::Vector2d> project(const Vec3& p_camera_m) const;
  // The camera-frame point at depth z_m (> 0) seen at pixel (u, v) (the lens undone).
  Vec3 unproject(double u_px, double v_px, double z_m) const;

  // Pixel to ideal normalised coordinates (x / z, y / z) and back, the lens included.
  Eigen::Vector2d normalised(double u_px, double v_px) const noexcept {
    return distortion.undistort({(u_px - cx_px) / fx_px, (v_px - cy_px) / fy_px});
  }
  Eigen::Vector2d pixel(const Eigen::Vector2d& ideal) const noexcept {
    const Eigen::Vector2d d = distortion.distort(ideal);
    return {fx_px * d.x() + cx_px, fy_px * d.y() + cy_px};
  }
};

// Depth unit of the depth images: one count is one millimetre.
inline constexpr double kDepthUnitM = 0.001;

struct Frame {
  cv::Mat color_bgr;  // CV_8UC3, height_px x width_px
  cv::Mat depth_mm;   // CV_16UC1, same size, aligned to colour; 0 = no data
  Intrinsics intrinsics;
  TimePoint time{0};
  std::uint64_t sequence = 0;   // increases by one per frame from a source
  double device_time_ms = 0.0;  // the camera's own time stamp (a RealSense's clock); 0: none

  // Allocates both images for `intrinsics` (set-up only; a frame of the right size is left alone).
  void allocate(const Intrinsics& intrinsics);
  bool matches(const Intrinsics& intrinsics) const;
};

// Copies `from` into `to`, reusing `to`'s buffers (no allocation when the sizes already match).
void copy_frame(const Frame& from, Frame& to);

}  // namespace armlab::camera
