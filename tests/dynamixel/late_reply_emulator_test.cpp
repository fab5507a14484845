// Late replies for real: the X430 emulator behind a pty holds back a share of its replies (the
// `delay` fault) past the bus's deadline, so they arrive while the bus waits for later requests.
// Reads alternate between two registers of the same size with different values; a read may fail,
// but it must never return the other register's value.

#include <gtest/gtest.h>

#include <memory>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "support/property.hpp"

namespace armlab::dynamixel {
namespace {

using namespace std::chrono_literals;

constexpr std::int64_t kMin = 1000;  // Min Position Limit of every servo
constexpr std::int64_t kMax = 3000;  // Max Position Limit

struct DelayingServos {
  explicit DelayingServos(std::uint64_t seed)
      : server(servos(seed), clock), port(server.path(), serial(), clock) {}

  static SerialOptions serial() {
    SerialOptions o;
    o.usb_serial_sysfs = "/nonexistent";
    o.margin = 4ms;
    return o;
  }
  static std::unique_ptr<sim::ServoBus> servos(std::uint64_t seed) {
    sim::FaultConfig f;
    f.seed = seed;
    f.delay_reply_fraction = 0.3;
    f.delay_s = 0.0075;  // one and a half reply deadlines (1 ms latency timer + 4 ms margin)
    auto bus = std::make_unique<sim::ServoBus>(f);
    for (std::uint8_t id : {1, 2}) {
      sim::ServoConfig c;
      c.id = id;
      c.baud_rate = 3;  // 1 Mbps
      c.return_delay_time = 0;
      c.min_position_limit = static_cast<std::int32_t>(kMin);
      c.max_position_limit = static_cast<std::int32_t>(kMax);
      bus->add(c);
    }
    return bus;
  }
  std::uint64_t replies_delayed() {
    std::uint64_t n = 0;
    server.with_bus([&](sim::ServoBus& b) { n = b.stats().replies_delayed; });
    return n;
  }

  MonotonicClock clock;
  sim::PtyServer server;
  SerialTransport port;
};

TEST(LateRepliesFromTheEmulator, NeverPassForTheNextRead) {
  DelayingServos rig(testing::property_seed());
  Bus bus(rig.port);
  const int reads = static_cast<int>(testing::property_count(200));
  int ok = 0;
  for (int i = 0; i < reads; ++i) {
    const bool max = i % 2 == 0;
    std::int64_t value = -1;
    const BusResult r =
        bus.read_value(1, max ? reg::kMaxPositionLimit : reg::kMinPositionLimit, 4, value);
    if (!r.ok()) continue;
    ++ok;
    ASSERT_EQ(value, max ? kMax : kMin) << "read " << i;
  }
  EXPECT_GT(ok, reads / 4);
  EXPECT_GT(rig.replies_delayed(), 0u);
  EXPECT_GT(bus.stats().stale_replies, 0u);
}

TEST(LateRepliesFromTheEmulator, NeverPassForTheNextSyncRead) {
  DelayingServos rig(testing::property_seed() + 1);
  Bus bus(rig.port);
  const std::uint8_t ids[] = {1, 2};
  const int reads = static_cast<int>(testing::property_count(200));
  int ok = 0;
  for (int i = 0; i < reads; ++i) {
    const bool max = i % 2 == 0;
    std::array<std::uint8_t, 8> data{};
    std::array<BusResult, 2> results{};
    (void)bus.sync_read(max ? reg::kMaxPositionLimit : reg::kMinPositionLimit, 4, ids, data,
                        results);
    for (std::size_t k = 0; k < 2; ++k) {
      if (!results[k].ok()) continue;
      ++ok;
      ASSERT_EQ(get_le(&data[4 * k], 4, true), max ? kMax : kMin) << "read " << i << " servo " << k;
    }
  }
  EXPECT_GT(ok, reads / 2);
  EXPECT_GT(rig.replies_delayed(), 0u);
  EXPECT_GT(bus.stats().stale_replies, 0u);
}

}  // namespace
}  // namespace armlab::dynamixel
