#include "armlab/dynamixel/codec.hpp"

#include <algorithm>
#include <cstring>

namespace armlab::dynamixel {
namespace {

constexpr std::uint8_t kStatus = static_cast<std::uint8_t>(Instruction::kStatus);

constexpr bool valid_target(std::uint8_t id) {
  return id <= kMaxServoId || id == kBroadcastId;
}
constexpr bool valid_unicast(std::uint8_t id) {
  return id <= kMaxServoId;
}

// Builds one frame in place: header and ID first, the region (instruction and params) pushed
// byte by byte with stuffing applied as it goes, then LEN and CRC on finish().
class FrameWriter {
 public:
  FrameWriter(std::span<std::uint8_t> out, std::uint8_t id, bool stuffing = true)
      : out_(out), stuffing_(stuffing) {
    if (out_.size() < kPrefixBytes) {
      error_ = EncodeError::kBufferTooSmall;
      return;
    }
    std::copy(kHeader.begin(), kHeader.end(), out_.begin());
    out_[4] = id;
    pos_ = kPrefixBytes;
  }

  void push(std::uint8_t b) {
    put(b);
    if (stuffing_ && last_[0] == 0xFF && last_[1] == 0xFF && b == 0xFD) {
      put(0xFD);
      last_ = {0, 0};
      return;
    }
    last_ = {last_[1], b};
  }
  void push_u16(std::uint16_t v) {
    push(static_cast<std::uint8_t>(v & 0xFF));
    push(static_cast<std::uint8_t>(v >> 8));
  }
  void push(std::span<const std::uint8_t> bytes) {
    for (std::uint8_t b : bytes) push(b);
  }
  // Writes LEN now (for chains whose running CRCs cover it), from the final region size.
  void set_length(std::size_t region_bytes) {
    if (error_ == EncodeError::kNone)
      put_u16(&out_[5], static_cast<std::uint16_t>(region_bytes + 2));
  }
  // Appends the CRC of everything so far (a fast reply's intermediate CRC).
  void push_running_crc() {
    if (error_ != EncodeError::kNone) return;
    const std::uint16_t crc = crc16(out_.first(pos_));
    put(static_cast<std::uint8_t>(crc & 0xFF));
    put(static_cast<std::uint8_t>(crc >> 8));
  }
  void fail(EncodeError e) {
    if (error_ == EncodeError::kNone) error_ = e;
  }

  Encoded finish() {
    if (error_ != EncodeError::kNone) return {0, error_};
    const std::size_t total = pos_ + 2;
    if (total > kMaxFrameBytes) return {0, EncodeError::kTooLarge};
    if (total > out_.size()) return {0, EncodeError::kBufferTooSmall};
    put_u16(&out_[5], static_cast<std::uint16_t>(pos_ - kPrefixBytes + 2));
    const std::uint16_t crc = crc16(out_.first(pos_));
    put_u16(&out_[pos_], crc);
    return {total, EncodeError::kNone};
  }

 private:
  void put(std::uint8_t b) {
    if (error_ != EncodeError::kNone) return;
    if (pos_ >= kMaxFrameBytes) {
      error_ = EncodeError::kTooLarge;
      return;
    }
    if (pos_ >= out_.size()) {
      error_ = EncodeError::kBufferTooSmall;
      return;
    }
    out_[pos_++] = b;
  }

  std::span<std::uint8_t> out_;
  std::size_t pos_ = 0;
  std::array<std::uint8_t, 2> last_{0, 0};
  bool stuffing_;
  EncodeError error_ = EncodeError::kNone;
};

bool unique_unicast(std::span<const std::uint8_t> ids) {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (!valid_unicast(ids[i])) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (ids[j] == ids[i]) return false;
    }
  }
  return true;
}

// Bulk items: at least one, each a unicast ID, no ID twice.
template <class Item>
EncodeError check_bulk_ids(std::span<const Item> items) {
  if (items.empty()) return EncodeError::kInvalidArgument;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (!valid_unicast(items[i].id)) return EncodeError::kInvalidId;
    for (std::size_t j = 0; j < i; ++j) {
      if (items[j].id == items[i].id) return EncodeError::kInvalidId;
    }
  }
  return EncodeError::kNone;
}

Encoded encode_no_params(std::uint8_t id, Instruction instruction, std::span<std::uint8_t> out) {
  return encode_instruction(id, instruction, {}, out);
}

Encoded encode_address_data(std::uint8_t id, Instruction instruction, std::uint16_t address,
                            std::span<const std::uint8_t> data, std::span<std::uint8_t> out) {
  if (!valid_target(id)) return {0, EncodeError::kInvalidId};
  if (data.empty()) return {0, EncodeError::kInvalidArgument};
  FrameWriter w(out, id);
  w.push(static_cast<std::uint8_t>(instruction));
  w.push_u16(address);
  w.push(data);
  return w.finish();
}

Encoded encode_sync_read_like(Instruction instruction, std::uint16_t address, std::uint16_t length,
                              std::span<const std::uint8_t> ids, std::span<std::uint8_t> out) {
  if (ids.empty() || length == 0) return {0, EncodeError::kInvalidArgument};
  if (!unique_unicast(ids)) return {0, EncodeError::kInvalidId};
  FrameWriter w(out, kBroadcastId);
  w.push(static_cast<std::uint8_t>(instruction));
  w.push_u16(address);
  w.push_u16(length);
  w.push(ids);
  return w.finish();
}

}  // namespace

Encoded encode_instruction(std::uint8_t id, Instruction instruction,
                           std::span<const std::uint8_t> params, std::span<std::uint8_t> out) {
  if (!valid_target(id)) return {0, EncodeError::kInvalidId};
  FrameWriter w(out, id);
  w.push(static_cast<std::uint8_t>(instruction));
  w.push(params);
  return w.finish();
}

Encoded encode_status(std::uint8_t id, ErrorByte error, std::span<const std::uint8_t> params,
                      std::span<std::uint8_t> out) {
  if (!valid_unicast(id)) return {0, EncodeError::kInvalidId};
  FrameWriter w(out, id);
  w.push(kStatus);
  w.push(error.raw);
  w.push(params);
  return w.finish();
}

Encoded encode_fast_sync_status(std::span<const FastStatusPart> parts,
                                std::span<std::uint8_t> out) {
  if (parts.empty()) return {0, EncodeError::kInvalidArgument};
  std::size_t region = 1;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!valid_unicast(parts[i].id)) return {0, EncodeError::kInvalidId};
    // Fast bulk read: each part carries its own servo's length.
    if (parts[i].data.empty()) return {0, EncodeError::kInvalidArgument};
    region += 2 + parts[i].data.size() + (i + 1 < parts.size() ? 2 : 0);
  }
  if (kPrefixBytes + region + 2 > kMaxFrameBytes) return {0, EncodeError::kTooLarge};
  FrameWriter w(out, kBroadcastId, /*stuffing=*/false);
  w.set_length(region);
  w.push(kStatus);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) w.push_running_crc();
    w.push(parts[i].error.raw);
    w.push(parts[i].id);
    w.push(parts[i].data);
  }
  return w.finish();
}

Encoded encode_ping(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_no_params(id, Instruction::kPing, out);
}

Encoded encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length,
                    std::span<std::uint8_t> out) {
  if (!valid_unicast(id)) return {0, EncodeError::kInvalidId};
  if (length == 0) return {0, EncodeError::kInvalidArgument};
  FrameWriter w(out, id);
  w.push(static_cast<std::uint8_t>(Instruction::kRead));
  w.push_u16(address);
  w.push_u16(length);
  return w.finish();
}

Encoded encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                     std::span<std::uint8_t> out) {
  return encode_address_data(id, Instruction::kWrite, address, data, out);
}

Encoded encode_reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                         std::span<std::uint8_t> out) {
  return encode_address_data(id, Instruction::kRegWrite, address, data, out);
}

Encoded encode_action(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_no_params(id, Instruction::kAction, out);
}

Encoded encode_reboot(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_no_params(id, Instruction::kReboot, out);
}

Encoded encode_factory_reset(std::uint8_t id, ResetScope scope, FactoryReset permission,
                             std::span<std::uint8_t> out) {
  if (permission != FactoryReset::kAllowed) return {0, EncodeError::kRefused};
  if (!valid_unicast(id)) return {0, EncodeError::kInvalidId};
  const std::uint8_t option = static_cast<std::uint8_t>(scope);
  return encode_instruction(id, Instruction::kFactoryReset, {&option, 1}, out);
}

Encoded encode_clear(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_instruction(id, Instruction::kClear, kClearMultiTurnParams, out);
}

Encoded encode_sync_read(std::uint16_t address, std::uint16_t length,
                         std::span<const std::uint8_t> ids, std::span<std::uint8_t> out) {
  return encode_sync_read_like(Instruction::kSyncRead, address, length, ids, out);
}

Encoded encode_fast_sync_read(std::uint16_t address, std::uint16_t length,
                              std::span<const std::uint8_t> ids, std::span<std::uint8_t> out) {
  return encode_sync_read_like(Instruction::kFastSyncRead, address, length, ids, out);
}

Encoded encode_sync_write(std::uint16_t address, std::uint16_t length,
                          std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data,
                          std::span<std::uint8_t> out) {
  if (ids.empty() || length == 0 || data.size() != ids.size() * length) {
    return {0, EncodeError::kInvalidArgument};
  }
  if (!unique_unicast(ids)) return {0, EncodeError::kInvalidId};
  FrameWriter w(out, kBroadcastId);
  w.push(static_cast<std::uint8_t>(Instruction::kSyncWrite));
  w.push_u16(address);
  w.push_u16(length);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    w.push(ids[i]);
    w.push(data.subspan(i * length, length));
  }
  return w.finish();
}

Encoded encode_bulk_read(std::span<const BulkReadItem> items, std::span<std::uint8_t> out) {
  if (const EncodeError e = check_bulk_ids(items); e != EncodeError::kNone) return {0, e};
  FrameWriter w(out, kBroadcastId);
  w.push(static_cast<std::uint8_t>(Instruction::kBulkRead));
  for (const BulkReadItem& item : items) {
    if (item.length == 0) return {0, EncodeError::kInvalidArgument};
    w.push(item.id);
    w.push_u16(item.address);
    w.push_u16(item.length);
  }
  return w.finish();
}

Encoded encode_bulk_write(std::span<const BulkWriteItem> items, std::span<std::uint8_t> out) {
  if (const EncodeError e = check_bulk_ids(items); e != EncodeError::kNone) return {0, e};
  FrameWriter w(out, kBroadcastId);
  w.push(static_cast<std::uint8_t>(Instruction::kBulkWrite));
  for (const BulkWriteItem& item : items) {
    if (item.data.empty() || item.data.size() > 0xFFFF) return {0, EncodeError::kInvalidArgument};
    w.push(item.id);
    w.push_u16(item.address);
    w.push_u16(static_cast<std::uint16_t>(item.data.size()));
    w.push(item.data);
  }
  return w.finish();
}

// ---- Decoding ----

std::string_view to_string(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kIncomplete:
      return "incomplete packet";
    case DecodeStatus::kBadHeader:
      return "no packet header";
    case DecodeStatus::kBadId:
      return "invalid ID";
    case DecodeStatus::kBadLength:
      return "invalid length";
    case DecodeStatus::kBadCrc:
      return "CRC mismatch";
  }
  return "unknown decode status";
}

FrameCheck check_frame(std::span<const std::uint8_t> bytes) {
  const std::size_t head = std::min(bytes.size(), kHeader.size());
  if (!std::equal(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(head),
                  kHeader.begin())) {
    return {DecodeStatus::kBadHeader, 0};
  }
  if (bytes.size() < kPrefixBytes) return {DecodeStatus::kIncomplete, 0};
  const std::uint8_t id = bytes[4];
  if (id == 0xFD || id == 0xFF) return {DecodeStatus::kBadId, 0};
  const std::uint16_t len = get_u16(&bytes[5]);
  if (len < 3) return {DecodeStatus::kBadLength, 0};
  const std::size_t frame_size = kPrefixBytes + len;
  if (frame_size > kMaxFrameBytes) return {DecodeStatus::kBadLength, 0};
  if (bytes.size() > kPrefixBytes && bytes[kPrefixBytes] == kStatus && len < 4) {
    return {DecodeStatus::kBadLength, 0};
  }
  if (bytes.size() < frame_size) return {DecodeStatus::kIncomplete, 0};
  const std::uint16_t expected = get_u16(&bytes[frame_size - 2]);
  if (crc16(bytes.first(frame_size - 2)) != expected) return {DecodeStatus::kBadCrc, frame_size};
  return {DecodeStatus::kOk, frame_size};
}

DecodeStatus decode_packet(std::span<const std::uint8_t> bytes, Packet& out) {
  const FrameCheck check = check_frame(bytes);
  if (check.status != DecodeStatus::kOk) return check.status;
  const auto region = bytes.subspan(kPrefixBytes, check.frame_size - kPrefixBytes - 2);
  const std::uint8_t id = bytes[4];
  const bool is_status = region[0] == kStatus;
  std::size_t n = 0;
  if (is_status && id == kBroadcastId) {
    n = region.size();
    std::copy(region.begin(), region.end(), out.param_storage.begin());
  } else {
    n = unstuff(region, out.param_storage);
  }
  // Unstuffing only shrinks, and the storage holds the largest region, so n >= 1 here.
  const std::size_t skip = is_status ? 2 : 1;
  if (n < skip) return DecodeStatus::kBadLength;
  out.id = id;
  out.instruction = out.param_storage[0];
  out.error = ErrorByte{is_status ? out.param_storage[1] : std::uint8_t{0}};
  std::memmove(out.param_storage.data(), out.param_storage.data() + skip, n - skip);
  out.param_count = static_cast<std::uint16_t>(n - skip);
  return DecodeStatus::kOk;
}

std::size_t stuff(std::span<const std::uint8_t> in, std::span<std::uint8_t> out) {
  std::size_t n = 0;
  std::uint8_t a = 0;
  std::uint8_t b = 0;
  for (std::uint8_t c : in) {
    if (n >= out.size()) return 0;
    out[n++] = c;
    if (a == 0xFF && b == 0xFF && c == 0xFD) {
      if (n >= out.size()) return 0;
      out[n++] = 0xFD;
      a = b = 0;
      continue;
    }
    a = b;
    b = c;
  }
  return n;
}

std::size_t unstuff(std::span<const std::uint8_t> in, std::span<std::uint8_t> out) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (i >= 3 && in[i] == 0xFD && in[i - 1] == 0xFD && in[i - 2] == 0xFF && in[i - 3] == 0xFF) {
      continue;
    }
    if (n >= out.size()) return 0;
    out[n++] = in[i];
  }
  return n;
}

// ---- Parameter readers ----

std::span<const std::uint8_t> SyncWriteParams::find(std::uint8_t wanted) const {
  for (std::size_t i = 0; i < count(); ++i) {
    if (id(i) == wanted) return data(i);
  }
  return {};
}

BulkReadItem BulkReadParams::item(std::size_t i) const {
  const std::uint8_t* e = &entries[i * 5];
  return BulkReadItem{e[0], get_u16(e + 1), get_u16(e + 3)};
}

bool BulkWriteReader::next(BulkWriteItem& item) {
  if (rest_.empty()) return false;
  if (rest_.size() < 5) {
    malformed_ = true;
    rest_ = {};
    return false;
  }
  const std::uint16_t length = get_u16(&rest_[3]);
  if (length == 0 || rest_.size() < 5u + length) {
    malformed_ = true;
    rest_ = {};
    return false;
  }
  item = BulkWriteItem{rest_[0], get_u16(&rest_[1]), rest_.subspan(5, length)};
  rest_ = rest_.subspan(5u + length);
  return true;
}

bool parse_read(const Packet& packet, ReadParams& out) {
  if (packet.instruction_code() != Instruction::kRead || packet.param_count != 4) return false;
  out = ReadParams{get_u16(&packet.param_storage[0]), get_u16(&packet.param_storage[2])};
  return true;
}

bool parse_write(const Packet& packet, WriteParams& out) {
  const auto code = packet.instruction_code();
  if ((code != Instruction::kWrite && code != Instruction::kRegWrite) || packet.param_count < 3) {
    return false;
  }
  out = WriteParams{get_u16(&packet.param_storage[0]), packet.params().subspan(2)};
  return true;
}

bool parse_sync_read(const Packet& packet, SyncReadParams& out) {
  const auto code = packet.instruction_code();
  if ((code != Instruction::kSyncRead && code != Instruction::kFastSyncRead) ||
      packet.param_count < 5) {
    return false;
  }
  out = SyncReadParams{get_u16(&packet.param_storage[0]), get_u16(&packet.param_storage[2]),
                       packet.params().subspan(4)};
  return out.length > 0;
}

bool parse_sync_write(const Packet& packet, SyncWriteParams& out) {
  if (packet.instruction_code() != Instruction::kSyncWrite || packet.param_count < 4) return false;
  const std::uint16_t length = get_u16(&packet.param_storage[2]);
  const auto blocks = packet.params().subspan(4);
  if (length == 0 || blocks.empty() || blocks.size() % (length + 1u) != 0) return false;
  out = SyncWriteParams{get_u16(&packet.param_storage[0]), length, blocks};
  return true;
}

bool parse_bulk_read(const Packet& packet, BulkReadParams& out) {
  const auto code = packet.instruction_code();
  if ((code != Instruction::kBulkRead && code != Instruction::kFastBulkRead) ||
      packet.param_count == 0 || packet.param_count % 5 != 0) {
    return false;
  }
  out = BulkReadParams{packet.params()};
  return true;
}

bool parse_ping_reply(const Packet& status, PingReply& out) {
  if (!status.is_status() || status.param_count != 3) return false;
  out = PingReply{get_u16(&status.param_storage[0]), status.param_storage[2]};
  return true;
}

std::size_t FastStatusReader::count() const {
  if (!packet_.is_status() || packet_.id != kBroadcastId || length_ == 0) return 0;
  const std::size_t stride = length_ + 4u;  // ID, data, CRC, next ERR
  const std::size_t size = packet_.param_count + 3u;
  return size % stride == 0 ? size / stride : 0;
}

FastStatusPart FastStatusReader::part(std::size_t i) const {
  const std::size_t offset = i * (length_ + 4u);
  const auto params = packet_.params();
  const ErrorByte error = i == 0 ? packet_.error : ErrorByte{params[offset - 1]};
  return FastStatusPart{params[offset], error, params.subspan(offset + 1, length_)};
}

}  // namespace armlab::dynamixel
