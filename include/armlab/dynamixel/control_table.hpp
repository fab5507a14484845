#pragma once
// The X430 control table (XM430-W350 and XL430-W250, firmware 2.0 protocol): every item's address,
// size, memory area, access, signedness, and which models have it. The emulator builds its
// registers from it; the driver and the `servo read NAME` tool look items up in it.
//
// All lookups are constexpr-table scans: no allocation, realtime-safe.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace armlab::dynamixel {

enum class Model : std::uint16_t {
  kXm430W350 = 1020,
  kXl430W250 = 1060,
};
// The model for a Model Number register value, if it is one of ours.
std::optional<Model> model_from_number(std::uint16_t model_number);
// "XM430-W350", "XL430-W250", or "unknown model".
std::string_view model_name(Model model);
std::string_view model_name(std::uint16_t model_number);
// Parses "XM430-W350" / "xl430-w250" (case-insensitive).
std::optional<Model> model_from_name(std::string_view name);

enum class Area : std::uint8_t { kEeprom, kRam };  // EEPROM: writable only while torque is off
enum class Access : std::uint8_t { kReadWrite, kReadOnly };

// Bit set of models that have an item.
enum ModelSet : std::uint8_t { kXm430 = 1, kXl430 = 2, kAllX430 = kXm430 | kXl430 };
constexpr std::uint8_t model_bit(Model m) {
  return m == Model::kXm430W350 ? kXm430 : kXl430;
}

struct ControlItem {
  std::uint16_t address = 0;
  std::uint8_t size = 0;  // bytes: 1, 2 or 4
  Area area = Area::kRam;
  Access access = Access::kReadWrite;
  bool is_signed = false;
  std::uint8_t models = kAllX430;
  std::string_view name{};  // as the e-Manual spells it: "Goal Position"
  std::string_view unit{};  // register units, for people: "0.229 rpm", "counts", ""

  constexpr bool available_on(Model m) const { return (models & model_bit(m)) != 0; }
  constexpr bool writable() const { return access == Access::kReadWrite; }
  constexpr std::uint16_t end() const { return static_cast<std::uint16_t>(address + size); }
};

// Addresses, for code that needs one item without a lookup.
namespace reg {
inline constexpr std::uint16_t kModelNumber = 0;
inline constexpr std::uint16_t kModelInformation = 2;
inline constexpr std::uint16_t kFirmwareVersion = 6;
inline constexpr std::uint16_t kId = 7;
inline constexpr std::uint16_t kBaudRate = 8;
inline constexpr std::uint16_t kReturnDelayTime = 9;
inline constexpr std::uint16_t kDriveMode = 10;
inline constexpr std::uint16_t kOperatingMode = 11;
inline constexpr std::uint16_t kSecondaryId = 12;
inline constexpr std::uint16_t kProtocolType = 13;
inline constexpr std::uint16_t kHomingOffset = 20;
inline constexpr std::uint16_t kMovingThreshold = 24;
inline constexpr std::uint16_t kTemperatureLimit = 31;
inline constexpr std::uint16_t kMaxVoltageLimit = 32;
inline constexpr std::uint16_t kMinVoltageLimit = 34;
inline constexpr std::uint16_t kPwmLimit = 36;
inline constexpr std::uint16_t kCurrentLimit = 38;
inline constexpr std::uint16_t kVelocityLimit = 44;
inline constexpr std::uint16_t kMaxPositionLimit = 48;
inline constexpr std::uint16_t kMinPositionLimit = 52;
inline constexpr std::uint16_t kShutdown = 63;
inline constexpr std::uint16_t kTorqueEnable = 64;
inline constexpr std::uint16_t kLed = 65;
inline constexpr std::uint16_t kStatusReturnLevel = 68;
inline constexpr std::uint16_t kRegisteredInstruction = 69;
inline constexpr std::uint16_t kHardwareErrorStatus = 70;
inline constexpr std::uint16_t kVelocityIGain = 76;
inline constexpr std::uint16_t kVelocityPGain = 78;
inline constexpr std::uint16_t kPositionDGain = 80;
inline constexpr std::uint16_t kPositionIGain = 82;
inline constexpr std::uint16_t kPositionPGain = 84;
inline constexpr std::uint16_t kFeedforward2ndGain = 88;
inline constexpr std::uint16_t kFeedforward1stGain = 90;
inline constexpr std::uint16_t kBusWatchdog = 98;
inline constexpr std::uint16_t kGoalPwm = 100;
inline constexpr std::uint16_t kGoalCurrent = 102;
inline constexpr std::uint16_t kGoalVelocity = 104;
inline constexpr std::uint16_t kProfileAcceleration = 108;
inline constexpr std::uint16_t kProfileVelocity = 112;
inline constexpr std::uint16_t kGoalPosition = 116;
inline constexpr std::uint16_t kRealtimeTick = 120;
inline constexpr std::uint16_t kMoving = 122;
inline constexpr std::uint16_t kMovingStatus = 123;
inline constexpr std::uint16_t kPresentPwm = 124;
inline constexpr std::uint16_t kPresentCurrent = 126;  // Present Load on the XL430
inline constexpr std::uint16_t kPresentVelocity = 128;
inline constexpr std::uint16_t kPresentPosition = 132;
inline constexpr std::uint16_t kVelocityTrajectory = 136;
inline constexpr std::uint16_t kPositionTrajectory = 140;
inline constexpr std::uint16_t kPresentInputVoltage = 144;
inline constexpr std::uint16_t kPresentTemperature = 146;
inline constexpr std::uint16_t kBackupReady = 147;
// Indirect Address n (2 bytes) holds the address that Indirect Data n (1 byte) reads and writes:
// 1-28 at 168 / 224, 29-56 at 578 / 634. `index` counts from 0 (index 0 is item 1).
inline constexpr std::size_t kIndirectCount = 56;
constexpr std::uint16_t indirect_address(std::size_t index) {
  return static_cast<std::uint16_t>(index < 28 ? 168 + 2 * index : 578 + 2 * (index - 28));
}
constexpr std::uint16_t indirect_data(std::size_t index) {
  return static_cast<std::uint16_t>(index < 28 ? 224 + index : 634 + (index - 28));
}
inline constexpr std::uint16_t kTableEnd = 662;  // one past Indirect Data 56
// The control loop's one read: current/load, velocity, position (126..135).
inline constexpr std::uint16_t kStateReadAddress = kPresentCurrent;
inline constexpr std::uint16_t kStateReadLength = 10;
inline constexpr std::uint16_t kEepromEnd = 64;  // addresses below this are EEPROM
}  // namespace reg

// Operating Mode (11) values.
enum class OperatingMode : std::uint8_t {
  kCurrent = 0,  // XM only
  kVelocity = 1,
  kPosition = 3,
  kExtendedPosition = 4,
  kCurrentBasedPosition = 5,  // XM only
  kPwm = 16,
};
bool mode_available(OperatingMode mode, Model model);

// Drive Mode (10) bits.
inline constexpr std::uint8_t kDriveReverse = 1u << 0;
inline constexpr std::uint8_t kDriveTimeBasedProfile = 1u << 2;
inline constexpr std::uint8_t kDriveTorqueOnByGoalUpdate = 1u << 3;

// Baud Rate (8) register value to bits per second (0 if the value is undefined), and back.
std::uint32_t baud_from_register(std::uint8_t value);
std::optional<std::uint8_t> baud_register(std::uint32_t bits_per_second);
// The baud rates the X430 supports, in register order.
inline constexpr std::array<std::uint32_t, 8> kBaudRates{9600,    57600,   115200,  1000000,
                                                         2000000, 3000000, 4000000, 4500000};

// Every item, in address order (Model Number .. Backup Ready, then the indirect items). Address 126
// appears twice: Present Current (XM), Present Load (XL). Addresses between items are reserved.
std::span<const ControlItem> control_table();

// The item named `name` on `model`. Case-insensitive; spaces, '_' and '-' are interchangeable
// ("goal_position", "Goal Position", "GOAL-POSITION"). nullptr when unknown or not on that model.
const ControlItem* find_item(std::string_view name, Model model);
// The item starting exactly at `address` on `model`, or nullptr.
const ControlItem* find_item(std::uint16_t address, Model model);
// The known item name closest to `name` (for "did you mean"), for error messages.
std::string_view nearest_item_name(std::string_view name);

// Decodes an item's value from its little-endian bytes (data.size() must be item.size).
std::int64_t decode_item(const ControlItem& item, std::span<const std::uint8_t> data);

}  // namespace armlab::dynamixel
