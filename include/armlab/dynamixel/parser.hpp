#pragma once
// A streaming Protocol 2.0 parser: bytes go in as they arrive (any split), packets come out.
// It finds headers in noise, waits for partial packets, and on a bad CRC, an impossible ID or an
// impossible length it reports the fault, counts it and resynchronises one byte past the false
// header, so a good packet that follows (or hides inside the bad one) is not lost. It parses
// instruction packets (emulator side) and status packets (driver side) alike.
//
// Fixed storage, no allocation, no locks: realtime-safe. Not thread-safe.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "armlab/dynamixel/codec.hpp"

namespace armlab::dynamixel {

enum class ParseEvent : std::uint8_t {
  kPacket,     // `out` holds a good kPacket
  kNeedMore,   // nothing complete in the buffer: feed more bytes
  kBadCrc,     // a frame failed its CRC; it was skipped
  kBadLength,  // a header with an impossible LEN; skipped
  kBadId,      // a header with an impossible ID; skipped
};
std::string_view to_string(ParseEvent event);

// Running totals since construction or reset_stats().
struct ParserStats {
  std::uint64_t packets = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t bad_length = 0;
  std::uint64_t bad_id = 0;
  std::uint64_t garbage_bytes = 0;     // bytes skipped while looking for a header
  std::uint64_t dropped_partials = 0;  // incomplete frames given up by drop_partial()
  std::uint64_t overflow_bytes = 0;    // bytes feed() could not take
};

class PacketParser {
 public:
  // Twice the largest frame, so a frame that starts late in the buffer always fits.
  static constexpr std::size_t kCapacity = 2 * kMaxFrameBytes;

  // Appends bytes; returns how many were taken (fewer only if the caller never drains with
  // next(); the rest are counted in overflow_bytes).
  std::size_t feed(std::span<const std::uint8_t> bytes);

  // Takes the next packet out of the buffer. Call until need_more: every other event means the
  // parser moved on and there may be more behind it.
  [[nodiscard]] ParseEvent next(Packet& out);

  // Gives up on an incomplete frame at the front (the reader's deadline passed): skips its first
  // byte so the next call rescans the rest. Returns true if there was one.
  bool drop_partial();

  // Forgets all buffered bytes (counted as garbage) but keeps the stats.
  void clear();
  void reset_stats() { stats_ = {}; }

  std::size_t buffered() const { return end_ - begin_; }
  // The ID byte of the last frame that failed its CRC (untrusted: for attributing the fault).
  std::uint8_t last_bad_crc_id() const { return last_bad_crc_id_; }
  const ParserStats& stats() const { return stats_; }

 private:
  void skip(std::size_t n, bool garbage);

  std::array<std::uint8_t, kCapacity> buffer_{};
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  ParserStats stats_{};
  std::uint8_t last_bad_crc_id_ = 0;
};

}  // namespace armlab::dynamixel
