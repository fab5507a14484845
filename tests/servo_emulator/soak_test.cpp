// The acceptance soak: six servos, 1 % of replies dropped and 1 % of reply bytes corrupted,
// cycles of one sync write of goals and one sync read back. Every injected fault must surface as
// a failure of that servo in that cycle, no value that differs from what was written may be
// accepted, and the run must finish (ctest's timeout catches a hang). --count=N sets the cycles.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "rig.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;
namespace reg = dynamixel::reg;

constexpr auto& kIds = testing::kArmIds;

FaultConfig soak_faults(std::uint64_t seed) {
  FaultConfig f;
  f.seed = seed;
  f.drop_reply_fraction = 0.01;
  f.corrupt_byte_fraction = 0.01;
  return f;
}

struct SoakTally {
  std::uint64_t cycles = 0;
  std::uint64_t faults = 0;        // replies the emulator dropped or corrupted
  std::uint64_t failures = 0;      // servo reads the host reported as failed
  std::uint64_t collateral = 0;    // failures beyond the faults of their cycle
  std::uint64_t missed = 0;        // cycles with fewer failures than faults: must stay 0
  std::uint64_t false_alarms = 0;  // failures in a cycle without a fault: must stay 0
  std::uint64_t wrong_values = 0;  // accepted reads that differ from what was written: must stay 0
  std::uint64_t write_failures = 0;
};

// One cycle: sync write random goals, sync read them back (with the present state after them).
// The harness says how many faults the emulator has injected so far, and settles the line after
// a cycle (see the pty soak).
template <class Harness>
void run_cycles(dxl::Bus& host, std::uint64_t cycles, std::uint64_t seed, Harness& harness,
                SoakTally& tally) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::uint32_t> goal(0, 4095);
  std::array<std::uint8_t, 6 * 4> goals{};
  std::array<std::uint8_t, 6 * 20> back{};
  std::array<dxl::BusResult, 6> results{};
  std::uint64_t before = harness.faults();
  for (std::uint64_t c = 0; c < cycles; ++c) {
    for (std::size_t i = 0; i < kIds.size(); ++i) dxl::put_u32(goals.data() + 4 * i, goal(rng));
    if (!host.sync_write(reg::kGoalPosition, 4, kIds, goals).ok()) ++tally.write_failures;
    // Goal Position (116) through Present Position (132..135): 20 bytes a servo.
    const dxl::SyncResult s = host.sync_read(reg::kGoalPosition, 20, kIds, back, results);
    harness.settle(!s.ok());
    const std::uint64_t after = harness.faults();
    const std::uint64_t faults = after - before;
    before = after;
    std::uint64_t failed = 0;
    for (std::size_t i = 0; i < kIds.size(); ++i) {
      if (!results[i].ok()) {
        ++failed;
        continue;
      }
      if (std::memcmp(back.data() + 20 * i, goals.data() + 4 * i, 4) != 0) ++tally.wrong_values;
      const std::int64_t present = dxl::get_le(back.data() + 20 * i + 16, 4, true);
      if (present < -100 || present > 4195) ++tally.wrong_values;
    }
    EXPECT_EQ(failed, s.failed);
    ++tally.cycles;
    tally.faults += faults;
    tally.failures += failed;
    if (failed < faults) ++tally.missed;
    if (failed > faults) tally.collateral += failed - faults;
    if (faults == 0 && failed > 0) ++tally.false_alarms;
  }
}

void expect_clean(const SoakTally& t, const char* where) {
  std::printf(
      "%s: %llu cycles, %llu faults injected, %llu failures reported (%llu collateral, "
      "%llu in cycles without a fault), %llu write failures\n",
      where, static_cast<unsigned long long>(t.cycles), static_cast<unsigned long long>(t.faults),
      static_cast<unsigned long long>(t.failures), static_cast<unsigned long long>(t.collateral),
      static_cast<unsigned long long>(t.false_alarms),
      static_cast<unsigned long long>(t.write_failures));
  EXPECT_GT(t.faults, t.cycles / 10);  // the faults really happened (about 0.9 a cycle)
  EXPECT_EQ(t.missed, 0u) << where;
  EXPECT_EQ(t.wrong_values, 0u) << where;
  EXPECT_EQ(t.write_failures, 0u) << where;
}

TEST(Soak, LockstepTenThousandCyclesDetectEveryFault) {
  const std::uint64_t seed = armlab::testing::property_seed();
  VirtualClock clock;
  dxl::MemoryLink link(clock, 1'000'000);
  ServoBus bus(soak_faults(seed));
  testing::add_arm_servos(bus);
  MemoryServoLink serve(bus, link.device);
  dxl::Bus host(link.host);
  SoakTally tally;
  const std::uint64_t cycles = armlab::testing::property_count(10000);
  struct {
    ServoBus& bus;
    std::uint64_t faults() const {
      return bus.stats().replies_dropped + bus.stats().replies_corrupted;
    }
    void settle(bool) {}  // in lockstep every reply is in before the Bus returns
  } harness{bus};
  // Servos move between cycles as they would at 200 Hz.
  for (std::uint64_t done = 0; done < cycles; done += 100) {
    run_cycles(host, std::min<std::uint64_t>(100, cycles - done), seed + done, harness, tally);
    for (int i = 0; i < 5; ++i) {
      clock.advance(std::chrono::milliseconds(1));
      serve.step(0.001);
    }
  }
  expect_clean(tally, "lockstep");
  EXPECT_EQ(tally.false_alarms, 0u);  // in lockstep nothing is late: every failure is a fault
  EXPECT_EQ(tally.cycles, cycles);
}

// A pty harness stand-in for what a real servo guarantees: it answers within its Return Delay
// Time. The emulator is a thread on a shared, often overloaded host; when it is not scheduled
// for longer than the Bus's reply margin its replies arrive after the Bus gave up, inside the
// next transaction, and Protocol 2.0 has nothing (no sequence number) to tell a stale reply from
// the right one. So after each cycle the harness waits until the emulator has taken both packets
// and sent everything it owes, and after a failed cycle drains what is still in flight. That
// removes the host's scheduling from the result and leaves what the soak is about: injected
// faults. (The pty benchmark reports the stale replies a loaded host produces without it.)
struct PtyHarness {
  PtyServer& server;
  dxl::Transport& port;
  std::uint64_t instructions = 0;

  std::uint64_t faults() {
    std::uint64_t n = 0;
    server.with_bus(
        [&](ServoBus& b) { n = b.stats().replies_dropped + b.stats().replies_corrupted; });
    return n;
  }
  void settle(bool failed) {
    instructions += 2;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (bool done = false; !done;) {
      server.with_bus(
          [&](ServoBus& b) { done = b.stats().instructions >= instructions && !b.next_due(); });
      if (!done) std::this_thread::sleep_for(std::chrono::microseconds(50));
      ASSERT_LT(std::chrono::steady_clock::now(), give_up) << "the emulator stopped answering";
    }
    if (!failed) return;
    std::array<std::uint8_t, 512> stale{};
    while (port.read(stale, port.clock().now() + std::chrono::milliseconds(2)).size > 0) {
    }
  }
};

TEST(Soak, OverThePtyEveryFaultIsDetectedAndNothingHangs) {
  const std::uint64_t seed = armlab::testing::property_seed() + 1;
  auto bus = std::make_unique<ServoBus>(soak_faults(seed));
  testing::add_arm_servos(*bus);
  MonotonicClock clock;
  PtyServer server(std::move(bus), clock);
  dxl::SerialTransport port(server.path(), dxl::SerialOptions{}, clock);
  dxl::Bus host(port);
  const std::array<std::uint8_t, 6> torque{1, 1, 1, 1, 1, 1};
  ASSERT_TRUE(host.sync_write(reg::kTorqueEnable, 1, kIds, torque).ok());
  PtyHarness harness{server, port, 1};
  SoakTally tally;
  // Half the lockstep run: each failed cycle waits out the Bus's 3 ms margin; --count sets it.
  const std::uint64_t cycles = armlab::testing::property_count(5000);
  const auto start = std::chrono::steady_clock::now();
  run_cycles(host, cycles, seed, harness, tally);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("pty soak took %.1f s\n", seconds);
  expect_clean(tally, "pty");
  EXPECT_EQ(tally.cycles, cycles);
}

}  // namespace
}  // namespace armlab::sim
