#include "armlab/camera/camera_config.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "support/property.hpp"

namespace armlab::camera {
namespace {

CameraConfig parse(const std::string& text, std::vector<std::string>* errors = nullptr) {
  config::Diagnostics diag;
  auto doc = config::Document::parse(text, "camera.yaml", diag);
  config::Map root = doc.root();
  CameraConfig c = read_camera_config(root);
  root.finish();
  if (errors) {
    for (const auto& d : diag.items()) errors->push_back(d.str());
  }
  return c;
}

TEST(CameraConfig, TheShippedFileHoldsTheD435FactoryIntrinsics) {
  const CameraConfig c = load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  EXPECT_EQ(c.intrinsics.width_px, 640);
  EXPECT_EQ(c.intrinsics.height_px, 480);
  EXPECT_DOUBLE_EQ(c.intrinsics.fx_px, 608.0704);
  EXPECT_DOUBLE_EQ(c.intrinsics.fy_px, 608.2894);
  EXPECT_DOUBLE_EQ(c.intrinsics.cx_px, 317.8551);
  EXPECT_DOUBLE_EQ(c.intrinsics.cy_px, 239.5375);
  EXPECT_DOUBLE_EQ(c.frame_rate_hz, 30.0);
  EXPECT_DOUBLE_EQ(c.depth.noise_rms_at_1m_m, 0.0015);
  EXPECT_DOUBLE_EQ(c.depth.edge_step_m, 0.012);
  EXPECT_DOUBLE_EQ(c.colour.black_level, 0.03);
  EXPECT_DOUBLE_EQ(c.colour.white_balance_k, 5500.0);
}

TEST(CameraConfig, AMisspeltKeyIsReportedWithTheNearestKnownOne) {
  std::vector<std::string> errors;
  (void)parse(
      "width: 640\nheight: 480\nintrinsics: {fx: 600, fy: 600, cx: 320, cy: 240}\n"
      "depth: {noise_rms_at_1: 2 mm}\n",
      &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("camera.yaml:4"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("noise_rms_at_1m"), std::string::npos) << errors[0];
}

TEST(CameraConfig, AMissingFocalLengthIsReported) {
  std::vector<std::string> errors;
  (void)parse("width: 640\nheight: 480\nintrinsics: {fy: 600, cx: 320, cy: 240}\n", &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("fx"), std::string::npos) << errors[0];
}

TEST(CameraConfig, ValidateNamesTheFieldOutOfRange) {
  CameraConfig c =
      parse("width: 640\nheight: 480\nintrinsics: {fx: 600, fy: 600, cx: 320, cy: 240}\n");
  EXPECT_NO_THROW(c.validate());
  c.depth.max_range_m = 0.1;
  try {
    c.validate();
    FAIL() << "a max range below the min range must not validate";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    EXPECT_EQ(e.diagnostics()[0].key_path, "depth.max_range");
  }
}

TEST(CameraConfig, LensDistortionIsReadAndAnImplausibleTermIsRefused) {
  CameraConfig c = parse(
      "width: 640\nheight: 480\nintrinsics: {fx: 600, fy: 600, cx: 320, cy: 240}\n"
      "distortion: {k1: 0.11, k2: -0.24, p1: 0.001, p2: -0.0005}\n");
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion.k1, 0.11);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion.k2, -0.24);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion.p1, 0.001);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion.p2, -0.0005);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion.k3, 0.0);
  EXPECT_NO_THROW(c.validate());
  c.intrinsics.distortion.p2 = 0.5;
  try {
    c.validate();
    FAIL() << "a tangential term of 0.5 must not validate";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    EXPECT_EQ(e.diagnostics()[0].key_path, "distortion.p2");
  }
  std::vector<std::string> errors;
  (void)parse(
      "width: 640\nheight: 480\nintrinsics: {fx: 600, fy: 600, cx: 320, cy: 240}\n"
      "distortion: {k4: 0.1}\n",
      &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("camera.yaml:4"), std::string::npos) << errors[0];
}

}  // namespace
}  // namespace armlab::camera
