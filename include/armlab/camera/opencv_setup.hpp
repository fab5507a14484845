#pragma once
// How the daemon's process uses OpenCV. Process-wide; call once at start-up, before any thread
// uses OpenCV and before the cell's threads start.
//
// - No thread pool. OpenCV's own loops (the cv::parallel_for_ inside remap, cvtColor, blur, ...)
//   would run on a TBB pool of one worker per core, whose workers spin for a while after each
//   loop: on the arm's 2-core PC that pool takes the control thread's core, and ThreadSanitizer
//   cannot see TBB's hand-offs (neither library is instrumented), so it reports every buffer a
//   worker allocated and our thread freed. Every OpenCV function runs on the thread that calls it.
// - The image codecs loaded. imgcodecs builds its codec registry on the first imread/imwrite,
//   registering GDAL's drivers (11 ms of a first PNG encode's 14 ms here). Done at start-up, that
//   does not fall on the first snapshot or replay frame with the arm moving. Under
//   ThreadSanitizer it matters more: GDAL's registration trips a (suppressed) lock-order report
//   whose symbolisation holds TSan's thread registry for about half a second, stopping every
//   other thread at its next sleep, the servo emulator's included.

namespace armlab::camera {

void set_up_opencv();

}  // namespace armlab::camera
