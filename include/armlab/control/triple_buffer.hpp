#pragma once
// A lock-free triple buffer: one writer publishes the newest value, one reader takes the newest
// value, neither ever waits. The control thread publishes arm state through it every tick.
// T must be copyable; publish() and read() are realtime-safe (no allocation, no locks).

#include <array>
#include <atomic>
#include <cstdint>

namespace armlab::control {

template <class T>
class TripleBuffer {
 public:
  TripleBuffer() = default;
  explicit TripleBuffer(const T& initial) { slots_.fill(initial); }

  // Writer side: fill the slot returned by write_slot(), then publish().
  T& write_slot() { return slots_[write_]; }
  void publish() {
    // Hand the written slot over and take back whichever slot was spare.
    const std::uint8_t previous =
        shared_.exchange(static_cast<std::uint8_t>(write_ | kFresh), std::memory_order_acq_rel);
    write_ = previous & kIndex;
  }
  void publish(const T& value) {
    write_slot() = value;
    publish();
  }

  // Reader side: the newest published value (the same one again if nothing new came).
  const T& read() {
    if (shared_.load(std::memory_order_relaxed) & kFresh) {
      const std::uint8_t previous = shared_.exchange(read_, std::memory_order_acq_rel);
      read_ = previous & kIndex;
    }
    return slots_[read_];
  }
  // Whether a value newer than the last read() is waiting.
  bool fresh() const { return (shared_.load(std::memory_order_acquire) & kFresh) != 0; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  std::array<T, 3> slots_{};
  std::atomic<std::uint8_t> shared_{1};
  std::uint8_t write_ = 0;
  std::uint8_t read_ = 2;
};

}  // namespace armlab::control
