#include "armlab/world/blocks.hpp"

#include <array>
#include <cmath>

namespace armlab::sim {
namespace {
constexpr std::array<std::string_view, kNumBlockColours> kColourNames = {
    "red", "orange", "yellow", "green", "blue", "violet"};
}  // namespace

std::string_view colour_name(BlockColour colour) {
  return kColourNames[static_cast<int>(colour)];
}

std::string_view size_name(BlockSize size) {
  return size == BlockSize::kLarge ? "large" : "small";
}

std::optional<BlockColour> colour_from_name(std::string_view name) {
  if (name == "purple") return BlockColour::kViolet;
  for (int i = 0; i < kNumBlockColours; ++i) {
    if (kColourNames[i] == name) return static_cast<BlockColour>(i);
  }
  return std::nullopt;
}

std::optional<BlockSize> size_from_name(std::string_view name) {
  if (name == "large") return BlockSize::kLarge;
  if (name == "small") return BlockSize::kSmall;
  return std::nullopt;
}

std::string_view shape_name(DistractorShape shape) {
  return shape == DistractorShape::kArch ? "arch" : "cylinder";
}

std::optional<DistractorShape> shape_from_name(std::string_view name) {
  if (name == "cylinder") return DistractorShape::kCylinder;
  if (name == "arch") return DistractorShape::kArch;
  return std::nullopt;
}

double footprint_radius_m(DistractorShape shape) {
  if (shape == DistractorShape::kCylinder) return kCylinderRadius_m;
  return 0.5 * std::hypot(kArchLength_m, kArchDepth_m);
}

}  // namespace armlab::sim
