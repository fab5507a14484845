#pragma once
// Rigid transforms. A transform is named T_a_b: it maps coordinates in frame b to frame a.
// Frames: world = board surface (see config/board.yaml), base = arm base (x forward), camera =
// optical frame (z forward), tool = between the finger tips.

#include <Eigen/Geometry>
#include <cstdio>
#include <string>

namespace armlab {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Transform = Eigen::Isometry3d;

inline Transform make_transform(const Mat3& rotation, const Vec3& translation) {
  Transform T = Transform::Identity();
  T.linear() = rotation;
  T.translation() = translation;
  return T;
}

inline Transform translation(const Vec3& t) {
  return make_transform(Mat3::Identity(), t);
}

// Rotation from roll, pitch, yaw (rad) as R = Rz(yaw) * Ry(pitch) * Rx(roll).
inline Mat3 rotation_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

// Skew-symmetric matrix [w] with [w] v = w x v.
inline Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

// A position for people: "(x, y, z) mm", whole millimetres (logs and the CLI print mm).
inline std::string format_mm(const Vec3& p_m) {
  char s[80];
  std::snprintf(s, sizeof s, "(%.0f, %.0f, %.0f) mm", p_m.x() * 1e3, p_m.y() * 1e3, p_m.z() * 1e3);
  return s;
}

}  // namespace armlab
