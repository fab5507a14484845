#pragma once
// Dynamixel Protocol 2.0 basics: instruction codes, the status packet's ERR byte, the CRC-16 and
// little-endian field helpers. Everything here is constexpr or allocation-free and realtime-safe.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace armlab::dynamixel {

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxServoId = 252;
// FF FF FD 00: three header bytes and the reserved byte.
inline constexpr std::array<std::uint8_t, 4> kHeader{0xFF, 0xFF, 0xFD, 0x00};
// Header (4) + ID + LEN_L + LEN_H: bytes before the instruction byte.
inline constexpr std::size_t kPrefixBytes = 7;
// Largest frame (stuffed, on the wire) the codec builds or accepts. X430 servos take far less;
// this bounds every buffer.
inline constexpr std::size_t kMaxFrameBytes = 1024;
// Largest instruction+params region (after unstuffing) a decoded packet can carry.
inline constexpr std::size_t kMaxParamBytes = kMaxFrameBytes - kPrefixBytes - 2;

enum class Instruction : std::uint8_t {
  kPing = 0x01,
  kRead = 0x02,
  kWrite = 0x03,
  kRegWrite = 0x04,
  kAction = 0x05,
  kFactoryReset = 0x06,
  kReboot = 0x08,
  kClear = 0x10,
  kControlTableBackup = 0x20,
  kStatus = 0x55,
  kSyncRead = 0x82,
  kSyncWrite = 0x83,
  kFastSyncRead = 0x8A,
  kBulkRead = 0x92,
  kBulkWrite = 0x93,
  kFastBulkRead = 0x9A,
};
std::string_view to_string(Instruction instruction);

// The error number in the low 7 bits of a status packet's ERR byte.
enum class ServoError : std::uint8_t {
  kNone = 0,
  kResultFail = 1,   // the instruction could not be processed
  kInstruction = 2,  // undefined kInstruction, or action without reg write
  kCrc = 3,          // the servo saw a bad CRC in our packet
  kDataRange = 4,    // value out of range (also: goal writes while the bus watchdog tripped)
  kDataLength = 5,   // data shorter than the item
  kDataLimit = 6,    // value outside the item's limit
  kAccess = 7,       // read-only item, or an EEPROM write while torque is on
};
std::string_view to_string(ServoError error);

// A status packet's ERR byte: bit 7 Alert (a hardware error is latched: read Hardware Error
// Status, reboot to clear), bits 0..6 the error number.
struct ErrorByte {
  std::uint8_t raw = 0;

  static constexpr std::uint8_t kAlertBit = 0x80;
  static constexpr ErrorByte make(ServoError error, bool alert = false) {
    return ErrorByte{
        static_cast<std::uint8_t>(static_cast<std::uint8_t>(error) | (alert ? kAlertBit : 0))};
  }
  constexpr bool alert() const { return (raw & kAlertBit) != 0; }
  // Numbers above 7 are not defined by the protocol; error_number() keeps them as read.
  constexpr std::uint8_t error_number() const { return raw & 0x7F; }
  constexpr ServoError error() const { return static_cast<ServoError>(error_number()); }
  constexpr bool ok() const { return error_number() == 0; }
  friend constexpr bool operator==(ErrorByte, ErrorByte) = default;
};

// Bits of Hardware Error Status (address 70).
enum HardwareErrorBit : std::uint8_t {
  kHwInputVoltage = 1u << 0,
  kHwOverheating = 1u << 2,
  kHwEncoder = 1u << 3,
  kHwElectricalShock = 1u << 4,
  kHwOverload = 1u << 5,
};

// CRC-16, polynomial 0x8005, not reflected, no final XOR (Protocol 2.0). Table-driven. Pass the
// previous value as `crc` to continue a running CRC. Realtime-safe.
std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0);

// Little-endian field access; negative values are two's complement. Realtime-safe.
constexpr void put_u16(std::uint8_t* out, std::uint16_t v) {
  out[0] = static_cast<std::uint8_t>(v & 0xFF);
  out[1] = static_cast<std::uint8_t>(v >> 8);
}
constexpr void put_u32(std::uint8_t* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
constexpr std::uint16_t get_u16(const std::uint8_t* in) {
  return static_cast<std::uint16_t>(in[0] | (in[1] << 8));
}
constexpr std::uint32_t get_u32(const std::uint8_t* in) {
  return static_cast<std::uint32_t>(in[0]) | (static_cast<std::uint32_t>(in[1]) << 8) |
         (static_cast<std::uint32_t>(in[2]) << 16) | (static_cast<std::uint32_t>(in[3]) << 24);
}
// Writes the low `size` (1, 2 or 4) bytes of `v`.
constexpr void put_le(std::uint8_t* out, std::uint32_t v, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) out[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
// Reads `size` (1, 2 or 4) bytes; sign-extends when `is_signed`.
constexpr std::int64_t get_le(const std::uint8_t* in, std::size_t size, bool is_signed) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < size; ++i) v |= static_cast<std::uint32_t>(in[i]) << (8 * i);
  if (is_signed && size < 4 && size > 0 && (v & (1u << (8 * size - 1))) != 0) {
    return static_cast<std::int64_t>(v) - (std::int64_t{1} << (8 * size));
  }
  if (is_signed && size == 4) return static_cast<std::int32_t>(v);
  return v;
}

}  // namespace armlab::dynamixel
