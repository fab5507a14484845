#include "armlab/planner/free_spot.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace armlab::planner {
namespace {

// Half the diagonal of a square of side `side_m`: the circle any yaw of it stays in.
double circle_radius(double side_m) {
  return side_m * std::sqrt(0.5);
}

// The region's extent on the board, to lay the grid over.
BoxRegion extent(const Region& region, const BoxRegion& board) {
  BoxRegion box = board;
  if (const auto* b = std::get_if<BoxRegion>(&region.shape)) {
    box = *b;
  } else if (const auto* t = std::get_if<TagSurroundRegion>(&region.shape)) {
    box = {t->centre_m.x() - t->radius_m, t->centre_m.x() + t->radius_m,
           t->centre_m.y() - t->radius_m, t->centre_m.y() + t->radius_m};
  }
  box.x_min_m = std::max(box.x_min_m, board.x_min_m);
  box.x_max_m = std::min(box.x_max_m, board.x_max_m);
  box.y_min_m = std::max(box.y_min_m, board.y_min_m);
  box.y_max_m = std::min(box.y_max_m, board.y_max_m);
  return box;
}

bool square_inside_box(const BoxRegion& box, const Vec2& p, double half_m) {
  return p.x() - half_m >= box.x_min_m && p.x() + half_m <= box.x_max_m &&
         p.y() - half_m >= box.y_min_m && p.y() + half_m <= box.y_max_m;
}

// The axis-aligned square of half side `half_m` at `p` lies inside the region.
bool footprint_inside(const Region& region, const Vec2& p, double half_m) {
  if (const auto* b = std::get_if<BoxRegion>(&region.shape))
    return square_inside_box(*b, p, half_m);
  if (const auto* h = std::get_if<HalfPlaneRegion>(&region.shape)) {
    // The square's corner deepest toward the edge.
    const double reach = half_m * (std::abs(h->normal.x()) + std::abs(h->normal.y()));
    return (p - h->point_m).dot(h->normal) >= reach;
  }
  const auto& t = std::get<TagSurroundRegion>(region.shape);
  return (p - t.centre_m).norm() + half_m * std::sqrt(2.0) <= t.radius_m;
}

}  // namespace

std::optional<Vec2> find_free_spot(const Region& region, double side_m,
                                   std::span<const BlockPose> occupied, const Vec2& prefer_m,
                                   const Vec2& base_m, const SpotRules& rules,
                                   const std::function<bool(const Vec2&)>& reachable) {
  const BoxRegion box = extent(region, rules.board);
  const double half = side_m / 2 + rules.edge_margin_m;
  std::vector<Vec2> spots;
  for (double x = box.x_min_m; x <= box.x_max_m; x += rules.grid_m) {
    for (double y = box.y_min_m; y <= box.y_max_m; y += rules.grid_m) {
      const Vec2 p(x, y);
      if (!footprint_inside(region, p, half) || !square_inside_box(rules.board, p, half)) continue;
      if ((p - base_m).norm() < rules.min_reach_m) continue;
      const bool clear = std::all_of(occupied.begin(), occupied.end(), [&](const BlockPose& b) {
        const bool taller = b.centre_m.z() + b.side_m / 2 > side_m / 2 + rules.bar_above_centre_m;
        const double needed =
            std::max(circle_radius(side_m) + rules.gap_m, taller ? rules.tall_clear_m : 0.0);
        return (p - b.centre_m.head<2>()).norm() >= needed + circle_radius(b.side_m);
      });
      if (clear) spots.push_back(p);
    }
  }
  std::sort(spots.begin(), spots.end(), [&](const Vec2& a, const Vec2& b) {
    return (a - prefer_m).squaredNorm() < (b - prefer_m).squaredNorm();
  });
  for (const Vec2& p : spots) {
    if (reachable(p)) return p;
  }
  return std::nullopt;
}

}  // namespace armlab::planner
