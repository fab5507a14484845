#include "x430_firmware.hpp"

#include <array>
#include <cstdint>
#include <utility>

#include "armlab/servo_emulator/x430_model.hpp"

namespace armlab::sim {
namespace firmware {
namespace {

namespace reg = dynamixel::reg;

// address, min, max, XM default, XL default (e-Manual). Read-only items: the range the register
// can show. Model Number and Firmware Version defaults are filled in by the servo.
constexpr ItemRule kRules[] = {
    {reg::kModelNumber, 0, 65535, 1020, 1060},
    {reg::kModelInformation, 0, UINT32_MAX, 0, 0},
    {reg::kFirmwareVersion, 0, 255, 0, 0},
    {reg::kId, 0, 252, 1, 1},
    {reg::kBaudRate, 0, 7, 1, 1},
    {reg::kReturnDelayTime, 0, 254, 250, 250},
    {reg::kDriveMode, 0, 13, 0, 0},
    {reg::kOperatingMode, 0, 16, 3, 3},
    {reg::kSecondaryId, 0, 255, 255, 255},
    {reg::kProtocolType, 1, 2, 2, 2},
    {reg::kHomingOffset, -1044479, 1044479, 0, 0},
    {reg::kMovingThreshold, 0, 1023, 10, 10},
    {reg::kTemperatureLimit, 0, 100, 80, 72},
    {reg::kMaxVoltageLimit, 60, 160, 160, 140},
    {reg::kMinVoltageLimit, 60, 160, 95, 60},
    {reg::kPwmLimit, 0, 885, 885, 885},
    {reg::kCurrentLimit, 0, 1193, 1193, 0},
    {reg::kVelocityLimit, 0, 1023, 200, 265},
    {reg::kMaxPositionLimit, 0, 4095, 4095, 4095},
    {reg::kMinPositionLimit, 0, 4095, 0, 0},
    {reg::kShutdown, 0, 255, 0x34, 0x34},
    {reg::kTorqueEnable, 0, 1, 0, 0},
    {reg::kLed, 0, 1, 0, 0},
    {reg::kStatusReturnLevel, 0, 2, 2, 2},
    {reg::kRegisteredInstruction, 0, 1, 0, 0},
    {reg::kHardwareErrorStatus, 0, 255, 0, 0},
    {reg::kVelocityIGain, 0, 16383, 1920, 1000},
    {reg::kVelocityPGain, 0, 16383, 100, 100},
    {reg::kPositionDGain, 0, 16383, 0, 4000},
    {reg::kPositionIGain, 0, 16383, 0, 0},
    {reg::kPositionPGain, 0, 16383, 800, 640},
    {reg::kFeedforward2ndGain, 0, 16383, 0, 0},
    {reg::kFeedforward1stGain, 0, 16383, 0, 0},
    {reg::kBusWatchdog, 0, 127, 0, 0},
    {reg::kGoalPwm, -885, 885, 0, 0},
    {reg::kGoalCurrent, -1193, 1193, 0, 0},
    {reg::kGoalVelocity, -1023, 1023, 0, 0},
    {reg::kProfileAcceleration, 0, 32767, 0, 0},
    {reg::kProfileVelocity, 0, 32767, 0, 0},
    {reg::kGoalPosition, -1048575, 1048575, 0, 0},
    {reg::kRealtimeTick, 0, 32767, 0, 0},
    {reg::kMoving, 0, 1, 0, 0},
    {reg::kMovingStatus, 0, 255, 0, 0},
    {reg::kPresentPwm, -885, 885, 0, 0},
    {reg::kPresentCurrent, -32768, 32767, 0, 0},
    {reg::kPresentVelocity, INT32_MIN, INT32_MAX, 0, 0},
    {reg::kPresentPosition, INT32_MIN, INT32_MAX, 0, 0},
    {reg::kVelocityTrajectory, INT32_MIN, INT32_MAX, 0, 0},
    {reg::kPositionTrajectory, INT32_MIN, INT32_MAX, 0, 0},
    {reg::kPresentInputVoltage, 0, 65535, 0, 0},
    {reg::kPresentTemperature, 0, 255, 0, 0},
    {reg::kBackupReady, 0, 1, 0, 0},
};

// Indirect Address n points at any item byte (64..661) and leaves the factory pointing at
// Indirect Data n; Indirect Data holds whatever byte it points at.
template <std::size_t... I>
constexpr std::array<ItemRule, sizeof...(I)> indirect_address_rules(std::index_sequence<I...>) {
  return {ItemRule{reg::indirect_address(I), kIndirectTargetMin, reg::kTableEnd - 1,
                   reg::indirect_data(I), reg::indirect_data(I)}...};
}
constexpr auto kIndirectAddressRules =
    indirect_address_rules(std::make_index_sequence<reg::kIndirectCount>{});
constexpr ItemRule kIndirectDataRule{0, 0, 255, 0, 0};

constexpr ItemRule kNoRule{};

}  // namespace

const ItemRule& rule(std::uint16_t address) {
  for (const ItemRule& r : kRules) {
    if (r.address == address) return r;
  }
  for (const ItemRule& r : kIndirectAddressRules) {
    if (r.address == address) return r;
  }
  if (indirect_index(address) >= 0) return kIndirectDataRule;
  return kNoRule;
}

int indirect_index(std::uint16_t data_address) {
  if (data_address >= reg::indirect_data(0) && data_address <= reg::indirect_data(27)) {
    return data_address - reg::indirect_data(0);
  }
  if (data_address >= reg::indirect_data(28) && data_address < reg::kTableEnd) {
    return 28 + (data_address - reg::indirect_data(28));
  }
  return -1;
}

std::int64_t factory_default(std::uint16_t address, dynamixel::Model model) {
  const ItemRule& r = rule(address);
  return model == dynamixel::Model::kXm430W350 ? r.xm_default : r.xl_default;
}

const dynamixel::ControlItem* item_covering(std::uint16_t address, dynamixel::Model model) {
  for (const dynamixel::ControlItem& item : dynamixel::control_table()) {
    if (item.available_on(model) && address >= item.address && address < item.end()) return &item;
  }
  return nullptr;
}

}  // namespace firmware

namespace {
constexpr double kRpmToRadS = 2.0 * 3.14159265358979323846 / 60.0;
constexpr ServoModelSpec kXm{Model::kXm430W350, 46.0 * kRpmToRadS, 4.1, 2.3, 0.012, true};
constexpr ServoModelSpec kXl{Model::kXl430W250, 61.0 * kRpmToRadS, 1.5, 1.4, 0.005, false};
}  // namespace

const ServoModelSpec& model_spec(Model model) {
  return model == Model::kXm430W350 ? kXm : kXl;
}

}  // namespace armlab::sim
