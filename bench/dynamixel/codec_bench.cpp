// The control loop's bus work for the arm's six answering servos (IDs 1 2 4 5 6 7): the sync
// read of the state (address 126, 10 bytes) and the sync write of the goals (4 bytes each).
// Counters report the bytes on the wire per cycle; facts/dynamixel.md puts it at about 190.

#include <benchmark/benchmark.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <thread>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/dynamixel/parser.hpp"
#include "armlab/dynamixel/serial_transport.hpp"

namespace dx = armlab::dynamixel;

namespace {

constexpr std::array<std::uint8_t, 6> kIds{1, 2, 4, 5, 6, 7};

// The six status replies to the state read, back to back, as servos send them.
struct StateReplies {
  std::array<std::uint8_t, 512> bytes{};
  std::size_t size = 0;
  StateReplies() {
    for (std::uint8_t id : kIds) {
      std::array<std::uint8_t, dx::reg::kStateReadLength> state{};
      dx::put_u16(&state[0], 40);              // current
      dx::put_u32(&state[2], 0xFFFFFFF0u);     // velocity, negative
      dx::put_u32(&state[6], 2048u + id * 7);  // position
      size += dx::encode_status(id, dx::ErrorByte{}, state, std::span(bytes).subspan(size)).size;
    }
  }
};

void BM_SyncReadEncodeDecode(benchmark::State& state) {
  const StateReplies replies;
  std::array<std::uint8_t, dx::kMaxFrameBytes> tx{};
  dx::PacketParser parser;
  dx::Packet packet;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const dx::Encoded e =
        dx::encode_sync_read(dx::reg::kStateReadAddress, dx::reg::kStateReadLength, kIds, tx);
    benchmark::DoNotOptimize(tx.data());
    (void)parser.feed(std::span(replies.bytes).first(replies.size));
    std::int64_t sum = 0;
    while (parser.next(packet) == dx::ParseEvent::kPacket) {
      sum += dx::get_le(packet.params().data() + 6, 4, true);
    }
    benchmark::DoNotOptimize(sum);
    bytes = e.size + replies.size;
  }
  state.counters["wire_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_SyncReadEncodeDecode);

void BM_SyncWriteEncodeDecode(benchmark::State& state) {
  std::array<std::uint8_t, 4 * kIds.size()> goals{};
  for (std::size_t i = 0; i < kIds.size(); ++i) dx::put_u32(&goals[4 * i], 2048 + 10 * i);
  std::array<std::uint8_t, dx::kMaxFrameBytes> tx{};
  dx::Packet packet;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const dx::Encoded e = dx::encode_sync_write(dx::reg::kGoalPosition, 4, kIds, goals, tx);
    // What each servo (the emulator) does with it: decode and find its own goal.
    (void)dx::decode_packet(std::span(tx).first(e.size), packet);
    dx::SyncWriteParams sw;
    (void)dx::parse_sync_write(packet, sw);
    benchmark::DoNotOptimize(sw.find(7).data());
    bytes = e.size;
  }
  state.counters["wire_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_SyncWriteEncodeDecode);

// Answers every instruction with the prepared replies, from fixed storage.
class ReplayPeer final : public dx::MemoryListener {
 public:
  explicit ReplayPeer(const StateReplies& r) : replies_(r) {}
  void on_receive(dx::MemoryEndpoint& endpoint) override {
    std::array<std::uint8_t, 8> head{};
    (void)endpoint.read(head, armlab::TimePoint{0});
    const bool is_read = head[7] == static_cast<std::uint8_t>(dx::Instruction::kSyncRead);
    endpoint.discard_input();
    if (is_read) (void)endpoint.write(std::span(replies_.bytes).first(replies_.size));
  }

 private:
  const StateReplies& replies_;
};

// One control cycle through the Bus on the in-memory link: sync read + sync write.
void BM_BusCycleInMemory(benchmark::State& state) {
  const StateReplies replies;
  armlab::VirtualClock clock;
  dx::MemoryLink link(clock, 1'000'000);
  ReplayPeer peer(replies);
  link.device.set_listener(&peer);
  dx::Bus bus(link.host);
  std::array<std::uint8_t, 6 * dx::reg::kStateReadLength> data{};
  std::array<dx::BusResult, 6> results{};
  std::array<std::uint8_t, 24> goals{};
  for (auto _ : state) {
    const dx::SyncResult r =
        bus.sync_read(dx::reg::kStateReadAddress, dx::reg::kStateReadLength, kIds, data, results);
    if (!r.ok()) state.SkipWithError("sync read failed");
    if (!bus.sync_write(dx::reg::kGoalPosition, 4, kIds, goals).ok()) {
      state.SkipWithError("sync write failed");
    }
  }
  const double cycles = static_cast<double>(state.iterations());
  state.counters["wire_bytes"] =
      static_cast<double>(bus.stats().bytes_sent + bus.stats().bytes_received) / cycles;
  state.counters["wire_us_at_1M"] = state.counters["wire_bytes"] * 10.0;
}
BENCHMARK(BM_BusCycleInMemory);

// The same cycle through a real pseudo-terminal: SerialTransport on the slave, a thread on the
// master replaying the six replies to each sync read (it parses, it does not model servos). The
// time is the host side of the wire path: syscalls, ppoll wake-ups, the tty layer.
void BM_BusCycleOverPty(benchmark::State& state) {
  int master = -1;
  int slave = -1;
  char name[128];
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    state.SkipWithError("openpty failed");
    return;
  }
  const StateReplies replies;
  std::atomic<bool> stop{false};
  std::thread device([&] {
    dx::PacketParser parser;
    dx::Packet packet;
    std::array<std::uint8_t, 256> buf{};
    while (!stop.load()) {
      pollfd pfd{master, POLLIN, 0};
      if (poll(&pfd, 1, 20) <= 0) continue;
      const ssize_t n = ::read(master, buf.data(), buf.size());
      if (n <= 0) break;
      (void)parser.feed(std::span(buf).first(static_cast<std::size_t>(n)));
      while (parser.next(packet) == dx::ParseEvent::kPacket) {
        if (packet.instruction_code() == dx::Instruction::kSyncRead) {
          (void)::write(master, replies.bytes.data(), replies.size);
        }
      }
    }
  });
  {
    armlab::MonotonicClock clock;
    dx::SerialOptions options;
    options.usb_serial_sysfs = "/nonexistent";
    options.margin = std::chrono::milliseconds(20);
    dx::SerialTransport port(name, options, clock);
    dx::Bus bus(port);
    std::array<std::uint8_t, 6 * dx::reg::kStateReadLength> data{};
    std::array<dx::BusResult, 6> results{};
    std::array<std::uint8_t, 24> goals{};
    std::uint64_t failures = 0;
    for (auto _ : state) {
      failures +=
          bus.sync_read(dx::reg::kStateReadAddress, dx::reg::kStateReadLength, kIds, data, results)
              .failed;
      failures += bus.sync_write(dx::reg::kGoalPosition, 4, kIds, goals).ok() ? 0 : 1;
    }
    const double cycles = static_cast<double>(state.iterations());
    state.counters["wire_bytes"] =
        static_cast<double>(bus.stats().bytes_sent + bus.stats().bytes_received) / cycles;
    state.counters["failures"] = static_cast<double>(failures);
  }
  stop = true;
  device.join();
  close(master);
  close(slave);
}
BENCHMARK(BM_BusCycleOverPty)->UseRealTime();

}  // namespace
