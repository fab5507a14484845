#include "armlab/camera/frame.hpp"

namespace armlab::camera {

std::optional<Eigen::Vector2d> Intrinsics::project(const Vec3& p) const {
  if (p.z() <= 0.0) return std::nullopt;
  return pixel({p.x() / p.z(), p.y() / p.z()});
}

Vec3 Intrinsics::unproject(double u_px, double v_px, double z_m) const {
  const Eigen::Vector2d n = normalised(u_px, v_px);
  return Vec3(n.x() * z_m, n.y() * z_m, z_m);
}

bool Frame::matches(const Intrinsics& in) const {
  return color_bgr.type() == CV_8UC3 && depth_mm.type() == CV_16UC1 &&
         color_bgr.cols == in.width_px && color_bgr.rows == in.height_px &&
         depth_mm.cols == in.width_px && depth_mm.rows == in.height_px;
}

void Frame::allocate(const Intrinsics& in) {
  if (!matches(in)) {
    color_bgr.create(in.height_px, in.width_px, CV_8UC3);
    depth_mm.create(in.height_px, in.width_px, CV_16UC1);
  }
  intrinsics = in;
}

void copy_frame(const Frame& from, Frame& to) {
  from.color_bgr.copyTo(to.color_bgr);
  from.depth_mm.copyTo(to.depth_mm);
  to.intrinsics = from.intrinsics;
  to.time = from.time;
  to.sequence = from.sequence;
  to.device_time_ms = from.device_time_ms;
}

}  // namespace armlab::camera
