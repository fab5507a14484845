#include "armlab/cell/camera_thread.hpp"

#include "armlab/core/errors.hpp"

namespace armlab::cell {

CameraThread::CameraThread(camera::FrameSource& source, camera::FramePool& pool,
                           camera::FrameMailbox& mailbox, const Clock& clock, double poll_hz)
    : source_(source),
      pool_(pool),
      mailbox_(mailbox),
      clock_(clock),
      period_(from_seconds(1.0 / poll_hz)) {
  if (pool.size() < 3) {
    throw ArmlabError("camera thread: a frame pool of " + std::to_string(pool.size()) +
                      " frames; it needs at least 3 (camera, mailbox, vision)");
  }
  if (!(poll_hz > 0.0))
    throw ArmlabError("camera thread: poll rate " + std::to_string(poll_hz) +
                      " Hz; it must be above 0");
}

CameraThread::~CameraThread() {
  stop();
}

void CameraThread::start() {
  if (thread_.joinable()) return;
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

void CameraThread::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  thread_.join();
}

CameraThreadStats CameraThread::stats() const {
  return {frames_.load(), no_slot_.load(), errors_.load(), ended_.load()};
}

void CameraThread::run(const std::stop_token& stop) {
  TimePoint next = clock_.now();
  while (!stop.stop_requested() && !ended_.load()) {
    if (const auto slot = pool_.acquire()) {
      switch (source_.grab(clock_.now(), pool_.frame(*slot))) {
        case camera::GrabResult::kFrame:
          mailbox_.post(*slot);
          frames_.fetch_add(1);
          break;
        case camera::GrabResult::kNotReady:
          pool_.release(*slot);
          break;
        case camera::GrabResult::kEnd:
          pool_.release(*slot);
          ended_.store(true);
          break;
        case camera::GrabResult::kError:
          pool_.release(*slot);
          if (errors_.fetch_add(1) == 0) error_ = source_.last_error();
          break;
      }
    } else {
      no_slot_.fetch_add(1);
    }
    next += period_;
    const Duration wait = next - clock_.now();
    if (wait > Duration{0})
      std::this_thread::sleep_for(wait);
    else
      next = clock_.now();  // a slow render: no catching up with a burst
  }
}

}  // namespace armlab::cell
