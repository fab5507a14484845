#pragma once
// OpenCV's own loops (the cv::parallel_for_ inside remap, cvtColor, blur, ...) run on a TBB pool
// of one worker per core, and TBB's workers spin for a while after each loop. On the arm's 2-core
// PC that pool takes the control thread's core, and ThreadSanitizer cannot see TBB's hand-offs
// (neither library is instrumented), so it reports every buffer a worker allocated and our
// thread freed. The daemon's threads are its own: after this call every OpenCV function runs on
// the thread that calls it (the camera thread, the vision thread). Process-wide; call it once at
// start-up, before any thread uses OpenCV.

namespace armlab::camera {

void run_opencv_on_calling_threads();

}  // namespace armlab::camera
