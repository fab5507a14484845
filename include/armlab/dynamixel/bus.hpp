#pragma once
// Bus operations over a Transport: one Protocol 2.0 transaction per call. Every call returns a
// value or a typed error (timeout, CRC, wrong ID, malformed reply, the servo's own error number,
// the Alert flag) and counts it; nothing on the wire path throws, logs or allocates. Buffers are
// members, sized once.
//
// Reply deadlines come from the transport (wire time of the bytes sent and expected at its baud,
// plus its margin) plus BusOptions::return_delay per reply; never a fixed 16 ms.
//
// Late replies. Protocol 2.0 has no sequence number, so a reply that arrives after its request
// timed out looks like the answer to whatever is asked next. The bus keeps them apart three ways,
// none of which costs anything after a clean transaction:
// - every call first reads and drops whatever is buffered; after a transaction that left the line
//   in doubt (a timeout, a bad CRC, a malformed or stray reply, bytes left over) also what arrives
//   until the line has been quiet for BusOptions::drain_quiet, at most BusOptions::drain_limit;
// - each request that timed out is remembered (ID and reply size) for
//   BusOptions::late_reply_horizon; a reply of that ID and size that is not the size now expected
//   is dropped as the late one, and the wait for the right reply goes on;
// - while such a request is remembered, a read of the same ID and size is sent a few bytes longer
//   (the caller still gets exactly what it asked for), so its reply differs in size from the late
//   one and cannot be taken for it (a read that ends at the last register of a servo's table may
//   then be answered Data Range Error, a clean error). Writes and pings, whose replies carry no
//   values, are sent as they are.
// Dropped bytes and replies are counted in BusStats.
//
// Realtime-safe: sync_read, sync_write, fast_sync_read, bulk_read, bulk_write, read, write.
// Not thread-safe: one owner (the control thread, or the set-up code before it starts).

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/parser.hpp"
#include "armlab/dynamixel/transport.hpp"

namespace armlab::dynamixel {

enum class BusError : std::uint8_t {
  kNone,
  kTimeout,          // no reply by the deadline
  kCrc,              // only a reply with a bad CRC came
  kWrongId,          // only replies from other IDs came
  kBadReply,         // a reply of the wrong size or kind
  kServoError,       // the servo answered with an error number (ErrorByte::error())
  kTransport,        // the port is closed or failed
  kInvalidArgument,  // the request cannot be encoded (bad ID, size)
  kRefused,          // factory reset without FactoryReset::kAllowed
};
std::string_view to_string(BusError error);

// The outcome of one servo's part of a transaction.
struct [[nodiscard]] BusResult {
  BusError error = BusError::kNone;
  std::uint8_t id = 0;
  ErrorByte status{};  // the reply's ERR byte, when there was a reply

  constexpr bool ok() const { return error == BusError::kNone; }
  constexpr ServoError servo_error() const { return status.error(); }
  // A hardware error is latched in the servo (read Hardware Error Status; reboot clears it).
  // Reported on successful replies too.
  constexpr bool alert() const { return status.alert(); }
};

// The outcome of a multi-servo transaction: per-servo results are in the caller's span.
struct [[nodiscard]] SyncResult {
  BusError error = BusError::kNone;  // the first failure, in ID order
  std::uint8_t failed = 0;           // how many servos failed
  std::uint8_t first_failed_id = 0;
  bool any_alert = false;
  constexpr bool ok() const { return error == BusError::kNone; }
};

struct BusOptions {
  // Per reply: the servos' Return Delay Time (register 9 x 2 us). The arm runs with 0.
  Duration return_delay = Duration{0};
  // Status Return Level of the servos: 2 every instruction is answered; 1 only reads and ping;
  // 0 only ping. Decides which calls wait for a status packet.
  std::uint8_t status_return_level = 2;
  // After a transaction that left the line in doubt, the next one first drops input until none
  // has come for drain_quiet (longer than a six-servo reply at 1 Mbps, ~0.2 ms), but waits no
  // longer than drain_limit in all. Never spent after a clean transaction.
  Duration drain_quiet = std::chrono::microseconds(300);
  Duration drain_limit = std::chrono::milliseconds(1);
  // How long a request that timed out is remembered, in case its reply still comes.
  Duration late_reply_horizon = std::chrono::milliseconds(50);
};

// Counts since construction or reset_stats(), by kind.
struct BusStats {
  std::uint64_t transactions = 0;
  std::uint64_t replies = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t crc_errors = 0;
  std::uint64_t wrong_id = 0;
  std::uint64_t bad_replies = 0;
  std::uint64_t servo_errors = 0;
  std::uint64_t alerts = 0;
  std::uint64_t transport_errors = 0;
  std::uint64_t bytes_sent = 0;
  std::uint64_t bytes_received = 0;
  std::uint64_t drains = 0;         // quiet-window drains before a request (after a doubtful one)
  std::uint64_t stale_bytes = 0;    // bytes dropped before a request (drains or already buffered)
  std::uint64_t stale_replies = 0;  // late replies to earlier requests, discarded
  std::uint64_t widened_reads = 0;  // reads sent longer so their reply cannot pass for a late one
};

class Bus {
 public:
  explicit Bus(Transport& transport, BusOptions options = {});
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  // Ping one ID; fills `reply` with model number and firmware when it answers.
  BusResult ping(std::uint8_t id, PingReply* reply = nullptr);
  // Broadcast ping: every servo answers. Fills `ids` and `replies` (same index) in the order the
  // answers came and returns how many answered, at most ids.size(). Waits long enough for all
  // 253 IDs to answer, so it is for scanning, not for the control loop.
  std::size_t ping_all(std::span<std::uint8_t> ids, std::span<PingReply> replies);

  // Read `out.size()` bytes from `address`.
  BusResult read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out);
  // Write; waits for the status packet unless id is broadcast or Status Return Level < 2.
  BusResult write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data);
  BusResult reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data);
  BusResult action(std::uint8_t id);
  BusResult reboot(std::uint8_t id);
  // Resets the multi-turn count of Present Position.
  BusResult clear(std::uint8_t id);
  BusResult factory_reset(std::uint8_t id, ResetScope scope, FactoryReset permission);

  // Little-endian helpers for 1, 2 and 4 byte items.
  BusResult read_value(std::uint8_t id, std::uint16_t address, std::uint8_t size,
                       std::int64_t& value, bool is_signed = false);
  BusResult write_value(std::uint8_t id, std::uint16_t address, std::uint8_t size,
                        std::uint32_t value);

  // Sync read of `length` bytes at `address` from every ID: `data` receives ids.size() blocks of
  // `length` bytes in the order of `ids`, `results` one entry per ID. A servo that does not
  // answer is reported in its entry (its block is left as it was); the others are still read.
  SyncResult sync_read(std::uint16_t address, std::uint16_t length,
                       std::span<const std::uint8_t> ids, std::span<std::uint8_t> data,
                       std::span<BusResult> results);
  // The same over one chained reply (fast sync read): one missing servo breaks the whole reply.
  SyncResult fast_sync_read(std::uint16_t address, std::uint16_t length,
                            std::span<const std::uint8_t> ids, std::span<std::uint8_t> data,
                            std::span<BusResult> results);
  // Sync write of ids.size() blocks of `length` bytes (no replies).
  BusResult sync_write(std::uint16_t address, std::uint16_t length,
                       std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data);
  // Bulk read: each item its own range; `data` receives the blocks back to back in item order.
  SyncResult bulk_read(std::span<const BulkReadItem> items, std::span<std::uint8_t> data,
                       std::span<BusResult> results);
  BusResult bulk_write(std::span<const BulkWriteItem> items);

  const BusStats& stats() const { return stats_; }
  const ParserStats& parser_stats() const { return parser_.stats(); }
  void reset_stats();
  Transport& transport() { return transport_; }
  const BusOptions& options() const { return options_; }
  void set_options(const BusOptions& options) { options_ = options; }

 private:
  // Sends tx_[0..size); false (and counted) if the transport failed.
  bool send_frame(Encoded frame);
  // Waits for the next status packet from any ID until `deadline`. Returns none with packet_
  // filled, timeout (nothing), crc (only bad frames), or transport.
  BusError next_status(TimePoint deadline, bool& saw_crc, std::uint8_t& crc_id);
  // One request, one status reply from `id` with `expected_params` parameter bytes: begin()
  // then exchange().
  BusResult transact(std::uint8_t id, Encoded frame, std::uint16_t expected_params,
                     bool reply_expected);
  BusResult exchange(std::uint8_t id, Encoded frame, std::uint16_t expected_params,
                     bool reply_expected);
  Duration deadline_for(std::size_t bytes_out, std::size_t bytes_in, std::size_t replies) const;
  // Sends `frame` and gathers one status reply per entry of `layout` (ID, length, offset).
  template <class Layout>
  SyncResult collect(Encoded frame, const Layout& layout, std::span<std::uint8_t> data,
                     std::span<BusResult> results);
  SyncResult summarize(std::span<BusResult> results);
  void count(const BusResult& r);
  // Starts a transaction: drops (and counts) earlier input, after a doubtful transaction also
  // what arrives within BusOptions::drain_quiet.
  void begin();
  // Reads and drops input until none has come for `quiet` (0: what is buffered now), for no
  // longer than BusOptions::drain_limit.
  void drop_input(Duration quiet);
  // Counts (and settles) the complete status packets in the parser's buffer as stale.
  void drop_parsed();
  // packet_ is from an ID not asked: a late reply to an earlier request (counted stale, false)
  // or a stray (counted wrong_id, true).
  bool unexpected_reply();
  // Whether a transaction leaves the line in doubt, so that the next one drains first.
  void end(bool doubt);

  // Requests that timed out: a reply from `id` with `params` bytes may still come until `until`.
  struct Debt {
    TimePoint until{0};
    std::uint16_t params = 0;
    std::uint8_t id = 0;
    bool live = false;
  };
  static constexpr std::size_t kMaxDebts = 32;
  // How many bytes longer than asked a read may be sent to tell its reply from a late one.
  static constexpr std::uint16_t kMaxWiden = 7;
  static constexpr TimePoint kNotOwed = TimePoint::min();
  void owe(std::uint8_t id, std::uint16_t params);
  // Until when a reply from `id` with `params` bytes may still come, or kNotOwed.
  TimePoint owed_until(std::uint8_t id, std::uint16_t params) const;
  // Settles the debt of a reply from `id` with `params` bytes if there is one (counted stale).
  bool settle(std::uint8_t id, std::uint16_t params);
  void expire_debts();
  // How many bytes (0..kMaxWiden) to read beyond `length` so that the reply from `ids` is not of
  // a size still owed (when all are, the size given up on soonest). `parts` > 0: the reply is
  // one fast sync read status chaining that many blocks.
  std::uint16_t widen(std::span<const std::uint8_t> ids, std::uint16_t length,
                      std::size_t parts = 0);

  Transport& transport_;
  BusOptions options_;
  PacketParser parser_;
  Packet packet_;
  std::array<std::uint8_t, kMaxFrameBytes> tx_{};
  std::array<std::uint8_t, 512> rx_{};
  BusStats stats_{};
  bool in_doubt_ = false;
  std::array<Debt, kMaxDebts> debts_{};
  std::size_t next_debt_ = 0;
  std::size_t live_debts_ = 0;
  // A bulk read's items as sent (lengths widened); each item takes 5 parameter bytes.
  std::array<BulkReadItem, kMaxParamBytes / 5> bulk_wire_{};
};

}  // namespace armlab::dynamixel
