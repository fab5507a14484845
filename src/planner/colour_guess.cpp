#include "armlab/planner/colour_guess.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::planner {
namespace {

// Under this share of the two centres' distance a block may be taken for the missing colour.
constexpr double kNearerShare = 0.8;

double distance(const ColourFeature& a, const ColourFeature& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

}  // namespace

std::map<std::size_t, Colour> guess_missing_colours(const std::vector<ColourReading>& blocks,
                                                    const std::vector<Colour>& wanted,
                                                    const ColourCentres& centres) {
  std::map<std::size_t, Colour> guessed;
  const auto colour_of = [&](const ColourReading& b) -> std::optional<Colour> {
    if (const auto g = guessed.find(b.index); g != guessed.end()) return g->second;
    return b.colour;
  };
  const auto count = [&](Colour c) {
    return std::count_if(blocks.begin(), blocks.end(),
                         [&](const ColourReading& b) { return colour_of(b) == c; });
  };
  const auto centre = [&](Colour c) { return centres[static_cast<std::size_t>(c)]; };
  for (const Colour missing : wanted) {
    if (count(missing) > 0 || !centre(missing)) continue;
    const ColourReading* best = nullptr;
    double best_gap = 0.0;
    for (const ColourReading& b : blocks) {
      const auto own = colour_of(b);
      if (!own || !b.feature || !centre(*own)) continue;
      // Only a colour read more often than the step wants it (and than once) gives one up.
      const auto wants = std::count(wanted.begin(), wanted.end(), *own);
      if (count(*own) <= std::max<std::ptrdiff_t>(1, wants)) continue;
      const double gap =
          distance(*b.feature, *centre(missing)) - distance(*b.feature, *centre(*own));
      if (gap < kNearerShare * distance(*centre(*own), *centre(missing)) &&
          (best == nullptr || gap < best_gap)) {
        best = &b;
        best_gap = gap;
      }
    }
    if (best != nullptr) guessed[best->index] = missing;
  }
  return guessed;
}

}  // namespace armlab::planner
