// The camera's intrinsics from checkerboard pictures: pictures the simulated camera renders of a
// printed board give back the camera.yaml they were rendered with, a distorting lens is recovered
// from its corners, the camera.yaml written reads back as the calibration, and folders that
// cannot give a calibration are refused with the file and the reason.

#include "armlab/vision/intrinsics_calibration.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "armlab/core/errors.hpp"
#include "intrinsics_fixture.hpp"
#include "support/property.hpp"

namespace armlab::vision {
namespace {

using testing::TempFolder;

bool mentions(const std::string& message, const std::string& part) {
  return message.find(part) != std::string::npos;
}

class IntrinsicsCalibrationTest : public ::testing::Test {
 protected:
  camera::CameraConfig camera =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  CheckerboardOptions board;

  // Rendered once for every test (twelve 640x480 frames).
  static const std::vector<cv::Mat>& pictures() {
    static const std::vector<cv::Mat> images = testing::render_checkerboards(
        camera::load_camera_config(armlab::testing::source_path("config/camera.yaml")),
        CheckerboardOptions{});
    return images;
  }
};

TEST_F(IntrinsicsCalibrationTest, RenderedPicturesGiveBackTheCameraTheyWereRenderedWith) {
  const TempFolder dir("intrinsics_rendered");
  dir.write(pictures());
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_TRUE(cal) << cal.error().message;
  const camera::Intrinsics& k = cal->intrinsics;
  const camera::Intrinsics& truth = camera.intrinsics;
  std::cout << cal->views.size() << " views, RMS " << cal->reprojection_rms_px << " px: fx "
            << k.fx_px << " fy " << k.fy_px << " cx " << k.cx_px << " cy " << k.cy_px << " k1 "
            << k.distortion.k1 << " k2 " << k.distortion.k2 << " (truth fx " << truth.fx_px
            << " fy " << truth.fy_px << " cx " << truth.cx_px << " cy " << truth.cy_px << ")\n";
  EXPECT_EQ(cal->views.size(), pictures().size());
  EXPECT_TRUE(cal->skipped.empty());
  EXPECT_EQ(k.width_px, truth.width_px);
  EXPECT_EQ(k.height_px, truth.height_px);
  EXPECT_NEAR(k.fx_px, truth.fx_px, 0.005 * truth.fx_px);
  EXPECT_NEAR(k.fy_px, truth.fy_px, 0.005 * truth.fy_px);
  EXPECT_NEAR(k.cx_px, truth.cx_px, 2.0);
  EXPECT_NEAR(k.cy_px, truth.cy_px, 2.0);
  // The pictures were rendered through camera.yaml's lens: a ray lands where the true camera puts
  // it, to half a pixel halfway to the image's corner and to 2 px at the corner itself (beyond
  // every view's board: the fit extrapolates there), though the lens alone moves the corner by
  // pixels.
  auto ray_to = [&](double u, double v) {
    return Eigen::Vector2d((u - truth.cx_px) / truth.fx_px, (v - truth.cy_px) / truth.fy_px);
  };
  EXPECT_GT((truth.pixel(ray_to(0, 0)) - Eigen::Vector2d(0, 0)).norm(), 1.0);
  EXPECT_LT((k.pixel(ray_to(0, 0)) - truth.pixel(ray_to(0, 0))).norm(), 2.0);
  EXPECT_LT((k.pixel(ray_to(160, 120)) - truth.pixel(ray_to(160, 120))).norm(), 0.5);
  EXPECT_LT(cal->reprojection_rms_px, 0.3);
  for (const auto& v : cal->views) EXPECT_LT(v.reprojection_rms_px, 0.5) << v.name;
}

TEST_F(IntrinsicsCalibrationTest, ADistortingLensIsRecoveredFromItsCorners) {
  camera::Intrinsics truth = camera.intrinsics;
  truth.distortion = camera::Distortion{-0.11, 0.09, 0.0012, -0.0008, 0.0};
  std::mt19937_64 rng(armlab::testing::property_seed());
  std::normal_distribution<double> noise(0.0, 0.05);  // px, about cornerSubPix's on a sharp board
  std::vector<CheckerboardView> views;
  for (const Transform& T_world_camera : testing::checkerboard_poses()) {
    CheckerboardView v{"view " + std::to_string(views.size()), {}, 0.0};
    for (int y = 0; y < board.inner_corners_y; ++y) {
      for (int x = 0; x < board.inner_corners_x; ++x) {
        const Vec3 p_world(x * board.square_m, y * board.square_m, 0.0);
        const auto px = truth.project(T_world_camera.inverse() * p_world);
        ASSERT_TRUE(px.has_value());
        v.corners_px.emplace_back(*px + Eigen::Vector2d(noise(rng), noise(rng)));
      }
    }
    views.push_back(std::move(v));
  }
  const auto cal = calibrate_views(views, truth.width_px, truth.height_px, board);
  ASSERT_TRUE(cal) << cal.error().message;
  const camera::Intrinsics& k = cal->intrinsics;
  EXPECT_NEAR(k.fx_px, truth.fx_px, 0.002 * truth.fx_px);
  EXPECT_NEAR(k.fy_px, truth.fy_px, 0.002 * truth.fy_px);
  EXPECT_NEAR(k.cx_px, truth.cx_px, 1.0);
  EXPECT_NEAR(k.cy_px, truth.cy_px, 1.0);
  EXPECT_NEAR(k.distortion.k1, truth.distortion.k1, 0.01);
  EXPECT_NEAR(k.distortion.k2, truth.distortion.k2, 0.03);
  EXPECT_NEAR(k.distortion.p1, truth.distortion.p1, 0.0005);
  EXPECT_NEAR(k.distortion.p2, truth.distortion.p2, 0.0005);
  EXPECT_NEAR(cal->reprojection_rms_px, 0.05 * std::sqrt(2.0), 0.02);
}

TEST_F(IntrinsicsCalibrationTest, TheCameraYamlWrittenReadsBackAsTheCalibration) {
  const TempFolder dir("intrinsics_yaml");
  dir.write(pictures());
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_TRUE(cal) << cal.error().message;
  const std::string text = camera_yaml(*cal, "RealSense D435", 30.0);
  EXPECT_TRUE(mentions(text, "RMS reprojection error")) << text;
  const auto file = dir.path / "camera.yaml";
  std::ofstream(file) << text;
  const camera::CameraConfig back = camera::load_camera_config(file);
  EXPECT_EQ(back.model, "RealSense D435");
  EXPECT_NEAR(back.intrinsics.fx_px, cal->intrinsics.fx_px, 1e-4);
  EXPECT_NEAR(back.intrinsics.cy_px, cal->intrinsics.cy_px, 1e-4);
  EXPECT_NEAR(back.intrinsics.distortion.k1, cal->intrinsics.distortion.k1, 1e-6);
  EXPECT_NEAR(back.intrinsics.distortion.p2, cal->intrinsics.distortion.p2, 1e-6);
  EXPECT_EQ(back.intrinsics.width_px, 640);
  EXPECT_DOUBLE_EQ(back.frame_rate_hz, 30.0);
}

TEST_F(IntrinsicsCalibrationTest, AFolderWithoutImagesIsRefusedSayingSo) {
  const auto missing = calibrate_intrinsics_folder("/nonexistent/armlab/pictures", board);
  ASSERT_FALSE(missing);
  EXPECT_TRUE(mentions(missing.error().message, "/nonexistent/armlab/pictures: no such folder"))
      << missing.error().message;
  const TempFolder dir("intrinsics_empty");
  std::ofstream(dir.path / "notes.txt") << "not a picture\n";
  const auto empty = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_FALSE(empty);
  EXPECT_TRUE(mentions(empty.error().message, "holds no images")) << empty.error().message;
}

TEST_F(IntrinsicsCalibrationTest, ACorruptImageIsRefusedByName) {
  const TempFolder dir("intrinsics_corrupt");
  dir.write({pictures()[0], pictures()[1]});
  std::ofstream(dir.path / "view_05.png") << "\x89PNG\r\n\x1a\n truncated";
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_FALSE(cal);
  EXPECT_TRUE(mentions(cal.error().message, "view_05.png: cannot be read as an image"))
      << cal.error().message;
}

TEST_F(IntrinsicsCalibrationTest, PicturesOfMixedSizesAreRefusedNamingBoth) {
  const TempFolder dir("intrinsics_sizes");
  dir.write({pictures()[0], pictures()[1]});
  cv::Mat small;
  cv::resize(pictures()[2], small, cv::Size(320, 240));
  cv::imwrite((dir.path / "view_09.png").string(), small);
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_FALSE(cal);
  const std::string& m = cal.error().message;
  EXPECT_TRUE(mentions(m, "view_09.png is 320x240 but view_00.png is 640x480")) << m;
}

TEST_F(IntrinsicsCalibrationTest, NoBoardInAnyPictureIsRefusedWithTheCornerCounts) {
  const TempFolder dir("intrinsics_no_board");
  dir.write({cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)),
             cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 200, 200))});
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_FALSE(cal);
  EXPECT_TRUE(mentions(cal.error().message, "no 9x6 checkerboard (inner corners) in any of the 2"))
      << cal.error().message;
  // The same pictures searched for a board of other counts are refused the same way.
  CheckerboardOptions other;
  other.inner_corners_x = 7;
  other.inner_corners_y = 5;
  const TempFolder boards("intrinsics_wrong_counts");
  boards.write({pictures()[0]});
  const auto wrong = calibrate_intrinsics_folder(boards.path, other);
  ASSERT_FALSE(wrong);
  EXPECT_TRUE(mentions(wrong.error().message, "no 7x5 checkerboard")) << wrong.error().message;
}

TEST_F(IntrinsicsCalibrationTest, TooFewPicturesWithTheBoardAreRefusedListingThem) {
  const TempFolder dir("intrinsics_few");
  dir.write({pictures()[0], pictures()[1]});
  dir.write({cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90))}, "blank");
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_FALSE(cal);
  const std::string& m = cal.error().message;
  EXPECT_TRUE(mentions(m, "found in 2 picture(s) (view_00.png, view_01.png); at least 4")) << m;
}

TEST_F(IntrinsicsCalibrationTest, PicturesWithoutTheBoardAreSkippedAndListed) {
  const TempFolder dir("intrinsics_skipped");
  dir.write(pictures());
  dir.write({cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90))}, "blank");
  const auto cal = calibrate_intrinsics_folder(dir.path, board);
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->views.size(), pictures().size());
  ASSERT_EQ(cal->skipped.size(), 1u);
  EXPECT_TRUE(mentions(cal->skipped[0], "blank_00.png: no 9x6 board")) << cal->skipped[0];
}

TEST_F(IntrinsicsCalibrationTest, BadBoardOptionsAreRefused) {
  CheckerboardOptions o;
  o.inner_corners_x = 2;
  EXPECT_THROW(o.validate(), ArmlabError);
  o = {};
  o.inner_corners_y = o.inner_corners_x;
  EXPECT_THROW(o.validate(), ArmlabError);
  o = {};
  o.square_m = 0.0;
  EXPECT_THROW(o.validate(), ArmlabError);
}

}  // namespace
}  // namespace armlab::vision
