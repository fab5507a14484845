#include "armlab/servo_emulator/x430_servo.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "armlab/core/errors.hpp"
#include "armlab/dynamixel/codec.hpp"
#include "armlab/servo_emulator/motor_plant.hpp"
#include "x430_firmware.hpp"

namespace armlab::sim {
namespace {

namespace reg = dynamixel::reg;
using dynamixel::ControlItem;
using dynamixel::OperatingMode;

constexpr std::uint8_t mode_value(OperatingMode m) {
  return static_cast<std::uint8_t>(m);
}
constexpr std::uint8_t kKnownDriveBits = dynamixel::kDriveReverse |
                                         dynamixel::kDriveTimeBasedProfile |
                                         dynamixel::kDriveTorqueOnByGoalUpdate;

constexpr double kOverloadContinuousFraction = 0.5;  // of stall torque, sustainable forever
constexpr double kStallTemperatureRiseC = 100.0;     // steady-state rise at stall torque
constexpr double kThermalTimeConstantS = 240.0;
constexpr double kOpenLoopLeadRad = 1.0;  // PWM/current modes: reference this far ahead
constexpr double kOpenLoopGainPerRad = 100.0;
constexpr std::int64_t kInPositionCounts = 20;
constexpr std::int64_t kFollowingErrorCounts = 205;

std::int64_t decode(std::span<const std::uint8_t> bytes, bool is_signed) {
  return dynamixel::get_le(bytes.data(), bytes.size(), is_signed);
}

bool is_goal(std::uint16_t address) {
  return address == reg::kGoalPwm || address == reg::kGoalCurrent ||
         address == reg::kGoalVelocity || address == reg::kGoalPosition;
}

}  // namespace

X430Servo::X430Servo(const ServoConfig& config, std::unique_ptr<ServoPlant> plant)
    : config_(config), spec_(model_spec(config.model)), plant_(std::move(plant)) {
  if (!plant_) {
    plant_ = std::make_unique<MotorPlant>(
        MotorPlantConfig::for_model(config.model, config.supply_voltage_v));
  }
  load_defaults(true, false, false);
  const auto configure = [this](std::uint16_t address, std::int64_t value, const char* field) {
    const ControlItem* item = dynamixel::find_item(address, config_.model);
    if (check_item(*item, value) != ServoError::kNone) {
      throw ArmlabError("emulated servo ID " + std::to_string(config_.id) + " (" +
                        std::string(dynamixel::model_name(config_.model)) + "): " + field + " = " +
                        std::to_string(value) + " is not a valid " + std::string(item->name) +
                        " for this model; see the X430 control table");
    }
    set(*item, value);
  };
  configure(reg::kId, config.id, "id");
  configure(reg::kBaudRate, config.baud_rate, "baud_rate");
  configure(reg::kReturnDelayTime, config.return_delay_time, "return_delay_time");
  configure(reg::kDriveMode, config.drive_mode, "drive_mode");
  configure(reg::kOperatingMode, config.operating_mode, "operating_mode");
  configure(reg::kSecondaryId, config.secondary_id, "secondary_id");
  configure(reg::kMinPositionLimit, config.min_position_limit, "min_position_limit");
  configure(reg::kMaxPositionLimit, config.max_position_limit, "max_position_limit");
  if (config.min_position_limit > config.max_position_limit) {
    throw ArmlabError("emulated servo ID " + std::to_string(config.id) + ": min_position_limit " +
                      std::to_string(config.min_position_limit) + " is above max_position_limit " +
                      std::to_string(config.max_position_limit));
  }
  temperature_c_ = config.ambient_temperature_c;
  supply_voltage_v_ = config.supply_voltage_v;
  const double c = internal_counts(plant_->state().position_rad);
  turn_offset_counts_ = -std::floor(c / kCountsPerRev) * kCountsPerRev;
  hold_present();
  update_present();
}

void X430Servo::load_defaults(bool eeprom, bool keep_id, bool keep_baud) {
  for (const ControlItem& item : dynamixel::control_table()) {
    if ((item.area == dynamixel::Area::kEeprom) && !eeprom) continue;
    if (!item.available_on(config_.model)) continue;
    if (keep_id && item.address == reg::kId) continue;
    if (keep_baud && item.address == reg::kBaudRate) continue;
    set(item, firmware::factory_default(item.address, config_.model));
  }
  set(reg::kModelNumber, static_cast<std::int64_t>(config_.model));
  set(reg::kFirmwareVersion, config_.firmware_version);
}

std::int64_t X430Servo::get(const ControlItem& item) const {
  return decode(std::span<const std::uint8_t>(mem_.data() + item.address, item.size),
                item.is_signed);
}

void X430Servo::set(const ControlItem& item, std::int64_t value) {
  const auto raw = static_cast<std::uint64_t>(value);
  for (std::size_t i = 0; i < item.size; ++i)
    mem_[item.address + i] = static_cast<std::uint8_t>(raw >> (8 * i));
}

void X430Servo::set(std::uint16_t address, std::int64_t value) {
  if (const ControlItem* item = dynamixel::find_item(address, config_.model)) set(*item, value);
}

std::int64_t X430Servo::value(std::uint16_t address) const {
  const ControlItem* item = dynamixel::find_item(address, config_.model);
  return item ? get(*item) : 0;
}

bool X430Servo::position_mode() const {
  const std::uint8_t m = mem_[reg::kOperatingMode];
  return m == mode_value(OperatingMode::kPosition) ||
         m == mode_value(OperatingMode::kExtendedPosition) ||
         m == mode_value(OperatingMode::kCurrentBasedPosition);
}

double X430Servo::internal_counts(double shaft) const {
  return 2048.0 + (reversed() ? -shaft : shaft) * kCountsPerRad + turn_offset_counts_;
}

double X430Servo::shaft_rad(double counts) const {
  const double rad = (counts - 2048.0 - turn_offset_counts_) / kCountsPerRad;
  return reversed() ? -rad : rad;
}

std::uint16_t X430Servo::resolve(std::uint16_t address) const {
  const int n = firmware::indirect_index(address);
  return n < 0 ? address
               : static_cast<std::uint16_t>(
                     value(reg::indirect_address(static_cast<std::size_t>(n))));
}

ServoError X430Servo::read(std::uint16_t address, std::span<std::uint8_t> out) const {
  if (out.empty()) return ServoError::kDataLength;
  if (address + out.size() > kTableSize) return ServoError::kDataRange;
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = mem_[resolve(static_cast<std::uint16_t>(address + i))];
  return ServoError::kNone;
}

ServoError X430Servo::check_item(const ControlItem& item, std::int64_t v) const {
  if (item.address == reg::kBusWatchdog) {
    if (v < 0 || v > 127 || (watchdog_tripped_ && v != 0)) return ServoError::kDataRange;
    return ServoError::kNone;
  }
  const firmware::ItemRule& rule = firmware::rule(item.address);
  if (v < rule.min || v > rule.max) return ServoError::kDataRange;
  switch (item.address) {
    case reg::kOperatingMode:
      return dynamixel::mode_available(static_cast<OperatingMode>(v), config_.model)
                 ? ServoError::kNone
                 : ServoError::kDataRange;
    case reg::kDriveMode:
      return (v & ~std::int64_t{kKnownDriveBits}) ? ServoError::kDataRange : ServoError::kNone;
    case reg::kSecondaryId:
      return (v == 253 || v == 254) ? ServoError::kDataRange : ServoError::kNone;
    case reg::kTorqueEnable:
      return (v == 1 && hardware_error() != 0) ? ServoError::kResultFail : ServoError::kNone;
    default:
      break;
  }
  if (is_goal(item.address) && watchdog_tripped_) return ServoError::kDataRange;
  switch (item.address) {
    case reg::kGoalPosition:
      if (mem_[reg::kOperatingMode] == mode_value(OperatingMode::kPosition) &&
          (v < value(reg::kMinPositionLimit) || v > value(reg::kMaxPositionLimit))) {
        return ServoError::kDataLimit;
      }
      break;
    case reg::kGoalVelocity:
      if (std::abs(v) > value(reg::kVelocityLimit)) return ServoError::kDataLimit;
      break;
    case reg::kGoalPwm:
      if (std::abs(v) > value(reg::kPwmLimit)) return ServoError::kDataLimit;
      break;
    case reg::kGoalCurrent:
      if (std::abs(v) > value(reg::kCurrentLimit)) return ServoError::kDataLimit;
      break;
    default:
      break;
  }
  return ServoError::kNone;
}

ServoError X430Servo::stage(std::uint16_t address, std::span<const std::uint8_t> data,
                            StagedWrite& out) const {
  if (data.empty()) return ServoError::kDataLength;
  const std::size_t end = address + data.size();
  if (end > kTableSize) return ServoError::kDataRange;
  out.bytes = mem_;
  out.touched.reset();
  for (std::size_t i = 0; i < data.size(); ++i) {
    const std::uint16_t target = resolve(static_cast<std::uint16_t>(address + i));
    out.bytes[target] = data[i];
    out.touched.set(target);
  }
  // Item by item in address order (an indirect write may reach items in any order and spread):
  // every item reached must be reached whole, writable, and given a value its rules accept.
  for (std::size_t pos = 0; pos < kTableSize;) {
    if (!out.touched.test(pos)) {
      ++pos;
      continue;
    }
    const ControlItem* item =
        firmware::item_covering(static_cast<std::uint16_t>(pos), config_.model);
    if (item == nullptr) return ServoError::kAccess;  // a reserved address
    for (std::size_t b = item->address; b < item->end(); ++b) {
      if (!out.touched.test(b)) return ServoError::kDataLength;
    }
    if (!item->writable()) return ServoError::kAccess;
    if ((item->area == dynamixel::Area::kEeprom) && torque_enabled()) return ServoError::kAccess;
    const auto bytes = std::span<const std::uint8_t>(out.bytes.data() + item->address, item->size);
    if (const ServoError e = check_item(*item, decode(bytes, item->is_signed));
        e != ServoError::kNone)
      return e;
    pos = item->end();
  }
  return ServoError::kNone;
}

ServoError X430Servo::check_write(std::uint16_t address, std::span<const std::uint8_t> data) const {
  StagedWrite staged;
  return stage(address, data, staged);
}

ServoError X430Servo::write(std::uint16_t address, std::span<const std::uint8_t> data) {
  StagedWrite staged;
  if (const ServoError e = stage(address, data, staged); e != ServoError::kNone) return e;
  commit(staged);
  return ServoError::kNone;
}

void X430Servo::commit(const StagedWrite& staged) {
  for (std::size_t pos = 0; pos < kTableSize;) {
    if (!staged.touched.test(pos)) {
      ++pos;
      continue;
    }
    const ControlItem& item =
        *firmware::item_covering(static_cast<std::uint16_t>(pos), config_.model);
    const std::int64_t old = get(item);
    std::copy_n(staged.bytes.begin() + item.address, item.size, mem_.begin() + item.address);
    on_written(item, old);
    pos = item.end();
  }
  update_present();
}

void X430Servo::on_written(const ControlItem& item, std::int64_t old_value) {
  const std::int64_t now = get(item);
  switch (item.address) {
    case reg::kTorqueEnable:
      if (now == 1 && old_value == 0) {
        hold_present();
        if (position_mode()) {
          set(reg::kGoalPosition, std::llround(profile_.position()) + value(reg::kHomingOffset));
        } else {
          start_goal();
        }
      }
      break;
    case reg::kOperatingMode:
      if (now != old_value) {
        set(reg::kProfileAcceleration, 0);
        set(reg::kProfileVelocity, 0);
        hold_present();
      }
      break;
    case reg::kBusWatchdog:
      watchdog_tripped_ = false;
      since_instruction_s_ = 0.0;
      break;
    case reg::kGoalPwm:
    case reg::kGoalCurrent:
    case reg::kGoalVelocity:
    case reg::kGoalPosition:
      if (!torque_enabled() &&
          (mem_[reg::kDriveMode] & dynamixel::kDriveTorqueOnByGoalUpdate) != 0 &&
          hardware_error() == 0) {
        set(reg::kTorqueEnable, 1);
        hold_present();
      }
      if (torque_enabled()) start_goal();
      break;
    default:
      break;
  }
}

void X430Servo::start_goal() {
  const std::uint8_t m = mem_[reg::kOperatingMode];
  const double accel_register = static_cast<double>(value(reg::kProfileAcceleration));
  if (position_mode()) {
    const double goal = static_cast<double>(value(reg::kGoalPosition) - value(reg::kHomingOffset));
    const double velocity_register = static_cast<double>(value(reg::kProfileVelocity));
    if (velocity_register == 0.0) {
      profile_.step_to(goal);
    } else if ((mem_[reg::kDriveMode] & dynamixel::kDriveTimeBasedProfile) != 0) {
      profile_.plan_time_based(goal, velocity_register / 1000.0, accel_register / 1000.0);
    } else {
      const double limit = static_cast<double>(value(reg::kVelocityLimit));
      const double v = limit > 0.0 ? std::min(velocity_register, limit) : velocity_register;
      profile_.plan_velocity_based(goal, v * kCountsPerSPerVelocityUnit,
                                   accel_register * kCountsPerS2PerAccelUnit);
    }
  } else if (m == mode_value(OperatingMode::kVelocity)) {
    profile_.plan_velocity(
        static_cast<double>(value(reg::kGoalVelocity)) * kCountsPerSPerVelocityUnit,
        accel_register * kCountsPerS2PerAccelUnit);
  } else {
    hold_present();
  }
}

void X430Servo::hold_present() {
  profile_.hold(internal_counts(plant_->state().position_rad));
}

ServoError X430Servo::reg_write(std::uint16_t address, std::span<const std::uint8_t> data) {
  if (const ServoError e = check_write(address, data); e != ServoError::kNone) return e;
  std::copy(data.begin(), data.end(), registered_.begin());
  registered_address_ = address;
  registered_length_ = static_cast<std::uint16_t>(data.size());
  mem_[reg::kRegisteredInstruction] = 1;
  return ServoError::kNone;
}

ServoError X430Servo::action() {
  if (registered_length_ == 0) return ServoError::kInstruction;
  const std::uint16_t length = registered_length_;
  registered_length_ = 0;
  mem_[reg::kRegisteredInstruction] = 0;
  return write(registered_address_, std::span<const std::uint8_t>(registered_.data(), length));
}

bool X430Servo::backed_up(const ControlItem& item) {
  switch (item.address) {
    case reg::kVelocityIGain:
    case reg::kVelocityPGain:
    case reg::kPositionDGain:
    case reg::kPositionIGain:
    case reg::kPositionPGain:
    case reg::kFeedforward2ndGain:
    case reg::kFeedforward1stGain:
    case reg::kProfileAcceleration:
    case reg::kProfileVelocity:
      return true;
    default:
      break;
  }
  if (item.area == dynamixel::Area::kEeprom) return item.writable();
  return item.address >= reg::indirect_address(0) && firmware::indirect_index(item.address) < 0;
}

ServoError X430Servo::check_control_table_backup(std::span<const std::uint8_t> params) const {
  if (params.size() != kBackupKey.size() + 1) return ServoError::kInstruction;
  const std::uint8_t option = params[0];
  if ((option != kBackupStore && option != kBackupRestore) ||
      !std::equal(kBackupKey.begin(), kBackupKey.end(), params.begin() + 1)) {
    return ServoError::kDataRange;
  }
  if (torque_enabled()) return ServoError::kAccess;
  if (option == kBackupRestore && !backup_valid_) return ServoError::kResultFail;
  return ServoError::kNone;
}

ServoError X430Servo::control_table_backup(std::span<const std::uint8_t> params) {
  if (const ServoError e = check_control_table_backup(params); e != ServoError::kNone) return e;
  if (params[0] == kBackupStore) {
    backup_ = mem_;
    backup_valid_ = true;
    update_present();
    return ServoError::kNone;
  }
  StagedWrite staged;
  staged.bytes = mem_;
  for (const ControlItem& item : dynamixel::control_table()) {
    if (!item.available_on(config_.model) || !backed_up(item)) continue;
    std::copy_n(backup_.begin() + item.address, item.size, staged.bytes.begin() + item.address);
    for (std::size_t b = item.address; b < item.end(); ++b) staged.touched.set(b);
  }
  commit(staged);
  return ServoError::kNone;
}

void X430Servo::reboot() {
  load_defaults(false, false, false);
  registered_length_ = 0;  // Registered Instruction (RAM) is back to 0 with the defaults
  time_s_ = 0.0;
  since_instruction_s_ = 0.0;
  watchdog_tripped_ = false;
  overload_s_ = 0.0;
  if (position_mode() &&
      mem_[reg::kOperatingMode] != mode_value(OperatingMode::kExtendedPosition)) {
    const double c = internal_counts(plant_->state().position_rad);
    turn_offset_counts_ -= std::floor(c / kCountsPerRev) * kCountsPerRev;
  }
  hold_present();
  set(reg::kGoalPosition, std::llround(profile_.position()) + value(reg::kHomingOffset));
  update_present();
}

ServoError X430Servo::check_factory_reset(std::uint8_t option) const {
  if (option != 0xFF && option != 0x01 && option != 0x02) return ServoError::kDataRange;
  if (torque_enabled()) return ServoError::kAccess;
  return ServoError::kNone;
}

ServoError X430Servo::factory_reset(std::uint8_t option) {
  if (const ServoError e = check_factory_reset(option); e != ServoError::kNone) return e;
  load_defaults(true, option != 0xFF, option == 0x02);
  reboot();
  return ServoError::kNone;
}

ServoError X430Servo::clear(std::span<const std::uint8_t> params) {
  if (!std::equal(params.begin(), params.end(), dynamixel::kClearMultiTurnParams.begin(),
                  dynamixel::kClearMultiTurnParams.end())) {
    return ServoError::kDataRange;
  }
  if (mem_[reg::kMoving] != 0) return ServoError::kResultFail;
  const double c = internal_counts(plant_->state().position_rad);
  turn_offset_counts_ -= std::floor(c / kCountsPerRev) * kCountsPerRev;
  hold_present();
  update_present();
  return ServoError::kNone;
}

void X430Servo::inject_hardware_error(std::uint8_t bits) {
  mem_[reg::kHardwareErrorStatus] |= bits;
  set(reg::kTorqueEnable, 0);
  hold_present();
  update_present();
}

void X430Servo::latch(std::uint8_t bits) {
  const auto enabled = static_cast<std::uint8_t>(bits & mem_[reg::kShutdown]);
  if (enabled == 0) return;
  inject_hardware_error(enabled);
}

void X430Servo::step(double dt_s) {
  time_s_ += dt_s;
  since_instruction_s_ += dt_s;
  const auto watchdog = value(reg::kBusWatchdog);
  if (watchdog > 0 && !watchdog_tripped_ &&
      since_instruction_s_ >= static_cast<double>(watchdog) * 0.020) {
    watchdog_tripped_ = true;
    set(reg::kBusWatchdog, -1);
    profile_.hold(profile_.position());
  }
  if (torque_enabled()) {
    profile_.advance(dt_s);
  } else {
    hold_present();
  }

  const std::uint8_t m = mem_[reg::kOperatingMode];
  const double counts_to_drive = kCountsPerRad / kPwmFull;
  const double pwm_limit = static_cast<double>(value(reg::kPwmLimit)) / kPwmFull;
  const double direction = reversed() ? -1.0 : 1.0;
  const double shaft = plant_->state().position_rad;
  PlantCommand command;
  command.torque_enabled = torque_enabled();
  command.kp_per_rad = static_cast<double>(value(reg::kPositionPGain)) / 128.0 * counts_to_drive;
  command.ki_per_rad_s =
      static_cast<double>(value(reg::kPositionIGain)) / 65536.0 * 1000.0 * counts_to_drive;
  command.kd_per_rad_per_s =
      static_cast<double>(value(reg::kPositionDGain)) / 16.0 * 0.001 * counts_to_drive;
  command.position_rad = shaft_rad(profile_.position());
  command.velocity_rad_s = direction * profile_.velocity() / kCountsPerRad;
  command.effort_limit = pwm_limit;
  const double current_fraction = spec_.has_current_control
                                      ? static_cast<double>(std::abs(value(reg::kGoalCurrent))) *
                                            kAmpsPerCurrentUnit / spec_.stall_current_a
                                      : 1.0;
  if (m == mode_value(OperatingMode::kCurrentBasedPosition))
    command.effort_limit = std::min(pwm_limit, current_fraction);
  if (m == mode_value(OperatingMode::kPwm) || m == mode_value(OperatingMode::kCurrent)) {
    const double goal = static_cast<double>(
        m == mode_value(OperatingMode::kPwm) ? value(reg::kGoalPwm) : value(reg::kGoalCurrent));
    const double sense = goal > 0.0 ? 1.0 : (goal < 0.0 ? -1.0 : 0.0);
    command.position_rad = shaft + direction * sense * kOpenLoopLeadRad;
    command.velocity_rad_s = 0.0;
    command.kp_per_rad = kOpenLoopGainPerRad;
    command.ki_per_rad_s = 0.0;
    command.kd_per_rad_per_s = 0.0;
    command.effort_limit = m == mode_value(OperatingMode::kPwm)
                               ? std::min(pwm_limit, std::abs(goal) / kPwmFull)
                               : std::min(pwm_limit, current_fraction);
    if (watchdog_tripped_) command.effort_limit = 0.0;
  }
  plant_->step(command, dt_s);

  const PlantState s = plant_->state();
  const double load = std::abs(s.torque_nm) / spec_.stall_torque_nm;
  const double c2 = kOverloadContinuousFraction * kOverloadContinuousFraction;
  overload_s_ = std::max(0.0, overload_s_ + (load * load - c2) / (1.0 - c2) * dt_s);
  temperature_c_ +=
      (config_.ambient_temperature_c + kStallTemperatureRiseC * load * load - temperature_c_) *
      std::min(1.0, dt_s / kThermalTimeConstantS);
  std::uint8_t detected = 0;
  if (overload_s_ >= config_.overload_trip_s) detected |= dynamixel::kHwOverload;
  if (temperature_c_ >= static_cast<double>(value(reg::kTemperatureLimit)))
    detected |= dynamixel::kHwOverheating;
  const double volts_register = supply_voltage_v_ / kVoltsPerVoltageUnit;
  if (volts_register < static_cast<double>(value(reg::kMinVoltageLimit)) ||
      volts_register > static_cast<double>(value(reg::kMaxVoltageLimit))) {
    detected |= dynamixel::kHwInputVoltage;
  }
  latch(detected);
  update_present();
}

void X430Servo::update_present() {
  const PlantState s = plant_->state();
  const double direction = reversed() ? -1.0 : 1.0;
  const std::int64_t homing = value(reg::kHomingOffset);
  const std::int64_t present = std::llround(internal_counts(s.position_rad)) + homing;
  const std::int64_t velocity =
      std::llround(direction * s.velocity_rad_s / kRadPerSPerVelocityUnit);
  const double torque = direction * s.torque_nm;
  double current = 0.0;
  if (spec_.has_current_control) {
    current = torque / (spec_.stall_torque_nm / spec_.stall_current_a) / kAmpsPerCurrentUnit;
  } else {
    current = torque / spec_.stall_torque_nm * 1000.0;
  }
  double pwm = 0.0;
  if (torque_enabled()) {
    pwm = (torque / spec_.stall_torque_nm +
           direction * s.velocity_rad_s / spec_.no_load_speed_rad_s) *
          kPwmFull;
  }
  set(reg::kPresentPosition, present);
  set(reg::kPresentVelocity, velocity);
  set(reg::kPresentCurrent, std::clamp<std::int64_t>(std::llround(current), -32768, 32767));
  set(reg::kPresentPwm, std::clamp<std::int64_t>(std::llround(pwm), -885, 885));
  set(reg::kVelocityTrajectory, std::llround(profile_.velocity() / kCountsPerSPerVelocityUnit));
  set(reg::kPositionTrajectory, std::llround(profile_.position()) + homing);
  const bool moving = profile_.in_progress() || std::abs(velocity) > value(reg::kMovingThreshold);
  mem_[reg::kMoving] = moving ? 1 : 0;
  std::uint8_t status = static_cast<std::uint8_t>(static_cast<std::uint8_t>(profile_.type()) << 4);
  if (position_mode() && std::abs(value(reg::kGoalPosition) - present) <= kInPositionCounts)
    status |= 0x01;
  if (profile_.in_progress()) status |= 0x02;
  if (torque_enabled() &&
      std::abs(value(reg::kPositionTrajectory) - present) > kFollowingErrorCounts) {
    status |= 0x08;
  }
  mem_[reg::kMovingStatus] = status;
  set(reg::kRealtimeTick, static_cast<std::int64_t>(time_s_ * 1000.0) % 32768);
  set(reg::kPresentInputVoltage, std::llround(supply_voltage_v_ / kVoltsPerVoltageUnit));
  set(reg::kPresentTemperature, std::clamp<std::int64_t>(std::llround(temperature_c_), 0, 255));
  mem_[reg::kBackupReady] = backup_valid_ ? 1 : 0;
}

}  // namespace armlab::sim
