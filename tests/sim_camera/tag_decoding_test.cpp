// Acceptance: the rendered tags decode with libapriltag at the camera's resolution and distance,
// and each corner lands within 0.5 px of the projection of its true world position.

#include <apriltag/apriltag.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "armlab/sim_camera/camera_renderer.hpp"
#include "sim_test_scenes.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

struct Detection {
  int id = -1;
  int hamming = 0;
  std::array<Eigen::Vector2d, 4> corners;
};

// libapriltag at full resolution (no decimation, no blur), one thread.
class Detector {
 public:
  explicit Detector(const TagFamily& family) : td_(apriltag_detector_create()) {
    apriltag_detector_add_family(td_, family.get());
    td_->quad_decimate = 1.0f;
    td_->quad_sigma = 0.0f;
    td_->nthreads = 1;
    td_->refine_edges = true;
  }
  ~Detector() { apriltag_detector_destroy(td_); }
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  // libapriltag puts the centre of pixel (u, v) at (u + 0.5, v + 0.5); the corners are converted
  // to the camera convention of frame.hpp (centre at (u, v)).
  std::vector<Detection> detect(const cv::Mat& bgr) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    image_u8_t im{grey.cols, grey.rows, static_cast<int32_t>(grey.step), grey.data};
    zarray_t* found = apriltag_detector_detect(td_, &im);
    std::vector<Detection> out;
    for (int i = 0; i < zarray_size(found); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found, i, &d);
      Detection det;
      det.id = d->id;
      det.hamming = d->hamming;
      for (int k = 0; k < 4; ++k)
        det.corners[k] = Eigen::Vector2d(d->p[k][0] - 0.5, d->p[k][1] - 0.5);
      out.push_back(det);
    }
    apriltag_detections_destroy(found);
    return out;
  }

 private:
  apriltag_detector_t* td_;
};

class TagDecoding : public ::testing::Test {
 protected:
  camera::CameraConfig config =
      camera::load_camera_config(armlab::testing::source_path("config/camera.yaml"));
  camera::BoardConfig board =
      camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  TagFamily family{board.tag_family};
  Detector detector{family};

  // Renders the board from `T_world_camera`, detects, and checks every tag; returns the worst
  // corner error in px.
  double check_all_tags(const Transform& T_world_camera, std::uint64_t seed, int blocks = 0) {
    CameraRenderer renderer(config, RenderOptions{seed});
    const RenderScene scene = testing::board_scene(board, family, blocks);
    camera::Frame frame;
    renderer.render(scene, T_world_camera, TimePoint{0}, frame);
    const auto detections = detector.detect(frame.color_bgr);
    const Transform T_camera_world = T_world_camera.inverse();
    double worst = 0.0;
    for (const camera::TagConfig& tag : board.tags) {
      int seen = 0;
      for (const Detection& d : detections) {
        if (d.id != tag.id) continue;
        ++seen;
        EXPECT_EQ(d.hamming, 0) << "tag " << tag.id;
        const auto truth = camera::tag_corners_world(tag);
        for (int k = 0; k < 4; ++k) {
          const auto expected = config.intrinsics.project(T_camera_world * truth[k]);
          EXPECT_TRUE(expected.has_value());
          if (!expected) continue;
          const double error = (d.corners[k] - *expected).norm();
          worst = std::max(worst, error);
          EXPECT_LT(error, 0.5) << "tag " << tag.id << " corner " << k << " detected at "
                                << d.corners[k].transpose() << ", truth " << expected->transpose();
        }
      }
      EXPECT_EQ(seen, 1) << "tag " << tag.id << " decoded " << seen << " times";
    }
    EXPECT_EQ(detections.size(), board.tags.size());
    return worst;
  }
};

TEST_F(TagDecoding, EveryLabTagDecodesFromTheLabMountWithCornersWithinHalfAPixel) {
  const double worst = check_all_tags(testing::lab_camera_pose(), 1);
  RecordProperty("worst_corner_error_px", std::to_string(worst));
}

TEST_F(TagDecoding, TagsDecodeFromRandomMountsAroundOneMetreWithBlocksOnTheBoard) {
  const auto seed = armlab::testing::property_seed();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> tilt(2.0, 8.0), yaw(-10.0, 10.0), height(0.95, 1.05);
  const auto count = armlab::testing::property_count(3);
  for (std::uint64_t i = 0; i < count; ++i) {
    const double t = tilt(rng), y = yaw(rng), h = height(rng);
    SCOPED_TRACE("seed " + std::to_string(seed) + " case " + std::to_string(i) + ": tilt " +
                 std::to_string(t) + " deg, yaw " + std::to_string(y) + " deg, height " +
                 std::to_string(h) + " m");
    check_all_tags(testing::lab_camera_pose(t, y, h), seed + i, 12);
  }
}

}  // namespace
}  // namespace armlab::sim
