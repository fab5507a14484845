#include "sim_camera/meshes.hpp"

#include <cmath>

#include "armlab/core/units.hpp"

namespace armlab::sim::detail {
namespace {

// One point of a profile swept around z: height z, radius r (0 = a pole), capsule half shift.
struct ProfilePoint {
  double z;
  double r;
  double shift;
};

// Makes every triangle face away from `inside` (all our closed shapes are convex).
void orient_outward(UnitMesh& m, const Vec3& inside) {
  for (auto& t : m.triangles) {
    auto at = [&](int i) {
      return Vec3(m.vertices[i].x(), m.vertices[i].y(), m.vertices[i].z() + m.shift[i]);
    };
    const Vec3 a = at(t[0]), b = at(t[1]), c = at(t[2]);
    const Vec3 n = (b - a).cross(c - a);
    if (n.dot((a + b + c) / 3.0 - inside) < 0.0) std::swap(t[1], t[2]);
  }
}

UnitMesh box_mesh() {
  UnitMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    m.shift.push_back(0.0);
  }
  // Each face as four corner indices going round it; the +z face (4, 5, 7, 6) carries a texture.
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f) {
    m.triangles.push_back({faces[f][0], faces[f][1], faces[f][2]});
    m.triangles.push_back({faces[f][0], faces[f][2], faces[f][3]});
    m.textured.push_back(f == 1);
    m.textured.push_back(f == 1);
  }
  orient_outward(m, Vec3::Zero());
  return m;
}

UnitMesh plane_mesh() {
  UnitMesh m;
  m.vertices = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.shift = {0, 0, 0, 0};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};  // counter-clockwise seen from +z
  m.textured = {true, true};
  return m;
}

UnitMesh revolve(const std::vector<ProfilePoint>& profile, int segments) {
  UnitMesh m;
  std::vector<int> first;  // index of each profile point's first vertex
  for (const auto& p : profile) {
    first.push_back(static_cast<int>(m.vertices.size()));
    const int count = p.r == 0.0 ? 1 : segments;
    for (int s = 0; s < count; ++s) {
      const double a = 2.0 * kPi * s / segments;
      m.vertices.emplace_back(p.r * std::cos(a), p.r * std::sin(a), p.z);
      m.shift.push_back(p.shift);
    }
  }
  for (std::size_t k = 0; k + 1 < profile.size(); ++k) {
    const bool pole_a = profile[k].r == 0.0, pole_b = profile[k + 1].r == 0.0;
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      const int a0 = first[k] + (pole_a ? 0 : s), a1 = first[k] + (pole_a ? 0 : s1);
      const int b0 = first[k + 1] + (pole_b ? 0 : s), b1 = first[k + 1] + (pole_b ? 0 : s1);
      if (!pole_a) m.triangles.push_back({a0, a1, b1});
      if (!pole_b) m.triangles.push_back({a0, b1, b0});
    }
  }
  m.textured.assign(m.triangles.size(), false);
  orient_outward(m, Vec3::Zero());
  return m;
}

std::vector<ProfilePoint> hemisphere(double from_rad, double to_rad, int steps, double shift) {
  std::vector<ProfilePoint> out;
  for (int i = 0; i <= steps; ++i) {
    const double lat = from_rad + (to_rad - from_rad) * i / steps;
    const double r = std::abs(std::abs(lat) - kPi / 2) < 1e-12 ? 0.0 : std::cos(lat);
    out.push_back({std::sin(lat), r, shift});
  }
  return out;
}

}  // namespace

UnitMeshes::UnitMeshes(int segments) {
  const int lat_steps = std::max(2, segments / 4);
  meshes_[static_cast<int>(RenderShape::kBox)] = box_mesh();
  meshes_[static_cast<int>(RenderShape::kPlane)] = plane_mesh();
  meshes_[static_cast<int>(RenderShape::kCylinder)] =
      revolve({{-1, 0, 0}, {-1, 1, 0}, {1, 1, 0}, {1, 0, 0}}, segments);
  meshes_[static_cast<int>(RenderShape::kSphere)] =
      revolve(hemisphere(-kPi / 2, kPi / 2, 2 * lat_steps, 0.0), segments);
  auto capsule = hemisphere(-kPi / 2, 0.0, lat_steps, -1.0);
  const auto top = hemisphere(0.0, kPi / 2, lat_steps, 1.0);
  capsule.insert(capsule.end(), top.begin(), top.end());
  meshes_[static_cast<int>(RenderShape::kCapsule)] = revolve(capsule, segments);
}

ShapeScale unit_scale(const RenderPrimitive& p) {
  const Vec3& h = p.half_size_m;
  switch (p.shape) {
    case RenderShape::kBox:
      return {h, 0.0, h.z()};
    case RenderShape::kPlane:
      return {Vec3(h.x(), h.y(), 0.0), 0.0, 0.0};
    case RenderShape::kCylinder:
      return {Vec3(h.x(), h.x(), h.y()), 0.0, 0.0};
    case RenderShape::kSphere:
      return {Vec3::Constant(h.x()), 0.0, 0.0};
    case RenderShape::kCapsule:
      return {Vec3::Constant(h.x()), h.y(), 0.0};
  }
  return {};
}

void place_vertices(const UnitMesh& mesh, const RenderPrimitive& primitive,
                    const Transform& T_frame_geom, std::vector<Vec3>& vertices) {
  const ShapeScale sc = unit_scale(primitive);
  vertices.resize(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    Vec3 local = sc.scale.cwiseProduct(mesh.vertices[i]);
    local.z() += mesh.shift[i] * sc.shift_m;
    vertices[i] = T_frame_geom * local;
  }
}

}  // namespace armlab::sim::detail
