#pragma once
// Puts the board of config/board.yaml into a render scene: the board as a 12 mm grey slab with its
// top at z = 0 and the lab's black grid lines (every 50 mm, offset 25 mm in y), and each AprilTag
// as a printed decal (its 5-cell border square of the configured size, the data ring and three
// cells of white paper around it). A tag configured above the board stands on a grey post.
// Set-up only (allocates textures); throws ArmlabError when a tag id is not in the family.

#include "armlab/camera/board.hpp"
#include "armlab/sim_camera/apriltag_texture.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim {

// Appends the board and tag primitives (and the tag textures) to `scene`.
void add_board(RenderScene& scene, const camera::BoardConfig& board, const TagFamily& family);

}  // namespace armlab::sim
