#include "armlab/vision/board_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "armlab/core/errors.hpp"
#include "armlab/vision/projection.hpp"

namespace armlab::vision {
namespace {

constexpr double kProfileStepPx = 0.25;
constexpr double kSideFromPx = 1.75;  // the line's sides are read this far from its darkest point
constexpr double kSideToPx = 3.0;     // up to here
constexpr double kCoreHalfPx = 1.25;  // the dark core whose centroid is the line's centre
constexpr double kCrossingClearanceM = 0.005;

// Bilinear grey level at (u, v); nothing off the image.
std::optional<double> grey_at(const cv::Mat& grey, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= grey.cols || v0 + 1 >= grey.rows) return std::nullopt;
  const double fu = u - u0, fv = v - v0;
  const auto* r0 = grey.ptr<std::uint8_t>(v0);
  const auto* r1 = grey.ptr<std::uint8_t>(v0 + 1);
  return (1 - fv) * ((1 - fu) * r0[u0] + fu * r0[u0 + 1]) +
         fv * ((1 - fu) * r1[u0] + fu * r1[u0 + 1]);
}

bool under_a_tag(const Vec3& p, const camera::BoardConfig& board, double clearance_m) {
  for (const auto& tag : board.tags) {
    const Vec3 local =
        tag.T_world_tag.inverse() * Vec3(p.x(), p.y(), tag.T_world_tag.translation().z());
    if (std::abs(local.x()) < clearance_m && std::abs(local.y()) < clearance_m) return true;
  }
  return false;
}

// The offset (px, along `normal`) of a thin dark line crossing the profile through `centre`, or
// nothing when the profile shows none: its darkest point inside the window, both sides brighter by
// a clear margin and about equal (a shadow's or a block's edge is a step, not a line).
std::optional<double> find_line(const cv::Mat& grey, const Eigen::Vector2d& centre,
                                const Eigen::Vector2d& normal, double search_px) {
  const int half = static_cast<int>(std::ceil((search_px + kSideToPx) / kProfileStepPx));
  std::array<double, 2 * 64 + 1> profile{};
  if (2 * half + 1 > static_cast<int>(profile.size())) return std::nullopt;
  for (int i = -half; i <= half; ++i) {
    const Eigen::Vector2d p = centre + (i * kProfileStepPx) * normal;
    const auto g = grey_at(grey, p.x(), p.y());
    if (!g) return std::nullopt;
    const int k = i + half;  // 0 at the profile's start
    profile[static_cast<std::size_t>(k)] = *g;
  }
  auto at = [&](int i) {
    const int k = i + half;
    return profile[static_cast<std::size_t>(k)];
  };
  const int search = static_cast<int>(std::floor(search_px / kProfileStepPx));
  int darkest = -search;
  for (int i = -search; i <= search; ++i) {
    if (at(i) < at(darkest)) darkest = i;
  }
  const int side_from = static_cast<int>(std::lround(kSideFromPx / kProfileStepPx));
  const int side_to = static_cast<int>(std::lround(kSideToPx / kProfileStepPx));
  double left = 0.0, right = 0.0;
  for (int i = side_from; i <= side_to; ++i) {
    left += at(darkest - i);
    right += at(darkest + i);
  }
  left /= side_to - side_from + 1;
  right /= side_to - side_from + 1;
  const double depth = std::min(left, right) - at(darkest);
  if (!(depth > std::max(5.0, 0.12 * std::max(left, right)))) return std::nullopt;
  if (std::abs(left - right) > 0.5 * depth) return std::nullopt;
  if (std::abs(darkest) > search - static_cast<int>(1.0 / kProfileStepPx)) return std::nullopt;
  const double background = 0.5 * (left + right);
  const int core = static_cast<int>(std::lround(kCoreHalfPx / kProfileStepPx));
  double weight = 0.0, moment = 0.0;
  for (int i = darkest - core; i <= darkest + core; ++i) {
    const double w = std::max(0.0, background - at(i));
    weight += w;
    moment += w * i * kProfileStepPx;
  }
  if (!(weight > 0.0)) return std::nullopt;
  return moment / weight;
}

}  // namespace

void BoardGridOptions::validate() const {
  auto fail = [](const std::string& field, double value, const std::string& limit) {
    throw ArmlabError("board grid option " + field + " = " + std::to_string(value) + ": " + limit);
  };
  if (!(pitch_m >= 0.0)) fail("pitch_m", pitch_m, "must be 0 (no grid) or more");
  if (!(sample_step_m > 0.0)) fail("sample_step_m", sample_step_m, "must be above 0");
  if (!(search_px >= 1.0 && search_px <= 12.0)) fail("search_px", search_px, "must be 1..12 px");
  if (!(tag_clearance_m >= 0.0)) fail("tag_clearance_m", tag_clearance_m, "must be 0 or more");
  if (!(edge_clearance_m >= 0.0)) fail("edge_clearance_m", edge_clearance_m, "must be 0 or more");
  if (min_points < 1) fail("min_points", min_points, "must be 1 or more");
}

std::vector<GridObservation> find_grid_points(const cv::Mat& grey, const camera::BoardConfig& board,
                                              const camera::Intrinsics& k,
                                              const Transform& T_world_camera,
                                              const BoardGridOptions& options, double search_px,
                                              const std::vector<Vec3>& anchors, double within_m) {
  std::vector<GridObservation> found;
  if (!(options.pitch_m > 0.0) || grey.empty()) return found;
  const double edge = options.edge_clearance_m;
  const double x_lo = board.x_min_m + edge, x_hi = board.x_max_m - edge;
  const double y_lo = board.y_min_m + edge, y_hi = board.y_max_m - edge;
  // Lines of one family at c = origin + n pitch inside [lo, hi]; samples along them are put
  // halfway between the crossing lines' spacing steps, so none sits on a crossing line.
  auto lines = [&](double origin, double lo, double hi) {
    std::vector<double> at;
    for (double c = origin + std::ceil((lo - origin) / options.pitch_m) * options.pitch_m; c <= hi;
         c += options.pitch_m) {
      at.push_back(c);
    }
    return at;
  };
  // Along a line of one family the other family's lines cross it; a sample on a crossing sees a
  // dark line all along its search, so samples that close to one are skipped.
  auto near_crossing = [&](double c, double origin) {
    return std::abs(std::remainder(c - origin, options.pitch_m)) < kCrossingClearanceM;
  };
  auto search_line = [&](const Vec3& a, const Vec3& direction, double length) {
    for (double s = 0.5 * options.sample_step_m; s < length; s += options.sample_step_m) {
      const Vec3 p = a + s * direction;
      const bool crossing = direction.x() != 0.0 ? near_crossing(p.x(), options.origin_x_m)
                                                 : near_crossing(p.y(), options.origin_y_m);
      if (crossing || under_a_tag(p, board, options.tag_clearance_m)) continue;
      bool near = false;
      for (const Vec3& a : anchors) near = near || (a - p).head<2>().norm() <= within_m;
      if (!near) continue;
      const auto px = world_to_pixel(p, k, T_world_camera);
      const auto px_next = world_to_pixel(p + 0.001 * direction, k, T_world_camera);
      if (!px || !px_next || !in_image(*px, k)) continue;
      const Eigen::Vector2d along = (*px_next - *px).normalized();
      const Eigen::Vector2d normal(-along.y(), along.x());
      const auto offset = find_line(grey, *px, normal, search_px);
      if (!offset) continue;
      const Eigen::Vector2d seen = *px + *offset * normal;
      found.push_back(GridObservation{p, p + 0.01 * direction, k.normalised(seen.x(), seen.y())});
    }
  };
  const double y_start =
      options.origin_y_m +
      std::floor((y_lo - options.origin_y_m) / options.pitch_m) * options.pitch_m;
  const double x_start =
      options.origin_x_m +
      std::floor((x_lo - options.origin_x_m) / options.pitch_m) * options.pitch_m;
  for (const double x : lines(options.origin_x_m, x_lo, x_hi))
    search_line(Vec3(x, y_start, 0.0), Vec3::UnitY(), y_hi - y_start);
  for (const double y : lines(options.origin_y_m, y_lo, y_hi))
    search_line(Vec3(x_start, y, 0.0), Vec3::UnitX(), x_hi - x_start);
  return found;
}

std::optional<double> grid_residual(const GridObservation& o, const Transform& T_camera_world) {
  const Vec3 a = T_camera_world * o.a_world;
  const Vec3 b = T_camera_world * o.b_world;
  if (!(a.z() > 0.0) || !(b.z() > 0.0)) return std::nullopt;
  const Vec3 line =
      Vec3(a.x() / a.z(), a.y() / a.z(), 1.0).cross(Vec3(b.x() / b.z(), b.y() / b.z(), 1.0));
  const double norm = line.head<2>().norm();
  if (!(norm > 0.0)) return std::nullopt;
  return line.dot(Vec3(o.seen_normalised.x(), o.seen_normalised.y(), 1.0)) / norm;
}

}  // namespace armlab::vision
