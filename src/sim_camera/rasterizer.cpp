#include "sim_camera/rasterizer.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace armlab::sim::detail {
namespace {

constexpr int kSubpixelBits = 8;
constexpr std::int64_t kOne = std::int64_t{1} << kSubpixelBits;
// Farther than this off the image a vertex would overflow nothing, but such triangles are
// degenerate slivers of geometry behind the near plane's clip; they are dropped.
constexpr double kGuardBandPx = 1.0e6;

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

std::int64_t ceil_div(std::int64_t a, std::int64_t b) {
  return -floor_div(-a, b);
}

// A pixel centre exactly on an edge belongs to the triangle for which the edge runs "down" (or,
// if horizontal, "left"); reversing the edge reverses the answer, so neighbours never share it.
bool owns_edge(std::int64_t dx, std::int64_t dy) {
  return dy > 0 || (dy == 0 && dx < 0);
}

}  // namespace

void Rasterizer::reset(const camera::Intrinsics& intrinsics, double near_m) {
  in_ = intrinsics;
  near_m_ = near_m;
  width_ = intrinsics.width_px;
  height_ = intrinsics.height_px;
  inv_depth_.assign(static_cast<std::size_t>(width_) * height_, 0.0f);
  ids_.assign(static_cast<std::size_t>(width_) * height_, kNoTriangle);
}

void Rasterizer::clear() {
  std::fill(inv_depth_.begin(), inv_depth_.end(), 0.0f);
  std::fill(ids_.begin(), ids_.end(), kNoTriangle);
}

Rasterizer::ScreenVertex Rasterizer::project(const Vec3& p) const {
  const double w = 1.0 / p.z();
  return {in_.fx_px * p.x() * w + in_.cx_px, in_.fy_px * p.y() * w + in_.cy_px, w};
}

void Rasterizer::draw(const Vec3& a, const Vec3& b, const Vec3& c, std::uint32_t id,
                      float depth_bias) {
  const std::array<Vec3, 3> tri = {a, b, c};
  int inside = 0;
  for (const auto& p : tri) inside += p.z() >= near_m_ ? 1 : 0;
  if (inside == 0) return;
  if (inside == 3) {
    fill(project(a), project(b), project(c), id, depth_bias);
    return;
  }
  // Clip the polygon at z = near (Sutherland-Hodgman against one plane): 3 or 4 vertices remain.
  std::array<Vec3, 4> poly;
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3& p = tri[i];
    const Vec3& q = tri[(i + 1) % 3];
    const bool p_in = p.z() >= near_m_;
    const bool q_in = q.z() >= near_m_;
    if (p_in) poly[n++] = p;
    if (p_in != q_in) {
      const double t = (near_m_ - p.z()) / (q.z() - p.z());
      poly[n++] = p + t * (q - p);
    }
  }
  const ScreenVertex s0 = project(poly[0]);
  for (int i = 1; i + 1 < n; ++i) fill(s0, project(poly[i]), project(poly[i + 1]), id, depth_bias);
}

void Rasterizer::fill(const ScreenVertex& v0, const ScreenVertex& v1, const ScreenVertex& v2,
                      std::uint32_t id, float depth_bias) {
  for (const auto* v : {&v0, &v1, &v2}) {
    if (std::abs(v->x) > kGuardBandPx || std::abs(v->y) > kGuardBandPx) return;
  }
  std::array<std::int64_t, 3> X = {std::llround(v0.x * kOne), std::llround(v1.x * kOne),
                                   std::llround(v2.x * kOne)};
  std::array<std::int64_t, 3> Y = {std::llround(v0.y * kOne), std::llround(v1.y * kOne),
                                   std::llround(v2.y * kOne)};
  std::array<double, 3> W = {v0.w, v1.w, v2.w};
  std::int64_t area = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
  if (area == 0) return;
  if (area < 0) {
    std::swap(X[1], X[2]);
    std::swap(Y[1], Y[2]);
    std::swap(W[1], W[2]);
    area = -area;
  }

  const std::int64_t min_x =
      std::max<std::int64_t>(0, ceil_div(std::min({X[0], X[1], X[2]}), kOne));
  const std::int64_t max_x =
      std::min<std::int64_t>(width_ - 1, floor_div(std::max({X[0], X[1], X[2]}), kOne));
  const std::int64_t min_y =
      std::max<std::int64_t>(0, ceil_div(std::min({Y[0], Y[1], Y[2]}), kOne));
  const std::int64_t max_y =
      std::min<std::int64_t>(height_ - 1, floor_div(std::max({Y[0], Y[1], Y[2]}), kOne));
  if (min_x > max_x || min_y > max_y) return;

  // Edge k runs from vertex k to vertex k+1; E_k(P) >= 0 inside, E_k(opposite vertex) = area.
  struct Edge {
    std::int64_t step_x;  // change of E for one pixel right
    std::int64_t step_y;  // change of E for one pixel down
    std::int64_t row0;    // E at (min_x, min_y), tie bias included
  };
  std::array<Edge, 3> e;
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3;
    const std::int64_t dx = X[j] - X[k];
    const std::int64_t dy = Y[j] - Y[k];
    const std::int64_t px = min_x * kOne - X[k];
    const std::int64_t py = min_y * kOne - Y[k];
    e[k].step_x = -dy * kOne;
    e[k].step_y = dx * kOne;
    e[k].row0 = dx * py - dy * px - (owns_edge(dx, dy) ? 0 : 1);
  }

  // Inverse depth is affine in screen space: w = w0 + wx (x - x0) + wy (y - y0).
  const double inv_area = 1.0 / static_cast<double>(area);
  const double ax = static_cast<double>(X[1] - X[0]) / kOne,
               ay = static_cast<double>(Y[1] - Y[0]) / kOne;
  const double bx = static_cast<double>(X[2] - X[0]) / kOne,
               by = static_cast<double>(Y[2] - Y[0]) / kOne;
  const double dw1 = W[1] - W[0], dw2 = W[2] - W[0];
  const double scale = static_cast<double>(kOne) * kOne * inv_area;
  const double wx = (dw1 * by - dw2 * ay) * scale;
  const double wy = (dw2 * ax - dw1 * bx) * scale;
  const double x0 = static_cast<double>(X[0]) / kOne, y0 = static_cast<double>(Y[0]) / kOne;

  std::array<std::int64_t, 3> r = {e[0].row0, e[1].row0, e[2].row0};
  for (std::int64_t y = min_y; y <= max_y; ++y) {
    // The row's span inside all three edges, solved exactly from E_k = r_k + step_x_k (x - min_x)
    // >= 0, so only covered pixels are visited.
    std::int64_t lo = 0, hi = max_x - min_x;
    for (int k = 0; k < 3; ++k) {
      const std::int64_t s = e[k].step_x;
      if (s > 0) {
        lo = std::max(lo, ceil_div(-r[k], s));
      } else if (s < 0) {
        hi = std::min(hi, floor_div(r[k], -s));
      } else if (r[k] < 0) {
        hi = -1;
      }
    }
    const double w_row =
        W[0] + wx * (static_cast<double>(min_x) - x0) + wy * (static_cast<double>(y) - y0);
    float* depth = inv_depth_.data() + y * width_ + min_x;
    std::uint32_t* ids = ids_.data() + y * width_ + min_x;
    for (std::int64_t i = lo; i <= hi; ++i) {
      const float w = static_cast<float>(w_row + wx * static_cast<double>(i)) * depth_bias;
      if (w > depth[i]) {
        depth[i] = w;
        ids[i] = id;
      }
    }
    for (int k = 0; k < 3; ++k) r[k] += e[k].step_y;
  }
}

}  // namespace armlab::sim::detail
