#pragma once
// Hands frames from the camera thread to the vision thread, newest first. The camera grabs into a
// pool slot it acquired and posts the slot's index; posting over an index the vision thread has
// not taken yet gives that older slot back to the pool (drop-oldest, one deep: vision always works
// on the newest frame and never falls behind the camera). take() hands the newest index over; its
// taker releases it to the pool when done. Every slot is always in exactly one place: free, with
// the camera, in the mailbox or with vision.
//
// One producer, one consumer. Lock-free (one atomic exchange per post or take); never allocates.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "armlab/camera/frame_pool.hpp"

namespace armlab::camera {

class FrameMailbox {
 public:
  explicit FrameMailbox(FramePool& pool) : pool_(pool) {}
  FrameMailbox(const FrameMailbox&) = delete;
  FrameMailbox& operator=(const FrameMailbox&) = delete;
  // Gives an untaken frame back to the pool.
  ~FrameMailbox() { (void)drop(); }

  // Camera side: `index` (acquired from the pool and filled) is now the newest frame. Returns true
  // when an older, untaken frame was dropped.
  bool post(std::size_t index) {
    posted_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t old =
        slot_.exchange(static_cast<std::int64_t>(index), std::memory_order_acq_rel);
    if (old < 0) return false;
    pool_.release(static_cast<std::size_t>(old));
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  // Vision side: the newest frame's slot, now the caller's (release it to the pool when done).
  [[nodiscard]] std::optional<std::size_t> take() {
    const std::int64_t index = slot_.exchange(kEmpty, std::memory_order_acq_rel);
    if (index < 0) return std::nullopt;
    return static_cast<std::size_t>(index);
  }

  // Empties the mailbox, giving its frame back to the pool; true if there was one.
  bool drop() {
    const std::int64_t index = slot_.exchange(kEmpty, std::memory_order_acq_rel);
    if (index < 0) return false;
    pool_.release(static_cast<std::size_t>(index));
    return true;
  }

  std::uint64_t posted() const { return posted_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::int64_t kEmpty = -1;
  FramePool& pool_;
  std::atomic<std::int64_t> slot_{kEmpty};
  std::atomic<std::uint64_t> posted_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace armlab::camera
