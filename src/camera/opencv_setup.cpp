#include "armlab/camera/opencv_setup.hpp"

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

namespace armlab::camera {

void set_up_opencv() {
  cv::setNumThreads(0);  // 0: no pool; each parallel_for_ runs sequentially on its caller
  // Any codec call builds the registry; a 1x1 PNG is the cheapest that surely does.
  std::vector<unsigned char> png;
  (void)cv::imencode(".png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)), png);
}

}  // namespace armlab::camera
