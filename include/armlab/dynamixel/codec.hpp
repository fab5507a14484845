#pragma once
// Protocol 2.0 packets: builders for every instruction, status packet encoding (for the servo
// emulator) and decoding of one complete frame into a Packet, plus readers for the parameter
// blocks of the multi-servo instructions and of fast sync read replies.
//
// Every function here writes into caller-owned buffers and never allocates, locks or throws:
// realtime-safe. Encoders apply byte stuffing; decoders remove it (fast sync read replies, sent
// unstuffed from the broadcast ID, are left as they are).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "armlab/dynamixel/protocol.hpp"

namespace armlab::dynamixel {

enum class EncodeError : std::uint8_t {
  kNone,
  kBufferTooSmall,   // `out` cannot hold the frame (kMaxFrameBytes always can)
  kTooLarge,         // the frame would exceed kMaxFrameBytes
  kInvalidId,        // ID above 252 where a unicast ID is needed, or a repeated sync ID
  kInvalidArgument,  // data size does not match the length, empty ID list, length 0
  kRefused,          // factory reset without FactoryReset::kAllowed
};

// Size of the frame written, or why nothing usable was written.
struct [[nodiscard]] Encoded {
  std::size_t size = 0;
  EncodeError error = EncodeError::kNone;
  constexpr bool ok() const { return error == EncodeError::kNone; }
};

// Generic builders. `params` is the unstuffed instruction parameter block.
Encoded encode_instruction(std::uint8_t id, Instruction instruction,
                           std::span<const std::uint8_t> params, std::span<std::uint8_t> out);
// A status packet from servo `id` (stuffed). Used by the emulator and by tests.
Encoded encode_status(std::uint8_t id, ErrorByte error, std::span<const std::uint8_t> params,
                      std::span<std::uint8_t> out);

// One servo's part of a fast sync read or fast bulk read reply.
struct FastStatusPart {
  std::uint8_t id = 0;
  ErrorByte error{};
  std::span<const std::uint8_t> data{};  // exactly the length requested from this servo
};
// The single reply to a fast sync read or fast bulk read, from the broadcast ID, not stuffed
// (parts of a fast bulk read may differ in length; none may be empty):
//   FF FF FD 00 FE LEN LEN 55 | ERR1 ID1 DATA1 CRC1 | ERR2 ID2 DATA2 CRC2 | ... | ERRn IDn DATAn
//   CRC
// Each servo appends its part to the chain; CRCk (k < n) is the running CRC of every byte from
// the first FF through DATAk, and the last CRC is the ordinary packet CRC over everything before
// it.
Encoded encode_fast_sync_status(std::span<const FastStatusPart> parts, std::span<std::uint8_t> out);

// Instruction builders, one per instruction (IDs 0..252 or kBroadcastId where the protocol allows).
Encoded encode_ping(std::uint8_t id, std::span<std::uint8_t> out);
Encoded encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length,
                    std::span<std::uint8_t> out);
Encoded encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                     std::span<std::uint8_t> out);
Encoded encode_reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                         std::span<std::uint8_t> out);
Encoded encode_action(std::uint8_t id, std::span<std::uint8_t> out);
Encoded encode_reboot(std::uint8_t id, std::span<std::uint8_t> out);

// Factory reset wipes a servo's ID, baud and calibration, so it is only built when asked for by
// name: without FactoryReset::kAllowed the builder returns EncodeError::kRefused.
enum class FactoryReset : std::uint8_t { kRefused, kAllowed };
enum class ResetScope : std::uint8_t {
  kEverything = 0xFF,     // all items, ID and baud too
  kKeepId = 0x01,         // all but ID
  kKeepIdAndBaud = 0x02,  // all but ID and baud rate
};
Encoded encode_factory_reset(std::uint8_t id, ResetScope scope, FactoryReset permission,
                             std::span<std::uint8_t> out);

// Clear: resets the multi-turn revolution count of Present Position (extended position mode,
// servo stopped). Parameters 0x01 then the fixed key 44 58 4C 22.
inline constexpr std::array<std::uint8_t, 5> kClearMultiTurnParams{0x01, 0x44, 0x58, 0x4C, 0x22};
Encoded encode_clear(std::uint8_t id, std::span<std::uint8_t> out);

// Sync read / fast sync read: one range on many servos. IDs must be unique unicast IDs.
Encoded encode_sync_read(std::uint16_t address, std::uint16_t length,
                         std::span<const std::uint8_t> ids, std::span<std::uint8_t> out);
Encoded encode_fast_sync_read(std::uint16_t address, std::uint16_t length,
                              std::span<const std::uint8_t> ids, std::span<std::uint8_t> out);
// Sync write: `data` holds ids.size() blocks of `length` bytes, in the order of `ids`.
Encoded encode_sync_write(std::uint16_t address, std::uint16_t length,
                          std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data,
                          std::span<std::uint8_t> out);

struct BulkReadItem {
  std::uint8_t id = 0;
  std::uint16_t address = 0;
  std::uint16_t length = 0;
};
struct BulkWriteItem {
  std::uint8_t id = 0;
  std::uint16_t address = 0;
  std::span<const std::uint8_t> data{};
};
Encoded encode_bulk_read(std::span<const BulkReadItem> items, std::span<std::uint8_t> out);
Encoded encode_bulk_write(std::span<const BulkWriteItem> items, std::span<std::uint8_t> out);

// ---- Decoding ----

// A decoded packet: fixed storage, no allocation. For a status packet `error` is its ERR byte
// and params() excludes it; for an instruction packet `error` is 0.
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;  // Instruction code; 0x55 for status packets
  ErrorByte error{};
  std::uint16_t param_count = 0;
  std::array<std::uint8_t, kMaxParamBytes> param_storage{};

  bool is_status() const { return instruction == static_cast<std::uint8_t>(Instruction::kStatus); }
  Instruction instruction_code() const { return static_cast<Instruction>(instruction); }
  std::span<const std::uint8_t> params() const { return {param_storage.data(), param_count}; }
};

enum class DecodeStatus : std::uint8_t {
  kOk,
  kIncomplete,  // fewer bytes than the header or LEN says
  kBadHeader,   // does not start with FF FF FD 00
  kBadId,       // ID 253 or 255: never valid
  kBadLength,   // LEN too small for the packet type, or the frame would exceed kMaxFrameBytes
  kBadCrc,
};
std::string_view to_string(DecodeStatus status);

// Size of the complete frame starting at bytes[0], judged from the header and LEN only, or why
// none can be read there. `frame_size` is set when the status is ok or bad_crc.
struct FrameCheck {
  DecodeStatus status = DecodeStatus::kIncomplete;
  std::size_t frame_size = 0;
};
FrameCheck check_frame(std::span<const std::uint8_t> bytes);

// Decodes one complete frame (bytes[0] is the first FF; extra bytes after the frame are ignored).
// A fast sync read reply decodes to id kBroadcastId with error = ERR1 and params from ID1 on;
// read it with FastStatusReader.
DecodeStatus decode_packet(std::span<const std::uint8_t> bytes, Packet& out);

// Byte stuffing of an instruction+params region: after every FF FF FD add FD. Return the size
// written, or 0 if `out` is too small (a non-empty input never stuffs to 0 bytes).
std::size_t stuff(std::span<const std::uint8_t> in, std::span<std::uint8_t> out);
std::size_t unstuff(std::span<const std::uint8_t> in, std::span<std::uint8_t> out);

// ---- Parameter readers (views into a Packet's params; valid while the packet lives) ----

struct ReadParams {
  std::uint16_t address = 0;
  std::uint16_t length = 0;
};
struct WriteParams {
  std::uint16_t address = 0;
  std::span<const std::uint8_t> data{};
};
struct SyncReadParams {
  std::uint16_t address = 0;
  std::uint16_t length = 0;
  std::span<const std::uint8_t> ids{};
};
struct SyncWriteParams {
  std::uint16_t address = 0;
  std::uint16_t length = 0;
  std::span<const std::uint8_t> blocks{};  // count() blocks of ID + length data bytes
  std::size_t count() const { return blocks.size() / (length + 1u); }
  std::uint8_t id(std::size_t i) const { return blocks[i * (length + 1u)]; }
  std::span<const std::uint8_t> data(std::size_t i) const {
    return blocks.subspan(i * (length + 1u) + 1, length);
  }
  // The data addressed to `id`, or an empty span when the packet has none for it.
  std::span<const std::uint8_t> find(std::uint8_t id) const;
};
struct BulkReadParams {
  std::span<const std::uint8_t> entries{};  // 5 bytes each: ID, ADDR_L, ADDR_H, LEN_L, LEN_H
  std::size_t count() const { return entries.size() / 5; }
  BulkReadItem item(std::size_t i) const;
};
// Bulk write entries have their own lengths, so they are walked in order.
class BulkWriteReader {
 public:
  explicit BulkWriteReader(std::span<const std::uint8_t> params) : rest_(params) {}
  // Fills `item` with the next entry; false at the end or on a truncated entry (then malformed()).
  bool next(BulkWriteItem& item);
  bool malformed() const { return malformed_; }

 private:
  std::span<const std::uint8_t> rest_;
  bool malformed_ = false;
};

// Each returns false when the packet is not that instruction or its params have the wrong size.
bool parse_read(const Packet& packet, ReadParams& out);
bool parse_write(const Packet& packet, WriteParams& out);         // write and reg write
bool parse_sync_read(const Packet& packet, SyncReadParams& out);  // sync and fast sync read
bool parse_sync_write(const Packet& packet, SyncWriteParams& out);
bool parse_bulk_read(const Packet& packet, BulkReadParams& out);  // bulk and fast bulk read

// Ping reply: model number and firmware version.
struct PingReply {
  std::uint16_t model_number = 0;
  std::uint8_t firmware = 0;
};
bool parse_ping_reply(const Packet& status, PingReply& out);

// Walks a fast sync read reply decoded by decode_packet, given the per-servo data length.
class FastStatusReader {
 public:
  FastStatusReader(const Packet& status, std::uint16_t length) : packet_(status), length_(length) {}
  // Number of parts the reply holds; 0 if its size is not a whole number of parts.
  std::size_t count() const;
  // Part i: its ID, ERR byte and data (views into the packet).
  FastStatusPart part(std::size_t i) const;

 private:
  const Packet& packet_;
  std::uint16_t length_;
};

}  // namespace armlab::dynamixel
