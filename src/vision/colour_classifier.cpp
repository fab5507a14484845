#include "armlab/vision/colour_classifier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armlab/core/errors.hpp"

namespace armlab::vision {
namespace {

// Lightness separates what chromaticity alone cannot (yellow from a pale orange); it weighs less
// because shade on a top face (the arm's shadow) changes it without changing the paint.
constexpr double kLightnessWeight = 0.1;
constexpr double kFloor = 1e-4;

}  // namespace

std::vector<ColourClass> default_colour_classes() {
  // `armlabd eval vision --scenes 40 --seed 5000 --fit-colours`.
  return {
      {"red", {0.9834, 0.0029, 0.0012}},    {"orange", {1.4112, 0.2583, 0.0010}},
      {"yellow", {1.4285, 1.1254, 0.0012}}, {"green", {0.0109, 0.5267, 0.0380}},
      {"blue", {0.0017, 0.0635, 0.9128}},   {"violet", {0.2032, 0.0204, 0.6417}},
  };
}

std::array<double, 3> ColourClassifier::feature(const LinearColour& c) {
  // Chromaticity, not log ratios: a channel the camera's black clamp crushed to nothing (the green
  // of a red block in dim light) would make a log ratio anything; its share of the sum is simply 0.
  const double r = std::max(c[0], 0.0);
  const double g = std::max(c[1], 0.0);
  const double b = std::max(c[2], 0.0);
  const double sum = std::max(r + g + b, kFloor);
  return {r / sum, g / sum, kLightnessWeight * std::log(sum)};
}

ColourClassifier::ColourClassifier(std::vector<ColourClass> classes)
    : classes_(std::move(classes)) {
  if (classes_.empty()) throw ArmlabError("vision: the colour classifier needs at least one class");
  for (const auto& c : classes_) {
    for (double v : c.relative_to_board) {
      if (!(v > 0.0)) {
        throw ArmlabError("vision: colour class " + c.name +
                          " has a reference that is not positive (each of r, g, b relative to "
                          "the board must be > 0)");
      }
    }
    centres_.push_back(feature(c.relative_to_board));
  }
}

ColourMatch ColourClassifier::classify(const LinearColour& relative) const {
  const auto f = feature(relative);
  double best = std::numeric_limits<double>::infinity();
  double second = best;
  int index = -1;
  for (std::size_t i = 0; i < centres_.size(); ++i) {
    const auto& c = centres_[i];
    const double d = std::hypot(f[0] - c[0], f[1] - c[1], f[2] - c[2]);
    if (d < best) {
      second = best;
      best = d;
      index = static_cast<int>(i);
    } else if (d < second) {
      second = d;
    }
  }
  return {index, best, std::isfinite(second) ? second - best : best};
}

double srgb_to_linear(std::uint8_t value) {
  static const std::array<double, 256> table = [] {
    std::array<double, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double s = i / 255.0;
      t[i] = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
    }
    return t;
  }();
  return table[value];
}

}  // namespace armlab::vision
