#pragma once
// Internal to the camera renderer: a z-buffered triangle rasterizer that records, per pixel, the
// id of the nearest triangle and its inverse depth. Triangles are given in the camera's optical
// frame (metres), clipped at a near plane, projected with pinhole intrinsics, snapped to a 1/256 px
// grid and filled with a tie rule that gives a pixel centre on a shared edge to exactly one of the
// two triangles (no cracks, no double hits). Pixel centres are at integer coordinates.

#include <cstdint>
#include <vector>

#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"

namespace armlab::sim::detail {

inline constexpr std::uint32_t kNoTriangle = 0xffffffffu;

class Rasterizer {
 public:
  // Allocates the buffers (set-up).
  void reset(const camera::Intrinsics& intrinsics, double near_m);
  // Empties the buffers for a new frame (no allocation).
  void clear();
  // Draws triangle (a, b, c) (camera frame, metres) as `id`. Both windings are drawn; the caller
  // culls back faces. `depth_bias` scales the inverse depth (> 1 draws it slightly nearer).
  void draw(const Vec3& a, const Vec3& b, const Vec3& c, std::uint32_t id, float depth_bias = 1.0f);

  int width() const { return width_; }
  int height() const { return height_; }
  // Row-major, width * height. Inverse depth in 1/m (0 = nothing drawn) and triangle ids.
  const std::vector<float>& inverse_depth() const { return inv_depth_; }
  const std::vector<std::uint32_t>& ids() const { return ids_; }

 private:
  struct ScreenVertex {
    double x = 0.0;  // px
    double y = 0.0;  // px
    double w = 0.0;  // 1 / z, 1/m
  };
  void fill(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2,
            std::uint32_t id, float depth_bias);
  ScreenVertex project(const Vec3& p) const;

  camera::Intrinsics in_;
  double near_m_ = 0.02;
  int width_ = 0;
  int height_ = 0;
  std::vector<float> inv_depth_;
  std::vector<std::uint32_t> ids_;
};

}  // namespace armlab::sim::detail
