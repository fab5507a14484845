// Pixel <-> world: the functions invert each other for any camera pose, and refuse what has no
// answer (no depth, a ray that never meets the plane).

#include "armlab/vision/projection.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "armlab/camera/camera_config.hpp"
#include "armlab/core/units.hpp"
#include "support/property.hpp"

namespace armlab::vision {
namespace {

class Projection : public ::testing::Test {
 protected:
  camera::Intrinsics k =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml")).intrinsics;
  Transform T_world_camera = make_transform(
      rotation_rpy(kPi + deg_to_rad(5.5), 0.0, deg_to_rad(1.0)), Vec3(0.0088, 0.1504, 1.001));
};

TEST_F(Projection, APixelWithItsDepthGoesToTheWorldAndBackForRandomPoses) {
  const auto seed = armlab::testing::property_seed();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(-kPi, kPi), offset(-0.5, 0.5), u(0.0, 639.0),
      v(0.0, 479.0), depth(300.0, 2500.0);
  for (std::uint64_t i = 0; i < armlab::testing::property_count(200); ++i) {
    const Transform T = make_transform(rotation_rpy(angle(rng), angle(rng), angle(rng)),
                                       Vec3(offset(rng), offset(rng), 1.0 + offset(rng)));
    const double pu = u(rng), pv = v(rng), d = depth(rng);
    const auto p = pixel_to_world(pu, pv, d, k, T);
    ASSERT_TRUE(p.has_value());
    const auto back = world_to_pixel(*p, k, T);
    ASSERT_TRUE(back.has_value()) << "seed " << seed << " case " << i;
    EXPECT_NEAR(back->x(), pu, 1e-9);
    EXPECT_NEAR(back->y(), pv, 1e-9);
    EXPECT_NEAR(world_depth_mm(*p, T), d, 1e-9);
    EXPECT_TRUE(in_image(*back, k));
  }
}

TEST_F(Projection, ThePrincipalPointAtOneMetreLiesOneMetreAlongTheOpticalAxis) {
  const auto p = pixel_to_world(k.cx_px, k.cy_px, 1000.0, k, T_world_camera);
  ASSERT_TRUE(p.has_value());
  const Vec3 expected = T_world_camera.translation() + T_world_camera.linear().col(2);
  EXPECT_LT((*p - expected).norm(), 1e-12);
}

TEST_F(Projection, NoDepthGivesNoPoint) {
  EXPECT_FALSE(pixel_to_world(320, 240, 0.0, k, T_world_camera).has_value());
  EXPECT_FALSE(pixel_to_world(320, 240, -5.0, k, T_world_camera).has_value());
  EXPECT_FALSE(pixel_to_world(320, 240, std::numeric_limits<double>::quiet_NaN(), k, T_world_camera)
                   .has_value());
}

TEST_F(Projection, APixelsRayMeetsAPlaneWhereThatPointProjectsBackToThePixel) {
  for (const double z : {0.0, 0.038, 0.15}) {
    const auto p = pixel_to_world_plane(100.0, 400.0, z, k, T_world_camera);
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR(p->z(), z, 1e-12);
    const auto back = world_to_pixel(*p, k, T_world_camera);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR(back->x(), 100.0, 1e-9);
    EXPECT_NEAR(back->y(), 400.0, 1e-9);
  }
  // Above the camera: the ray meets that plane behind it.
  EXPECT_FALSE(pixel_to_world_plane(320, 240, 2.0, k, T_world_camera).has_value());
  // A camera looking along the horizon: the principal ray never meets the board.
  const Transform level = make_transform(rotation_rpy(-kPi / 2, 0.0, 0.0), Vec3(0.0, 0.0, 1.0));
  EXPECT_FALSE(pixel_to_world_plane(k.cx_px, k.cy_px, 0.0, k, level).has_value());
}

TEST_F(Projection, PointsBehindTheCameraHaveNoPixelAndTheImageEdgeIsHalfAPixelOut) {
  EXPECT_FALSE(world_to_pixel(Vec3(0.0, 0.15, 2.0), k, T_world_camera).has_value());
  EXPECT_TRUE(in_image(Eigen::Vector2d(-0.49, 479.49), k));
  EXPECT_FALSE(in_image(Eigen::Vector2d(-0.51, 10.0), k));
  EXPECT_FALSE(in_image(Eigen::Vector2d(10.0, 479.5), k));
}

}  // namespace
}  // namespace armlab::vision
