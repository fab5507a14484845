#pragma once
// Internal to the camera renderer: the lens. The scene is rasterized through a pinhole into a
// scratch image a few pixels larger than the output (so it covers every ray the distorted image
// sees), then each output pixel samples the scratch image where its ray lands: the maps are built
// once from the intrinsics (Intrinsics::normalised undoes the lens), so the picture carries the
// Brown-Conrady distortion of camera.yaml and vision must undo it. With no distortion the maps are
// the identity and the sampling is exact.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "armlab/camera/frame.hpp"

namespace armlab::sim::detail {

class LensMaps {
 public:
  // Set-up (allocates).
  explicit LensMaps(const camera::Intrinsics& out);

  // The pinhole camera of the scratch image: same focal lengths, principal point moved by the
  // margins, no distortion.
  const camera::Intrinsics& scratch() const { return scratch_; }
  // For cv::remap (fixed point, bilinear): output pixel -> scratch pixel.
  const cv::Mat& map_xy() const { return map_xy_; }
  const cv::Mat& map_fraction() const { return map_fraction_; }
  // Per output pixel (row-major): the scratch pixel to its upper left and where the ray falls
  // between it and the next one (0..1 in x and y). Always inside the scratch image with its
  // right and lower neighbours.
  const std::vector<std::int32_t>& index() const { return index_; }
  const std::vector<float>& fraction_x() const { return fraction_x_; }
  const std::vector<float>& fraction_y() const { return fraction_y_; }

 private:
  camera::Intrinsics scratch_;
  cv::Mat map_xy_;
  cv::Mat map_fraction_;
  std::vector<std::int32_t> index_;
  std::vector<float> fraction_x_;
  std::vector<float> fraction_y_;
};

}  // namespace armlab::sim::detail
