#include "armlab/camera/opencv_threads.hpp"

#include <opencv2/core/utility.hpp>

namespace armlab::camera {

void run_opencv_on_calling_threads() {
  cv::setNumThreads(0);  // 0: no pool; each parallel_for_ runs sequentially on its caller
}

}  // namespace armlab::camera
