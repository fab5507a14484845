#include "armlab/sim_camera/board_scene.hpp"

#include "armlab/world/palette.hpp"

namespace armlab::sim {
namespace {

// The tag printed on a sheet: 3 cells (15 mm) of white paper around the 45 mm tag.
constexpr int kPaperMarginCells = 3;
constexpr double kRaisedTagM = 0.001;  // a tag centre this far above the board stands on a post
constexpr double kPostHalfWidthM = 0.02;
constexpr double kBoardThicknessM = 0.012;  // its edges show in perspective near the image rim
// facts/armlab.md: lines every 50 mm, through x = 0 and offset 25 mm from the origin in y.
constexpr double kGridPitchM = 0.05;
constexpr double kGridLineWidthM = 0.002;
constexpr double kGridLineYM = 0.025;

}  // namespace

void add_board(RenderScene& scene, const camera::BoardConfig& board, const TagFamily& family) {
  RenderPrimitive slab;
  slab.shape = RenderShape::kBox;
  const Vec3 centre(0.5 * (board.x_min_m + board.x_max_m), 0.5 * (board.y_min_m + board.y_max_m),
                    -0.5 * kBoardThicknessM);
  slab.T_world_geom = translation(centre);
  slab.half_size_m = Vec3(0.5 * (board.x_max_m - board.x_min_m),
                          0.5 * (board.y_max_m - board.y_min_m), 0.5 * kBoardThicknessM);
  slab.albedo = kBoardAlbedo;
  slab.casts_shadow = false;  // nothing lies under it
  slab.grid.pitch_m = kGridPitchM;
  slab.grid.line_width_m = kGridLineWidthM;
  slab.grid.origin_x_m = -centre.x();
  slab.grid.origin_y_m = kGridLineYM - centre.y();
  slab.grid.line_albedo = kBoardLineAlbedo;
  scene.primitives.push_back(slab);

  for (const camera::TagConfig& tag : board.tags) {
    scene.textures.push_back(family.texture(tag.id, kPaperMarginCells));
    const double cell_m = tag.size_m / family.width_at_border();
    const double half_m = 0.5 * cell_m * (family.total_width() + 2 * kPaperMarginCells);
    const double height_m = tag.T_world_tag.translation().z();
    if (height_m > kRaisedTagM) {
      RenderPrimitive post;
      post.shape = RenderShape::kBox;
      post.T_world_geom = tag.T_world_tag * translation(Vec3(0.0, 0.0, -0.5 * height_m));
      post.half_size_m = Vec3(kPostHalfWidthM, kPostHalfWidthM, 0.5 * height_m);
      post.albedo = kPostAlbedo;
      scene.primitives.push_back(post);
    }
    RenderPrimitive p;
    p.shape = RenderShape::kPlane;
    p.T_world_geom = tag.T_world_tag;
    p.half_size_m = Vec3(half_m, half_m, 0.0);
    p.albedo = kPaperAlbedo;
    p.texture_id = static_cast<int>(scene.textures.size() - 1);
    p.decal = true;
    scene.primitives.push_back(p);
  }
}

}  // namespace armlab::sim
