#pragma once
// The emulated Dynamixel bus: X430 servos sharing one half-duplex line. Instruction bytes go in
// (any split, any noise), status bytes come out, as the real servos would send them:
// - every Protocol 2.0 instruction: ping (unicast and broadcast), read, write, reg write, action,
//   reboot, factory reset (unicast only), clear, control table backup, sync read/write, bulk
//   read/write, fast sync read, fast bulk read (each part as long as its servo's request);
//   anything else addressed to a servo answers Instruction Error, as does a packet whose
//   parameters do not fit its instruction;
// - Status Return Level (0: ping only, 1: ping and reads, 2: everything), the Alert bit while a
//   hardware error is latched, Secondary ID (the servo acts on packets to that ID, never answers),
//   the servo's baud rate (a servo whose Baud Rate differs from the line hears nothing) and
//   Protocol Type (a servo set to 1, Protocol 1.0, hears nothing of this 2.0 bus);
// - a corrupted instruction whose ID field names a servo answers CRC Error (at level 2), a
//   broadcast one is ignored; byte stuffing both ways (the codec's);
// - reply timing (ReplyTiming), on by default: a servo starts its reply when the request has
//   crossed the wire (10 bits a byte at the line rate), the reply before it has, and its Return
//   Delay Time has passed; so a 7-ID sync read of 4 bytes at 1 Mbps ends 1.26 ms after the
//   request starts, as on the real line. ReplyTiming::instant() answers at once (tests that want
//   it). Behind the pty a transaction's replies are written when the last is due; in lockstep the
//   host's read cannot wait, so the link delivers a transaction's replies when it arrives and
//   last_transaction() says how long the line would have been busy.
// Faults (faults.hpp) are drawn from one seeded generator: the same bytes give the same replies.
//
// Time: receive/transmit take the caller's clock reading; step(dt) advances servos and timed
// faults. Not thread-safe (PtyServer serialises access). No allocation after set-up.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "armlab/core/clock.hpp"
#include "armlab/dynamixel/parser.hpp"
#include "armlab/servo_emulator/faults.hpp"
#include "armlab/servo_emulator/x430_servo.hpp"

namespace armlab::sim {

struct BusStats {
  std::uint64_t bytes_received = 0;
  std::uint64_t bytes_ignored = 0;      // arrived at a baud no servo listens at
  std::uint64_t instructions = 0;       // good instruction packets
  std::uint64_t bad_frames = 0;         // bad CRC, length or ID
  std::uint64_t crc_error_replies = 0;  // CRC Error statuses answered
  std::uint64_t replies = 0;            // status packets made (before faults)
  std::uint64_t bytes_sent = 0;
  std::uint64_t replies_dropped = 0;  // faults
  std::uint64_t replies_corrupted = 0;
  std::uint64_t bytes_corrupted = 0;
  std::uint64_t replies_delayed = 0;
  std::uint64_t request_bytes_corrupted = 0;
  std::uint64_t hardware_errors_injected = 0;
  std::uint64_t outbox_overflows = 0;  // replies lost because nobody took the earlier ones
};

struct ReplyTiming {
  bool return_delay = true;  // each servo waits its Return Delay Time (register 9)
  bool wire_time = true;     // and the request and the replies before it take their line time
  // Replies due the moment the request arrives (no line, no Return Delay Time).
  static constexpr ReplyTiming instant() { return {false, false}; }
};

class ServoBus {
 public:
  static constexpr std::size_t kMaxServos = 32;

  explicit ServoBus(const FaultConfig& faults = {}, ReplyTiming timing = {});
  ServoBus(const ServoBus&) = delete;
  ServoBus& operator=(const ServoBus&) = delete;

  // Set-up: adds a servo. Throws ArmlabError on a repeated ID or more than kMaxServos.
  X430Servo& add(const ServoConfig& config, std::unique_ptr<ServoPlant> plant = nullptr);
  // The servo whose primary ID is `id`, or nullptr.
  X430Servo* servo(std::uint8_t id);
  std::size_t size() const { return servos_.size(); }
  X430Servo& at(std::size_t i) { return *servos_[i]; }

  // Bytes from the host on a line running at `line_baud` bps, arriving at `now`.
  void receive(std::span<const std::uint8_t> bytes, std::uint32_t line_baud, TimePoint now);
  // Moves the status bytes due by `now` into `out` (whole packets, in due order); returns the
  // count.
  std::size_t transmit(std::span<std::uint8_t> out, TimePoint now);
  // When the next queued reply is due, if any.
  std::optional<TimePoint> next_due() const;
  // When the last reply of the latest transaction has left the wire (before faults delay any),
  // and how long that transaction kept the line busy from the request's first byte.
  TimePoint transaction_end() const { return transaction_cursor_; }
  Duration last_transaction() const { return transaction_cursor_ - request_start_; }
  // Forgets queued replies and half-received bytes (the line was cut).
  void disconnect();

  // Advances every servo and the timed faults by dt seconds.
  void step(double dt_s);
  double time_s() const { return time_s_; }

  ReplyTiming timing() const { return timing_; }
  void set_timing(ReplyTiming timing) { timing_ = timing; }
  const FaultConfig& faults() const { return faults_; }
  const BusStats& stats() const { return stats_; }

 private:
  enum class ReplyKind : std::uint8_t { kPing, kRead, kOther };
  struct Pending {
    TimePoint due{0};
    std::uint16_t size = 0;  // 0: free slot
    std::uint64_t order = 0;
    std::array<std::uint8_t, dynamixel::kMaxFrameBytes> bytes{};
  };
  struct Target {
    X430Servo* servo = nullptr;
    bool answers = false;  // primary ID (not broadcast, not secondary)
  };

  void process(const dynamixel::Packet& packet, TimePoint now);
  void answer_bad_crc(std::uint8_t id, TimePoint now);
  // The servos that hear and act on a packet to `id` (primary, secondary, or all for broadcast).
  std::size_t targets(std::uint8_t id, std::array<Target, kMaxServos>& out);
  X430Servo* hearing(std::uint8_t id);
  // Whether `s` hears the line: its baud rate, and Protocol Type 2 (the only protocol emulated).
  bool listens(const X430Servo& s) const;
  static constexpr std::uint8_t kProtocol2 = 2;
  void reply(X430Servo& servo, ReplyKind kind, ServoError error, std::span<const std::uint8_t> data,
             bool alert, std::uint8_t id, std::uint8_t level);
  void enqueue(std::span<const std::uint8_t> frame, TimePoint due);
  TimePoint reply_due(const X430Servo& servo, std::size_t frame_bytes);
  double uniform();

  FaultConfig faults_;
  ReplyTiming timing_{};
  std::vector<std::unique_ptr<X430Servo>> servos_;  // sorted by ID
  dynamixel::PacketParser parser_;
  dynamixel::Packet packet_;
  std::uint32_t line_baud_ = 0;
  TimePoint request_start_{0};
  TimePoint transaction_start_{0};
  TimePoint transaction_cursor_{0};
  std::vector<Pending> outbox_;  // fixed size, allocated at construction
  std::uint64_t next_order_ = 0;
  std::array<std::uint8_t, dynamixel::kMaxFrameBytes> scratch_{};
  std::array<std::uint8_t, dynamixel::kMaxFrameBytes> frame_{};
  std::mt19937_64 rng_;
  double time_s_ = 0.0;
  bool hardware_error_fired_ = false;
  BusStats stats_{};
};

}  // namespace armlab::sim
