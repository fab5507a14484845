#pragma once
// Internal to the camera renderer: the shadow map of one directional light. The scene's casters
// (every primitive but planes and decals) are rasterized as seen from the light, by a pinhole
// 100 m up the light's direction whose pixels are 1.5 mm on the board (so it acts as a distant
// lamp); a camera pixel is lit where nothing in the map is nearer the lamp than it is. Lookups
// compare the four nearest texels and blend them (percentage-closer filtering), which gives the
// shadow's edge a penumbra of about one texel.
//
// Not thread-safe. build() allocates only the first time (the map's largest size is reserved).

#include <array>
#include <vector>

#include "armlab/core/frames.hpp"
#include "armlab/world/render_scene.hpp"
#include "sim_camera/meshes.hpp"
#include "sim_camera/rasterizer.hpp"

namespace armlab::sim::detail {

class ShadowMap {
 public:
  static constexpr int kMaxSidePx = 1024;
  static constexpr double kTexelM = 0.0015;

  // Rasterizes the casters of `scene` for a light travelling along `direction_world` (unit).
  void build(const RenderScene& scene, const Vec3& direction_world, const UnitMeshes& meshes);
  // Prepares lookups from a pinhole camera at T_world_camera with inverse intrinsics K_inv.
  void set_view(const Transform& T_world_camera, const Mat3& K_inv);
  // Share of the lamp seen (0 shadow, 1 lit) at camera pixel (x, y) whose inverse depth is
  // `inverse_depth` (1/m); `bias_m` is how far nearer the lamp a caster must be to count.
  float visibility(double x, double y, float inverse_depth, float bias_m) const {
    if (empty_ || inverse_depth <= 0.0f) return 1.0f;
    if (x < x_lo_ || x > x_hi_ || y < y_lo_ || y > y_hi_) return 1.0f;
    // In float: light pixels are ~1e3 and depths ~100 m, so 1e-7 of relative error is 0.1 mm.
    const float w = inverse_depth, fx = static_cast<float>(x), fy = static_cast<float>(y);
    const float qx = a_[0] * fx + a_[1] * fy + a_[2] + a_[9] * w;
    const float qy = a_[3] * fx + a_[4] * fy + a_[5] + a_[10] * w;
    const float qz = a_[6] * fx + a_[7] * fy + a_[8] + a_[11] * w;
    if (qz <= 0.0f) return 1.0f;
    const float inv_qz = 1.0f / qz;
    const float u = qx * inv_qz, v = qy * inv_qz;
    if (!(u >= 0.0f && v >= 0.0f && u < width_ - 1 && v < height_ - 1)) return 1.0f;
    const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
    const float fu = u - static_cast<float>(u0), fv = v - static_cast<float>(v0);
    // The receiver is at depth qz / w from the lamp; a caster's inverse depth s shadows it when
    // 1 / s < qz / w - bias, i.e. s (qz - bias w) > w.
    const float scale = qz - bias_m * w, limit = w;
    const float* row = raster_.inverse_depth().data() + static_cast<std::size_t>(v0) * width_ + u0;
    const float lit00 = row[0] * scale > limit ? 0.0f : 1.0f;
    const float lit10 = row[1] * scale > limit ? 0.0f : 1.0f;
    const float lit01 = row[width_] * scale > limit ? 0.0f : 1.0f;
    const float lit11 = row[width_ + 1] * scale > limit ? 0.0f : 1.0f;
    return (lit00 * (1.0f - fu) + lit10 * fu) * (1.0f - fv) +
           (lit01 * (1.0f - fu) + lit11 * fu) * fv;
  }
  // The texel size (m), for the receivers' bias.
  double texel_m() const { return texel_m_; }

 private:
  Rasterizer raster_;
  bool reserved_ = false;
  bool empty_ = true;
  Transform T_light_world_ = Transform::Identity();
  double f_px_ = 1.0;
  double cx_px_ = 0.0;
  double cy_px_ = 0.0;
  double texel_m_ = kTexelM;
  int width_ = 0;
  int height_ = 0;
  double receiver_z_lo_m_ = 0.0;  // world heights the map's rays are bounded by
  double caster_z_hi_m_ = 0.0;
  double x_lo_ = 0.0, x_hi_ = 0.0, y_lo_ = 0.0, y_hi_ = 0.0;  // camera pixels a shadow can reach
  Mat3 A_ = Mat3::Identity();  // camera pixel (x, y, 1) to light pixel (homogeneous), over depth
  Vec3 b_ = Vec3::Zero();      // ... plus b times the camera pixel's inverse depth
  std::array<float, 12> a_{};  // A row-major, then b: what visibility() uses
  std::vector<Vec3> vertices_;
};

}  // namespace armlab::sim::detail
