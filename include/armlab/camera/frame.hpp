#pragma once
// One camera frame: 8-bit colour in BGR order (OpenCV's native order, so cv::imwrite and the
// OpenCV colour conversions take it as is) and depth aligned to it pixel for pixel (uint16, mm,
// 0 = no data, as the RealSense delivers it), with the pinhole intrinsics of the colour stream
// and the time the frame was taken.
//
// Pixel convention (OpenCV's): the centre of pixel (column u, row v) is at image coordinates
// (u, v); a camera-frame point (x, y, z) (optical frame: x right, y down, z forward, metres)
// projects to (fx x / z + cx, fy y / z + cy). Depth is z (along the optical axis), not the range.

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>

#include "armlab/core/clock.hpp"
#include "armlab/core/frames.hpp"

namespace armlab::camera {

struct Intrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;

  // Pixel coordinates of a camera-frame point, or nothing if it is not in front of the camera.
  std::optional<Eigen::Vector2d> project(const Vec3& p_camera_m) const;
  // The camera-frame point at depth z_m (> 0) seen at pixel (u, v).
  Vec3 unproject(double u_px, double v_px, double z_m) const;
};

// Depth unit of the depth images: one count is one millimetre.
inline constexpr double kDepthUnitM = 0.001;

struct Frame {
  cv::Mat color_bgr;  // CV_8UC3, height_px x width_px
  cv::Mat depth_mm;   // CV_16UC1, same size, aligned to colour; 0 = no data
  Intrinsics intrinsics;
  TimePoint time{0};
  std::uint64_t sequence = 0;  // increases by one per frame from a source

  // Allocates both images for `intrinsics` (set-up only; a frame of the right size is left alone).
  void allocate(const Intrinsics& intrinsics);
  bool matches(const Intrinsics& intrinsics) const;
};

// Copies `from` into `to`, reusing `to`'s buffers (no allocation when the sizes already match).
void copy_frame(const Frame& from, Frame& to);

}  // namespace armlab::camera
