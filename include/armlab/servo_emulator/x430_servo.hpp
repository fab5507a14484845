#pragma once
// One emulated X430 servo (XM430-W350 or XL430-W250): its control table and the firmware rules
// around it, its own motion profile, and the plant it drives. The bus emulator (servo_bus.hpp)
// turns packets into calls on this class; tests and the simulator may call it directly.
//
// Firmware rules modelled (facts/dynamixel.md; choices where the e-Manual is silent are marked *):
// - Writes: outside the table -> Data Range; a range that starts or ends inside an item -> Data
//   Length; a gap (or an XM-only item on the XL) or a read-only item -> Access; EEPROM (< 64) while
//   Torque Enable = 1 -> Access; a value outside the item's fixed range, an Operating Mode the
//   model lacks, a Drive Mode with unknown bits, a Secondary ID of 253/254 -> Data Range; a goal
//   beyond its limit register (Goal Position outside the position limits in position mode, Goal
//   Velocity above Velocity Limit, Goal PWM above PWM Limit, Goal Current above Current Limit) ->
//   Data Limit *; any goal while the bus watchdog has tripped -> Data Range; Torque Enable = 1
//   while a shutdown error is latched -> Result Fail *. A write that fails changes nothing.
// - Action with nothing registered -> Instruction Error.
// - Reads may start and end anywhere inside the table (0..661); reserved addresses between items
//   read 0 (the e-Manual's block reads return 0 there *). Registered Instruction (69) reads 1 from
//   a Reg Write until Action (or reboot).
// - Indirect Address n (168.., 578..) holds an address 64..661; Indirect Data n (224.., 634..)
//   reads and writes the byte there. A write through indirect data must reach whole items, and
//   obeys their rules as a direct write does; the items are checked and applied in address order.
// - Control Table Backup (0x20, option 0x01 store / 0x02 restore, then "CTRL"): torque off or
//   Access Error; it keeps the EEPROM items, the gains, the profile registers and the indirect
//   addresses in a backup area that survives reboot and factory reset *; Backup Ready (147) reads
//   1 while it holds data; restore without one -> Result Fail *; a wrong option or key -> Data
//   Range *.
// - Protocol Type (13) takes 1 or 2; at 1 the servo listens for Protocol 1.0 only, so the bus
//   (which speaks 2.0) never reaches it again until the line speaks 1.0 *.
// - Moving (122) is 1 while a profile runs or |Present Velocity| > Moving Threshold (24).
// - Torque on holds the present position (Goal Position := Present Position) *. Changing Operating
//   Mode zeroes Profile Acceleration and Profile Velocity. Drive Mode bit 3 turns torque on when a
//   goal is written with torque off.
// - Hardware errors: overload (I^2 t of the delivered torque above half the stall torque; about
//   2 s at stall *), overheating (a first-order thermal model against Temperature Limit), input
//   voltage (outside the voltage limits) are latched in Hardware Error Status only when enabled in
//   Shutdown *, and a latched error cuts torque and raises the Alert bit. Only reboot clears it.
// - Bus Watchdog: with a value n > 0, no instruction for n x 20 ms trips it: it reads -1 (0xFF),
//   the servo stops where its trajectory is, and goal writes answer Data Range until 0 is written.
// - Realtime Tick counts ms since power-on or reboot, modulo 32768.
// - PWM and current modes drive the plant as a saturated position loop (reference a radian ahead in
//   the commanded direction, effort limit = Goal PWM / 885 or Goal Current / stall current) *.
// - In-position (Moving Status bit 0) within 20 counts of the goal; following error (bit 3) when
//   the shaft is more than 205 counts (18 deg) behind the trajectory *.
//
// Units: register values are raw (counts, 0.229 rpm, ...); time in s. Not thread-safe: one owner.
// Realtime-safe after construction: read, write, step and the instruction calls never allocate.

#include <array>
#include <bitset>
#include <cstdint>
#include <memory>
#include <span>

#include "armlab/dynamixel/control_table.hpp"
#include "armlab/dynamixel/protocol.hpp"
#include "armlab/servo_emulator/servo_plant.hpp"
#include "armlab/servo_emulator/servo_profile.hpp"
#include "armlab/servo_emulator/x430_model.hpp"

namespace armlab::sim {

using dynamixel::ServoError;

// How a servo left the factory (or whoever set it up last): the EEPROM it powers up with, the
// electrical and thermal surroundings. Everything not listed is the model's factory default.
struct ServoConfig {
  Model model = Model::kXm430W350;
  std::uint8_t id = 1;
  std::uint8_t firmware_version = 46;
  std::uint8_t baud_rate = 1;            // Baud Rate register: 1 = 57600 (factory), 3 = 1 Mbps
  std::uint8_t return_delay_time = 250;  // 2 us units
  std::uint8_t drive_mode = 0;
  std::uint8_t operating_mode = 3;  // position
  std::uint8_t secondary_id = 255;  // 255 = none
  std::int32_t min_position_limit = 0;
  std::int32_t max_position_limit = 4095;
  double supply_voltage_v = 12.0;
  double ambient_temperature_c = 25.0;
  double overload_trip_s = 2.0;  // time at stall torque until Overload trips
};

class X430Servo {
 public:
  // Bytes of control table modelled: 0..661 (Indirect Data 56). Beyond it reads and writes answer
  // Data Range; the gaps between items read 0 and refuse writes (Access Error).
  static constexpr std::uint16_t kTableSize = dynamixel::reg::kTableEnd;
  // Control Table Backup parameters: the option, then the key.
  static constexpr std::uint8_t kBackupStore = 0x01;
  static constexpr std::uint8_t kBackupRestore = 0x02;
  static constexpr std::array<std::uint8_t, 4> kBackupKey{'C', 'T', 'R', 'L'};

  // Drives `plant`; with no plant, the default MotorPlant of the model at the supply voltage.
  explicit X430Servo(const ServoConfig& config, std::unique_ptr<ServoPlant> plant = nullptr);

  // --- Control table, as the Read/Write instructions reach it (return the status error number).
  [[nodiscard]] ServoError read(std::uint16_t address, std::span<std::uint8_t> out) const;
  [[nodiscard]] ServoError write(std::uint16_t address, std::span<const std::uint8_t> data);
  // What write() would answer, without writing.
  [[nodiscard]] ServoError check_write(std::uint16_t address,
                                       std::span<const std::uint8_t> data) const;

  // --- The other instructions.
  [[nodiscard]] ServoError reg_write(std::uint16_t address, std::span<const std::uint8_t> data);
  [[nodiscard]] ServoError action();  // applies the registered write, if any
  void reboot();                      // RAM to defaults, hardware error cleared, torque off
  // Option 0xFF resets everything, 0x01 all but ID, 0x02 all but ID and baud; torque must be off.
  [[nodiscard]] ServoError factory_reset(std::uint8_t option);
  [[nodiscard]] ServoError check_factory_reset(std::uint8_t option) const;
  // Clear option 0x01 (multi-turn reset): Present Position back into one turn; only at rest.
  [[nodiscard]] ServoError clear(std::span<const std::uint8_t> params);
  // Control Table Backup with its parameters (option and key); see the rules above.
  [[nodiscard]] ServoError control_table_backup(std::span<const std::uint8_t> params);
  [[nodiscard]] ServoError check_control_table_backup(std::span<const std::uint8_t> params) const;
  // Every instruction packet this servo accepts feeds the bus watchdog.
  void feed_watchdog() { since_instruction_s_ = 0.0; }

  // Advances the firmware (profile, watchdog, protections) and the plant by dt seconds.
  void step(double dt_s);

  // --- State the bus needs (all from the control table).
  std::uint8_t id() const { return mem_[dynamixel::reg::kId]; }
  std::uint8_t secondary_id() const { return mem_[dynamixel::reg::kSecondaryId]; }
  std::uint8_t status_return_level() const { return mem_[dynamixel::reg::kStatusReturnLevel]; }
  std::uint32_t baud_bps() const {
    return dynamixel::baud_from_register(mem_[dynamixel::reg::kBaudRate]);
  }
  double return_delay_s() const { return mem_[dynamixel::reg::kReturnDelayTime] * 2e-6; }
  std::uint8_t hardware_error() const { return mem_[dynamixel::reg::kHardwareErrorStatus]; }
  bool alert() const { return hardware_error() != 0; }
  bool torque_enabled() const { return mem_[dynamixel::reg::kTorqueEnable] != 0; }
  std::uint8_t protocol_type() const { return mem_[dynamixel::reg::kProtocolType]; }
  Model model() const { return config_.model; }
  // Any register, signed or not as the item is; 0 for a gap.
  std::int64_t value(std::uint16_t address) const;

  // --- Fault injection: latches `bits` in Hardware Error Status (with shutdown) now.
  void inject_hardware_error(std::uint8_t bits);
  void set_supply_voltage(double volts) { supply_voltage_v_ = volts; }

  ServoPlant& plant() { return *plant_; }
  const ServoPlant& plant() const { return *plant_; }

 private:
  // A write as it would land: the table with the new bytes in, and which bytes they are.
  struct StagedWrite {
    std::array<std::uint8_t, kTableSize> bytes{};
    std::bitset<kTableSize> touched;
  };
  ServoError stage(std::uint16_t address, std::span<const std::uint8_t> data,
                   StagedWrite& out) const;
  void commit(const StagedWrite& staged);
  // The address a byte of the table shows: Indirect Data's target, every other byte its own.
  std::uint16_t resolve(std::uint16_t address) const;
  static bool backed_up(const dynamixel::ControlItem& item);
  std::int64_t get(const dynamixel::ControlItem& item) const;
  void set(const dynamixel::ControlItem& item, std::int64_t value);
  void set(std::uint16_t address, std::int64_t value);
  ServoError check_item(const dynamixel::ControlItem& item, std::int64_t value) const;
  void on_written(const dynamixel::ControlItem& item, std::int64_t old_value);
  void load_defaults(bool eeprom, bool keep_id, bool keep_baud);
  void start_goal();
  void hold_present();
  void latch(std::uint8_t bits);
  void update_present();
  double internal_counts(double shaft_rad) const;
  double shaft_rad(double internal_counts) const;
  bool position_mode() const;
  bool reversed() const {
    return (mem_[dynamixel::reg::kDriveMode] & dynamixel::kDriveReverse) != 0;
  }

  ServoConfig config_;
  ServoModelSpec spec_;
  std::unique_ptr<ServoPlant> plant_;
  std::array<std::uint8_t, kTableSize> mem_{};
  ServoProfile profile_;  // internal counts: Present Position minus Homing Offset
  std::array<std::uint8_t, kTableSize> registered_{};
  std::uint16_t registered_address_ = 0;
  std::uint16_t registered_length_ = 0;
  std::array<std::uint8_t, kTableSize> backup_{};  // the backup area (flash on the servo)
  bool backup_valid_ = false;
  double turn_offset_counts_ = 0.0;
  double time_s_ = 0.0;
  double since_instruction_s_ = 0.0;
  bool watchdog_tripped_ = false;
  double overload_s_ = 0.0;
  double temperature_c_ = 25.0;
  double supply_voltage_v_ = 12.0;
};

}  // namespace armlab::sim
