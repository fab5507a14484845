#pragma once
// Which block to take for a colour no block reads as, when a step wants one of each. Shade turns
// violet to blue and orange to red (facts/armlab.md): a rainbow's six blocks may read as two
// "blue" and no violet. Of the colours read more often than the step wants, the block whose
// colour lies nearest the missing one (against its own reading) is taken for it, and only while
// that gap is under 0.8 of the distance between the two colours' centres, so a block plainly of
// its colour is never taken for another and a colour that is simply absent stays absent.
//
// Distances are in the colour classifier's feature space (vision::ColourClassifier::feature).

#include <array>
#include <cstddef>
#include <map>
#include <optional>
#include <vector>

#include "armlab/planner/task_file.hpp"

namespace armlab::planner {

using ColourFeature = std::array<double, 3>;

struct ColourReading {
  std::size_t index = 0;                 // the caller's (the tracker's)
  std::optional<Colour> colour;          // as read
  std::optional<ColourFeature> feature;  // what it was read from (none: not known)
};

// Each colour's centre, by Colour (none: the classifier has no such class).
using ColourCentres = std::array<std::optional<ColourFeature>, kNumColours>;

// The blocks to take for colours of `wanted` that none of `blocks` reads as: index to colour.
std::map<std::size_t, Colour> guess_missing_colours(const std::vector<ColourReading>& blocks,
                                                    const std::vector<Colour>& wanted,
                                                    const ColourCentres& centres);

}  // namespace armlab::planner
