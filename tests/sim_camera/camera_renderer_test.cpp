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
  // The lens remap samples at 1/32 px (OpenCV's fixed-point maps): a few 0.01 px at most.
  EXPECT_NEAR(m.m10 / m.m00, truth->x(), 0.03);
  EXPECT_NEAR(m.m01 / m.m00, truth->y(), 0.03);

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
        // Off the board: nothing, or (just beyond its rim) the board's 12 mm edge, below the top.
        const std::uint16_t mm = exact_frame.depth_mm.at<std::uint16_t>(v, u);
        if (!inside(-0.03)) {
          ASSERT_EQ(mm, 0) << "off the board: no return";
        } else if (mm != 0) {
          ASSERT_GE(mm, z * 1000.0 - 0.5) << u << "," << v;
          ASSERT_LE(mm, z * 1000.0 + 30.0) << u << "," << v;
        }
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
      // The D435's disparity steps (1/32 px of 385 px x 50 mm) and rounding to whole mm.
      const double step_mm = 1000.0 * z * z / (385.0 * 0.05 * 32.0);
      expected_var += sigma * sigma + step_mm * step_mm / 12.0 + 1.0 / 12.0;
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

// Mean grey level over a small square around the pixel where world point `p` is seen.
double grey_at(const camera::Frame& f, const camera::Intrinsics& in,
               const Transform& T_world_camera, const Vec3& p, int half = 2) {
  const auto px = in.project(T_world_camera.inverse() * p);
  cv::Mat grey;
  cv::cvtColor(f.color_bgr(cv::Rect(cvRound(px->x()) - half, cvRound(px->y()) - half, 2 * half + 1,
                                    2 * half + 1)),
               grey, cv::COLOR_BGR2GRAY);
  return cv::mean(grey)[0];
}

TEST(CameraRenderer, ABlockCastsItsShadowOnTheBoardAwayFromTheLamp) {
  const camera::CameraConfig config = d435();
  CameraRenderer renderer(config, exact());
  RenderScene scene;
  scene.primitives.push_back(plane(Vec3::Zero(), 1.0, kBoardAlbedo));
  scene.primitives.push_back(testing::block(BlockColour::kGreen, 0.038, Vec3(0, 0, 0.019)));
  // The lamp up and to the -x side: the light travels towards +x, 45 deg down.
  scene.lights.push_back(RenderLight{Vec3(1, 0, -1).normalized(), 0.8, 5500.0});
  scene.ambient_intensity = 0.2;
  scene.ambient_colour_temperature_k = 5500.0;
  const Transform pose = looking_down(1.0);
  camera::Frame f;
  renderer.render(scene, pose, TimePoint{0}, f);
  const camera::Intrinsics& in = config.intrinsics;
  const double shade = grey_at(f, in, pose, Vec3(0.035, 0.0, 0.0));  // 16 mm beyond the block
  const double lit = grey_at(f, in, pose, Vec3(-0.035, 0.0, 0.0));   // the lamp's side
  const double beyond = grey_at(f, in, pose, Vec3(0.08, 0.0, 0.0));  // past the shadow's end
  const double beside = grey_at(f, in, pose, Vec3(0.035, 0.06, 0.0));
  // In the shadow only the ambient light is left: 0.2 of 0.2 + 0.8 cos 45 deg.
  EXPECT_LT(shade, 0.7 * lit) << shade << " vs " << lit;
  EXPECT_NEAR(beyond, lit, 2.0);
  EXPECT_NEAR(beside, lit, 2.0);
}

TEST(CameraRenderer, ATallerBlockShadowsTheTopOfItsNeighbour) {
  const camera::CameraConfig config = d435();
  CameraRenderer renderer(config, exact());
  RenderScene scene;
  scene.primitives.push_back(plane(Vec3::Zero(), 1.0, kBoardAlbedo));
  scene.primitives.push_back(testing::block(BlockColour::kYellow, 0.025, Vec3(0.04, 0, 0.0125)));
  RenderPrimitive tower = testing::block(BlockColour::kBlue, 0.038, Vec3(0, 0, 0.057));
  tower.half_size_m.z() = 0.057;  // a stack of three
  scene.primitives.push_back(tower);
  scene.lights.push_back(RenderLight{Vec3(1, 0, -1).normalized(), 0.8, 5500.0});
  scene.ambient_intensity = 0.2;
  scene.ambient_colour_temperature_k = 5500.0;
  camera::Frame with_tower, alone;
  const Transform pose = looking_down(1.0);
  renderer.render(scene, pose, TimePoint{0}, with_tower);
  scene.primitives.pop_back();
  renderer.render(scene, pose, TimePoint{0}, alone);
  const Vec3 top(0.04, 0.0, 0.025);
  const double shaded = grey_at(with_tower, config.intrinsics, pose, top);
  const double lit = grey_at(alone, config.intrinsics, pose, top);
  EXPECT_LT(shaded, 0.7 * lit) << shaded << " vs " << lit;
}

TEST(CameraRenderer, TheBoardIsGreyWithBlackLinesEvery50mmAndTagsOnWhitePaper) {
  const camera::CameraConfig config = d435();
  const camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  TagFamily family(board.tag_family);
  const RenderScene scene = testing::board_scene(board, family);
  const Transform pose = testing::lab_camera_pose();
  CameraRenderer renderer(config, exact());
  camera::Frame f;
  renderer.render(scene, pose, TimePoint{0}, f);
  const camera::Intrinsics& in = config.intrinsics;
  // Along y = 100 mm (between lines: they run at y = 75 and 125 mm), crossing x = 50 k.
  cv::Mat grey;
  cv::cvtColor(f.color_bgr, grey, cv::COLOR_BGR2GRAY);
  const auto darkest_near = [&](const Vec3& p) {  // the 3 x 3 pixels around where p is seen
    const auto px = in.project(pose.inverse() * p);
    double lowest = 255.0;
    cv::minMaxLoc(grey(cv::Rect(cvRound(px->x()) - 1, cvRound(px->y()) - 1, 3, 3)), &lowest);
    return lowest;
  };
  for (double x = -0.35; x <= 0.351; x += 0.05) {
    const double on_line = darkest_near(Vec3(x, 0.1, 0.0));
    const double between = grey_at(f, in, pose, Vec3(x + 0.025, 0.1, 0.0), 0);
    EXPECT_LT(on_line, 0.75 * between) << "x = " << x;
    EXPECT_GT(between, 90.0);  // mid grey in a well-lit lab
    EXPECT_LT(between, 150.0);
  }
  for (double y = -0.125; y <= 0.426; y += 0.05) {  // lines at y = 25 mm + 50 k
    EXPECT_LT(darkest_near(Vec3(0.125, y, 0.0)),
              0.75 * grey_at(f, in, pose, Vec3(0.125, y + 0.025, 0.0), 0))
        << "y = " << y;
  }
  // The paper around tag 1 (-250, -25) mm: its 45 mm print plus 15 mm of white on each side.
  const double paper = grey_at(f, in, pose, Vec3(-0.25 + 0.0295, -0.025, 0.0), 1);
  EXPECT_GT(paper, 1.4 * grey_at(f, in, pose, Vec3(-0.25 + 0.045, -0.025 + 0.01, 0.0), 1));
}

TEST(CameraRenderer, TheLensPutsAPointWhereTheDistortionModelSaysNotWhereAPinholeWould) {
  camera::CameraConfig config = d435();
  ASSERT_TRUE(config.intrinsics.distortion.any()) << "camera.yaml should carry a lens";
  CameraRenderer renderer(config, exact());
  RenderScene scene = unlit_scene();
  scene.textures.push_back(RenderTexture{3, 3, {0, 0, 0, 0, 255, 0, 0, 0, 0}});
  const Transform pose = looking_down(1.0);
  camera::Intrinsics pinhole = config.intrinsics;
  pinhole.distortion = {};
  // Points towards the corners and edges, where the lens moves them most.
  for (const Vec3& centre : {Vec3(0.3, 0.22, 0.0), Vec3(-0.33, -0.12, 0.0), Vec3(0.2, -0.3, 0.0)}) {
    scene.primitives.clear();
    RenderPrimitive card = plane(centre, 0.015);
    card.texture_id = 0;
    scene.primitives.push_back(card);
    camera::Frame frame;
    renderer.render(scene, pose, TimePoint{0}, frame);
    cv::Mat grey;
    cv::cvtColor(frame.color_bgr, grey, cv::COLOR_BGR2GRAY);
    const cv::Moments m = cv::moments(grey, false);
    const Eigen::Vector2d seen(m.m10 / m.m00, m.m01 / m.m00);
    const Eigen::Vector2d lens = *config.intrinsics.project(pose.inverse() * centre);
    const Eigen::Vector2d hole = *pinhole.project(pose.inverse() * centre);
    EXPECT_LT((seen - lens).norm(), 0.1) << seen.transpose() << " vs " << lens.transpose();
    EXPECT_GT((seen - hole).norm(), 1.5) << "the lens should move it";
  }
}

// Distinct depth readings (mm) over the middle of a plane `distance_m` below the camera.
std::vector<int> depth_values_at(double distance_m) {
  CameraRenderer renderer(d435(), RenderOptions{3});
  RenderScene scene = unlit_scene();
  scene.primitives.push_back(plane(Vec3::Zero(), 3.0));
  camera::Frame f;
  renderer.render(scene, looking_down(distance_m), TimePoint{0}, f);
  std::vector<int> values;
  for (int v = 140; v < 340; ++v) {
    for (int u = 220; u < 420; ++u) values.push_back(f.depth_mm.at<std::uint16_t>(v, u));
  }
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  return values;
}

int smallest_gap(const std::vector<int>& values) {
  int gap = 1 << 20;
  for (std::size_t i = 1; i < values.size(); ++i) gap = std::min(gap, values[i] - values[i - 1]);
  return gap;
}

TEST(CameraRenderer, DepthComesInDisparityStepsThatGrowWithTheSquareOfTheDistance) {
  // f B = 385 px x 50 mm in 1/32 px steps: 0.4 mm at 0.5 m (every mm appears), 6.5 mm at 2 m.
  EXPECT_EQ(smallest_gap(depth_values_at(0.5)), 1);
  const std::vector<int> far = depth_values_at(2.0);
  ASSERT_GT(far.size(), 4u);
  EXPECT_GE(smallest_gap(far), 5);
  EXPECT_LE(smallest_gap(far), 8);
}

TEST(CameraRenderer, FlyingPixelsAtABlockEdgeReadDepthsBetweenTheBlockAndTheBoard) {
  const camera::CameraConfig config = d435();
  RenderScene scene = unlit_scene();
  scene.primitives.push_back(plane(Vec3::Zero(), 1.0));
  scene.primitives.push_back(testing::block(BlockColour::kGreen, 0.038, Vec3(0, 0, 0.019)));
  const auto between = [&](const RenderOptions& options) {
    CameraRenderer renderer(config, options);
    camera::Frame f;
    renderer.render(scene, looking_down(1.0), TimePoint{0}, f);
    int count = 0;
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const int mm = f.depth_mm.at<std::uint16_t>(v, u);
        count += mm > 962 + 8 && mm < 1000 - 8 ? 1 : 0;  // top face 962 mm, board 1000 mm
      }
    }
    return count;
  };
  EXPECT_EQ(between(exact()), 0);
  const int flying = between(RenderOptions{5});
  // The outline is about 4 x 23 px; a third of its pixels on either side of the step fly.
  EXPECT_GT(flying, 15);
  EXPECT_LT(flying, 120);
}

TEST(CameraRenderer, TheScenesDepthErrorTiltsAndOffsetsTheReading) {
  const camera::CameraConfig config = d435();
  RenderScene scene = unlit_scene();
  scene.primitives.push_back(plane(Vec3::Zero(), 2.0));
  scene.depth_error = RenderDepthError{0.010, deg_to_rad(1.0), deg_to_rad(-0.5)};
  CameraRenderer renderer(config, RenderOptions{9});
  camera::Frame f;
  renderer.render(scene, looking_down(1.0), TimePoint{0}, f);
  const camera::Intrinsics& in = config.intrinsics;
  // Mean error over a patch around pixel (u, v) against the plane 1 m away.
  const auto mean_error = [&](int u, int v) {
    double sum = 0.0;
    int n = 0;
    for (int dv = -20; dv <= 20; ++dv) {
      for (int du = -20; du <= 20; ++du) {
        sum += f.depth_mm.at<std::uint16_t>(v + dv, u + du) - 1000.0;
        ++n;
      }
    }
    return sum / n;
  };
  for (const auto& [u, v] : {std::pair{60, 240}, std::pair{580, 240}, std::pair{320, 40},
                             std::pair{320, 440}, std::pair{320, 240}}) {
    const double expected =
        10.0 + 1000.0 * (std::tan(deg_to_rad(1.0)) * (u - in.cx_px) / in.fx_px +
                         std::tan(deg_to_rad(-0.5)) * (v - in.cy_px) / in.fy_px);
    EXPECT_NEAR(mean_error(u, v), expected, 0.6) << u << "," << v;
  }
  CameraRenderer clean(config, exact());
  clean.render(scene, looking_down(1.0), TimePoint{0}, f);
  EXPECT_NEAR(mean_error(580, 240), 0.0, 0.5) << "the error is the sensor's: off without noise";
}

TEST(CameraRenderer, AShinyFaceShowsAHighlightWhereItMirrorsTheLamp) {
  const camera::CameraConfig config = d435();
  CameraRenderer renderer(config, exact());
  RenderScene scene;
  testing::add_lab_lighting(scene);
  scene.lights[0].direction_world = -Vec3::UnitZ();  // straight down: mirrored into the camera
  RenderPrimitive b = testing::block(BlockColour::kBlue, 0.038, Vec3(0, 0, 0.019));
  scene.primitives.push_back(b);
  camera::Frame matte, shiny;
  renderer.render(scene, looking_down(1.0), TimePoint{0}, matte);
  scene.primitives[0].specular = kPaintSpecular;
  renderer.render(scene, looking_down(1.0), TimePoint{0}, shiny);
  const Vec3 top(0, 0, 0.038);
  EXPECT_GT(grey_at(shiny, config.intrinsics, looking_down(1.0), top),
            grey_at(matte, config.intrinsics, looking_down(1.0), top) + 8.0);
}

TEST(CameraRenderer, DefocusSpreadsASharpEdgeOverMorePixels) {
  const camera::CameraConfig config = d435();
  RenderScene scene = unlit_scene(1.0);
  scene.primitives.push_back(plane(Vec3(0.1, 0, 0), 0.1));  // white, its -x edge under the camera
  const auto edge_width = [&](double sigma) {
    RenderOptions o = exact();
    o.defocus_sigma_px = sigma;
    CameraRenderer renderer(config, o);
    camera::Frame f;
    renderer.render(scene, looking_down(1.0), TimePoint{0}, f);
    int partial = 0;
    for (int u = 300; u < 340; ++u) {
      const int g = f.color_bgr.at<cv::Vec3b>(240, u)[1];
      partial += g > 10 && g < 245 ? 1 : 0;
    }
    return partial;
  };
  EXPECT_LE(edge_width(0.0), 1);
  EXPECT_GE(edge_width(0.6), 2);
  EXPECT_GE(edge_width(1.5), 4);
}

}  // namespace
}  // namespace armlab::sim
