#pragma once
// Time is passed in, never read from a global: every component is a step function of explicit
// time, so the same code runs threaded on the monotonic clock or in lockstep on a virtual clock.

#include <chrono>
#include <cstdint>

namespace armlab {

// Nanoseconds since the clock's epoch (CLOCK_MONOTONIC for the real clock, 0 for a virtual one).
using Duration = std::chrono::nanoseconds;
using TimePoint = std::chrono::nanoseconds;

constexpr double to_seconds(Duration d) {
  return std::chrono::duration<double>(d).count();
}
constexpr Duration from_seconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}

class Clock {
 public:
  virtual ~Clock() = default;
  // Realtime-safe.
  virtual TimePoint now() const = 0;
};

// CLOCK_MONOTONIC.
class MonotonicClock final : public Clock {
 public:
  TimePoint now() const override;
};

// A clock that moves only when told; lockstep runs and tests use it.
class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(TimePoint start = TimePoint{0}) : now_(start) {}
  TimePoint now() const override { return now_; }
  void advance(Duration dt) { now_ += dt; }
  void set(TimePoint t) { now_ = t; }

 private:
  TimePoint now_;
};

}  // namespace armlab
