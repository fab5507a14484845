#pragma once
// The reflectances (linear RGB albedo) the simulated camera uses for the lab's things: the six
// block colours (blocks.hpp's BlockColour), the board and the tag paper. The MuJoCo world's geom
// colours come from here too, so there is one palette. Orange sits close to red and violet close
// to blue, as on the real blocks: under a dim warm light orange drifts towards red.

#include <array>

#include "armlab/world/blocks.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim {

inline constexpr std::array<BlockColour, kNumBlockColours> kRainbow = {
    BlockColour::kRed,   BlockColour::kOrange, BlockColour::kYellow,
    BlockColour::kGreen, BlockColour::kBlue,   BlockColour::kViolet};

// Painted wood, linear reflectance.
constexpr LinearRgb block_albedo(BlockColour colour) {
  switch (colour) {
    case BlockColour::kRed:
      return {0.55f, 0.035f, 0.03f};
    case BlockColour::kOrange:
      return {0.80f, 0.17f, 0.02f};
    case BlockColour::kYellow:
      return {0.80f, 0.60f, 0.03f};
    case BlockColour::kGreen:
      return {0.04f, 0.30f, 0.07f};
    case BlockColour::kBlue:
      return {0.025f, 0.08f, 0.45f};
    case BlockColour::kViolet:
      return {0.14f, 0.05f, 0.33f};
  }
  return {0.5f, 0.5f, 0.5f};
}

inline constexpr LinearRgb kBoardAlbedo{0.55f, 0.53f, 0.48f};  // light grey-beige board
inline constexpr LinearRgb kPaperAlbedo{0.85f, 0.85f, 0.85f};  // tag paper (white texels)
inline constexpr LinearRgb kPostAlbedo{0.30f, 0.30f, 0.30f};   // posts under raised tags

}  // namespace armlab::sim
