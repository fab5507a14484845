#pragma once
// Timing of a fixed-rate loop: achieved rate, cycle time and wake-up latency percentiles, overruns.
// Fixed-size histograms (1 us bins up to 50 ms), so recording is realtime-safe; percentiles are
// read off the histogram, exact to the bin. One thread records; any thread may read a report at
// any time (every figure is a relaxed atomic: a report taken mid-cycle may be one cycle behind
// in some figures, never torn).

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "armlab/core/clock.hpp"

namespace armlab::control {

class LatencyHistogram {
 public:
  static constexpr int kBins = 50000;  // 1 us each; the last bin collects everything above
  void record(Duration d);
  void clear();
  std::uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  // p in [0, 1]; 0 when empty. Resolution 1 us.
  Duration percentile(double p) const;
  Duration max() const { return Duration{max_ns_.load(std::memory_order_relaxed)}; }
  Duration sum() const { return Duration{sum_ns_.load(std::memory_order_relaxed)}; }
  // How many were at most bounds[i], for rising bounds (a cumulative histogram, one pass), to
  // the microsecond: a value in a bound's own microsecond counts above it.
  template <std::size_t N>
  std::array<std::uint64_t, N> at_most(const std::array<Duration, N>& bounds) const {
    std::array<std::uint64_t, N> out{};
    std::uint64_t seen = 0;
    std::size_t b = 0;
    for (int i = 0; i < kBins && b < N; ++i) {
      // Bin i holds [i, i+1) us: all of it is at most a bound of i+1 us or more.
      while (b < N && bounds[b] < Duration{static_cast<std::int64_t>(i + 1) * 1000})
        out[b++] = seen;
      seen += bins_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
    }
    while (b < N) out[b++] = seen;
    return out;
  }

 private:
  std::array<std::atomic<std::uint32_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> max_ns_{0};
  std::atomic<std::int64_t> sum_ns_{0};
};

struct LoopReport {
  double target_rate_hz = 0.0;
  double achieved_rate_hz = 0.0;
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;  // cycles that finished after the next cycle's deadline
  Duration cycle_p50{0}, cycle_p99{0}, cycle_max{0};
  Duration wake_p50{0}, wake_p99{0}, wake_max{0};  // lateness of the wake-up behind the deadline
  // The wake-up lateness as a histogram: how many cycles woke at most kWakeBounds[i] late.
  static constexpr std::array<Duration, 10> kWakeBounds{
      Duration{10'000},    Duration{25'000},    Duration{50'000},    Duration{100'000},
      Duration{250'000},   Duration{500'000},   Duration{1'000'000}, Duration{2'500'000},
      Duration{5'000'000}, Duration{10'000'000}};
  std::array<std::uint64_t, kWakeBounds.size()> wake_at_most{};
  Duration wake_sum{0};
  // A table for people, times in us.
  std::string table() const;
};

class LoopStatistics {
 public:
  explicit LoopStatistics(Duration period) : period_(period) {}
  // One cycle: when it should have started, when it woke, when it finished. Realtime-safe.
  void record(TimePoint deadline, TimePoint woke, TimePoint finished);
  LoopReport report() const;
  void clear();

 private:
  Duration period_;
  LatencyHistogram cycle_;
  LatencyHistogram wake_;
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::int64_t> first_ns_{-1};
  std::atomic<std::int64_t> last_ns_{0};
};

}  // namespace armlab::control
