#include "armlab/dynamixel/protocol.hpp"

namespace armlab::dynamixel {
namespace {

constexpr std::array<std::uint16_t, 256> make_crc_table() {
  std::array<std::uint16_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint16_t crc = static_cast<std::uint16_t>(i << 8);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x8005)
                                : static_cast<std::uint16_t>(crc << 1);
    }
    table[i] = crc;
  }
  return table;
}

constexpr std::array<std::uint16_t, 256> kCrcTable = make_crc_table();
static_assert(kCrcTable[1] == 0x8005);

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes) {
    const auto index = static_cast<std::uint8_t>((crc >> 8) ^ b);
    crc = static_cast<std::uint16_t>((crc << 8) ^ kCrcTable[index]);
  }
  return crc;
}

std::string_view to_string(Instruction instruction) {
  switch (instruction) {
    case Instruction::kPing:
      return "ping";
    case Instruction::kRead:
      return "read";
    case Instruction::kWrite:
      return "write";
    case Instruction::kRegWrite:
      return "reg write";
    case Instruction::kAction:
      return "action";
    case Instruction::kFactoryReset:
      return "factory reset";
    case Instruction::kReboot:
      return "reboot";
    case Instruction::kClear:
      return "clear";
    case Instruction::kControlTableBackup:
      return "control table backup";
    case Instruction::kStatus:
      return "status";
    case Instruction::kSyncRead:
      return "sync read";
    case Instruction::kSyncWrite:
      return "sync write";
    case Instruction::kFastSyncRead:
      return "fast sync read";
    case Instruction::kBulkRead:
      return "bulk read";
    case Instruction::kBulkWrite:
      return "bulk write";
    case Instruction::kFastBulkRead:
      return "fast bulk read";
  }
  return "unknown instruction";
}

std::string_view to_string(ServoError error) {
  switch (error) {
    case ServoError::kNone:
      return "no error";
    case ServoError::kResultFail:
      return "result fail";
    case ServoError::kInstruction:
      return "instruction error";
    case ServoError::kCrc:
      return "CRC error";
    case ServoError::kDataRange:
      return "data range error";
    case ServoError::kDataLength:
      return "data length error";
    case ServoError::kDataLimit:
      return "data limit error";
    case ServoError::kAccess:
      return "access error";
  }
  return "undefined error number";
}

}  // namespace armlab::dynamixel
