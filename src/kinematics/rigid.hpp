#pragma once
// A rigid motion kept as rotation and translation apart, composed in place. Right-multiplying by a
// rotation about a coordinate axis touches two columns; the RX200's axes are all coordinate axes,
// which is what keeps forward kinematics under 100 ns. Other axes take the general Rodrigues path.

#include "armlab/core/fast_math.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::kinematics::detail {

// All joints' sines and cosines first: independent, so the loop vectorises.
inline std::array<SinCos, kNumJoints> joint_sincos(const JointArray& q,
                                                   const JointArray& offset = {}) {
  std::array<SinCos, kNumJoints> out;
  for (std::size_t i = 0; i < kNumJoints; ++i) out[i] = fast_sincos(q[i] + offset[i]);
  return out;
}

struct Rigid {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();

  Transform transform() const { return make_transform(R, p); }

  // k if w is +-e_k, else -1.
  static int coordinate_axis(const Vec3& w) {
    for (int k = 0; k < 3; ++k) {
      const int a = (k + 1) % 3;
      const int b = (k + 2) % 3;
      if (w[a] == 0.0 && w[b] == 0.0 && (w[k] == 1.0 || w[k] == -1.0)) return k;
    }
    return -1;
  }

  // R <- R * rot(w, theta), w a unit vector.
  void rotate_local(const Vec3& w, SinCos sc) {
    const double c = sc.cos, s = sc.sin;
    auto turn = [&](int a, int b) {  // columns a, b of R rotate by theta about the third axis
      const Vec3 ca = R.col(a), cb = R.col(b);
      R.col(a) = c * ca + s * cb;
      R.col(b) = c * cb - s * ca;
    };
    if (w.y() == 0.0 && w.z() == 0.0 && w.x() == 1.0) return turn(1, 2);
    if (w.x() == 0.0 && w.z() == 0.0 && w.y() == 1.0) return turn(2, 0);
    if (w.x() == 0.0 && w.y() == 0.0 && w.z() == 1.0) return turn(0, 1);
    const double k = 1.0 - c;
    Mat3 E;
    E << c + k * w.x() * w.x(), k * w.x() * w.y() - s * w.z(), k * w.x() * w.z() + s * w.y(),
        k * w.y() * w.x() + s * w.z(), c + k * w.y() * w.y(), k * w.y() * w.z() - s * w.x(),
        k * w.z() * w.x() - s * w.y(), k * w.z() * w.y() + s * w.x(), c + k * w.z() * w.z();
    R = (R * E).eval();
  }

  // this <- this * exp([S] theta) for a revolute screw (w unit, v = -w x q).
  void then_screw(const Screw& screw, SinCos sc) {
    const int k = coordinate_axis(screw.w);
    if (k >= 0) {
      // About +-e_k: only columns a and b turn, and p gains (R_old - R_new) q, which involves only
      // q's components a and b (q = w x v: sign * (-v_b, v_a)).
      const int a = (k + 1) % 3;
      const int b = (k + 2) % 3;
      const double sign = screw.w[k];
      const double c = sc.cos;
      const double s = sign * sc.sin;
      const double qa = -sign * screw.v[b];
      const double qb = sign * screw.v[a];
      const Vec3 ca = R.col(a);
      const Vec3 cb = R.col(b);
      const double one_c = 1.0 - c;
      p += (one_c * qa + s * qb) * ca + (one_c * qb - s * qa) * cb;
      R.col(a) = c * ca + s * cb;
      R.col(b) = c * cb - s * ca;
      return;
    }
    const Vec3 q = screw.point();
    const Vec3 Rq = R * q;
    rotate_local(screw.w, sc);
    // exp moves points by (I - E) q, so p gains R q - R E q.
    p += Rq - R * q;
  }

  // this <- this * Rz(theta) Tz(d) Tx(a) Rx(alpha): one standard DH link.
  void then_dh(double d, double a, SinCos theta, SinCos alpha) {
    p += d * R.col(2);
    rotate_local(Vec3::UnitZ(), theta);
    p += a * R.col(0);
    rotate_local(Vec3::UnitX(), alpha);
  }

  void then_screw(const Screw& screw, double theta) { then_screw(screw, fast_sincos(theta)); }
  void then_dh(const DhRow& row, double theta) {
    then_dh(row.d_m, row.a_m, fast_sincos(theta), fast_sincos(row.alpha_rad));
  }

  void then(const Transform& T) {
    p += R * T.translation();
    R = (R * T.linear()).eval();
  }
  void then_translation(const Vec3& t) { p += R * t; }
};

}  // namespace armlab::kinematics::detail
