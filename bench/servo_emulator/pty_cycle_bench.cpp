// One control-loop cycle against the emulated arm over a real pty, through the project's serial
// transport and Bus: a sync read of the state (address 126, 10 bytes) of the six answering
// servos and a sync write of their goals (Return Delay Time 0). With wire-time emulation on, the
// emulator sends each reply when a 1 Mbps line would have carried it, so the time per cycle is
// wire time plus what the pty and the context switches add; with it off (the default of the
// pty server), only the latter.
// Counters: bytes on the wire per cycle (facts/dynamixel.md: about 190), the wire time those bytes
// take at 1 Mbps, failed cycles and their kind (timeouts here mean the emulator thread was not
// scheduled within the Bus's reply margin: on a loaded machine that happens).

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "armlab/dynamixel/transport.hpp"
#include "armlab/servo_emulator/pty_server.hpp"

namespace {

namespace dx = armlab::dynamixel;
namespace sim = armlab::sim;

constexpr std::array<std::uint8_t, 6> kIds{1, 2, 4, 5, 6, 7};

void BM_PtyReadWriteCycle(benchmark::State& state) {
  const bool wire_time = state.range(0) != 0;
  auto bus = std::make_unique<sim::ServoBus>();
  for (std::uint8_t id : kIds) {
    sim::ServoConfig c;
    c.id = id;
    c.model = (id == 2 || id == 4) ? sim::Model::kXm430W350 : sim::Model::kXl430W250;
    c.baud_rate = 3;
    c.return_delay_time = 0;
    bus->add(c);
  }
  armlab::MonotonicClock clock;
  sim::PtyServerOptions options;
  options.timing.wire_time = wire_time;
  sim::PtyServer server(std::move(bus), clock, options);
  dx::SerialTransport port(server.path(), dx::SerialOptions{}, clock);
  dx::Bus host(port);
  const std::array<std::uint8_t, 6> torque{1, 1, 1, 1, 1, 1};
  if (!host.sync_write(dx::reg::kTorqueEnable, 1, kIds, torque).ok()) {
    state.SkipWithError("torque on failed");
    return;
  }
  std::array<std::uint8_t, 6 * dx::reg::kStateReadLength> data{};
  std::array<dx::BusResult, 6> results{};
  std::array<std::uint8_t, 6 * 4> goals{};
  std::int64_t failures = 0;
  std::uint32_t goal = 2048;
  host.reset_stats();
  for (auto _ : state) {
    const dx::SyncResult r =
        host.sync_read(dx::reg::kStateReadAddress, dx::reg::kStateReadLength, kIds, data, results);
    goal = goal == 2048 ? 2100 : 2048;
    for (std::size_t i = 0; i < kIds.size(); ++i) dx::put_u32(goals.data() + 4 * i, goal);
    const dx::BusResult w = host.sync_write(dx::reg::kGoalPosition, 4, kIds, goals);
    if (!r.ok() || !w.ok()) ++failures;
  }
  const dx::BusStats& s = host.stats();
  const double cycles = static_cast<double>(state.iterations());
  const double bytes = static_cast<double>(s.bytes_sent + s.bytes_received) / cycles;
  state.counters["wire_bytes"] = bytes;
  state.counters["wire_us_at_1M"] =
      std::chrono::duration<double, std::micro>(
          dx::wire_time(1'000'000, static_cast<std::size_t>(std::lround(bytes))))
          .count();
  state.counters["failed_cycles"] = static_cast<double>(failures);
  state.counters["timeouts"] = static_cast<double>(s.timeouts);
  state.counters["wrong_id"] = static_cast<double>(s.wrong_id);
  state.counters["other_errors"] =
      static_cast<double>(s.crc_errors + s.bad_replies + s.servo_errors);
}
BENCHMARK(BM_PtyReadWriteCycle)
    ->ArgName("wire_time")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(2.0);

}  // namespace
