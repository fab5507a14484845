#pragma once
// Scenes and camera poses shared by the camera renderer's tests and benchmark.

#include "armlab/camera/board.hpp"
#include "armlab/camera/camera_config.hpp"
#include "armlab/core/units.hpp"
#include "armlab/sim_camera/board_scene.hpp"
#include "armlab/world/palette.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim::testing {

// The lab's camera mount (facts/armlab.md): t = (8.8, 150.4, 1001) mm, looking down (180 deg
// about x) with about 5.5 deg of tilt, plus a little yaw.
inline Transform lab_camera_pose(double tilt_deg = 5.5, double yaw_deg = 1.0,
                                 double height_m = 1.001) {
  return make_transform(rotation_rpy(0.0, 0.0, deg_to_rad(yaw_deg)) *
                            rotation_rpy(kPi + deg_to_rad(tilt_deg), 0.0, 0.0),
                        Vec3(0.0088, 0.1504, height_m));
}

// A well-lit lab: a ceiling lamp slightly off vertical and ambient light, both at 5000 K.
inline void add_lab_lighting(RenderScene& scene, double intensity = 0.8, double kelvin = 5000.0) {
  scene.lights.push_back(RenderLight{Vec3(0.2, 0.3, -1.0).normalized(), intensity, kelvin});
  scene.ambient_intensity = 0.3 * intensity / 0.8;
  scene.ambient_colour_temperature_k = kelvin;
}

inline RenderPrimitive block(BlockColour colour, double size_m, const Vec3& centre_m,
                             double yaw_rad = 0.0) {
  RenderPrimitive p;
  p.shape = RenderShape::kBox;
  p.T_world_geom = make_transform(rotation_rpy(0.0, 0.0, yaw_rad), centre_m);
  p.half_size_m = Vec3::Constant(0.5 * size_m);
  p.albedo = block_albedo(colour);
  return p;
}

// The board with its tags and `blocks` blocks (at most 12) of alternating size and colour laid out
// in a grid in front of the arm, resting on the board.
inline RenderScene board_scene(const camera::BoardConfig& board, const TagFamily& family,
                               int blocks = 0) {
  RenderScene scene;
  add_board(scene, board, family);
  add_lab_lighting(scene);
  for (int i = 0; i < blocks; ++i) {
    const double size = (i % 2 == 0) ? 0.038 : 0.025;
    const int row = i / 4;  // four blocks a row
    const Vec3 centre(-0.15 + 0.1 * (i % 4), 0.05 + 0.08 * row, 0.5 * size);
    scene.primitives.push_back(block(kRainbow[i % 6], size, centre, 0.3 * i));
  }
  return scene;
}

}  // namespace armlab::sim::testing
