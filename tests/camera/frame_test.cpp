#include "armlab/camera/frame.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace armlab::camera {
namespace {

Intrinsics d435() {
  return Intrinsics{640, 480, 608.0704, 608.2894, 317.8551, 239.5375, {}};
}

TEST(Intrinsics, ProjectsAPointOnTheAxisToThePrincipalPoint) {
  const auto p = d435().project(Vec3(0.0, 0.0, 1.0));
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ(p->x(), 317.8551);
  EXPECT_DOUBLE_EQ(p->y(), 239.5375);
}

TEST(Intrinsics, ProjectsAnOffAxisPointWithTheFocalLengths) {
  // 0.1 m right and 0.05 m down at 1 m: 60.807 px right, 30.414 px down.
  const auto p = d435().project(Vec3(0.1, 0.05, 1.0));
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), 317.8551 + 60.80704, 1e-9);
  EXPECT_NEAR(p->y(), 239.5375 + 30.41447, 1e-9);
}

TEST(Intrinsics, RejectsPointsBehindTheCamera) {
  EXPECT_FALSE(d435().project(Vec3(0.0, 0.0, -1.0)).has_value());
  EXPECT_FALSE(d435().project(Vec3(0.1, 0.0, 0.0)).has_value());
}

TEST(Intrinsics, UnprojectInvertsProject) {
  const Vec3 p(-0.21, 0.13, 0.97);
  const auto uv = d435().project(p);
  ASSERT_TRUE(uv.has_value());
  const Vec3 back = d435().unproject(uv->x(), uv->y(), p.z());
  EXPECT_NEAR((back - p).norm(), 0.0, 1e-12);
}

TEST(Distortion, RadialAndTangentialTermsMoveAPointAsBrownConradyDefinesThem) {
  // (x, y) = (0.2, 0.1): r^2 = 0.05. k1 = 0.1 alone scales by 1 + 0.1 * 0.05 = 1.005.
  Distortion radial;
  radial.k1 = 0.1;
  const Eigen::Vector2d r = radial.distort({0.2, 0.1});
  EXPECT_NEAR(r.x(), 0.201, 1e-15);
  EXPECT_NEAR(r.y(), 0.1005, 1e-15);
  // p1 = 0.01 alone: dx = 2 p1 x y = 0.0004, dy = p1 (r^2 + 2 y^2) = 0.0007.
  Distortion tangential;
  tangential.p1 = 0.01;
  const Eigen::Vector2d t = tangential.distort({0.2, 0.1});
  EXPECT_NEAR(t.x(), 0.2004, 1e-15);
  EXPECT_NEAR(t.y(), 0.1007, 1e-15);
  // p2 = 0.01 alone: dx = p2 (r^2 + 2 x^2) = 0.0013, dy = 2 p2 x y = 0.0004.
  Distortion other;
  other.p2 = 0.01;
  const Eigen::Vector2d o = other.distort({0.2, 0.1});
  EXPECT_NEAR(o.x(), 0.2013, 1e-15);
  EXPECT_NEAR(o.y(), 0.1004, 1e-15);
}

TEST(Distortion, UndistortInvertsDistortAcrossTheWholeImage) {
  Intrinsics k = d435();
  k.distortion = Distortion{0.12, -0.25, 0.0015, -0.001, 0.1};
  double worst_px = 0.0;
  for (double u = 0.0; u <= 640.0; u += 32.0) {
    for (double v = 0.0; v <= 480.0; v += 32.0) {
      const Vec3 p = k.unproject(u, v, 0.9);
      const auto back = k.project(p);
      ASSERT_TRUE(back.has_value());
      worst_px = std::max(worst_px, (*back - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-6);
}

TEST(Distortion, APinholeLeavesProjectionAsItWas) {
  Intrinsics k = d435();
  EXPECT_FALSE(k.distortion.any());
  k.distortion.k2 = 0.05;
  EXPECT_TRUE(k.distortion.any());
  // A corner point moves under k2 but the principal point never does.
  const Vec3 corner(0.3, 0.2, 1.0);
  EXPECT_GT((*k.project(corner) - *d435().project(corner)).norm(), 0.1);
  EXPECT_NEAR((*k.project(Vec3(0, 0, 1)) - *d435().project(Vec3(0, 0, 1))).norm(), 0.0, 1e-12);
}

TEST(Frame, AllocateSizesBothImagesAndCopyReusesBuffers) {
  Frame a;
  a.allocate(d435());
  EXPECT_TRUE(a.matches(d435()));
  EXPECT_EQ(a.color_bgr.type(), CV_8UC3);
  EXPECT_EQ(a.depth_mm.type(), CV_16UC1);
  a.color_bgr.setTo(cv::Scalar(1, 2, 3));
  a.depth_mm.setTo(1000);
  a.time = TimePoint{42};
  a.sequence = 7;

  Frame b;
  b.allocate(d435());
  const uchar* colour_buffer = b.color_bgr.data;
  copy_frame(a, b);
  EXPECT_EQ(b.color_bgr.data, colour_buffer);
  EXPECT_EQ(b.color_bgr.at<cv::Vec3b>(100, 200), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(b.depth_mm.at<std::uint16_t>(479, 639), 1000);
  EXPECT_EQ(b.time, TimePoint{42});
  EXPECT_EQ(b.sequence, 7u);
}

}  // namespace
}  // namespace armlab::camera
