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
    const double w = inverse_depth;
    const double qx = A_(0, 0) * x + A_(0, 1) * y + A_(0, 2) + b_.x() * w;
    const double qy = A_(1, 0) * x + A_(1, 1) * y + A_(1, 2) + b_.y() * w;
    const double qz = A_(2, 0) * x + A_(2, 1) * y + A_(2, 2) + b_.z() * w;
    if (qz <= 0.0) return 1.0f;
    const double inv_qz = 1.0 / qz;
    const double u = qx * inv_qz, v = qy * inv_qz;
    if (!(u >= 0.0 && v >= 0.0 && u < width_ - 1 && v < height_ - 1)) return 1.0f;
    const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
    const float fu = static_cast<float>(u - u0), fv = static_cast<float>(v - v0);
    // The receiver is at depth qz / w from the lamp; a caster's inverse depth s shadows it when
    // 1 / s < qz / w - bias, i.e. s (qz - bias w) > w.
    const float scale = static_cast<float>(qz - bias_m * w), limit = static_cast<float>(w);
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
  Mat3 A_ = Mat3::Identity();  // camera pixel (x, y, 1) to light pixel (homogeneous), over depth
  Vec3 b_ = Vec3::Zero();      // ... plus b times the camera pixel's inverse depth
  std::vector<Vec3> vertices_;
};

}  // namespace armlab::sim::detail
