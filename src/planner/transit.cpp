#include "armlab/planner/transit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armlab/core/units.hpp"
#include "armlab/planner/grasp_choice.hpp"

namespace armlab::planner {
namespace {

// Points along the arc: a few per centimetre of a long swing, enough that no block's footprint
// falls between two of them.
constexpr int kSamples = 64;

}  // namespace

std::optional<double> transit_height(const Vec3& from_m, const Vec3& to_m,
                                     std::span<const BlockPose> around, const TransitSpec& spec) {
  const Eigen::Vector2d base = spec.base_m.head<2>();
  const Eigen::Vector2d a = from_m.head<2>() - base;
  const Eigen::Vector2d b = to_m.head<2>() - base;
  const double angle_a = std::atan2(a.y(), a.x());
  const double sweep = wrap_angle(std::atan2(b.y(), b.x()) - angle_a);
  double needed = -std::numeric_limits<double>::infinity();
  bool struck = false;
  for (const BlockPose& block : around) {
    // The blocks under either end (the stack the move leaves or goes onto) are cleared by the
    // straight lift off them and the straight descent onto them.
    if (distance_to_footprint(from_m.head<2>(), block) == 0.0 ||
        distance_to_footprint(to_m.head<2>(), block) == 0.0)
      continue;
    const double over =
        block.centre_m.z() + block.side_m / 2 + spec.clearance_m + spec.hang_below_m;
    for (int i = 0; i <= kSamples; ++i) {
      const double s = static_cast<double>(i) / kSamples;
      const double radius = a.norm() + s * (b.norm() - a.norm());
      const double angle = angle_a + s * sweep;
      const Eigen::Vector2d at = base + radius * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      if (distance_to_footprint(at, block) > spec.reach_m + spec.margin_m) continue;
      needed = std::max(needed, over);
      struck = struck || from_m.z() + s * (to_m.z() - from_m.z()) < over;
    }
  }
  if (!struck) return std::nullopt;
  return std::max({needed, from_m.z(), to_m.z()});
}

}  // namespace armlab::planner
