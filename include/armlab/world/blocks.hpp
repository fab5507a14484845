#pragma once
// The wooden blocks of the workcell (facts/armlab.md): cubes of two sizes in six colours. Block
// poses are in the world frame (the board surface, z up); a block's frame is at its centre with
// its axes along its edges.

#include <optional>
#include <string_view>

#include "armlab/core/frames.hpp"

namespace armlab::sim {

// Rainbow order: the order line 'em up and stack 'em high score against.
enum class BlockColour { kRed, kOrange, kYellow, kGreen, kBlue, kViolet };
inline constexpr int kNumBlockColours = 6;

enum class BlockSize { kLarge, kSmall };

inline constexpr double kLargeBlockSide_m = 0.038;
inline constexpr double kSmallBlockSide_m = 0.025;
inline constexpr double kLargeBlockMass_kg = 0.039;

constexpr double block_side_m(BlockSize size) {
  return size == BlockSize::kLarge ? kLargeBlockSide_m : kSmallBlockSide_m;
}
// Same wood for both sizes: the small block's mass scales with its volume.
constexpr double block_mass_kg(BlockSize size) {
  const double ratio = block_side_m(size) / kLargeBlockSide_m;
  return kLargeBlockMass_kg * ratio * ratio * ratio;
}

std::string_view colour_name(BlockColour colour);                    // "red" ... "violet"
std::string_view size_name(BlockSize size);                          // "large", "small"
std::optional<BlockColour> colour_from_name(std::string_view name);  // "purple" is violet too
std::optional<BlockSize> size_from_name(std::string_view name);

// One block: what it is and where it is (a scene's start pose, or the ground truth after a run).
struct BlockState {
  BlockColour colour = BlockColour::kRed;
  BlockSize size = BlockSize::kLarge;
  Transform T_world_block = Transform::Identity();
};

// Level 3's distractors: wooden shapes in the block colours that are not blocks and must not be
// picked as blocks. Same wood as the blocks. A cylinder stands on its base (radius 19 mm, 38 mm
// tall, axis along the object's z); an arch is 76 mm long (x), 38 mm deep (y) and 38 mm tall with
// a 38 mm wide, 19 mm high opening under it. The object's frame is at its centre.
enum class DistractorShape { kCylinder, kArch };

inline constexpr double kDistractorHeight_m = 0.038;
inline constexpr double kCylinderRadius_m = 0.019;
inline constexpr double kArchLength_m = 0.076;
inline constexpr double kArchDepth_m = 0.038;
inline constexpr double kArchOpeningWidth_m = 0.038;
inline constexpr double kArchOpeningHeight_m = 0.019;

std::string_view shape_name(DistractorShape shape);  // "cylinder", "arch"
std::optional<DistractorShape> shape_from_name(std::string_view name);
// Half the diagonal of its footprint: the circle it needs on the board.
double footprint_radius_m(DistractorShape shape);

struct DistractorState {
  DistractorShape shape = DistractorShape::kCylinder;
  BlockColour colour = BlockColour::kRed;
  Transform T_world_object = Transform::Identity();
};

}  // namespace armlab::sim
