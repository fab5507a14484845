#pragma once
// The camera's thread (design.md: camera source -> frame indices -> vision thread): at the
// source's frame rate it acquires a pool slot, grabs into it and posts the index to the mailbox
// the vision thread takes from (drop-oldest). A thin wrapper: the source is a step function of the
// time it is given (the simulated camera renders then, a replay reads its next snapshot, a
// RealSense would hand over its newest frame), the thread only calls it on a schedule.
//
// Owns its thread (RAII: the destructor stops and joins). Counters are safe to read while it runs.

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "armlab/camera/frame_mailbox.hpp"
#include "armlab/camera/frame_pool.hpp"
#include "armlab/camera/frame_source.hpp"
#include "armlab/core/clock.hpp"

namespace armlab::cell {

struct CameraThreadStats {
  std::uint64_t frames = 0;   // grabbed and posted
  std::uint64_t no_slot = 0;  // every pool slot was in use: a frame skipped
  std::uint64_t errors = 0;   // the source failed (last_error() says why)
  bool ended = false;         // a finite source (a replay) has no more frames
};

class CameraThread {
 public:
  // `poll_hz`: how often it asks the source (a little faster than the frame rate, so a due frame
  // is grabbed within one poll period). All references must outlive the thread. Throws
  // ArmlabError for a pool of fewer than 3 frames (one with the camera, one in the mailbox, one
  // with vision: fewer and vision would be handed stale frames) or poll_hz <= 0.
  CameraThread(camera::FrameSource& source, camera::FramePool& pool, camera::FrameMailbox& mailbox,
               const Clock& clock, double poll_hz);
  ~CameraThread();
  CameraThread(const CameraThread&) = delete;
  CameraThread& operator=(const CameraThread&) = delete;

  void start();
  void stop();  // idempotent
  CameraThreadStats stats() const;
  // The source's first error (what went wrong first usually explains the rest); read after stop().
  const std::string& first_error() const { return error_; }

 private:
  void run(const std::stop_token& stop);

  camera::FrameSource& source_;
  camera::FramePool& pool_;
  camera::FrameMailbox& mailbox_;
  const Clock& clock_;
  Duration period_;
  std::atomic<std::uint64_t> frames_{0}, no_slot_{0}, errors_{0};
  std::atomic<bool> ended_{false};
  std::string error_;
  std::jthread thread_;
};

}  // namespace armlab::cell
