#include "armlab/vision/colour_classifier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armlab/core/errors.hpp"

namespace armlab::vision {
namespace {

// Lightness separates what chromaticity alone cannot (yellow from a pale orange, orange from red);
// it weighs less because shade on a top face (the arm's shadow) changes it without changing the
// paint.
constexpr double kLightnessWeight = 0.2;
constexpr double kFloor = 1e-4;
// Shares of the channels' powers, not of the channels: under warm light the board has little blue,
// so a violet's blue over the board's is 3-30 times its centre's and swamped its red share (violet
// read blue; orange's green likewise). Tuned on seeds 20000-20999 (0.5 amplified red's noise in
// green: red read orange).
constexpr double kPower = 0.7;

}  // namespace

std::vector<ColourClass> default_colour_classes() {
  // `armlabd eval vision --scenes 80 --seed 5000 --fit-colours` on the simulated camera (the
  // board's grey, painted-block hues, dim to bright, 2700 to 6500 K).
  return {
      {"red", {3.8702, 0.0171, 0.0193}},    {"orange", {5.5288, 0.5321, 0.0119}},
      {"yellow", {5.8885, 4.0920, 0.0352}}, {"green", {0.0581, 1.6455, 0.1410}},
      {"blue", {0.0238, 0.2859, 3.2317}},   {"violet", {0.6020, 0.1003, 2.3506}},
  };
}

std::array<double, 3> ColourClassifier::feature(const LinearColour& c) {
  // Chromaticity, not log ratios: a channel the camera's black clamp crushed to nothing (the green
  // of a red block in dim light) would make a log ratio anything; its share of the sum is simply 0.
  // A highlight adds the light's own colour, about equally to every channel once the board's
  // colour is divided out; every block paint has one channel near zero, so the smallest channel
  // is the highlight's share and comes off first (the dichromatic model, for saturated paints).
  const double white = std::max(0.0, std::min({c[0], c[1], c[2]}));
  const double r = std::max(c[0] - white, 0.0);
  const double g = std::max(c[1] - white, 0.0);
  const double b = std::max(c[2] - white, 0.0);
  const double sum = std::max(r + g + b, kFloor);
  const double rs = std::pow(r, kPower), gs = std::pow(g, kPower), bs = std::pow(b, kPower);
  const double ssum = std::max(rs + gs + bs, kFloor);
  return {rs / ssum, gs / ssum, kLightnessWeight * std::log(sum)};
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
