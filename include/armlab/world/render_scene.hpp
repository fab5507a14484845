#pragma once
// What the simulated camera draws: a plain list of primitives (boxes, planes, cylinders, spheres,
// capsules), the textures some of them carry (AprilTags), printed grids (the board's lines), the
// lights (each casts shadows) and the depth sensor's per-scene error. The
// MuJoCo world fills it from its geoms each frame; the board scene adds the board and its tags;
// camera_renderer.hpp turns it into a colour + aligned depth frame.
//
// Frames and units: every pose is T_world_geom (geom frame to world, metres); sizes are half
// sizes in metres in the geom frame, following MuJoCo's geom size convention. Colours are linear
// reflectances in [0, 1] (not sRGB). Plain values; filling a scene allocates only when a vector
// grows, so a scene reused frame after frame (clear() keeps capacity and the textures, which are
// set up once) does not allocate.

#include <cstdint>
#include <vector>

#include "armlab/core/frames.hpp"

namespace armlab::sim {

// Linear RGB reflectance (albedo) or light colour, each channel in [0, 1].
struct LinearRgb {
  float r = 0.0f;
  float g = 0.0f;
  float b = 0.0f;
};

enum class RenderShape : std::uint8_t {
  kBox,       // half_size_m = (hx, hy, hz)
  kPlane,     // half_size_m = (hx, hy, -): the rectangle |x| <= hx, |y| <= hy, z = 0, seen from +z
              // only
  kCylinder,  // half_size_m = (radius, half_length, -), axis along geom z
  kSphere,    // half_size_m = (radius, -, -)
  kCapsule,   // half_size_m = (radius, half_length of the cylinder part, -), axis along geom z
};

inline constexpr int kNoTexture = -1;

// Lines printed on a primitive's textured face (a plane, or a box's +z face): one family along geom
// x and one along geom y, `pitch_m` apart, each `line_width_m` wide, one crossing at `origin_m`
// (geom x, y). Drawn with their exact coverage of each pixel (no aliasing). pitch_m = 0: none.
struct RenderGrid {
  double pitch_m = 0.0;
  double line_width_m = 0.0015;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  LinearRgb line_albedo{0.013f, 0.013f, 0.013f};
};

struct RenderPrimitive {
  RenderShape shape = RenderShape::kBox;
  Transform T_world_geom = Transform::Identity();
  Vec3 half_size_m = Vec3::Zero();
  LinearRgb albedo{0.5f, 0.5f, 0.5f};
  // Index into RenderScene::textures, or kNoTexture. A texture covers a plane's rectangle or a
  // box's +z face: texture column 0 at the face's -x edge, row 0 at its +y edge (so a face seen
  // from above with +y up shows the texture as an image). Texels multiply the albedo.
  int texture_id = kNoTexture;
  // A decal (a printed tag lying on the board) is drawn over a coplanar surface instead of
  // fighting it for the z-buffer; it is treated as 2 um nearer than it is. Decals and planes
  // receive shadows but cast none.
  bool decal = false;
  // Whether it is drawn into the lamps' shadow maps. Off for what nothing stands below (the board
  // slab), which would only cost time.
  bool casts_shadow = true;
  RenderGrid grid;
  // Blinn-Phong highlight: the share of the light reflected as a highlight (painted wood ~0.05,
  // 0 = matte) and how tight it is (the exponent of n.h).
  float specular = 0.0f;
  int shininess = 32;
};

// A grey-level texture: a grid of texels, row-major, 0 = black, 255 = the albedo itself. Texels are
// square areas with sharp edges (tag cells), filtered by area when drawn.
struct RenderTexture {
  int width_texels = 0;
  int height_texels = 0;
  std::vector<std::uint8_t> texels;  // width_texels * height_texels values
};

// A directional light (a distant lamp). Lambert shading: irradiance intensity * max(0, n . -dir),
// where nothing stands between the surface and the lamp (shadows from every non-plane primitive).
struct RenderLight {
  Vec3 direction_world = -Vec3::UnitZ();  // the direction the light travels (unit vector)
  double intensity = 0.8;                 // 1.0: a bright lab; 0.2: dim
  double colour_temperature_k = 5000.0;   // 2700 K warm bulb .. 6500 K daylight
};

// How the depth sensor's reading departs from the truth in one scene, on top of its noise: a plane
// z' = z + offset_m + z (tan(tilt_x_rad) x_n + tan(tilt_y_rad) y_n) over the image, x_n and y_n the
// pixel's normalised coordinates (the "tens of mm" across the board labs measured before fitting a
// plane). Zero when the renderer's sensor noise is off.
struct RenderDepthError {
  double offset_m = 0.0;
  double tilt_x_rad = 0.0;  // the error grows to the right of the image (camera x)
  double tilt_y_rad = 0.0;  // the error grows down the image (camera y)
};

inline constexpr int kMaxRenderLights = 4;

struct RenderScene {
  std::vector<RenderPrimitive> primitives;
  std::vector<RenderTexture> textures;
  std::vector<RenderLight> lights;  // at most kMaxRenderLights are drawn
  // Light from every direction (walls, ceiling), independent of the surface normal.
  double ambient_intensity = 0.25;
  double ambient_colour_temperature_k = 5000.0;
  // Where nothing is drawn: the colour seen (linear) and no depth.
  LinearRgb background{0.02f, 0.02f, 0.02f};
  RenderDepthError depth_error;

  void clear() {
    primitives.clear();
    lights.clear();
  }
};

}  // namespace armlab::sim
