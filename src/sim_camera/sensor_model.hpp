#pragma once
// Internal to the camera renderer: the pieces of the sensor model that are plain functions —
// colour temperature to RGB, the sRGB encoding and counter-based noise (a hash of seed, frame and
// pixel, so a frame's noise does not depend on what was rendered before it).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "armlab/world/render_scene.hpp"

namespace armlab::sim::detail {

// The colour of a black body at `kelvin` seen through R, G, B channels (Planck's law sampled at
// 610, 550 and 465 nm), scaled so green is 1.
LinearRgb black_body_rgb(double kelvin);

// splitmix64's finaliser: a well-mixed 64-bit hash.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Standard normal quantiles at (k + 0.5) / 1024, k = 0..1023: indexed by 10 random bits they give
// a Gaussian number (mean 0, standard deviation 1 to within 0.5 %, tails cut at 3.3) for one table
// lookup.
class NormalQuantiles {
 public:
  static constexpr int kBits = 10;
  static constexpr std::uint32_t kMask = (1u << kBits) - 1;
  NormalQuantiles();
  float operator()(std::uint64_t bits) const { return table_[bits & kMask]; }

 private:
  std::array<float, 1u << kBits> table_{};
};

// A uniform number in [0, 1) from 64 random bits.
inline float uniform_from_bits(std::uint64_t bits) {
  return static_cast<float>(bits >> 40) * (1.0f / 16777216.0f);
}

// The D435's stereo depth: depth is f B / disparity, and the disparity comes in steps of 1/32 px
// (the D4 processor's sub-pixel resolution), so the depth step grows with the square of the
// distance: 0.4 mm at 0.5 m, 1.6 mm at 1 m, 6.5 mm at 2 m. f is the depth imager's focal length
// at 640x480 (about 385 px for its 87 deg field of view), B the 50 mm baseline.
inline constexpr double kStereoFocalPx = 385.0;
inline constexpr double kStereoBaselineM = 0.050;
inline constexpr double kDisparitySteps = 32.0;  // per pixel of disparity

// A depth rounded to the nearest one the disparity steps allow (a table).
class StereoQuantiser {
 public:
  static constexpr int kMaxSteps = 8192;  // down to 7.5 cm
  StereoQuantiser();
  // From the inverse of the depth (1/m), so no division is needed.
  float from_inverse(float inverse_depth) const {
    // Clamped as a float (min and max, no branches): the same step as clamping the integer.
    const float steps =
        std::min(std::max(1.0f, kFB * inverse_depth + 0.5f), static_cast<float>(kMaxSteps - 1));
    return inverse_depth > 0.0f ? depth_[static_cast<int>(steps)] : 0.0f;
  }

 private:
  static constexpr float kFB =
      static_cast<float>(kStereoFocalPx * kStereoBaselineM * kDisparitySteps);
  std::array<float, kMaxSteps> depth_{};
};

// Share of the pixels beside a depth step (that keep a return) reading a depth between the two
// sides: the stereo matcher's window straddles the edge ("flying pixels").
inline constexpr float kFlyingPixelFraction = 0.35f;

// Linear [0, 1] to 8-bit sRGB through a table, after the black clamp: (linear - black) / (1 -
// black).
class SrgbEncoder {
 public:
  static constexpr int kSize = 4096;
  explicit SrgbEncoder(double black_level = 0.0);
  // Branch-free (min and max instructions): a row of pixels encodes without mispredictions. NaN
  // maps to 0.
  std::uint8_t operator()(float linear) const {
    const float x = linear * (kSize - 1) + 0.5f;
    const float clamped = std::min(std::max(0.0f, x), static_cast<float>(kSize - 1));
    return table_[static_cast<int>(clamped)];
  }

 private:
  std::array<std::uint8_t, kSize> table_{};
};

}  // namespace armlab::sim::detail
