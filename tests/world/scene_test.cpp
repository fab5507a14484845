#include "armlab/world/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "support/property.hpp"

namespace armlab::sim {
namespace {

Scene parse(const std::string& text, std::optional<std::uint64_t> seed,
            std::vector<std::string>* errors) {
  config::Diagnostics diag;
  Scene scene = parse_scene(text, "scene.yaml", seed, diag);
  for (const auto& d : diag.items()) errors->push_back(d.str());
  return scene;
}

const char* const kRandom = R"(
name: random
seed: 3
regions:
  - {name: tag_box, min: [-250 mm, -25 mm], max: [250 mm, 275 mm]}
keep_out:
  - {centre: [0, 0], radius: 120 mm}
random_blocks:
  - region: tag_box
    count: [3, 6]
    sizes: [large, small]
)";

TEST(Scene, FixedBlocksAreReadWithUnitsAndRestOnTheBoardUnlessZIsGiven) {
  std::vector<std::string> errors;
  const Scene scene = parse(R"(
name: fixed
event: line_em_up
blocks:
  - {colour: red, size: large, position: [100 mm, 200 mm], yaw: 90 deg}
  - {colour: purple, size: small, position: [0.1, 0.2, 0.05]}
T_world_camera: {translation: [0, 150 mm, 1 m], rpy: [180 deg, 5 deg, 0]}
lighting: {lights: [{direction: [0, 0, -1], intensity: 0.3, colour_temperature_k: 2700}], ambient_intensity: 0.1}
arm_differences: {joint_zero_offsets: [0.5 deg, 0, 0, 0, 0], backlash: [0, 0.2 deg, 0, 0, 0]}
)",
                            std::nullopt, &errors);
  ASSERT_TRUE(errors.empty()) << errors.front();
  ASSERT_EQ(scene.blocks.size(), 2u);
  EXPECT_EQ(scene.event, "line_em_up");
  EXPECT_NEAR(scene.blocks[0].T_world_block.translation().z(), 0.019, 1e-12);
  EXPECT_NEAR(scene.blocks[0].T_world_block.translation().x(), 0.1, 1e-12);
  EXPECT_NEAR(scene.blocks[0].T_world_block.rotation()(1, 0), 1.0, 1e-12);
  EXPECT_EQ(scene.blocks[1].colour, BlockColour::kViolet);
  EXPECT_EQ(scene.blocks[1].size, BlockSize::kSmall);
  EXPECT_NEAR(scene.blocks[1].T_world_block.translation().z(), 0.05, 1e-12);
  EXPECT_NEAR(scene.T_world_camera.translation().z(), 1.0, 1e-12);
  EXPECT_NEAR(scene.T_world_camera.rotation()(2, 2), -std::cos(deg_to_rad(5)), 1e-9);
  ASSERT_EQ(scene.lighting.lights.size(), 1u);
  EXPECT_DOUBLE_EQ(scene.lighting.lights[0].colour_temperature_k, 2700.0);
  EXPECT_DOUBLE_EQ(scene.lighting.ambient_intensity, 0.1);
  EXPECT_NEAR(scene.arm_differences.joint_zero_offset_rad[0], deg_to_rad(0.5), 1e-12);
  EXPECT_TRUE(scene.arm_differences.any());
}

TEST(Scene, DistractorsStandOnTheBoardAndRandomBlocksKeepClearOfThem) {
  std::vector<std::string> errors;
  const Scene scene = parse(R"(
name: level3
regions:
  - name: strip
    min: [-0.1, 0.2]
    max: [0.1, 0.3]
distractors:
  - {shape: arch, colour: blue, position: [0, 0.25], yaw: 90 deg}
  - {shape: cylinder, colour: red, position: [0.05, 0.21]}
  - {shape: triangle, colour: red, position: [0, 0]}
random_blocks:
  - {region: strip, count: 2, sizes: [small]}
)",
                            4, &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("triangle"), std::string::npos) << errors[0];
  ASSERT_EQ(scene.distractors.size(), 3u);
  EXPECT_EQ(scene.distractors[0].shape, DistractorShape::kArch);
  EXPECT_NEAR(scene.distractors[0].T_world_object.translation().z(), kDistractorHeight_m / 2,
              1e-12);
  for (const auto& b : scene.blocks) {
    for (std::size_t k = 0; k < 2; ++k) {
      const auto& d = scene.distractors[k];
      const double apart =
          (b.T_world_block.translation() - d.T_world_object.translation()).head<2>().norm();
      EXPECT_GT(apart, footprint_radius_m(d.shape) + block_side_m(b.size) * std::sqrt(0.5));
    }
  }
}

TEST(Scene, DifferencesAreOffByDefault) {
  std::vector<std::string> errors;
  const Scene scene = parse("name: plain\n", std::nullopt, &errors);
  EXPECT_TRUE(errors.empty());
  EXPECT_FALSE(scene.arm_differences.any());
  EXPECT_TRUE(scene.blocks.empty());
}

TEST(Scene, RandomBlocksLandInsideTheirRegionApartAndClearOfTheKeepOut) {
  const auto seed0 = testing::property_seed();
  const auto count = testing::property_count(200);
  for (std::uint64_t k = 0; k < count; ++k) {
    std::vector<std::string> errors;
    const Scene scene = parse(kRandom, seed0 + k, &errors);
    ASSERT_TRUE(errors.empty()) << errors.front() << " seed " << seed0 + k;
    ASSERT_GE(scene.blocks.size(), 3u);
    ASSERT_LE(scene.blocks.size(), 6u);
    for (std::size_t i = 0; i < scene.blocks.size(); ++i) {
      const auto& b = scene.blocks[i];
      const Vec3 p = b.T_world_block.translation();
      const double h = block_side_m(b.size) / 2.0;
      EXPECT_NEAR(p.z(), h, 1e-12);
      for (double sx : {-h, h}) {
        for (double sy : {-h, h}) {
          const Vec3 c = b.T_world_block * Vec3(sx, sy, 0);
          EXPECT_GE(c.x(), -0.25);
          EXPECT_LE(c.x(), 0.25);
          EXPECT_GE(c.y(), -0.025);
          EXPECT_LE(c.y(), 0.275);
        }
      }
      EXPECT_GE(p.head<2>().norm(), 0.12) << "seed " << seed0 + k;
      for (std::size_t j = 0; j < i; ++j) {
        const auto& o = scene.blocks[j];
        const double apart = (p - o.T_world_block.translation()).head<2>().norm();
        EXPECT_GT(apart, (block_side_m(b.size) + block_side_m(o.size)) * std::sqrt(0.5))
            << "seed " << seed0 + k;
      }
    }
  }
}

TEST(Scene, TheSameSeedGivesTheSameBlocksAndAnotherSeedOthers) {
  std::vector<std::string> errors;
  const Scene a = parse(kRandom, 11, &errors);
  const Scene b = parse(kRandom, 11, &errors);
  const Scene c = parse(kRandom, 12, &errors);
  ASSERT_TRUE(errors.empty());
  ASSERT_EQ(a.blocks.size(), b.blocks.size());
  for (std::size_t i = 0; i < a.blocks.size(); ++i) {
    EXPECT_TRUE(a.blocks[i].T_world_block.matrix() == b.blocks[i].T_world_block.matrix());
    EXPECT_EQ(a.blocks[i].colour, b.blocks[i].colour);
  }
  EXPECT_EQ(a.seed, 11u);
  bool differs = a.blocks.size() != c.blocks.size();
  for (std::size_t i = 0; !differs && i < a.blocks.size(); ++i) {
    differs = !(a.blocks[i].T_world_block.matrix() == c.blocks[i].T_world_block.matrix());
  }
  EXPECT_TRUE(differs);
}

TEST(Scene, PreStackedBlocksSitCentredOnEachOtherLargeUnderSmall) {
  std::vector<std::string> errors;
  const Scene scene = parse(R"(
name: stacked
regions: [{name: all, min: [-0.4, 0.1], max: [0.4, 0.4]}]
random_blocks:
  - {region: all, count: 8, sizes: [large, small], stack_up_to: 4}
)",
                            5, &errors);
  ASSERT_TRUE(errors.empty()) << errors.front();
  ASSERT_EQ(scene.blocks.size(), 8u);
  int raised = 0;
  for (const auto& b : scene.blocks) {
    const Vec3 p = b.T_world_block.translation();
    const double h = block_side_m(b.size) / 2.0;
    if (p.z() - h < 1e-9) continue;
    ++raised;
    // Something of the right height is right under it.
    bool supported = false;
    for (const auto& o : scene.blocks) {
      const Vec3 q = o.T_world_block.translation();
      if ((p - q).head<2>().norm() < 1e-9 &&
          std::abs(q.z() + block_side_m(o.size) / 2 - (p.z() - h)) < 1e-9) {
        supported = true;
        EXPECT_FALSE(o.size == BlockSize::kSmall && b.size == BlockSize::kLarge);
      }
    }
    EXPECT_TRUE(supported);
  }
  EXPECT_GT(raised, 0);
}

TEST(Scene, MistakesAreReportedWithFileLineColumnAndSuggestions) {
  std::vector<std::string> errors;
  (void)parse(R"(
name: broken
regions:
  - {name: tag_box, min: [0, 0], max: [0.1, 0.1]}
blocks:
  - {colour: pink, size: large, position: [0, 0]}
random_blocks:
  - {region: tag_bx, count: 2}
  - {region: tag_box, count: 30}
colour: red
)",
              std::nullopt, &errors);
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_NE(errors[0].find("scene.yaml:6:"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("pink"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("did you mean 'tag_box'"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("could not place 30 blocks"), std::string::npos) << errors[2];
  EXPECT_NE(errors[3].find("colour"), std::string::npos) << errors[3];
}

TEST(Scene, TheSceneFilesInTheRepositoryLoad) {
  for (const char* name :
       {"pick_n_stack.yaml", "pick_n_sort.yaml", "line_em_up.yaml", "stack_em_high.yaml",
        "to_the_sky.yaml", "accuracy.yaml", "pick_n_sort_level3.yaml"}) {
    config::Diagnostics diag;
    const Scene scene =
        load_scene(testing::source_path(std::string("config/sim/") + name), std::nullopt, diag);
    EXPECT_TRUE(diag.empty()) << name << ": " << (diag.empty() ? "" : diag.items().front().str());
    EXPECT_FALSE(scene.blocks.empty()) << name;
    EXPECT_FALSE(scene.event.empty() && std::string(name) != "accuracy.yaml") << name;
  }
}

const char* const kAppearance = R"(
name: appearance
seed: 1
regions:
  - {name: tag_box, min: [-250 mm, -25 mm], max: [250 mm, 275 mm]}
random_blocks:
  - {region: tag_box, count: [3, 6]}
lighting:
  brightness: {random: [0.35, 1.4]}
  colour_temperature: {random: [2700, 6500]}
  light_azimuth: {random: [0 deg, 360 deg]}
  light_elevation: {random: [50 deg, 85 deg]}
camera:
  depth_offset: {random: [-15 mm, 15 mm]}
  depth_tilt: {random: [-1.2 deg, 1.2 deg]}
)";

TEST(Scene, LightingAndDepthErrorAreDrawnFromTheSeedOverTheirWholeRange) {
  const auto seeds = static_cast<int>(armlab::testing::property_count(200));
  double dimmest = 10.0, brightest = 0.0, warmest = 1e5, coolest = 0.0, lowest = 90.0;
  double largest_tilt = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    std::vector<std::string> errors;
    const Scene s = parse(kAppearance, static_cast<std::uint64_t>(seed), &errors);
    ASSERT_TRUE(errors.empty()) << errors.front();
    const SceneLighting& l = s.lighting;
    ASSERT_EQ(l.lights.size(), 1u);
    ASSERT_GE(l.brightness, 0.35);
    ASSERT_LE(l.brightness, 1.4);
    const double kelvin = l.lights[0].colour_temperature_k;
    ASSERT_GE(kelvin, 2700.0);
    ASSERT_LE(kelvin, 6500.0);
    EXPECT_DOUBLE_EQ(l.ambient_colour_temperature_k, kelvin);  // one colour for the room
    const Vec3& d = l.lights[0].direction_world;
    ASSERT_NEAR(d.norm(), 1.0, 1e-12);
    const double elevation = rad_to_deg(std::asin(-d.z()));
    ASSERT_GE(elevation, 50.0 - 1e-9);
    ASSERT_LE(elevation, 85.0 + 1e-9);
    ASSERT_LE(std::abs(s.depth_error.offset_m), 0.015);
    ASSERT_LE(std::abs(s.depth_error.tilt_x_rad), deg_to_rad(1.2));
    ASSERT_LE(std::abs(s.depth_error.tilt_y_rad), deg_to_rad(1.2));
    EXPECT_NE(s.depth_error.tilt_x_rad, s.depth_error.tilt_y_rad);  // two draws, not one
    dimmest = std::min(dimmest, l.brightness);
    brightest = std::max(brightest, l.brightness);
    warmest = std::min(warmest, kelvin);
    coolest = std::max(coolest, kelvin);
    lowest = std::min(lowest, elevation);
    largest_tilt = std::max(largest_tilt, std::abs(s.depth_error.tilt_x_rad));
  }
  EXPECT_GT(brightest / dimmest, 3.5);  // dim to bright, a factor of 4 over the range
  EXPECT_LT(warmest, 3200.0);
  EXPECT_GT(coolest, 6000.0);
  EXPECT_LT(lowest, 55.0);
  EXPECT_GT(largest_tilt, deg_to_rad(1.0));
}

TEST(Scene, RandomLightingNeitherMovesTheBlocksNorChangesForTheSameSeed) {
  std::vector<std::string> errors;
  const std::string plain =
      std::string(kAppearance).substr(0, std::string(kAppearance).find("lighting:"));
  const Scene a = parse(kAppearance, 7, &errors);
  const Scene b = parse(kAppearance, 7, &errors);
  const Scene c = parse(plain, 7, &errors);
  const Scene other = parse(kAppearance, 8, &errors);
  ASSERT_TRUE(errors.empty()) << errors.front();
  EXPECT_EQ(a.lighting.brightness, b.lighting.brightness);
  EXPECT_EQ(a.depth_error.offset_m, b.depth_error.offset_m);
  EXPECT_NE(a.lighting.brightness, other.lighting.brightness);
  ASSERT_EQ(a.blocks.size(), c.blocks.size());
  for (std::size_t i = 0; i < a.blocks.size(); ++i) {
    EXPECT_TRUE(a.blocks[i].T_world_block.isApprox(c.blocks[i].T_world_block, 0.0));
  }
  EXPECT_EQ(c.lighting.brightness, 1.0);  // without the fields: the defaults
  EXPECT_EQ(c.depth_error.offset_m, 0.0);
}

TEST(Scene, ALightingRangeOutsideItsLimitsIsAnErrorWithItsLine) {
  std::vector<std::string> errors;
  parse("name: x\nlighting:\n  brightness: {random: [0.5, 20]}\n", std::nullopt, &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("scene.yaml:3"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("random"), std::string::npos) << errors[0];
  errors.clear();
  parse("name: x\ncamera:\n  depth_tilt: [9 deg, 0]\n", std::nullopt, &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("5 deg"), std::string::npos) << errors[0];
}

TEST(Scene, TheAppearanceLineNamesBrightnessTemperatureLampAndDepthError) {
  std::vector<std::string> errors;
  const Scene s = parse(kAppearance, 3, &errors);
  const std::string line = describe_appearance(s.lighting, s.depth_error);
  EXPECT_NE(line.find("brightness"), std::string::npos) << line;
  EXPECT_NE(line.find(" K at azimuth"), std::string::npos) << line;
  EXPECT_NE(line.find("depth error: offset"), std::string::npos) << line;
}

TEST(Scene, BrightnessScalesEveryLightAndTheAmbient) {
  SceneLighting l;
  l.lights = {RenderLight{-Vec3::UnitZ(), 0.8, 4000.0}};
  l.ambient_intensity = 0.25;
  l.brightness = 0.5;
  RenderScene scene;
  l.apply_to(scene);
  ASSERT_EQ(scene.lights.size(), 1u);
  EXPECT_DOUBLE_EQ(scene.lights[0].intensity, 0.4);
  EXPECT_DOUBLE_EQ(scene.ambient_intensity, 0.125);
}

}  // namespace
}  // namespace armlab::sim
