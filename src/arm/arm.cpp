#include "armlab/arm/arm.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace armlab::arm {
namespace {

namespace dx = dynamixel;
namespace reg = dynamixel::reg;
using dx::BusError;
using dx::BusResult;

constexpr std::uint16_t kSnapshotLength = 72;  // addresses 0..71: EEPROM, torque, errors

// Off the tick (start-up, recovery), a transaction whose reply was lost or garbled is asked
// again: on a noisy bus one lost reply in a hundred would otherwise refuse the arm. Every
// start-up transaction is a ping, a read or a register write, so asking twice does no harm. An
// answer that is an error (a refused write, a wrong model) is final.
constexpr int kStartupAttempts = 4;

bool lost_or_garbled(const BusResult& r) {
  switch (r.error) {
    case BusError::kTimeout:
    case BusError::kCrc:
    case BusError::kWrongId:
    case BusError::kBadReply:
      return true;
    case BusError::kServoError:
      return r.servo_error() == dx::ServoError::kCrc;  // our request was garbled on the way
    default:
      return false;
  }
}

template <class Transaction>
BusResult with_retries(Transaction&& transaction) {
  BusResult r = transaction();
  for (int attempt = 1; attempt < kStartupAttempts && lost_or_garbled(r); ++attempt)
    r = transaction();
  return r;
}

std::string hex8(unsigned v) {
  static const char* digits = "0123456789ABCDEF";
  return std::string("0x") + digits[(v >> 4) & 0xF] + digits[v & 0xF];
}

std::string describe(const BusResult& r) {
  std::string s(dx::to_string(r.error));
  if (r.error == BusError::kServoError)
    s += std::string(": ") + std::string(dx::to_string(r.servo_error()));
  if (r.alert()) s += " (alert: a hardware error is latched)";
  return s;
}

std::string hardware_errors(std::uint8_t bits) {
  std::string s;
  auto add = [&](std::uint8_t bit, const char* name) {
    if ((bits & bit) == 0) return;
    if (!s.empty()) s += ", ";
    s += name;
  };
  add(dx::kHwInputVoltage, "input voltage");
  add(dx::kHwOverheating, "overheating");
  add(dx::kHwEncoder, "encoder");
  add(dx::kHwElectricalShock, "electrical shock");
  add(dx::kHwOverload, "overload");
  return (s.empty() ? "unknown" : s) + " (Hardware Error Status " + hex8(bits) + ")";
}

std::string servo_label(const ServoSpec& s) {
  return s.name + " (ID " + std::to_string(s.id) + ", " + std::string(dx::model_name(s.model)) +
         ")";
}

std::string baud_text(std::uint32_t baud) {
  return baud % 1000000 == 0 ? std::to_string(baud / 1000000) + " Mbps"
                             : std::to_string(baud) + " baud";
}

}  // namespace

std::string_view to_string(GripperStatus status) {
  switch (status) {
    case GripperStatus::kIdle:
      return "idle";
    case GripperStatus::kMoving:
      return "moving";
    case GripperStatus::kAtGoal:
      return "at its goal";
    case GripperStatus::kHolding:
      return "holding an object";
    case GripperStatus::kClosed:
      return "closed on nothing";
    case GripperStatus::kOpen:
      return "open";
    case GripperStatus::kBlocked:
      return "blocked";
    case GripperStatus::kUnknown:
      return "unknown";
  }
  return "unknown";
}

std::string StartupReport::problems() const {
  std::string out;
  for (const ServoReport& s : servos) {
    for (const std::string& p : s.problems) out += p + "\n";
  }
  return out;
}

std::string StartupReport::str() const {
  std::ostringstream out;
  out << (ok ? "arm start-up: ok" : "arm start-up: REFUSED") << "\n";
  for (const ServoReport& s : servos) {
    out << "  " << s.name << " ID " << int(s.id) << ": ";
    if (s.found) {
      out << dx::model_name(s.model_number) << " (model " << s.model_number << ") firmware "
          << int(s.firmware);
    } else {
      out << "not found";
    }
    for (const std::string& c : s.changes) out << "; " << c;
    out << "\n";
    for (const std::string& p : s.problems) out << "    problem: " << p << "\n";
  }
  if (!torque_order.empty()) {
    out << "  torque on:";
    for (const std::string& n : torque_order) out << " " << n;
    out << "\n";
  }
  out << "  EEPROM writes: " << eeprom_writes << "\n";
  return out.str();
}

ArmStartupError::ArmStartupError(StartupReport report)
    : ArmlabError("the arm cannot start:\n" + report.problems()), report_(std::move(report)) {}

// ---- GripperMonitor ----

GripperStatus GripperMonitor::update(const ArmCommand& command, const ArmState& state,
                                     TimePoint now) {
  int intent = 0;
  if (command.gripper_mode == GripperMode::kPosition) {
    intent = 2;
  } else if (command.gripper_effort > 0.0) {
    intent = 1;
  } else if (command.gripper_effort < 0.0) {
    intent = -1;
  }
  const GripperGeometry& g = config_.geometry;
  const double finger = finger_from_servo_rad(g, state.gripper_position_rad);
  if (intent != intent_ || (intent == 2 && command.gripper_position_rad != goal_rad_)) {
    intent_ = intent;
    goal_rad_ = command.gripper_position_rad;
    intent_since_ = now;
    slow_ = false;
    still_finger_m_ = finger;
    still_since_ = now;
  }
  if (state.gripper_stale) return GripperStatus::kUnknown;
  if (intent_ == 0) return GripperStatus::kIdle;

  constexpr double kTolerance_m = 0.001;
  // Within this for the stall time, and not plainly moving, the fingers are stopped whatever the
  // velocity reading says.
  constexpr double kStillTravel_m = 0.0005;
  constexpr double kPlainlyMovingFactor = 10.0;
  const double speed = std::abs(state.gripper_velocity_rad_s);
  const bool slow = speed < config_.stall_velocity_rad_s;
  if (slow && !slow_) slow_since_ = now;
  slow_ = slow;
  if (std::abs(finger - still_finger_m_) > kStillTravel_m) {
    still_finger_m_ = finger;
    still_since_ = now;
  }
  const Duration window = from_seconds(config_.stall_time_s);
  const bool still =
      now - still_since_ >= window && speed < kPlainlyMovingFactor * config_.stall_velocity_rad_s;
  // Right after a command the fingers are still at rest: give them time to start.
  const bool stalled =
      ((slow_ && now - slow_since_ >= window) || still) && now - intent_since_ >= 2 * window;

  if (intent_ == 2) {
    if (std::abs(finger - finger_from_servo_rad(g, goal_rad_)) < kTolerance_m) {
      return GripperStatus::kAtGoal;
    }
    return stalled ? GripperStatus::kBlocked : GripperStatus::kMoving;
  }
  if (intent_ == 1) {
    if (finger <= g.finger_min_m + kTolerance_m) return GripperStatus::kClosed;
    return stalled ? GripperStatus::kHolding : GripperStatus::kMoving;
  }
  if (finger >= g.finger_max_m - kTolerance_m) return GripperStatus::kOpen;
  return stalled ? GripperStatus::kBlocked : GripperStatus::kMoving;
}

// ---- Arm ----

Arm::Arm(dx::Bus& bus, ArmConfig config) : bus_(bus), config_(std::move(config)) {
  dx::BusOptions options = bus_.options();
  options.return_delay = std::chrono::microseconds(2 * config_.return_delay_time);
  bus_.set_options(options);
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    state_ids_[j] = config_.joints[j].id;
    state_joint_[j] = static_cast<int>(j);
    goal_ids_[j] = config_.joints[j].id;
  }
  state_ids_[kNumJoints] = config_.gripper.id;
  state_joint_[kNumJoints] = static_cast<int>(kNumJoints);
  goal_ids_[kNumJoints] = config_.gripper.id;
  state_count_ = kNumJoints + 1;
  for (const ServoSpec& s : config_.servos) {
    if (servo_count_ < kMaxServos) all_ids_[servo_count_++] = s.id;
    if (s.role == ServoRole::kShadow && state_count_ < kMaxServos) {
      state_ids_[state_count_] = s.id;
      state_joint_[state_count_] = s.joint;
      ++state_count_;
    }
  }
  const GripperGeometry& g = config_.gripper.geometry;
  gripper_closed_rad_ = servo_rad_from_finger(g, g.finger_min_m);
  gripper_open_rad_ = servo_rad_from_finger(g, g.finger_max_m);
  if (gripper_closed_rad_ > gripper_open_rad_) std::swap(gripper_closed_rad_, gripper_open_rad_);
}

double Arm::gripper_rad_for_finger(double finger_m) const {
  const GripperGeometry& g = config_.gripper.geometry;
  return servo_rad_from_finger(g, std::clamp(finger_m, g.finger_min_m, g.finger_max_m));
}

double Arm::finger_for_gripper_rad(double servo_rad) const {
  return finger_from_servo_rad(config_.gripper.geometry, servo_rad);
}

StartupReport Arm::start_or_throw(TimePoint now) {
  StartupReport report = start(now);
  if (!report.ok) throw ArmStartupError(std::move(report));
  return report;
}

bool Arm::reboot_and_wait(const ServoSpec& spec) {
  (void)bus_.reboot(spec.id);
  for (int attempt = 0; attempt < 20; ++attempt) {
    if (bus_.ping(spec.id).ok()) return true;
  }
  return false;
}

StartupReport Arm::start(TimePoint now) {
  StartupReport report;
  // Until their Return Delay Time is set, servos may still wait the factory 500 us per reply.
  const dx::BusOptions configured = bus_.options();
  dx::BusOptions startup = configured;
  startup.return_delay =
      std::max(configured.return_delay, Duration(std::chrono::microseconds(500)));
  bus_.set_options(startup);
  struct Restore {
    dx::Bus& bus;
    dx::BusOptions options;
    ~Restore() { bus.set_options(options); }
  } restore{bus_, configured};
  // 1. Find every servo and check what it is, before writing anything.
  bool all_found = true;
  for (const ServoSpec& spec : config_.servos) {
    ServoReport r;
    r.name = spec.name;
    r.id = spec.id;
    dx::PingReply ping;
    // A lost reply is not a missing servo: ask a few times before naming it.
    const BusResult res = with_retries([&] { return bus_.ping(spec.id, &ping); });
    if (!res.ok()) {
      all_found = false;
      r.problems.push_back(servo_label(spec) + " does not answer a ping at " +
                           baud_text(config_.baud) + " (" + describe(res) +
                           "). Likely causes: no power or a loose cable on this servo; its ID is " +
                           "not " + std::to_string(spec.id) + "; or its Baud Rate is not " +
                           baud_text(config_.baud) + " (new servos ship as ID 1 at 57600 baud). " +
                           "`armlabd servo scan --baud all` lists what is on the bus.");
      report.servos.push_back(std::move(r));
      continue;
    }
    r.found = true;
    r.model_number = ping.model_number;
    r.firmware = ping.firmware;
    if (dx::model_from_number(ping.model_number) != spec.model) {
      all_found = false;
      r.problems.push_back(
          spec.name + " (ID " + std::to_string(spec.id) + ") is a " +
          std::string(dx::model_name(ping.model_number)) + " (model number " +
          std::to_string(ping.model_number) + ") but the config says " +
          std::string(dx::model_name(spec.model)) + " (" +
          std::to_string(static_cast<unsigned>(spec.model)) +
          "). A different servo answers on this ID: a wrong servo fitted, or IDs swapped (on some "
          "units the shoulder's IDs 2 and 3 were swapped at the factory). Fix the wiring or IDs, "
          "or the servo model in the config.");
    }
    report.servos.push_back(std::move(r));
  }
  if (!all_found) return report;

  // 2-3. Hardware errors, then EEPROM. Primaries before shadows: once a shadow has its Secondary
  // ID it also takes every write meant for its primary, so its own settings go last.
  bool ok = true;
  for (int pass = 0; pass < 2 && ok; ++pass) {
    for (std::size_t i = 0; i < config_.servos.size() && ok; ++i) {
      const ServoSpec& spec = config_.servos[i];
      if ((spec.role == ServoRole::kShadow) != (pass == 1)) continue;
      ok = configure(spec, report.servos[i], report.eeprom_writes);
    }
  }
  bus_.set_options(configured);
  // 4. RAM set-up; 5. torque, in order.
  for (std::size_t i = 0; ok && i < config_.servos.size(); ++i) {
    ok = hold_and_profile(config_.servos[i], report.servos[i]);
  }
  for (std::size_t i = 0; ok && i < config_.servos.size(); ++i) {
    const ServoSpec& spec = config_.servos[i];
    const BusResult r =
        with_retries([&] { return bus_.write_value(spec.id, reg::kTorqueEnable, 1, 1); });
    if (!r.ok()) {
      report.servos[i].problems.push_back("could not turn torque on for " + servo_label(spec) +
                                          ": " + describe(r));
      ok = false;
      break;
    }
    report.torque_order.push_back(spec.name);
  }
  if (!ok) {
    (void)set_torque(false);
    return report;
  }
  // 6. The state, as the control loop will see it.
  IoResult io = read_state(now, report.state);
  for (int attempt = 1;
       attempt < kStartupAttempts && io != IoResult::kOk && io != IoResult::kDisconnected;
       ++attempt) {
    io = read_state(now, report.state);
  }
  if (io != IoResult::kOk) {
    for (std::size_t k = 0; k < state_count_; ++k) {
      if (state_results_[k].ok()) continue;
      const ServoSpec* spec = config_.servo(state_ids_[k]);
      const auto index = static_cast<std::size_t>(spec - config_.servos.data());
      report.servos[index].problems.push_back("the first state read got no good reply from " +
                                              servo_label(*spec) + " (" +
                                              describe(state_results_[k]) + ")");
    }
    (void)set_torque(false);
    return report;
  }
  report.ok = true;
  return report;
}

bool Arm::configure(const ServoSpec& spec, ServoReport& report, int& eeprom_writes) {
  std::array<std::uint8_t, kSnapshotLength> table{};
  auto read_table = [&] { return with_retries([&] { return bus_.read(spec.id, 0, table); }); };
  BusResult r = read_table();
  if (r.ok() && table[reg::kHardwareErrorStatus] != 0) {
    const std::uint8_t bits = table[reg::kHardwareErrorStatus];
    if (!reboot_and_wait(spec)) {
      report.problems.push_back(servo_label(spec) + " had " + hardware_errors(bits) +
                                " and did not come back after a reboot: check its supply");
      return false;
    }
    report.changes.push_back("rebooted: " + hardware_errors(bits));
    r = read_table();
  }
  if (!r.ok()) {
    report.problems.push_back("could not read the control table of " + servo_label(spec) + ": " +
                              describe(r));
    return false;
  }

  struct Wanted {
    std::uint16_t address;
    std::uint8_t size;
    std::int64_t value;
    bool applies;
  };
  const std::uint8_t drive = static_cast<std::uint8_t>(spec.reverse ? dx::kDriveReverse : 0);
  const bool position = spec.mode == dx::OperatingMode::kPosition;
  const Wanted wanted[] = {
      {reg::kReturnDelayTime, 1, config_.return_delay_time, true},
      {reg::kDriveMode, 1, drive, true},
      {reg::kOperatingMode, 1, static_cast<std::uint8_t>(spec.mode), true},
      {reg::kSecondaryId, 1, spec.secondary_id, true},
      {reg::kMaxPositionLimit, 4, spec.max_position_counts, position},
      {reg::kMinPositionLimit, 4, spec.min_position_counts, position},
      {reg::kPwmLimit, 2, spec.pwm_limit.value_or(0), spec.pwm_limit.has_value()},
  };
  bool torque_on = table[reg::kTorqueEnable] != 0;
  for (const Wanted& w : wanted) {
    if (!w.applies) continue;
    const dx::ControlItem* item = dx::find_item(w.address, spec.model);
    const std::int64_t current = dx::get_le(&table[w.address], w.size, item && item->is_signed);
    if (current == w.value) continue;
    if (torque_on) {
      const BusResult off =
          with_retries([&] { return bus_.write_value(spec.id, reg::kTorqueEnable, 1, 0); });
      if (!off.ok()) {
        report.problems.push_back("could not turn torque off on " + servo_label(spec) +
                                  " to change its EEPROM: " + describe(off));
        return false;
      }
      report.changes.emplace_back("torque off for EEPROM writes");
      torque_on = false;
    }
    const BusResult wr = with_retries([&] {
      return bus_.write_value(spec.id, w.address, w.size, static_cast<std::uint32_t>(w.value));
    });
    const std::string what = std::string(item ? item->name : "register") + " " +
                             std::to_string(current) + " -> " + std::to_string(w.value);
    if (!wr.ok()) {
      report.problems.push_back("could not set " + what + " on " + servo_label(spec) + ": " +
                                describe(wr));
      return false;
    }
    report.changes.push_back(what);
    ++eeprom_writes;
  }
  return true;
}

bool Arm::hold_and_profile(const ServoSpec& spec, ServoReport& report) {
  auto fail = [&](const std::string& what, const BusResult& r) {
    report.problems.push_back("could not " + what + " on " + servo_label(spec) + ": " +
                              describe(r));
    return false;
  };
  const bool profile = config_.use_servo_profile && spec.role != ServoRole::kGripper;
  auto write = [&](std::uint16_t address, std::int64_t value) {
    return with_retries(
        [&] { return bus_.write_value(spec.id, address, 4, static_cast<std::uint32_t>(value)); });
  };
  BusResult r = write(reg::kProfileAcceleration, profile ? spec.profile_acceleration : 0);
  if (!r.ok()) return fail("set Profile Acceleration", r);
  r = write(reg::kProfileVelocity, profile ? spec.profile_velocity : 0);
  if (!r.ok()) return fail("set Profile Velocity", r);
  std::int64_t present = 0;
  r = with_retries(
      [&] { return bus_.read_value(spec.id, reg::kPresentPosition, 4, present, true); });
  if (!r.ok()) return fail("read Present Position", r);
  const std::int64_t goal =
      std::clamp<std::int64_t>(present, spec.min_position_counts, spec.max_position_counts);
  r = write(reg::kGoalPosition, goal);
  return r.ok() || fail("hold Present Position", r);
}

IoResult Arm::from_sync(const dx::SyncResult& s, std::size_t n) {
  if (s.ok()) return IoResult::kOk;
  if (s.error == BusError::kTransport) return IoResult::kDisconnected;
  return s.failed >= n ? IoResult::kTimeout : IoResult::kPartial;
}

IoResult Arm::read_state(TimePoint now, ArmState& out) {
  const auto ids = std::span(state_ids_).first(state_count_);
  const dx::SyncResult s =
      bus_.sync_read(reg::kStateReadAddress, reg::kStateReadLength, ids,
                     std::span(state_data_).first(state_count_ * reg::kStateReadLength),
                     std::span(state_results_).first(state_count_));
  out.time = now;
  out.alert = {};
  out.gripper_alert = false;
  for (std::size_t k = 0; k < state_count_; ++k) {
    const BusResult& r = state_results_[k];
    const int joint = state_joint_[k];
    const bool is_gripper = joint == static_cast<int>(kNumJoints);
    const bool is_shadow = k > kNumJoints;
    alerted_[k] = r.alert();
    if (is_gripper) {
      out.gripper_alert = r.alert();
    } else {
      out.alert[joint] = out.alert[joint] || r.alert();
    }
    if (is_shadow) continue;  // its reading only adds its alert; the primary gives the values
    if (is_gripper) {
      out.gripper_stale = !r.ok();
    } else {
      out.stale[joint] = !r.ok();
    }
    if (!r.ok()) continue;
    const std::uint8_t* block = &state_data_[k * reg::kStateReadLength];
    const std::int64_t effort = dx::get_le(block, 2, true);
    const std::int64_t velocity = dx::get_le(block + 2, 4, true);
    const std::int64_t counts = dx::get_le(block + 6, 4, true);
    last_counts_[k] = static_cast<std::int32_t>(counts);
    have_counts_[k] = true;
    if (is_gripper) {
      const GripperConfig& g = config_.gripper;
      const JointMapping identity{};
      out.gripper_effort_nm = effort_nm_from_units(g.model, identity, effort);
      out.gripper_velocity_rad_s = joint_velocity_from_units(identity, velocity);
      out.gripper_position_rad = servo_rad_from_counts(counts);
      continue;
    }
    const JointConfig& jc = config_.joints[joint];
    out.effort_nm[joint] = effort_nm_from_units(jc.model, jc.mapping, effort);
    out.velocity_rad_s[joint] = joint_velocity_from_units(jc.mapping, velocity);
    out.position_rad[joint] = joint_rad_from_counts(jc.mapping, counts);
  }
  return from_sync(s, state_count_);
}

IoResult Arm::write_command(const ArmCommand& command) {
  bool held = false;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const JointConfig& jc = config_.joints[j];
    std::int32_t counts = 0;
    if (std::isfinite(command.position_rad[j])) {
      counts = counts_from_joint_rad(jc.mapping,
                                     std::clamp(command.position_rad[j], jc.min_rad, jc.max_rad));
    } else {
      held = true;
      counts = have_counts_[j] ? last_counts_[j]
                               : counts_from_joint_rad(jc.mapping, 0.5 * (jc.min_rad + jc.max_rad));
    }
    dx::put_u32(&goal_data_[4 * j], static_cast<std::uint32_t>(counts));
  }
  double gripper_rad = have_counts_[kNumJoints] ? servo_rad_from_counts(last_counts_[kNumJoints])
                                                : gripper_open_rad_;
  if (command.gripper_mode == GripperMode::kPosition) {
    if (std::isfinite(command.gripper_position_rad)) {
      gripper_rad = command.gripper_position_rad;
    } else {
      held = true;
    }
  } else if (command.gripper_effort > 0.0) {
    gripper_rad = gripper_closed_rad_;
  } else if (command.gripper_effort < 0.0) {
    gripper_rad = gripper_open_rad_;
  } else if (!std::isfinite(command.gripper_effort)) {
    held = true;
  }
  gripper_rad = std::clamp(gripper_rad, gripper_closed_rad_, gripper_open_rad_);
  dx::put_u32(&goal_data_[4 * kNumJoints],
              static_cast<std::uint32_t>(counts_from_servo_rad(gripper_rad)));
  const BusResult r = bus_.sync_write(reg::kGoalPosition, 4, goal_ids_, goal_data_);
  if (!r.ok())
    return r.error == BusError::kTransport ? IoResult::kDisconnected : IoResult::kTimeout;
  return held ? IoResult::kPartial : IoResult::kOk;
}

IoResult Arm::set_torque(bool enabled) {
  if (enabled) {
    // Hold where the servos are, so enabling torque never jumps to a stale goal.
    bool all_known = true;
    for (std::size_t k = 0; k <= kNumJoints; ++k) {
      all_known = all_known && have_counts_[k];
      dx::put_u32(&goal_data_[4 * k], static_cast<std::uint32_t>(last_counts_[k]));
    }
    if (all_known) {
      const BusResult g = bus_.sync_write(reg::kGoalPosition, 4, goal_ids_, goal_data_);
      if (!g.ok())
        return g.error == BusError::kTransport ? IoResult::kDisconnected : IoResult::kTimeout;
    }
  }
  for (std::size_t i = 0; i < servo_count_; ++i) torque_data_[i] = enabled ? 1 : 0;
  return write_torque();
}

IoResult Arm::set_joints_limp() {
  for (std::size_t i = 0; i < servo_count_; ++i)
    torque_data_[i] = config_.servos[i].role == ServoRole::kGripper ? 1 : 0;
  return write_torque();
}

IoResult Arm::write_torque() {
  const BusResult r =
      bus_.sync_write(reg::kTorqueEnable, 1, std::span(all_ids_).first(servo_count_),
                      std::span(torque_data_).first(servo_count_));
  if (!r.ok())
    return r.error == BusError::kTransport ? IoResult::kDisconnected : IoResult::kTimeout;
  return IoResult::kOk;
}

IoResult Arm::reboot_alerted() {
  std::size_t sent = 0;
  std::size_t answered = 0;
  for (std::size_t k = 0; k < state_count_; ++k) {
    if (!alerted_[k]) continue;
    ++sent;
    const BusResult r = bus_.reboot(state_ids_[k]);
    if (r.error == BusError::kTransport) return IoResult::kDisconnected;
    if (r.ok()) {
      ++answered;
      alerted_[k] = false;
    }
  }
  if (answered == sent) return IoResult::kOk;
  return answered == 0 ? IoResult::kTimeout : IoResult::kPartial;
}

}  // namespace armlab::arm
