#pragma once
// Pixels and the world: a pixel with its aligned depth to a world point, a pixel's ray onto a
// horizontal plane, and a world point back to its pixel, for a camera with camera/frame.hpp's
// pixel convention and intrinsics (pinhole and lens distortion) whose optical frame sits at
// T_world_camera in the world.
//
// Units: pixels (u right, v down), depth in mm along the optical axis (the depth image's counts,
// 0 = no data), world in metres. Realtime-safe: inline, noexcept, no allocation.

#include <Eigen/Core>
#include <cmath>
#include <optional>

#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"

namespace armlab::vision {

// The camera-frame direction of pixel (u, v) (the lens undone), scaled so its z is 1.
inline Vec3 pixel_ray_camera(double u_px, double v_px, const camera::Intrinsics& k) noexcept {
  const Eigen::Vector2d n = k.normalised(u_px, v_px);
  return Vec3(n.x(), n.y(), 1.0);
}

// The world point seen at pixel (u, v) at depth depth_mm, or nothing when there is no depth
// (depth_mm <= 0 or not a number).
inline std::optional<Vec3> pixel_to_world(double u_px, double v_px, double depth_mm,
                                          const camera::Intrinsics& k,
                                          const Transform& T_world_camera) noexcept {
  if (!(depth_mm > 0.0)) return std::nullopt;
  return T_world_camera * (pixel_ray_camera(u_px, v_px, k) * (depth_mm * camera::kDepthUnitM));
}

// Where the ray of pixel (u, v) meets the plane z = plane_z_m of the world, or nothing when the ray
// runs parallel to it or meets it behind the camera.
inline std::optional<Vec3> pixel_to_world_plane(double u_px, double v_px, double plane_z_m,
                                                const camera::Intrinsics& k,
                                                const Transform& T_world_camera) noexcept {
  const Vec3 direction = T_world_camera.linear() * pixel_ray_camera(u_px, v_px, k);
  const Vec3& origin = T_world_camera.translation();
  if (std::abs(direction.z()) < 1e-12) return std::nullopt;
  const double s = (plane_z_m - origin.z()) / direction.z();
  if (s <= 0.0) return std::nullopt;
  return origin + s * direction;
}

// The pixel a world point projects to, or nothing when it is not in front of the camera. The
// pixel may lie outside the image; in_image() says whether it is inside.
inline std::optional<Eigen::Vector2d> world_to_pixel(const Vec3& p_world_m,
                                                     const camera::Intrinsics& k,
                                                     const Transform& T_world_camera) noexcept {
  const Vec3 p = T_world_camera.linear().transpose() * (p_world_m - T_world_camera.translation());
  if (!(p.z() > 0.0)) return std::nullopt;
  return k.pixel({p.x() / p.z(), p.y() / p.z()});
}

// The depth (mm, along the optical axis) the camera would read for a world point.
inline double world_depth_mm(const Vec3& p_world_m, const Transform& T_world_camera) noexcept {
  const Vec3 p = T_world_camera.linear().transpose() * (p_world_m - T_world_camera.translation());
  return p.z() / camera::kDepthUnitM;
}

// True when pixel coordinates fall on the image (pixel centres 0..width-1, 0..height-1, each pixel
// covering half a pixel either side).
inline bool in_image(const Eigen::Vector2d& px, const camera::Intrinsics& k) noexcept {
  return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < k.width_px - 0.5 &&
         px.y() < k.height_px - 0.5;
}

}  // namespace armlab::vision
