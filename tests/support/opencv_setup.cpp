// Linked into the tests that run a cell in their own process: OpenCV is set up there as it is in
// armlabd (armlab/camera/opencv_setup.hpp), so what the tests exercise, and what
// ThreadSanitizer sees, is the daemon's threading.

#include "armlab/camera/opencv_setup.hpp"

namespace {
const bool kOpencvSetUp = [] {
  armlab::camera::set_up_opencv();
  return true;
}();
}  // namespace
