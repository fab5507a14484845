#include "armlab/control/loop_statistics.hpp"

#include <algorithm>
#include <cstdio>

namespace armlab::control {

// The recording thread is the only writer: plain load-then-store keeps each update one cheap
// store, and readers on other threads see whole values.
constexpr auto kRelaxed = std::memory_order_relaxed;

void LatencyHistogram::record(Duration d) {
  const auto us = std::clamp<std::int64_t>(d.count() / 1000, 0, kBins - 1);
  auto& bin = bins_[static_cast<std::size_t>(us)];
  bin.store(bin.load(kRelaxed) + 1, kRelaxed);
  count_.store(count_.load(kRelaxed) + 1, kRelaxed);
  if (d.count() > max_ns_.load(kRelaxed)) max_ns_.store(d.count(), kRelaxed);
  sum_ns_.store(sum_ns_.load(kRelaxed) + std::max<std::int64_t>(d.count(), 0), kRelaxed);
}

void LatencyHistogram::clear() {
  for (auto& bin : bins_) bin.store(0, kRelaxed);
  count_.store(0, kRelaxed);
  max_ns_.store(0, kRelaxed);
  sum_ns_.store(0, kRelaxed);
}

Duration LatencyHistogram::percentile(double p) const {
  const std::uint64_t count = count_.load(kRelaxed);
  const Duration max_d = max();
  if (count == 0) return Duration{0};
  const auto rank =
      static_cast<std::uint64_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(count - 1)) + 1;
  std::uint64_t seen = 0;
  for (int i = 0; i < kBins; ++i) {
    seen += bins_[static_cast<std::size_t>(i)].load(kRelaxed);
    // The last bin collects everything beyond the range: the only value known there is the max.
    if (seen >= rank)
      return i == kBins - 1 ? max_d
                            : std::min(Duration{static_cast<std::int64_t>(i) * 1000}, max_d);
  }
  return max_d;
}

void LoopStatistics::record(TimePoint deadline, TimePoint woke, TimePoint finished) {
  if (first_ns_.load(kRelaxed) < 0) first_ns_.store(deadline.count(), kRelaxed);
  last_ns_.store(deadline.count(), kRelaxed);
  wake_.record(woke - deadline);
  cycle_.record(finished - woke);
  // The cycle ran into the next one's deadline: that tick is late or skipped.
  if (finished - deadline > period_) overruns_.store(overruns_.load(kRelaxed) + 1, kRelaxed);
}

LoopReport LoopStatistics::report() const {
  LoopReport r;
  r.target_rate_hz = 1.0 / to_seconds(period_);
  r.cycles = cycle_.count();
  r.overruns = overruns_.load(kRelaxed);
  const TimePoint first{first_ns_.load(kRelaxed)};
  const TimePoint last{last_ns_.load(kRelaxed)};
  if (r.cycles > 1 && first.count() >= 0 && last > first)
    r.achieved_rate_hz = static_cast<double>(r.cycles - 1) / to_seconds(last - first);
  r.cycle_p50 = cycle_.percentile(0.5);
  r.cycle_p99 = cycle_.percentile(0.99);
  r.cycle_max = cycle_.max();
  r.wake_p50 = wake_.percentile(0.5);
  r.wake_p99 = wake_.percentile(0.99);
  r.wake_max = wake_.max();
  r.wake_at_most = wake_.at_most(LoopReport::kWakeBounds);
  r.wake_sum = wake_.sum();
  return r;
}

void LoopStatistics::clear() {
  cycle_.clear();
  wake_.clear();
  overruns_.store(0, kRelaxed);
  first_ns_.store(-1, kRelaxed);
}

std::string LoopReport::table() const {
  auto us = [](Duration d) { return static_cast<double>(d.count()) / 1000.0; };
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "rate      %8.2f Hz achieved of %.2f Hz, %llu cycles, %llu overruns\n"
                "cycle     p50 %8.1f us   p99 %8.1f us   max %8.1f us\n"
                "wake-up   p50 %8.1f us   p99 %8.1f us   max %8.1f us (late behind the deadline)\n",
                achieved_rate_hz, target_rate_hz, static_cast<unsigned long long>(cycles),
                static_cast<unsigned long long>(overruns), us(cycle_p50), us(cycle_p99),
                us(cycle_max), us(wake_p50), us(wake_p99), us(wake_max));
  return buf;
}

}  // namespace armlab::control
