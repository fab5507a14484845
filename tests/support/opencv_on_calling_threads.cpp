// Linked into the tests that run a cell in their own process: OpenCV runs on the calling threads
// there as it does in armlabd (armlab/camera/opencv_threads.hpp), so what the tests exercise,
// and what ThreadSanitizer sees, is the daemon's threading.

#include "armlab/camera/opencv_threads.hpp"

namespace {
const bool kOpencvOnCallingThreads = [] {
  armlab::camera::run_opencv_on_calling_threads();
  return true;
}();
}  // namespace
