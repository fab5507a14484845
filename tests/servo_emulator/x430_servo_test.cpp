#include "armlab/servo_emulator/x430_servo.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>

#include "armlab/core/errors.hpp"
#include "armlab/servo_emulator/motor_plant.hpp"

namespace armlab::sim {
namespace {

namespace reg = dynamixel::reg;
using dynamixel::OperatingMode;

constexpr double kDt = 0.001;
constexpr std::uint8_t mode(OperatingMode m) {
  return static_cast<std::uint8_t>(m);
}

ServoError write_value(X430Servo& s, std::uint16_t address, std::int64_t value, std::size_t size) {
  std::array<std::uint8_t, 4> bytes{};
  for (std::size_t i = 0; i < size; ++i)
    bytes[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(value) >> (8 * i));
  return s.write(address, std::span<const std::uint8_t>(bytes.data(), size));
}
ServoError write1(X430Servo& s, std::uint16_t a, std::int64_t v) {
  return write_value(s, a, v, 1);
}
ServoError write2(X430Servo& s, std::uint16_t a, std::int64_t v) {
  return write_value(s, a, v, 2);
}
ServoError write4(X430Servo& s, std::uint16_t a, std::int64_t v) {
  return write_value(s, a, v, 4);
}

void run(X430Servo& s, double seconds) {
  for (int i = 0, n = static_cast<int>(std::lround(seconds / kDt)); i < n; ++i) s.step(kDt);
}

ServoConfig xm(std::uint8_t id = 1) {
  ServoConfig c;
  c.model = Model::kXm430W350;
  c.id = id;
  return c;
}
ServoConfig xl(std::uint8_t id = 1) {
  ServoConfig c;
  c.model = Model::kXl430W250;
  c.id = id;
  return c;
}

TEST(X430Servo, ReportsModelNumberFirmwareAndFactoryDefaults) {
  X430Servo m(xm(4));
  X430Servo l(xl(5));
  EXPECT_EQ(m.value(reg::kModelNumber), 1020);
  EXPECT_EQ(l.value(reg::kModelNumber), 1060);
  EXPECT_EQ(m.value(reg::kFirmwareVersion), 46);
  EXPECT_EQ(m.value(reg::kId), 4);
  EXPECT_EQ(m.value(reg::kReturnDelayTime), 250);
  EXPECT_EQ(m.value(reg::kOperatingMode), mode(OperatingMode::kPosition));
  EXPECT_EQ(m.value(reg::kStatusReturnLevel), 2);
  EXPECT_EQ(m.value(reg::kPositionPGain), 800);
  EXPECT_EQ(l.value(reg::kPositionPGain), 640);
  EXPECT_EQ(l.value(reg::kPositionDGain), 4000);
  EXPECT_EQ(m.value(reg::kShutdown), 0x34);
  EXPECT_EQ(m.value(reg::kPresentPosition), 2048);
  EXPECT_EQ(m.value(reg::kPresentInputVoltage), 120);
  std::array<std::uint8_t, 2> raw{};
  ASSERT_EQ(l.read(reg::kModelNumber, raw), ServoError::kNone);
  EXPECT_EQ(raw[0] | (raw[1] << 8), 1060);
}

TEST(X430Servo, RejectsAnInvalidSetUp) {
  ServoConfig c = xl();
  c.operating_mode = mode(OperatingMode::kCurrent);
  EXPECT_THROW(X430Servo{c}, ArmlabError);
  c = xm();
  c.id = 253;
  EXPECT_THROW(X430Servo{c}, ArmlabError);
}

TEST(X430Servo, EepromIsWritableOnlyWithTorqueOff) {
  X430Servo s(xm());
  EXPECT_EQ(write1(s, reg::kReturnDelayTime, 0), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kReturnDelayTime), 0);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  EXPECT_EQ(write1(s, reg::kReturnDelayTime, 100), ServoError::kAccess);
  EXPECT_EQ(write1(s, reg::kOperatingMode, mode(OperatingMode::kVelocity)), ServoError::kAccess);
  EXPECT_EQ(write4(s, reg::kMaxPositionLimit, 3000), ServoError::kAccess);
  EXPECT_EQ(s.value(reg::kReturnDelayTime), 0);
  EXPECT_EQ(write1(s, reg::kLed, 1), ServoError::kNone);  // RAM is fine
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 0), ServoError::kNone);
  EXPECT_EQ(write1(s, reg::kReturnDelayTime, 100), ServoError::kNone);
}

TEST(X430Servo, ReadOnlyGapsPartialItemsAndRangesAreRefused) {
  X430Servo s(xm());
  EXPECT_EQ(write2(s, reg::kModelNumber, 1), ServoError::kAccess);
  EXPECT_EQ(write4(s, reg::kPresentPosition, 0), ServoError::kAccess);
  EXPECT_EQ(write1(s, reg::kHardwareErrorStatus, 0), ServoError::kAccess);
  EXPECT_EQ(write1(s, 14, 0), ServoError::kAccess);                        // a gap
  EXPECT_EQ(write2(s, reg::kGoalPosition, 100), ServoError::kDataLength);  // half an item
  EXPECT_EQ(write1(s, reg::kGoalPosition + 1, 0), ServoError::kDataLength);
  EXPECT_EQ(write1(s, reg::kId, 253), ServoError::kDataRange);
  EXPECT_EQ(write1(s, reg::kBaudRate, 8), ServoError::kDataRange);
  EXPECT_EQ(write1(s, reg::kOperatingMode, 2), ServoError::kDataRange);
  EXPECT_EQ(write1(s, reg::kDriveMode, 0x02), ServoError::kDataRange);
  EXPECT_EQ(write1(s, reg::kSecondaryId, 254), ServoError::kDataRange);
  EXPECT_EQ(write4(s, reg::kGoalPosition, 5000), ServoError::kDataLimit);
  EXPECT_EQ(write4(s, reg::kGoalVelocity, 201), ServoError::kDataLimit);
  std::array<std::uint8_t, 4> out{};
  EXPECT_EQ(s.read(reg::kTableEnd - 2, out), ServoError::kDataRange);  // past Indirect Data 56
  EXPECT_EQ(s.read(0, std::span<std::uint8_t>()), ServoError::kDataLength);
  EXPECT_EQ(s.read(reg::kPresentPosition + 1, std::span(out).first(2)), ServoError::kNone);
}

TEST(X430Servo, AFailedMultiItemWriteChangesNothing) {
  X430Servo s(xm());
  // Profile Acceleration, Profile Velocity, Goal Position in one write; the goal is out of limits.
  std::array<std::uint8_t, 12> bytes{10, 0, 0, 0, 100, 0, 0, 0, 0x00, 0x20, 0, 0};
  EXPECT_EQ(s.write(reg::kProfileAcceleration, bytes), ServoError::kDataLimit);
  EXPECT_EQ(s.value(reg::kProfileAcceleration), 0);
  EXPECT_EQ(s.value(reg::kProfileVelocity), 0);
}

TEST(X430Servo, CurrentItemsAndModesExistOnlyOnTheXm) {
  X430Servo l(xl());
  EXPECT_EQ(write2(l, reg::kGoalCurrent, 10), ServoError::kAccess);
  EXPECT_EQ(write2(l, reg::kCurrentLimit, 10), ServoError::kAccess);
  EXPECT_EQ(write1(l, reg::kOperatingMode, mode(OperatingMode::kCurrent)), ServoError::kDataRange);
  EXPECT_EQ(write1(l, reg::kOperatingMode, mode(OperatingMode::kCurrentBasedPosition)),
            ServoError::kDataRange);
  EXPECT_EQ(write1(l, reg::kOperatingMode, mode(OperatingMode::kPwm)), ServoError::kNone);
  X430Servo m(xm());
  EXPECT_EQ(write2(m, reg::kGoalCurrent, 10), ServoError::kNone);
  EXPECT_EQ(write1(m, reg::kOperatingMode, mode(OperatingMode::kCurrentBasedPosition)),
            ServoError::kNone);
}

TEST(X430Servo, ChangingOperatingModeResetsTheProfile) {
  X430Servo s(xm());
  ASSERT_EQ(write4(s, reg::kProfileVelocity, 100), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kProfileAcceleration, 20), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kOperatingMode, mode(OperatingMode::kExtendedPosition)),
            ServoError::kNone);
  EXPECT_EQ(s.value(reg::kProfileVelocity), 0);
  EXPECT_EQ(s.value(reg::kProfileAcceleration), 0);
  ASSERT_EQ(write4(s, reg::kProfileVelocity, 100), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kOperatingMode, mode(OperatingMode::kExtendedPosition)),
            ServoError::kNone);
  EXPECT_EQ(s.value(reg::kProfileVelocity), 100);  // same mode: no change
}

TEST(X430Servo, AQuarterTurnWithAVelocityProfileTakesThePredictedTime) {
  X430Servo s(xm());
  ASSERT_EQ(write4(s, reg::kProfileVelocity, 60), ServoError::kNone);  // 13.7 rpm, below 46 no-load
  ASSERT_EQ(write4(s, reg::kProfileAcceleration, 15), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 2048 + 1024), ServoError::kNone);
  const double v = 60 * 0.229 / 60.0 * 4096.0;
  const double a = 15 * 214.577 / 3600.0 * 4096.0;
  const double predicted = 1024.0 / v + v / a;
  double t = 0.0;
  double max_lag = 0.0;
  while ((s.value(reg::kMovingStatus) & 0x02) != 0 && t < 5.0) {
    s.step(kDt);
    t += kDt;
    max_lag = std::max(max_lag, static_cast<double>(std::abs(s.value(reg::kPositionTrajectory) -
                                                             s.value(reg::kPresentPosition))));
  }
  EXPECT_NEAR(t, predicted, 2 * kDt);
  EXPECT_EQ(s.value(reg::kMovingStatus) >> 4, static_cast<int>(ProfileType::kTrapezoidal));
  EXPECT_LT(max_lag, 100.0);  // the motor keeps up with a profile well under its speed
  run(s, 0.3);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentPosition)), 3072.0, 5.0);
  EXPECT_EQ(s.value(reg::kMoving), 0);
  EXPECT_EQ(s.value(reg::kMovingStatus) & 0x01, 1);
  EXPECT_EQ(s.value(reg::kPresentVelocity), 0);
}

TEST(X430Servo, ProfileVelocityZeroStepsAndTheMotorRunsAtItsNoLoadSpeed) {
  X430Servo s(xm());
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 2048 + 2000), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kPositionTrajectory), 4048);
  EXPECT_EQ(s.value(reg::kMovingStatus) >> 4, static_cast<int>(ProfileType::kStep));
  run(s, 0.2);
  // Saturated drive: close to 46 rpm = 201 velocity units, never above it.
  const auto velocity = s.value(reg::kPresentVelocity);
  EXPECT_GT(velocity, 170);
  EXPECT_LE(velocity, 201);
  EXPECT_GT(s.value(reg::kPresentCurrent), 0);
  EXPECT_GT(s.value(reg::kPresentPwm), 800);
  run(s, 1.5);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentPosition)), 4048.0, 5.0);
}

TEST(X430Servo, ANewGoalMidMoveReplansFromThePresentVelocity) {
  X430Servo s(xm());
  ASSERT_EQ(write4(s, reg::kProfileVelocity, 80), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kProfileAcceleration, 10), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 3500), ServoError::kNone);
  run(s, 0.4);
  const auto before = s.value(reg::kVelocityTrajectory);
  ASSERT_GT(before, 30);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 1000), ServoError::kNone);  // reverse
  EXPECT_EQ(s.value(reg::kVelocityTrajectory), before);
  std::int64_t last = before;
  std::int64_t max_jump = 0;
  for (int i = 0; i < 4000; ++i) {
    s.step(kDt);
    max_jump = std::max(max_jump, std::abs(s.value(reg::kVelocityTrajectory) - last));
    last = s.value(reg::kVelocityTrajectory);
  }
  // 10 acceleration units is 156 velocity units/s: at most one unit a 1 ms step (plus rounding).
  EXPECT_LE(max_jump, 1);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentPosition)), 1000.0, 5.0);
}

TEST(X430Servo, TimeBasedProfileTakesProfileVelocityMilliseconds) {
  ServoConfig c = xl();
  c.drive_mode = dynamixel::kDriveTimeBasedProfile;
  X430Servo s(c);
  ASSERT_EQ(write4(s, reg::kProfileVelocity, 1200), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kProfileAcceleration, 300), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 1048), ServoError::kNone);
  double t = 0.0;
  while ((s.value(reg::kMovingStatus) & 0x02) != 0 && t < 5.0) {
    s.step(kDt);
    t += kDt;
  }
  EXPECT_NEAR(t, 1.2, 2 * kDt);
}

TEST(X430Servo, ReverseDriveModeTurnsTheShaftTheOtherWay) {
  ServoConfig c = xm();
  c.drive_mode = dynamixel::kDriveReverse;
  X430Servo s(c);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 2048 + 512), ServoError::kNone);
  run(s, 1.0);
  EXPECT_NEAR(s.plant().state().position_rad, -3.14159265358979 / 4, 0.01);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentPosition)), 2560.0, 5.0);
}

TEST(X430Servo, HomingOffsetShiftsPresentPosition) {
  X430Servo s(xm());
  ASSERT_EQ(write4(s, reg::kHomingOffset, 1000), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kPresentPosition), 3048);
  ASSERT_EQ(write4(s, reg::kHomingOffset, -48), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kPresentPosition), 2000);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kGoalPosition), 2000);  // torque on holds where it is
  run(s, 0.5);
  EXPECT_NEAR(s.plant().state().position_rad, 0.0, 0.005);
}

TEST(X430Servo, TorqueOnByGoalUpdateSwitchesTorqueOn) {
  ServoConfig c = xm();
  c.drive_mode = dynamixel::kDriveTorqueOnByGoalUpdate;
  X430Servo s(c);
  ASSERT_FALSE(s.torque_enabled());
  ASSERT_EQ(write4(s, reg::kGoalPosition, 2100), ServoError::kNone);
  EXPECT_TRUE(s.torque_enabled());
}

TEST(X430Servo, VelocityModeRampsToGoalVelocity) {
  ServoConfig c = xl();
  c.operating_mode = mode(OperatingMode::kVelocity);
  X430Servo s(c);
  ASSERT_EQ(write4(s, reg::kProfileAcceleration, 50), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalVelocity, -100), ServoError::kNone);
  run(s, 1.0);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentVelocity)), -100.0, 3.0);
  EXPECT_LT(s.value(reg::kPresentPosition), 2048 - 500);
  EXPECT_EQ(s.value(reg::kMoving), 1);
}

TEST(X430Servo, BusWatchdogStopsTheServoUntilZeroIsWritten) {
  ServoConfig c = xl();
  c.operating_mode = mode(OperatingMode::kVelocity);
  X430Servo s(c);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kBusWatchdog, 5), ServoError::kNone);  // 100 ms
  ASSERT_EQ(write4(s, reg::kGoalVelocity, 120), ServoError::kNone);
  for (int i = 0; i < 10; ++i) {  // fed every 50 ms: keeps running
    run(s, 0.05);
    s.feed_watchdog();
  }
  EXPECT_EQ(s.value(reg::kBusWatchdog), 5);
  EXPECT_GT(s.value(reg::kPresentVelocity), 100);
  run(s, 0.099);
  EXPECT_EQ(s.value(reg::kBusWatchdog), 5);
  run(s, 0.002);
  EXPECT_EQ(s.value(reg::kBusWatchdog), -1);
  std::uint8_t raw = 0;
  ASSERT_EQ(s.read(reg::kBusWatchdog, std::span(&raw, 1)), ServoError::kNone);
  EXPECT_EQ(raw, 0xFF);
  run(s, 0.5);
  EXPECT_EQ(s.value(reg::kPresentVelocity), 0);
  EXPECT_EQ(write4(s, reg::kGoalVelocity, 50), ServoError::kDataRange);
  EXPECT_EQ(write1(s, reg::kBusWatchdog, 5), ServoError::kDataRange);
  ASSERT_EQ(write1(s, reg::kBusWatchdog, 0), ServoError::kNone);
  EXPECT_EQ(write4(s, reg::kGoalVelocity, 50), ServoError::kNone);
  run(s, 1.0);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentVelocity)), 50.0, 3.0);
}

// The gripper closing on a rigid block in PWM mode: a hard stop 0.3 rad from where it starts.
X430Servo gripper_on_block(std::int64_t pwm) {
  ServoConfig c = xl(7);
  c.operating_mode = mode(OperatingMode::kPwm);
  MotorPlantConfig p = MotorPlantConfig::for_model(Model::kXl430W250);
  p.stop_min_rad = -0.3;
  X430Servo s(c, std::make_unique<MotorPlant>(p));
  EXPECT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  EXPECT_EQ(write2(s, reg::kGoalPwm, -pwm), ServoError::kNone);
  return s;
}

TEST(X430Servo, ClosingOnABlockAtFullPwmTripsOverloadAndOnlyRebootClearsIt) {
  X430Servo s = gripper_on_block(885);
  run(s, 0.3);
  EXPECT_NEAR(s.plant().state().position_rad, -0.3, 1e-9);
  EXPECT_LT(s.value(reg::kPresentCurrent), -950);  // ~100 % load
  EXPECT_EQ(s.hardware_error(), 0);
  double t = 0.3;
  while (s.hardware_error() == 0 && t < 10.0) {
    s.step(kDt);
    t += kDt;
  }
  EXPECT_EQ(s.hardware_error(), dynamixel::kHwOverload);
  EXPECT_GT(t, 1.5);
  EXPECT_LT(t, 3.0);
  EXPECT_TRUE(s.alert());
  EXPECT_FALSE(s.torque_enabled());
  EXPECT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kResultFail);
  run(s, 1.0);
  EXPECT_EQ(s.hardware_error(), dynamixel::kHwOverload);  // latched: time does not clear it
  EXPECT_EQ(s.value(reg::kPresentCurrent), 0);
  s.reboot();
  EXPECT_EQ(s.hardware_error(), 0);
  EXPECT_FALSE(s.alert());
  EXPECT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
}

TEST(X430Servo, ClosingOnABlockAtTheVendorsGraspPwmHoldsWithoutOverload) {
  X430Servo s = gripper_on_block(250);
  run(s, 20.0);
  EXPECT_EQ(s.hardware_error(), 0);
  EXPECT_TRUE(s.torque_enabled());
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentCurrent)), -250.0 / 885.0 * 1000.0, 5.0);
  EXPECT_EQ(s.value(reg::kPresentVelocity), 0);
}

TEST(X430Servo, ShutdownMaskDecidesWhatLatches) {
  X430Servo s = gripper_on_block(885);
  // With overload left out of Shutdown, the same stall never latches (torque must be off to write).
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 0), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kShutdown, dynamixel::kHwOverheating), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write2(s, reg::kGoalPwm, -885), ServoError::kNone);
  run(s, 5.0);
  EXPECT_EQ(s.hardware_error(), 0);
}

TEST(X430Servo, InjectedHardwareErrorCutsTorqueAndSetsAlert) {
  X430Servo s(xm());
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  s.inject_hardware_error(dynamixel::kHwOverheating);
  EXPECT_FALSE(s.torque_enabled());
  EXPECT_TRUE(s.alert());
  EXPECT_EQ(s.value(reg::kHardwareErrorStatus), dynamixel::kHwOverheating);
  s.reboot();
  EXPECT_FALSE(s.alert());
}

TEST(X430Servo, RebootResetsRamButKeepsEeprom) {
  X430Servo s(xm(9));
  ASSERT_EQ(write1(s, reg::kReturnDelayTime, 0), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kStatusReturnLevel, 1), ServoError::kNone);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  run(s, 0.5);
  EXPECT_GE(s.value(reg::kRealtimeTick), 499);
  s.reboot();
  EXPECT_EQ(s.value(reg::kReturnDelayTime), 0);
  EXPECT_EQ(s.value(reg::kStatusReturnLevel), 2);
  EXPECT_EQ(s.value(reg::kTorqueEnable), 0);
  EXPECT_EQ(s.value(reg::kRealtimeTick), 0);
  EXPECT_EQ(s.id(), 9);
}

TEST(X430Servo, RealtimeTickWrapsAt32767) {
  X430Servo s(xl());
  for (int i = 0; i < 33; ++i) s.step(1.0);
  EXPECT_EQ(s.value(reg::kRealtimeTick), 33000 % 32768);
}

TEST(X430Servo, FactoryResetRestoresTheFactoryIdAndBaud) {
  ServoConfig c = xm(6);
  c.baud_rate = 3;
  c.return_delay_time = 0;
  X430Servo keep(c);
  ASSERT_EQ(keep.factory_reset(0x02), ServoError::kNone);
  EXPECT_EQ(keep.id(), 6);
  EXPECT_EQ(keep.baud_bps(), 1000000u);
  EXPECT_EQ(keep.value(reg::kReturnDelayTime), 250);
  X430Servo all(c);
  ASSERT_EQ(all.factory_reset(0xFF), ServoError::kNone);
  EXPECT_EQ(all.id(), 1);
  EXPECT_EQ(all.baud_bps(), 57600u);
  EXPECT_EQ(all.factory_reset(0x07), ServoError::kDataRange);
  ASSERT_EQ(write1(all, reg::kTorqueEnable, 1), ServoError::kNone);
  EXPECT_EQ(all.factory_reset(0xFF), ServoError::kAccess);
}

TEST(X430Servo, RegWriteWaitsForAction) {
  X430Servo s(xm());
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  std::array<std::uint8_t, 4> goal{0x00, 0x0A, 0, 0};  // 2560
  ASSERT_EQ(s.reg_write(reg::kGoalPosition, goal), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kGoalPosition), 2048);
  ASSERT_EQ(s.action(), ServoError::kNone);
  EXPECT_EQ(s.value(reg::kGoalPosition), 2560);
  EXPECT_EQ(s.action(), ServoError::kInstruction);  // nothing registered any more
  EXPECT_EQ(s.reg_write(reg::kReturnDelayTime, std::span(goal).first(1)), ServoError::kAccess);
}

TEST(X430Servo, ClearBringsAMultiTurnPositionBackIntoOneTurn) {
  ServoConfig c = xm();
  c.operating_mode = mode(OperatingMode::kExtendedPosition);
  X430Servo s(c);
  ASSERT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
  ASSERT_EQ(write4(s, reg::kGoalPosition, 2048 + 4096 + 100), ServoError::kNone);
  const std::array<std::uint8_t, 5> clear{0x01, 0x44, 0x58, 0x4C, 0x22};
  run(s, 0.2);
  EXPECT_EQ(s.clear(clear), ServoError::kResultFail);  // still moving
  run(s, 2.5);
  ASSERT_NEAR(static_cast<double>(s.value(reg::kPresentPosition)), 6244.0, 5.0);
  EXPECT_EQ(s.clear(std::span(clear).first(4)), ServoError::kDataRange);
  ASSERT_EQ(s.clear(clear), ServoError::kNone);
  EXPECT_NEAR(static_cast<double>(s.value(reg::kPresentPosition)), 2148.0, 5.0);
}

TEST(X430Servo, LowSupplyVoltageLatchesOnlyWhenShutdownAsksForIt) {
  X430Servo s(xl());
  s.set_supply_voltage(5.0);
  s.step(kDt);
  EXPECT_EQ(s.hardware_error(), 0);  // input voltage is not in the default Shutdown 0x34
  EXPECT_EQ(s.value(reg::kPresentInputVoltage), 50);
  ASSERT_EQ(write1(s, reg::kShutdown, 0x35), ServoError::kNone);
  s.step(kDt);
  EXPECT_EQ(s.hardware_error(), dynamixel::kHwInputVoltage);
}

TEST(X430Servo, TheSameInputsGiveTheSameState) {
  auto run_once = [] {
    X430Servo s(xm());
    EXPECT_EQ(write4(s, reg::kProfileVelocity, 90), ServoError::kNone);
    EXPECT_EQ(write4(s, reg::kProfileAcceleration, 12), ServoError::kNone);
    EXPECT_EQ(write1(s, reg::kTorqueEnable, 1), ServoError::kNone);
    EXPECT_EQ(write4(s, reg::kGoalPosition, 3333), ServoError::kNone);
    run(s, 0.777);
    return std::array<std::int64_t, 3>{s.value(reg::kPresentPosition),
                                       s.value(reg::kPresentVelocity),
                                       s.value(reg::kPresentCurrent)};
  };
  EXPECT_EQ(run_once(), run_once());
}

}  // namespace
}  // namespace armlab::sim
