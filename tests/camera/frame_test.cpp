#include "armlab/camera/frame.hpp"

#include <gtest/gtest.h>

namespace armlab::camera {
namespace {

Intrinsics d435() {
  return Intrinsics{640, 480, 608.0704, 608.2894, 317.8551, 239.5375};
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
