#include "sim_camera/shadow_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armlab::sim::detail {
namespace {

constexpr double kLampDistanceM = 100.0;

bool casts_shadow(const RenderPrimitive& p) {
  return p.casts_shadow && p.shape != RenderShape::kPlane && !p.decal;
}

double bounding_radius(const RenderPrimitive& p) {
  const Vec3& h = p.half_size_m;
  switch (p.shape) {
    case RenderShape::kBox:
      return h.norm();
    case RenderShape::kCylinder:
      return std::hypot(h.x(), h.y());
    case RenderShape::kSphere:
      return h.x();
    case RenderShape::kCapsule:
      return h.x() + h.y();
    case RenderShape::kPlane:
      return std::hypot(h.x(), h.y());
  }
  return 0.0;
}

}  // namespace

void ShadowMap::build(const RenderScene& scene, const Vec3& direction_world,
                      const UnitMeshes& meshes) {
  if (!reserved_) {
    camera::Intrinsics most{kMaxSidePx, kMaxSidePx, 1.0, 1.0, 0.0, 0.0, {}};
    raster_.reset(most, 1.0);
    vertices_.reserve(1024);
    reserved_ = true;
  }
  // The lamp's frame: z along the light, looking at the casters' middle from far away.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::max()), hi = -lo;
  int casters = 0;
  for (const RenderPrimitive& p : scene.primitives) {
    if (!casts_shadow(p)) continue;
    const double r = bounding_radius(p);
    lo = lo.cwiseMin(p.T_world_geom.translation() - Vec3::Constant(r));
    hi = hi.cwiseMax(p.T_world_geom.translation() + Vec3::Constant(r));
    ++casters;
  }
  empty_ = casters == 0;
  receiver_z_lo_m_ = std::min(0.0, lo.z()) - 0.05;
  caster_z_hi_m_ = hi.z();
  width_ = height_ = 0;
  if (empty_) return;
  const Vec3 z = direction_world.normalized();
  const Vec3 helper = std::abs(z.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 x = helper.cross(z).normalized();
  const Vec3 y = z.cross(x);
  Mat3 R_world_light;
  R_world_light << x, y, z;
  const Vec3 middle = 0.5 * (lo + hi);
  const Transform T_world_light = make_transform(R_world_light, middle - kLampDistanceM * z);
  T_light_world_ = T_world_light.inverse();

  // The map covers the casters' bounding spheres as the lamp sees them.
  double u_lo = std::numeric_limits<double>::max(), u_hi = -u_lo, v_lo = u_lo, v_hi = -u_lo;
  for (const RenderPrimitive& p : scene.primitives) {
    if (!casts_shadow(p)) continue;
    const Vec3 c = T_light_world_ * p.T_world_geom.translation();
    const double r = bounding_radius(p) / c.z();
    u_lo = std::min(u_lo, c.x() / c.z() - r);
    u_hi = std::max(u_hi, c.x() / c.z() + r);
    v_lo = std::min(v_lo, c.y() / c.z() - r);
    v_hi = std::max(v_hi, c.y() / c.z() + r);
  }
  f_px_ = kLampDistanceM / kTexelM;
  const double span = std::max(u_hi - u_lo, v_hi - v_lo);
  if (span * f_px_ > kMaxSidePx - 4) f_px_ = (kMaxSidePx - 4) / span;
  texel_m_ = kLampDistanceM / f_px_;
  const int width = std::min(kMaxSidePx, static_cast<int>(std::ceil((u_hi - u_lo) * f_px_)) + 4);
  const int height = std::min(kMaxSidePx, static_cast<int>(std::ceil((v_hi - v_lo) * f_px_)) + 4);
  cx_px_ = 2.0 - u_lo * f_px_;
  cy_px_ = 2.0 - v_lo * f_px_;
  raster_.reset(camera::Intrinsics{width, height, f_px_, f_px_, cx_px_, cy_px_, {}}, 1.0);
  width_ = width;
  height_ = height;

  for (const RenderPrimitive& p : scene.primitives) {
    if (!casts_shadow(p)) continue;
    const UnitMesh& mesh = meshes.mesh(p.shape);
    place_vertices(mesh, p, T_light_world_ * p.T_world_geom, vertices_);
    for (const auto& t : mesh.triangles) {
      const Vec3& a = vertices_[t[0]];
      const Vec3& b = vertices_[t[1]];
      const Vec3& c = vertices_[t[2]];
      // A closed mesh's nearest surface to the lamp is one of the faces turned towards it.
      if ((b - a).cross(c - a).dot(a) >= 0.0) continue;
      raster_.draw(a, b, c, 0);
    }
  }
}

void ShadowMap::set_view(const Transform& T_world_camera, const Mat3& K_inv) {
  const Transform T_light_camera = T_light_world_ * T_world_camera;
  Mat3 K;
  K << f_px_, 0.0, cx_px_, 0.0, f_px_, cy_px_, 0.0, 0.0, 1.0;
  A_ = K * T_light_camera.linear() * K_inv;
  b_ = K * T_light_camera.translation();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a_[3 * r + c] = static_cast<float>(A_(r, c));
    a_[9 + r] = static_cast<float>(b_(r));
  }

  // Where in the camera's image a shadow can fall: the map's corner rays between the lowest
  // receiver (the board's underside, with room) and the highest caster, projected.
  x_lo_ = y_lo_ = -1e30;
  x_hi_ = y_hi_ = 1e30;
  if (empty_) return;
  const Transform T_world_light = T_light_world_.inverse();
  const Transform T_camera_world = T_world_camera.inverse();
  const Mat3 K_camera = K_inv.inverse();
  double x_lo = 1e30, x_hi = -1e30, y_lo = 1e30, y_hi = -1e30;
  for (const double u : {0.0, static_cast<double>(width_)}) {
    for (const double v : {0.0, static_cast<double>(height_)}) {
      const Vec3 ray =
          T_world_light.linear() * Vec3((u - cx_px_) / f_px_, (v - cy_px_) / f_px_, 1.0);
      for (const double z : {receiver_z_lo_m_, caster_z_hi_m_}) {
        const double t = (z - T_world_light.translation().z()) / ray.z();
        const Vec3 p = T_camera_world * (T_world_light.translation() + t * ray);
        if (p.z() <= 0.0) return;  // behind the camera: no bound, test every pixel
        const Vec3 px = K_camera * (p / p.z());
        x_lo = std::min(x_lo, px.x());
        x_hi = std::max(x_hi, px.x());
        y_lo = std::min(y_lo, px.y());
        y_hi = std::max(y_hi, px.y());
      }
    }
  }
  x_lo_ = x_lo - 2.0;
  x_hi_ = x_hi + 2.0;
  y_lo_ = y_lo - 2.0;
  y_hi_ = y_hi + 2.0;
}

}  // namespace armlab::sim::detail
