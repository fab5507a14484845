#include "armlab/control/loop_statistics.hpp"

#include <gtest/gtest.h>

namespace armlab::control {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

TEST(LatencyHistogram, PercentilesComeFromTheRecordedValues) {
  LatencyHistogram h;
  for (int i = 1; i <= 100; ++i) h.record(microseconds(i));
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.percentile(0.5), microseconds(50));
  EXPECT_EQ(h.percentile(0.99), microseconds(99));
  EXPECT_EQ(h.percentile(1.0), microseconds(100));
  EXPECT_EQ(h.max(), microseconds(100));
}

TEST(LatencyHistogram, AtMostCountsWhatFellBelowEachBoundAndTheSumAddsUp) {
  LatencyHistogram h;
  for (int i = 1; i <= 100; ++i) h.record(microseconds(i));
  h.record(milliseconds(80));  // beyond the range: above every bound but the last
  const auto at_most = h.at_most(std::array<Duration, 4>{microseconds(10), microseconds(50),
                                                         microseconds(101), milliseconds(100)});
  EXPECT_EQ(at_most[0], 9u);  // 1..9 us (a value in the bound's own microsecond counts above)
  EXPECT_EQ(at_most[1], 49u);
  EXPECT_EQ(at_most[2], 100u);
  EXPECT_EQ(at_most[3], 101u);
  EXPECT_EQ(h.sum(), microseconds(5050) + milliseconds(80));
  h.clear();
  EXPECT_EQ(h.sum(), Duration{0});
}

TEST(LatencyHistogram, ValuesBeyondTheRangeStillCountAndKeepTheirMax) {
  LatencyHistogram h;
  h.record(milliseconds(80));
  h.record(microseconds(3));
  EXPECT_EQ(h.max(), milliseconds(80));
  EXPECT_EQ(h.percentile(1.0), milliseconds(80));
  EXPECT_EQ(h.percentile(0.0), microseconds(3));
}

TEST(LoopStatistics, RateOverrunsAndJitterOfASimulatedLoop) {
  const Duration period = milliseconds(5);
  LoopStatistics s(period);
  TimePoint deadline{0};
  for (int i = 0; i < 1000; ++i) {
    // Every 100th cycle wakes a period and a half late: it finishes past the next deadline.
    const Duration late = (i % 100 == 99) ? microseconds(7500) : microseconds(20 + i % 7);
    s.record(deadline, deadline + late, deadline + late + microseconds(300));
    deadline += period;
  }
  const LoopReport r = s.report();
  EXPECT_EQ(r.cycles, 1000u);
  EXPECT_EQ(r.overruns, 10u);
  EXPECT_NEAR(r.achieved_rate_hz, 200.0, 1e-9);
  EXPECT_EQ(r.cycle_p50, microseconds(300));
  EXPECT_EQ(r.wake_max, microseconds(7500));
  EXPECT_LE(r.wake_p50, microseconds(26));
  EXPECT_NE(r.table().find("10 overruns"), std::string::npos);
}

}  // namespace
}  // namespace armlab::control
