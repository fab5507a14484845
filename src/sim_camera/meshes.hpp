#pragma once
// Internal to the camera renderer: the triangle meshes of the render shapes in unit size. A mesh
// vertex v becomes (sx vx, sy vy, sz vz + shift L) in the geom frame, where (sx, sy, sz) and L
// come from the primitive's half sizes (unit_scale), so one mesh serves every size. Triangles wind
// counter-clockwise seen from outside (a plane: seen from +z).

#include <array>
#include <vector>

#include "armlab/core/frames.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim::detail {

struct UnitMesh {
  std::vector<Vec3> vertices;
  std::vector<double> shift;  // -1, 0 or +1 a vertex (capsule halves)
  std::vector<std::array<int, 3>> triangles;
  std::vector<bool> textured;  // a triangle on the face a texture covers
};

struct ShapeScale {
  Vec3 scale = Vec3::Ones();
  double shift_m = 0.0;
  double textured_face_z_m = 0.0;  // z of the textured face in the geom frame
};

class UnitMeshes {
 public:
  explicit UnitMeshes(int round_segments);
  const UnitMesh& mesh(RenderShape shape) const { return meshes_[static_cast<int>(shape)]; }

 private:
  std::array<UnitMesh, 5> meshes_;
};

ShapeScale unit_scale(const RenderPrimitive& primitive);

// The mesh of `primitive` at its size, each vertex mapped by T_frame_geom into `vertices` (resized;
// no allocation once it has the capacity).
void place_vertices(const UnitMesh& mesh, const RenderPrimitive& primitive,
                    const Transform& T_frame_geom, std::vector<Vec3>& vertices);

}  // namespace armlab::sim::detail
