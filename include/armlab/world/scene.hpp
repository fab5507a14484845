#pragma once
// A simulated workcell scene: the blocks on the board (given one by one, or placed at random in a
// named region from a seed), the camera pose and lighting for the renderer, the hidden differences
// between the simulated arm and config/rx200.yaml, and the lab event the scene is for.
//
// Scene files live in config/sim/*.yaml and are read through armlab/core/config.hpp: every problem
// is reported as file:line:column with the key path. Lengths in m (or "38 mm"), angles in rad (or
// "90 deg"). Frames: world (the board surface, z up, see facts/armlab.md).
//
// Not realtime-safe: loading allocates and may throw ConfigError. Random placement is seeded and
// uses its own portable generator, so a scene and a seed give the same blocks everywhere.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armlab/core/config.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/world/blocks.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim {

// Differences between the simulated arm and its config, hidden from the code that drives it, so a
// real arm's accuracy problems can be reproduced. All zero (off) by default.
struct ArmDifferences {
  // Added to the length of the link that ends at joint i+1 (entry 4: wrist rotate axis to the
  // tool point). Entry 0 raises the shoulder, entries 1..3 lengthen the upper arm, forearm, wrist.
  std::array<double, kinematics::kNumJoints> link_length_offset_m{};
  // The true joint angle minus the angle the config believes (the servo zero is off by this).
  std::array<double, kinematics::kNumJoints> joint_zero_offset_rad{};
  // Total play between each servo shaft and its link.
  std::array<double, kinematics::kNumJoints> backlash_rad{};

  bool any() const;
};

// Light for the renderer (the physics does not use it), in render_scene.hpp's terms. A scene file
// gives each light, or the lab's one lamp by `brightness`, `colour_temperature`, `light_azimuth`
// and `light_elevation` (each a value or `{random: [lo, hi]}`, drawn from the scene's seed).
struct SceneLighting {
  std::vector<RenderLight> lights{RenderLight{}};
  double ambient_intensity = 0.25;
  double ambient_colour_temperature_k = 5000.0;
  // Scales every light and the ambient (the lamp's intensity and the room's): 0.35 a dim lab,
  // 1.4 a bright one. apply_to() applies it.
  double brightness = 1.0;

  // The lights and ambient as the renderer takes them (brightness applied).
  void apply_to(RenderScene& scene) const;
};

// One line for people: brightness, colour temperature, where the lamp is, the depth plane error.
std::string describe_appearance(const SceneLighting& lighting, const RenderDepthError& depth);

// Where random blocks go: an axis-aligned rectangle on the board.
struct SceneRegion {
  std::string name;
  double min_x_m = 0.0;
  double min_y_m = 0.0;
  double max_x_m = 0.0;
  double max_y_m = 0.0;
};

struct Scene {
  std::string name;
  std::string source;      // the file it came from
  std::string event;       // the lab event it sets up ("pick_n_stack", ...), empty for none
  int level = 1;           // the event's level it sets up (facts/armlab.md: 1 to 3)
  std::uint64_t seed = 0;  // the seed the random blocks were placed with
  std::vector<BlockState> blocks;
  std::vector<DistractorState> distractors;  // level 3: shapes that are not blocks
  std::vector<SceneRegion> regions;
  // Camera optical frame (z forward, x right, y down in the image) in the world frame.
  Transform T_world_camera = Transform::Identity();
  SceneLighting lighting;
  // The depth camera's error plane in this scene (`camera: {depth_offset, depth_tilt}`).
  RenderDepthError depth_error;
  ArmDifferences arm_differences;
};

// Reads a scene file. `seed` overrides the file's seed (for N seeded runs of one scene).
// Diagnostics go to `diagnostics`; the caller decides when to throw (diagnostics.throw_if_any()).
// Random placement that cannot fit its blocks (region too small) is a diagnostic, not a loop.
Scene load_scene(const std::filesystem::path& path, std::optional<std::uint64_t> seed,
                 config::Diagnostics& diagnostics);
Scene parse_scene(const std::string& text, const std::string& name,
                  std::optional<std::uint64_t> seed, config::Diagnostics& diagnostics);

}  // namespace armlab::sim
