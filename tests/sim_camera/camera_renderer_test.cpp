#include "armlab/sim_camera/camera_renderer.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "armlab/core/errors.hpp"
#include "sim_test_scenes.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

camera::CameraConfig d435() {
  return camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
}

RenderOptions exact() {
  RenderOptions o;
  o.sensor_noise = false;
  return o;
}

// Straight down from `height_m` above the world origin (camera x = world x, y = world -y).
Transform looking_down(double height_m, const Vec3& over = Vec3::Zero()) {
  return make_transform(rotation_rpy(kPi, 0.0, 0.0), over + Vec3(0.0, 0.0, height_m));
}

RenderPrimitive plane(const Vec3& centre, double half_m, LinearRgb albedo = {1.0f, 1.0f, 1.0f}) {
  RenderPrimitive p;
  p.shape = RenderShape::kPlane;
  p.T_world_geom = translation(centre);
  p.half_size_m = Vec3(half_m, half_m, 0.0);
  p.albedo = albedo;
  return p;
}

// Only ambient light, so every surface shows its albedo times `ambient`.
RenderScene unlit_scene(double ambient = 0.5) {
  RenderScene s;
  s.ambient_intensity = ambient;
  s.ambient_colour_temperature_k = 5500.0;  // the camera's white balance: neutral
  s.background = {0.0f, 0.0f, 0.0f};
  return s;
}

TEST(CameraRenderer, AKnownWorldPointLandsAtItsProjectedPixel) {
  // A 10 mm white square printed in the middle of a black 30 mm card (area-filtered texture): the
  // brightness-weighted centroid of the image is the projection of the square's centre, and the
  // brightness integral is its projected area.
  const camera::CameraConfig config = d435();
  CameraRenderer renderer(config, exact());
  RenderScene scene = unlit_scene();
  scene.textures.push_back(RenderTexture{3, 3, {0, 0, 0, 0, 255, 0, 0, 0, 0}});
  const Vec3 centre(0.1234, -0.0567, 0.02);
  RenderPrimitive card = plane(centre, 0.015);
  card.texture_id = 0;
  scene.primitives.push_back(card);
  const Transform T_world_camera = testing::lab_camera_pose(6.0, 3.0);
  camera::Frame frame;
  renderer.render(scene, T_world_camera, TimePoint{0}, frame);

  cv::Mat grey;
  cv::cvtColor(frame.color_bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Moments m = cv::moments(grey, false);
  const auto truth = config.intrinsics.project(T_world_camera.inverse() * centre);
  ASSERT_TRUE(truth.has_value());
  EXPECT_NEAR(m.m10 / m.m00, truth->x(), 0.02);
  EXPECT_NEAR(m.m01 / m.m00, truth->y(), 0.02);

  std::array<Eigen::Vector2d, 4> corners;
  const double h = 0.005;
  const Vec3 offsets[4] = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  for (int k = 0; k < 4; ++k)
    corners[k] = *config.intrinsics.project(T_world_camera.inverse() * (centre + offsets[k]));
  double area = 0.0;
  for (int k = 0; k < 4; ++k)
    area += corners[k].x() * corners[(k + 1) % 4].y() - corners[(k + 1) % 4].x() * corners[k].y();
  area = std::abs(area) / 2.0;
  const double white =
      grey.at<std::uint8_t>(cvRound(truth->y()), cvRound(truth->x()));  // fully covered
  EXPECT_NEAR(m.m00 / white, area, 0.01 * area);
}

TEST(CameraRenderer, TheBoardIsAtTheRightDistanceExactlyAndWithinTheNoiseModel) {
  const camera::CameraConfig config = d435();
  const camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  TagFamily family(board.tag_family);
  const RenderScene scene = testing::board_scene(board, family);
  const Transform T_world_camera = testing::lab_camera_pose();
  const Transform T_camera_world = T_world_camera.inverse();
  // The board plane z = 0 in camera coordinates: n . p = d.
  const Vec3 n = T_camera_world.linear() * Vec3::UnitZ();
  const double d = n.dot(T_camera_world.translation());

  CameraRenderer clean(config, exact());
  CameraRenderer noisy(config, RenderOptions{7});
  camera::Frame exact_frame, noisy_frame;
  clean.render(scene, T_world_camera, TimePoint{0}, exact_frame);
  noisy.render(scene, T_world_camera, TimePoint{0}, noisy_frame);

  double sum = 0.0, sum_sq = 0.0, expected_var = 0.0;
  int count = 0;
  for (int v = 100; v < 400; v += 3) {
    for (int u = 120; u < 520; u += 3) {
      const Vec3 ray = config.intrinsics.unproject(u, v, 1.0);
      const double z = d / n.dot(ray);  // depth of the board along this pixel's ray
      const Vec3 p = T_world_camera * (z * ray);
      auto inside = [&](double margin_m) {
        return p.x() > board.x_min_m + margin_m && p.x() < board.x_max_m - margin_m &&
               p.y() > board.y_min_m + margin_m && p.y() < board.y_max_m - margin_m;
      };
      if (!inside(-0.005)) {
        ASSERT_EQ(exact_frame.depth_mm.at<std::uint16_t>(v, u), 0) << "off the board: no return";
        continue;
      }
      if (!inside(0.005)) continue;  // the board's rim
      ASSERT_NEAR(clean.true_depth_m().at<float>(v, u), z, 2e-5) << u << "," << v;
      const std::uint16_t e = exact_frame.depth_mm.at<std::uint16_t>(v, u);
      ASSERT_LE(std::abs(e - z * 1000.0), 0.5 + 1e-3) << u << "," << v;
      const std::uint16_t mm = noisy_frame.depth_mm.at<std::uint16_t>(v, u);
      if (mm == 0) continue;
      const double err = mm - z * 1000.0;
      sum += err;
      sum_sq += err * err;
      const double sigma = config.depth.noise_rms_at_1m_m * 1000.0 * z * z;
      expected_var += sigma * sigma + 1.0 / 12.0;  // plus rounding to whole mm
      ++count;
    }
  }
  ASSERT_GT(count, 10000);
  EXPECT_NEAR(sum / count, 0.0, 0.1);
  EXPECT_NEAR(std::sqrt(sum_sq / count), std::sqrt(expected_var / count),
              0.1 * std::sqrt(expected_var / count));
}

// RMS depth error (mm) over the middle of a plane `distance_m` straight below the camera.
double depth_noise_at(double distance_m) {
  CameraRenderer renderer(d435(), RenderOptions{3});
  RenderScene scene = unlit_scene();
  scene.primitives.push_back(plane(Vec3::Zero(), 2.0));
  camera::Frame f;
  renderer.render(scene, looking_down(distance_m), TimePoint{0}, f);
  double sum_sq = 0.0;
  int n = 0;
  for (int v = 140; v < 340; ++v) {
    for (int u = 220; u < 420; ++u) {
      const double err = f.depth_mm.at<std::uint16_t>(v, u) - distance_m * 1000.0;
      sum_sq += err * err;
      ++n;
    }
  }
  return std::sqrt(sum_sq / n);
}

TEST(CameraRenderer, DepthNoiseGrowsWithTheSquareOfTheDistance) {
  const double near = depth_noise_at(0.8);
  const double far = depth_noise_at(2.4);
  EXPECT_NEAR(near, 1.5 * 0.8 * 0.8, 0.15 * 1.5 * 0.8 * 0.8);
  EXPECT_NEAR(far / near, 9.0, 1.0);
}

TEST(CameraRenderer, DepthHasHolesOnTheFarSideOfABlockEdgeOnly) {
  const camera::CameraConfig config = d435();
  CameraRenderer renderer(config, RenderOptions{5});
  RenderScene scene = unlit_scene();
  scene.primitives.push_back(plane(Vec3::Zero(), 1.0));  // fills the image
  scene.primitives.push_back(testing::block(BlockColour::kGreen, 0.038, Vec3(0, 0, 0.019)));
  camera::Frame f;
  renderer.render(scene, looking_down(1.0), TimePoint{0}, f);
  const cv::Mat& truth = renderer.true_depth_m();
  int holes = 0, block_holes = 0, far_from_edge_holes = 0;
  for (int v = 1; v < 479; ++v) {
    for (int u = 1; u < 639; ++u) {
      if (f.depth_mm.at<std::uint16_t>(v, u) != 0) continue;
      ++holes;
      const float z = truth.at<float>(v, u);
      if (z < 0.99f) ++block_holes;  // the block's top face is at 0.962 m
      bool next_to_step = false;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du)
          next_to_step |= truth.at<float>(v + dv, u + du) < z - 0.012f;
      }
      if (!next_to_step) ++far_from_edge_holes;
    }
  }
  // The block's outline is about 4 x 23 px long; 60 % of its far-side rim reads 0.
  EXPECT_GT(holes, 30);
  EXPECT_LT(holes, 92);
  EXPECT_EQ(block_holes, 0);
  EXPECT_EQ(far_from_edge_holes, 0);
}

TEST(CameraRenderer, TheSameSceneTimeAndSeedGiveTheSameImageBitForBit) {
  const camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  TagFamily family(board.tag_family);
  const RenderScene scene = testing::board_scene(board, family, 12);
  const Transform pose = testing::lab_camera_pose();
  CameraRenderer a(d435(), RenderOptions{11});
  CameraRenderer b(d435(), RenderOptions{11});
  CameraRenderer other_seed(d435(), RenderOptions{12});
  camera::Frame fa, fb, fc, fd;
  a.render(scene, pose, from_seconds(0.5), fa);
  a.render(scene, pose, from_seconds(1.0), fd);  // a frame in between must not matter
  a.render(scene, pose, from_seconds(0.5), fd);
  b.render(scene, pose, from_seconds(0.5), fb);
  EXPECT_EQ(cv::norm(fa.color_bgr, fb.color_bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.depth_mm, fb.depth_mm, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.color_bgr, fd.color_bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.depth_mm, fd.depth_mm, cv::NORM_INF), 0.0);

  other_seed.render(scene, pose, from_seconds(0.5), fc);
  EXPECT_GT(cv::norm(fa.depth_mm, fc.depth_mm, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(fa.color_bgr, fc.color_bgr, cv::NORM_L1), 0.0);
  b.render(scene, pose, from_seconds(0.6), fb);
  EXPECT_GT(cv::norm(fa.depth_mm, fb.depth_mm, cv::NORM_L1), 0.0);
}

TEST(CameraRenderer, TheBoardHasNoCracksBetweenItsTriangles) {
  // A plane is two triangles sharing a diagonal; every pixel inside it must be drawn.
  CameraRenderer renderer(d435(), exact());
  RenderScene scene = unlit_scene();
  scene.primitives.push_back(plane(Vec3::Zero(), 1.0));
  camera::Frame f;
  for (double yaw : {0.0, 0.3, 1.1, 2.5}) {
    const Transform pose =
        make_transform(rotation_rpy(kPi + 0.1, 0.05, yaw), Vec3(0.01, -0.02, 0.9));
    renderer.render(scene, pose, TimePoint{0}, f);
    EXPECT_EQ(cv::countNonZero(renderer.true_depth_m() == 0.0f), 0) << "yaw " << yaw;
  }
}

TEST(CameraRenderer, RoundShapesShowTheirTopsAtTheRightDepth) {
  const camera::CameraConfig config = d435();
  CameraRenderer renderer(config, exact());
  struct Case {
    RenderShape shape;
    Vec3 half;
    double centre_z;
  };
  // Each top is 0.1 m above the board, so 0.9 m from a camera 1 m up.
  const Case cases[] = {{RenderShape::kSphere, {0.05, 0, 0}, 0.05},
                        {RenderShape::kCylinder, {0.02, 0.05, 0}, 0.05},
                        {RenderShape::kCapsule, {0.02, 0.03, 0}, 0.05},
                        {RenderShape::kBox, {0.03, 0.02, 0.04}, 0.06}};
  for (const Case& c : cases) {
    RenderScene scene = unlit_scene();
    RenderPrimitive p;
    p.shape = c.shape;
    p.half_size_m = c.half;
    p.T_world_geom = translation(Vec3(0.05, 0.05, c.centre_z));
    scene.primitives.push_back(p);
    camera::Frame f;
    renderer.render(scene, looking_down(1.0), TimePoint{0}, f);
    const auto px = config.intrinsics.project(looking_down(1.0).inverse() * Vec3(0.05, 0.05, 0.1));
    const float z = renderer.true_depth_m().at<float>(cvRound(px->y()), cvRound(px->x()));
    EXPECT_NEAR(z, 0.9, 0.002) << "shape " << static_cast<int>(c.shape);
  }
}

// Mean hue (OpenCV's 0..180 scale) of a block's top face.
double block_hue(BlockColour colour, double intensity, double kelvin) {
  CameraRenderer renderer(d435(), exact());
  RenderScene scene;
  scene.primitives.push_back(plane(Vec3::Zero(), 0.3, kBoardAlbedo));
  scene.primitives.push_back(testing::block(colour, 0.038, Vec3(0, 0, 0.019)));
  testing::add_lab_lighting(scene, intensity, kelvin);
  camera::Frame f;
  renderer.render(scene, looking_down(1.0), TimePoint{0}, f);
  cv::Mat hsv;
  cv::cvtColor(f.color_bgr(cv::Rect(315, 235, 7, 7)), hsv, cv::COLOR_BGR2HSV);
  std::vector<cv::Mat> channels;
  cv::split(hsv, channels);
  return cv::mean(channels[0])[0];
}

TEST(CameraRenderer, ADimWarmLightMakesOrangeLookRed) {
  const double red = block_hue(BlockColour::kRed, 0.8, 5000.0);
  const double orange = block_hue(BlockColour::kOrange, 0.8, 5000.0);
  const double dim_orange = block_hue(BlockColour::kOrange, 0.25, 2700.0);
  EXPECT_GT(orange - red, 6.0);         // told apart in a well-lit lab
  EXPECT_LT(dim_orange, orange - 3.0);  // shifted towards red under the dim warm lamp
  EXPECT_LT(dim_orange - red, 0.5 * (orange - red));
}

TEST(CameraRenderer, BrighterLightGivesABrighterImage) {
  CameraRenderer renderer(d435(), exact());
  camera::Frame dim, bright;
  for (auto [intensity, frame] : {std::pair{0.3, &dim}, std::pair{1.0, &bright}}) {
    RenderScene scene;
    scene.primitives.push_back(plane(Vec3::Zero(), 1.0, kBoardAlbedo));
    testing::add_lab_lighting(scene, intensity);
    renderer.render(scene, looking_down(1.0), TimePoint{0}, *frame);
  }
  EXPECT_GT(cv::mean(bright.color_bgr)[1], 1.5 * cv::mean(dim.color_bgr)[1]);
}

TEST(CameraRenderer, BadOptionsAreRefused) {
  RenderOptions o;
  o.tag_supersampling = 0;
  EXPECT_THROW(CameraRenderer(d435(), o), ArmlabError);
  camera::CameraConfig c = d435();
  c.intrinsics.fx_px = -1.0;
  EXPECT_THROW(CameraRenderer(c, RenderOptions{}), ConfigError);
}

}  // namespace
}  // namespace armlab::sim
