// The Prometheus text written by MetricsText, read back by a parser of the exposition format
// written here from its grammar (not from the writer): families, types, labels, escapes, values.

#include "armlab/web/metrics_text.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "support/prometheus_text.hpp"

namespace armlab::web {
namespace {

using testing::parse_exposition;
using testing::Parsed;

TEST(MetricsText, WhatItWritesParsesAsTheExpositionFormat) {
  MetricsText m;
  m.counter("armlabd_loop_cycles_total", "Control periods run", 12345);
  m.gauge("armlabd_loop_rate_hz", "Achieved rate", 199.8);
  m.counter("armlabd_bus_timeouts_total", "Reads unanswered", 3, {{"servo", "1"}});
  m.counter("armlabd_bus_timeouts_total", "Reads unanswered", 0, {{"servo", "2"}});
  m.gauge("armlabd_task_info", "A task \\ with \"quotes\"\nand a newline", 1,
          {{"name", "say \"hi\"\\\n"}, {"state", "done"}});
  m.gauge("armlabd_world_age_seconds", "Age", INFINITY);
  const Parsed p = parse_exposition(m.text());
  EXPECT_TRUE(p.errors.empty()) << p.errors.front() << "\n" << m.text();
  EXPECT_EQ(p.types.at("armlabd_loop_cycles_total"), "counter");
  EXPECT_EQ(p.types.at("armlabd_loop_rate_hz"), "gauge");
  EXPECT_EQ(p.types.size(), 5u);  // one TYPE for the two servos' samples
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_cycles_total"), 12345);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_rate_hz"), 199.8);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_bus_timeouts_total{servo=\"1\"}"), 3);
  EXPECT_EQ(p.samples.count("armlabd_task_info{name=\"say \\\"hi\\\"\\\\\\n\",state=\"done\"}"), 1u)
      << m.text();
  EXPECT_TRUE(std::isinf(p.samples.at("armlabd_world_age_seconds")));
}

TEST(MetricsText, AHistogramHasItsBucketsUpToInfinityItsSumAndItsCount) {
  MetricsText m;
  m.histogram("armlabd_loop_wake_late_histogram_seconds", "Wake-up lateness", {1e-5, 2.5e-5, 1e-4},
              {10, 40, 95}, 100, 0.004);
  const Parsed p = parse_exposition(m.text());
  EXPECT_TRUE(p.errors.empty()) << p.errors.front() << "\n" << m.text();
  EXPECT_EQ(p.types.at("armlabd_loop_wake_late_histogram_seconds"), "histogram");
  EXPECT_EQ(p.types.size(), 1u);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_wake_late_histogram_seconds_bucket{le=\"1e-05\"}"),
                   10);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_wake_late_histogram_seconds_bucket{le=\"0.0001\"}"),
                   95);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_wake_late_histogram_seconds_bucket{le=\"+Inf\"}"),
                   100);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_wake_late_histogram_seconds_count"), 100);
  EXPECT_DOUBLE_EQ(p.samples.at("armlabd_loop_wake_late_histogram_seconds_sum"), 0.004);
  // A histogram's sample names are its family's only: a stray _bucket is caught.
  EXPECT_FALSE(parse_exposition("# TYPE a gauge\na_bucket 1\n").errors.empty());
}

TEST(MetricsText, TheParserHereCatchesWhatIsNotTheFormat) {
  // (So the test above could fail: each of these is a mistake the writer must not make.)
  EXPECT_FALSE(parse_exposition("x 1\n").errors.empty());  // no TYPE
  EXPECT_FALSE(parse_exposition("# TYPE x counter\n# TYPE x counter\nx 1\n").errors.empty());
  EXPECT_FALSE(parse_exposition("# TYPE x counter\nx{a=\"b\nc\"} 1\n").errors.empty());
  EXPECT_FALSE(parse_exposition("# TYPE x counter\nx one\n").errors.empty());
  EXPECT_FALSE(parse_exposition("# TYPE 9x counter\n").errors.empty());
}

}  // namespace
}  // namespace armlab::web
