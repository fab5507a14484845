#pragma once
// The reflectances (linear RGB albedo) the simulated camera uses for the lab's things: the six
// block colours (blocks.hpp's BlockColour), the board, its lines and the tag paper. The MuJoCo
// world's geom colours come from here too, so there is one palette. Orange sits close to red and
// violet close to blue, as on the real blocks: under a dim warm light orange drifts towards red.

#include <array>

#include "armlab/world/blocks.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim {

inline constexpr std::array<BlockColour, kNumBlockColours> kRainbow = {
    BlockColour::kRed,   BlockColour::kOrange, BlockColour::kYellow,
    BlockColour::kGreen, BlockColour::kBlue,   BlockColour::kViolet};

// Painted wood, linear reflectance: the sRGB colour a photo of the blocks under neutral light
// shows, decoded to linear (red 196,32,38 hue 358; orange 228,92,28 hue 19; yellow 236,196,40;
// green 46,136,66; blue 28,72,164 hue 221; violet 92,56,142 hue 265). Red and orange are 21 deg
// of hue apart and violet is a dark, greyish blue: the pairs the lab's students confused.
constexpr LinearRgb block_albedo(BlockColour colour) {
  switch (colour) {
    case BlockColour::kRed:
      return {0.552f, 0.0144f, 0.0194f};
    case BlockColour::kOrange:
      return {0.776f, 0.107f, 0.0116f};
    case BlockColour::kYellow:
      return {0.839f, 0.552f, 0.0212f};
    case BlockColour::kGreen:
      return {0.0273f, 0.246f, 0.0545f};
    case BlockColour::kBlue:
      return {0.0116f, 0.0648f, 0.371f};
    case BlockColour::kViolet:
      return {0.107f, 0.0395f, 0.271f};
  }
  return {0.5f, 0.5f, 0.5f};
}

// The lab's board: mid-grey paint (sRGB about 118 in a well-lit frame) with black lines.
inline constexpr LinearRgb kBoardAlbedo{0.181f, 0.181f, 0.175f};
inline constexpr LinearRgb kBoardLineAlbedo{0.013f, 0.013f, 0.013f};  // black marker lines
inline constexpr LinearRgb kPaperAlbedo{0.85f, 0.85f, 0.85f};         // tag paper (white texels)
inline constexpr LinearRgb kPostAlbedo{0.30f, 0.30f, 0.30f};          // posts under raised tags
inline constexpr float kPaintSpecular = 0.05f;  // the highlight share of painted wood and plastic

}  // namespace armlab::sim
