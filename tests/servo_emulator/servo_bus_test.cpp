// The emulated bus in lockstep: the project's Bus over the in-memory link, every instruction.
#include "armlab/servo_emulator/servo_bus.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/servo_emulator/memory_servo_link.hpp"
#include "rig.hpp"

namespace armlab::sim {
namespace {

namespace dxl = dynamixel;
namespace reg = dynamixel::reg;
using dxl::BusError;

using testing::read_register;
using testing::servo_at;

struct Lockstep {
  explicit Lockstep(const FaultConfig& faults = {}) : bus(faults) {}
  VirtualClock clock;
  dxl::MemoryLink link{clock, 1'000'000};
  ServoBus bus;
  MemoryServoLink serve{bus, link.device};
  dxl::Bus host{link.host};

  // Raw exchange, for what the Bus does not send: returns every status packet that came back.
  std::vector<dxl::Packet> exchange(std::span<const std::uint8_t> frame) {
    EXPECT_EQ(link.host.write(frame), dxl::TransportStatus::kOk);
    std::array<std::uint8_t, 2048> in{};
    const dxl::ReadResult r = link.host.read(in, clock.now());
    dxl::PacketParser parser;
    parser.feed(std::span(in.data(), r.size));
    std::vector<dxl::Packet> out;
    dxl::Packet p;
    for (dxl::ParseEvent e = parser.next(p); e != dxl::ParseEvent::kNeedMore; e = parser.next(p)) {
      if (e == dxl::ParseEvent::kPacket) out.push_back(p);
    }
    return out;
  }
  void run(double seconds) {
    for (int i = 0; i < static_cast<int>(std::lround(seconds * 1000)); ++i) {
      clock.advance(std::chrono::milliseconds(1));
      serve.step(0.001);
    }
  }
};

TEST(ServoBus, PingAnswersModelAndFirmware) {
  Lockstep t;
  t.bus.add(servo_at(1));
  t.bus.add(servo_at(5, Model::kXl430W250));
  dxl::PingReply reply;
  ASSERT_TRUE(t.host.ping(5, &reply).ok());
  EXPECT_EQ(reply.model_number, 1060);
  EXPECT_EQ(reply.firmware, 46);
  EXPECT_EQ(t.host.ping(9).error, BusError::kTimeout);
}

TEST(ServoBus, BroadcastPingIsAnsweredByEveryServoInIdOrder) {
  Lockstep t;
  for (std::uint8_t id : {7, 2, 4}) t.bus.add(servo_at(id));
  ServoConfig shadow = servo_at(3);
  shadow.secondary_id = 2;
  t.bus.add(shadow);
  std::array<std::uint8_t, 8> ids{};
  std::array<dxl::PingReply, 8> replies{};
  ASSERT_EQ(t.host.ping_all(ids, replies), 4u);
  EXPECT_EQ(ids[0], 2);
  EXPECT_EQ(ids[1], 3);  // a shadow answers a broadcast under its own ID
  EXPECT_EQ(ids[2], 4);
  EXPECT_EQ(ids[3], 7);
}

TEST(ServoBus, ReadAndWriteReachTheControlTable) {
  Lockstep t;
  t.bus.add(servo_at(1));
  ASSERT_TRUE(t.host.write_value(1, reg::kProfileVelocity, 4, 123).ok());
  EXPECT_EQ(read_register(t.host, 1, reg::kProfileVelocity, 4), 123);
  EXPECT_EQ(t.bus.servo(1)->value(reg::kProfileVelocity), 123);
  EXPECT_EQ(read_register(t.host, 1, reg::kModelNumber, 2), 1020);
}

TEST(ServoBus, ErrorRepliesCarryTheServosErrorNumber) {
  Lockstep t;
  t.bus.add(servo_at(1));
  ASSERT_TRUE(t.host.write_value(1, reg::kTorqueEnable, 1, 1).ok());
  dxl::BusResult r = t.host.write_value(1, reg::kReturnDelayTime, 1, 10);
  EXPECT_EQ(r.error, BusError::kServoError);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kAccess);
  r = t.host.write_value(1, reg::kStatusReturnLevel, 1, 3);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kDataRange);
  r = t.host.write_value(1, reg::kGoalPosition, 4, 5000);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kDataLimit);
  r = t.host.write_value(1, reg::kGoalPosition, 2, 100);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kDataLength);
  r = t.host.write_value(1, reg::kPresentPosition, 4, 0);
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kAccess);
  std::array<std::uint8_t, 8> out{};
  r = t.host.read(1, reg::kTableEnd - 4, out);  // runs past Indirect Data 56
  EXPECT_EQ(r.servo_error(), dxl::ServoError::kDataRange);
}

TEST(ServoBus, StatusReturnLevelDecidesWhatIsAnswered) {
  Lockstep t;
  t.bus.add(servo_at(1));
  ASSERT_TRUE(t.host.write_value(1, reg::kStatusReturnLevel, 1, 1).ok());
  EXPECT_EQ(t.host.write_value(1, reg::kLed, 1, 1).error,
            BusError::kTimeout);                   // no status any more
  EXPECT_EQ(t.bus.servo(1)->value(reg::kLed), 1);  // but it was written
  EXPECT_EQ(read_register(t.host, 1, reg::kLed, 1), 1);
  dxl::BusOptions level1;
  level1.status_return_level = 1;
  t.host.set_options(level1);
  ASSERT_TRUE(t.host.write_value(1, reg::kStatusReturnLevel, 1, 0).ok());
  EXPECT_EQ(t.bus.servo(1)->status_return_level(), 0);
  std::array<std::uint8_t, 1> out{};
  EXPECT_EQ(t.host.read(1, reg::kLed, out).error, BusError::kTimeout);
  EXPECT_TRUE(t.host.ping(1).ok());
}

TEST(ServoBus, TheShadowFollowsWritesToItsSecondaryIdAndNeverAnswers) {
  Lockstep t;
  t.bus.add(servo_at(2));
  ServoConfig shadow = servo_at(3);
  shadow.secondary_id = 2;
  shadow.drive_mode = dxl::kDriveReverse;
  t.bus.add(shadow);
  ASSERT_TRUE(t.host.write_value(2, reg::kTorqueEnable, 1, 1).ok());
  EXPECT_TRUE(t.bus.servo(3)->torque_enabled());
  const std::array<std::uint8_t, 1> ids{2};
  const std::array<std::uint8_t, 4> goal{0x00, 0x0A, 0x00, 0x00};  // 2560
  ASSERT_TRUE(t.host.sync_write(reg::kGoalPosition, 4, ids, goal).ok());
  EXPECT_EQ(t.bus.servo(3)->value(reg::kGoalPosition), 2560);
  t.run(1.0);
  // Both at 2560 in their own sense: the reversed shadow turned its shaft the other way.
  EXPECT_NEAR(t.bus.servo(2)->plant().state().position_rad,
              -t.bus.servo(3)->plant().state().position_rad, 1e-3);
  EXPECT_GT(t.bus.servo(2)->plant().state().position_rad, 0.7);
  // One status for the write to ID 2, from ID 2.
  std::array<std::uint8_t, 32> frame{};
  const std::array<std::uint8_t, 1> led{1};
  const auto e = dxl::encode_write(2, reg::kLed, led, frame);
  const auto replies = t.exchange(std::span(frame.data(), e.size));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].id, 2);
  EXPECT_EQ(t.bus.servo(3)->value(reg::kLed), 1);
}

TEST(ServoBus, RegWriteWaitsForABroadcastAction) {
  Lockstep t;
  t.bus.add(servo_at(1));
  t.bus.add(servo_at(2));
  const std::array<std::uint8_t, 4> v{200, 0, 0, 0};
  ASSERT_TRUE(t.host.reg_write(1, reg::kGoalVelocity, v).ok());
  ASSERT_TRUE(t.host.reg_write(2, reg::kGoalVelocity, v).ok());
  EXPECT_EQ(t.bus.servo(1)->value(reg::kGoalVelocity), 0);
  ASSERT_TRUE(t.host.action(dxl::kBroadcastId).ok());
  EXPECT_EQ(t.bus.servo(1)->value(reg::kGoalVelocity), 200);
  EXPECT_EQ(t.bus.servo(2)->value(reg::kGoalVelocity), 200);
  EXPECT_EQ(t.host.action(1).servo_error(), dxl::ServoError::kInstruction);
}

TEST(ServoBus, RebootIsTheOnlyWayOutOfAHardwareError) {
  Lockstep t;
  t.bus.add(servo_at(1));
  ASSERT_TRUE(t.host.write_value(1, reg::kTorqueEnable, 1, 1).ok());
  t.bus.servo(1)->inject_hardware_error(dxl::kHwOverheating);
  const dxl::BusResult r = t.host.write_value(1, reg::kLed, 1, 1);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.alert());
  EXPECT_EQ(read_register(t.host, 1, reg::kHardwareErrorStatus, 1), dxl::kHwOverheating);
  EXPECT_EQ(t.host.write_value(1, reg::kTorqueEnable, 1, 1).servo_error(),
            dxl::ServoError::kResultFail);
  ASSERT_TRUE(t.host.reboot(1).ok());
  const dxl::BusResult after = t.host.write_value(1, reg::kTorqueEnable, 1, 1);
  EXPECT_TRUE(after.ok());
  EXPECT_FALSE(after.alert());
}

TEST(ServoBus, FactoryResetAnswersThenForgetsIdAndBaud) {
  Lockstep t;
  t.bus.add(servo_at(6));
  ASSERT_TRUE(
      t.host.factory_reset(6, dxl::ResetScope::kEverything, dxl::FactoryReset::kAllowed).ok());
  EXPECT_EQ(t.host.ping(6).error, BusError::kTimeout);
  EXPECT_EQ(t.host.ping(1).error, BusError::kTimeout);  // at 57600 now
  t.link.host.set_baud(57600);
  EXPECT_TRUE(t.host.ping(1).ok());
}

TEST(ServoBus, AServoAtAnotherBaudRateHearsNothing) {
  Lockstep t;
  ServoConfig slow = servo_at(4);
  slow.baud_rate = 1;
  t.bus.add(slow);
  t.bus.add(servo_at(5));
  EXPECT_EQ(t.host.ping(4).error, BusError::kTimeout);
  EXPECT_TRUE(t.host.ping(5).ok());
  t.link.host.set_baud(57600);
  EXPECT_TRUE(t.host.ping(4).ok());
  EXPECT_EQ(t.host.ping(5).error, BusError::kTimeout);
}

TEST(ServoBus, ChangingIdAnswersFromTheOldIdThenListensOnTheNew) {
  Lockstep t;
  t.bus.add(servo_at(1));
  ASSERT_TRUE(t.host.write_value(1, reg::kId, 1, 9).ok());
  EXPECT_TRUE(t.host.ping(9).ok());
  EXPECT_EQ(t.host.ping(1).error, BusError::kTimeout);
}

TEST(ServoBus, SyncReadOfTheStateReturnsEveryServoInOrder) {
  Lockstep t;
  const auto& ids = testing::kArmIds;
  testing::add_arm_servos(t.bus);
  for (std::uint8_t id : ids) ASSERT_TRUE(t.host.write_value(id, reg::kTorqueEnable, 1, 1).ok());
  std::array<std::uint8_t, 6 * 4> goals{};
  for (std::size_t i = 0; i < ids.size(); ++i) dxl::put_u32(goals.data() + 4 * i, 1500 + 200 * i);
  ASSERT_TRUE(t.host.sync_write(reg::kGoalPosition, 4, ids, goals).ok());
  t.run(1.5);
  std::array<std::uint8_t, 60> data{};
  std::array<dxl::BusResult, 6> results{};
  const dxl::SyncResult s =
      t.host.sync_read(reg::kStateReadAddress, reg::kStateReadLength, ids, data, results);
  ASSERT_TRUE(s.ok()) << dxl::to_string(s.error);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::int64_t position = dxl::get_le(data.data() + 10 * i + 6, 4, true);
    EXPECT_NEAR(static_cast<double>(position), 1500.0 + 200.0 * i, 5.0) << "ID " << int(ids[i]);
    EXPECT_EQ(position, t.bus.servo(ids[i])->value(reg::kPresentPosition));
  }
  // One servo missing: reported, the others still read.
  const std::array<std::uint8_t, 3> with_missing{1, 3, 4};
  const dxl::SyncResult m = t.host.sync_read(reg::kPresentPosition, 4, with_missing, data, results);
  EXPECT_EQ(m.failed, 1);
  EXPECT_EQ(m.first_failed_id, 3);
  EXPECT_TRUE(results[0].ok());
  EXPECT_EQ(results[1].error, BusError::kTimeout);
  EXPECT_TRUE(results[2].ok());
}

TEST(ServoBus, FastSyncReadChainsOneReply) {
  Lockstep t;
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  for (std::uint8_t id : ids) t.bus.add(servo_at(id));
  std::array<std::uint8_t, 12> data{};
  std::array<dxl::BusResult, 3> results{};
  ASSERT_TRUE(t.host.fast_sync_read(reg::kPresentPosition, 4, ids, data, results).ok());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(dxl::get_le(data.data() + 4 * i, 4, true), 2048);
  std::array<std::uint8_t, 64> frame{};
  const auto e = dxl::encode_fast_sync_read(reg::kPresentPosition, 4, ids, frame);
  const auto replies = t.exchange(std::span(frame.data(), e.size));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].id, dxl::kBroadcastId);
  dxl::FastStatusReader reader(replies[0], 4);
  ASSERT_EQ(reader.count(), 3u);
  EXPECT_EQ(reader.part(0).id, 3);
  EXPECT_EQ(reader.part(1).id, 7);
  EXPECT_EQ(reader.part(2).id, 4);
}

TEST(ServoBus, BulkReadAndBulkWriteEachTheirOwnRange) {
  Lockstep t;
  t.bus.add(servo_at(1));
  t.bus.add(servo_at(2, Model::kXl430W250));
  const std::array<std::uint8_t, 1> led{1};
  const std::array<std::uint8_t, 4> velocity{0x40, 0x01, 0, 0};
  const std::array<dxl::BulkWriteItem, 2> writes{
      dxl::BulkWriteItem{1, reg::kLed, led},
      dxl::BulkWriteItem{2, reg::kProfileVelocity, velocity}};
  ASSERT_TRUE(t.host.bulk_write(writes).ok());
  const std::array<dxl::BulkReadItem, 2> reads{dxl::BulkReadItem{1, reg::kModelNumber, 2},
                                               dxl::BulkReadItem{2, reg::kProfileVelocity, 4}};
  std::array<std::uint8_t, 6> data{};
  std::array<dxl::BusResult, 2> results{};
  ASSERT_TRUE(t.host.bulk_read(reads, data, results).ok());
  EXPECT_EQ(dxl::get_u16(data.data()), 1020);
  EXPECT_EQ(dxl::get_u32(data.data() + 2), 0x140u);
  EXPECT_EQ(t.bus.servo(1)->value(reg::kLed), 1);
}

TEST(ServoBus, ClearResetsTheTurnCount) {
  Lockstep t;
  ServoConfig c = servo_at(1);
  c.operating_mode = static_cast<std::uint8_t>(dxl::OperatingMode::kExtendedPosition);
  t.bus.add(c);
  ASSERT_TRUE(t.host.write_value(1, reg::kTorqueEnable, 1, 1).ok());
  ASSERT_TRUE(t.host.write_value(1, reg::kGoalPosition, 4, 2048 + 4096).ok());
  t.run(2.5);
  EXPECT_NEAR(static_cast<double>(read_register(t.host, 1, reg::kPresentPosition, 4, true)), 6144.0,
              5.0);
  ASSERT_TRUE(t.host.clear(1).ok());
  EXPECT_NEAR(static_cast<double>(read_register(t.host, 1, reg::kPresentPosition, 4, true)), 2048.0,
              5.0);
}

TEST(ServoBus, ACorruptedInstructionIsAnsweredWithACrcError) {
  Lockstep t;
  t.bus.add(servo_at(1));
  std::array<std::uint8_t, 32> frame{};
  const std::array<std::uint8_t, 1> led{1};
  const auto e = dxl::encode_write(1, reg::kLed, led, frame);
  frame[e.size - 1] ^= 0x10;
  auto replies = t.exchange(std::span(frame.data(), e.size));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].id, 1);
  EXPECT_EQ(replies[0].error.error(), dxl::ServoError::kCrc);
  EXPECT_EQ(t.bus.servo(1)->value(reg::kLed), 0);
  const auto b = dxl::encode_write(dxl::kBroadcastId, reg::kLed, led, frame);
  frame[b.size - 2] ^= 0x01;
  EXPECT_TRUE(t.exchange(std::span(frame.data(), b.size)).empty());
  EXPECT_EQ(t.bus.stats().crc_error_replies, 1u);
}

TEST(ServoBus, UnknownOrMalformedInstructionsAnswerInstructionError) {
  Lockstep t;
  t.bus.add(servo_at(1));
  std::array<std::uint8_t, 32> frame{};
  const std::array<std::uint8_t, 1> one{0x01};
  auto e = dxl::encode_instruction(1, dxl::Instruction::kControlTableBackup, one, frame);
  auto replies = t.exchange(std::span(frame.data(), e.size));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].error.error(), dxl::ServoError::kInstruction);
  const std::array<std::uint8_t, 3> short_read{0x84, 0x00, 0x04};
  e = dxl::encode_instruction(1, dxl::Instruction::kRead, short_read, frame);
  replies = t.exchange(std::span(frame.data(), e.size));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].error.error(), dxl::ServoError::kInstruction);
}

TEST(ServoBus, RepliesAreByteStuffedAndUnstuffed) {
  Lockstep t;
  ServoConfig c = servo_at(1);
  c.operating_mode = static_cast<std::uint8_t>(dxl::OperatingMode::kExtendedPosition);
  t.bus.add(c);
  // -131073 is FF FF FD FF little-endian: the reply's params must be stuffed.
  ASSERT_TRUE(
      t.host.write_value(1, reg::kGoalPosition, 4, static_cast<std::uint32_t>(-131073)).ok());
  EXPECT_EQ(read_register(t.host, 1, reg::kGoalPosition, 4, true), -131073);
  std::array<std::uint8_t, 32> frame{};
  const auto e = dxl::encode_read(1, reg::kGoalPosition, 4, frame);
  ASSERT_EQ(t.link.host.write(std::span(frame.data(), e.size)), dxl::TransportStatus::kOk);
  std::array<std::uint8_t, 64> raw{};
  const dxl::ReadResult r = t.link.host.read(raw, t.clock.now());
  ASSERT_EQ(r.size, 16u);  // 15 + one stuffing byte
  const std::array<std::uint8_t, 4> stuffed{0xFF, 0xFF, 0xFD, 0xFD};
  EXPECT_TRUE(std::search(raw.begin() + 7, raw.begin() + 16, stuffed.begin(), stuffed.end()) !=
              raw.begin() + 16);
}

TEST(ServoBus, BusTrafficFeedsTheWatchdog) {
  Lockstep t;
  t.bus.add(servo_at(1));
  ASSERT_TRUE(t.host.write_value(1, reg::kTorqueEnable, 1, 1).ok());
  ASSERT_TRUE(t.host.write_value(1, reg::kBusWatchdog, 1, 3).ok());  // 60 ms
  for (int i = 0; i < 20; ++i) {
    t.run(0.04);
    ASSERT_TRUE(t.host.ping(1).ok());
  }
  EXPECT_EQ(read_register(t.host, 1, reg::kBusWatchdog, 1, true), 3);
  t.run(0.07);
  EXPECT_EQ(read_register(t.host, 1, reg::kBusWatchdog, 1, true), -1);
  EXPECT_EQ(t.host.write_value(1, reg::kGoalPosition, 4, 2100).servo_error(),
            dxl::ServoError::kDataRange);
  ASSERT_TRUE(t.host.write_value(1, reg::kBusWatchdog, 1, 0).ok());
  EXPECT_TRUE(t.host.write_value(1, reg::kGoalPosition, 4, 2100).ok());
}

TEST(ServoBus, TimedRepliesWaitForWireTimeAndReturnDelay) {
  FaultConfig none;
  ServoBus bus(none, ReplyTiming{true, true});
  ServoConfig a = servo_at(1);
  a.return_delay_time = 250;  // 500 us
  bus.add(a);
  bus.add(servo_at(2));
  std::array<std::uint8_t, 32> frame{};
  const std::array<std::uint8_t, 2> ids{1, 2};
  const auto e = dxl::encode_sync_read(reg::kPresentPosition, 4, ids, frame);
  bus.receive(std::span(frame.data(), e.size), 1'000'000, TimePoint{0});
  std::array<std::uint8_t, 128> out{};
  const Duration request = dxl::wire_time(1'000'000, e.size);  // 14 bytes: 140 us
  // ID 1 waits 500 us, then its 15 bytes take 150 us: the host has the whole reply at 650 us.
  EXPECT_EQ(bus.transmit(out, request + std::chrono::microseconds(649)), 0u);
  EXPECT_EQ(bus.transmit(out, request + std::chrono::microseconds(650)), 15u);
  // ID 2 (no delay of its own) follows ID 1's reply: its 15 bytes are in 150 us later.
  EXPECT_EQ(bus.transmit(out, request + std::chrono::microseconds(799)), 0u);
  EXPECT_EQ(bus.transmit(out, request + std::chrono::microseconds(800)), 15u);
  EXPECT_EQ(bus.last_transaction(), request + std::chrono::microseconds(800));
  EXPECT_FALSE(bus.next_due().has_value());
}

// Lockstep models the line too (the link hands the host the replies at once, as if it had waited):
// 21 request bytes and seven 15-byte replies at 1 Mbps keep the line busy 1.26 ms; instant()
// timing answers in no time, for tests that want it.
TEST(ServoBus, ASevenIdSyncReadKeepsTheLineBusy1260UsInLockstep) {
  Lockstep t;
  std::array<std::uint8_t, 7> ids{1, 2, 3, 4, 5, 6, 7};
  for (std::uint8_t id : ids) t.bus.add(servo_at(id));
  std::array<std::uint8_t, 28> data{};
  std::array<dxl::BusResult, 7> results{};
  ASSERT_TRUE(t.host.sync_read(reg::kPresentPosition, 4, ids, data, results).ok());
  EXPECT_EQ(t.bus.last_transaction(), std::chrono::microseconds(1260));
  ASSERT_TRUE(t.host.fast_sync_read(reg::kPresentPosition, 4, ids, data, results).ok());
  EXPECT_EQ(t.bus.last_transaction(), std::chrono::microseconds(850));
  t.bus.set_timing(ReplyTiming::instant());
  ASSERT_TRUE(t.host.sync_read(reg::kPresentPosition, 4, ids, data, results).ok());
  EXPECT_EQ(t.bus.last_transaction(), Duration{0});
}

// Protocol Type (13) is 2 from the factory; 1 switches the servo to Protocol 1.0, where this bus
// can no longer reach it. Nothing else is a protocol.
TEST(ServoBus, AServoSwitchedToProtocol1HearsNothingOf2) {
  Lockstep t;
  t.bus.add(servo_at(1));
  t.bus.add(servo_at(2));
  EXPECT_EQ(read_register(t.host, 1, reg::kProtocolType, 1), 2);
  EXPECT_EQ(t.host.write_value(1, reg::kProtocolType, 1, 3).servo_error(),
            dxl::ServoError::kDataRange);
  ASSERT_TRUE(t.host.write_value(1, reg::kProtocolType, 1, 1).ok());
  EXPECT_EQ(t.host.ping(1).error, BusError::kTimeout);
  EXPECT_TRUE(t.host.ping(2).ok());
}

TEST(ServoBus, DroppedCorruptedAndDelayedRepliesAreCountedAndSeeded) {
  auto run = [](const FaultConfig& f) {
    Lockstep t(f);
    t.bus.add(servo_at(1));
    std::array<int, 4> outcomes{};  // ok, timeout, crc, other
    for (int i = 0; i < 2000; ++i) {
      const dxl::BusResult r = t.host.ping(1);
      ++outcomes[r.ok()                          ? 0
                 : r.error == BusError::kTimeout ? 1
                 : r.error == BusError::kCrc     ? 2
                                                 : 3];
    }
    return std::make_pair(outcomes, t.bus.stats());
  };
  FaultConfig f;
  f.seed = 11;
  f.drop_reply_fraction = 0.05;
  f.corrupt_byte_fraction = 0.01;
  const auto [outcomes, stats] = run(f);
  EXPECT_EQ(stats.replies, 2000u);
  EXPECT_GT(stats.replies_dropped, 60u);
  EXPECT_LT(stats.replies_dropped, 140u);
  EXPECT_GT(stats.replies_corrupted, 100u);
  // Every fault is seen by the host as a failure, and no failure came from anywhere else.
  EXPECT_EQ(outcomes[0], 2000 - static_cast<int>(stats.replies_dropped + stats.replies_corrupted));
  EXPECT_EQ(outcomes[1] + outcomes[2] + outcomes[3],
            static_cast<int>(stats.replies_dropped + stats.replies_corrupted));
  EXPECT_EQ(run(f).second.bytes_corrupted, stats.bytes_corrupted);  // same seed, same faults
  f.seed = 12;
  EXPECT_NE(run(f).second.bytes_corrupted, stats.bytes_corrupted);

  FaultConfig delayed;
  delayed.delay_reply_fraction = 1.0;
  delayed.delay_s = 0.003;
  Lockstep t(delayed);
  t.bus.add(servo_at(1));
  EXPECT_EQ(t.host.ping(1).error, BusError::kTimeout);
  t.run(0.002);
  EXPECT_EQ(t.link.host.available(), 0u);   // still held back
  t.run(0.002);                             // 3 ms after the 0.1 ms the ping takes on the wire
  EXPECT_EQ(t.link.host.available(), 14u);  // the late reply arrived after its transaction
}

// corrupt=P is a chance per reply, as drop=P is; corrupt_byte=P a chance per byte, so a 14-byte
// ping reply at 5 % per byte is corrupted 1 - 0.95^14 = 51 % of the time.
TEST(ServoBus, CorruptIsAChancePerReplyAndCorruptByteAChancePerByte) {
  auto corrupted = [](const FaultConfig& f) {
    Lockstep t(f);
    t.bus.add(servo_at(1));
    for (int i = 0; i < 2000; ++i) (void)t.host.ping(1);
    EXPECT_EQ(t.bus.stats().replies, 2000u);
    return t.bus.stats().replies_corrupted;
  };
  FaultConfig per_reply;
  per_reply.corrupt_reply_fraction = 0.05;
  const std::uint64_t replies = corrupted(per_reply);
  EXPECT_GT(replies, 70u);  // 100 expected
  EXPECT_LT(replies, 130u);
  FaultConfig per_byte;
  per_byte.corrupt_byte_fraction = 0.05;
  const std::uint64_t bytes = corrupted(per_byte);
  EXPECT_GT(bytes, 950u);  // 1025 expected
  EXPECT_LT(bytes, 1100u);
}

TEST(ServoBus, InjectedHardwareErrorLatchesOnScheduleAndRaisesAlert) {
  FaultConfig f;
  f.hardware_error = HardwareErrorFault{7, dxl::kHwOverload, 0.5};
  Lockstep t(f);
  t.bus.add(servo_at(7, Model::kXl430W250));
  ASSERT_TRUE(t.host.write_value(7, reg::kTorqueEnable, 1, 1).ok());
  t.run(0.4);
  EXPECT_FALSE(t.host.ping(7).alert());
  t.run(0.2);
  const dxl::BusResult r = t.host.ping(7);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.alert());
  EXPECT_EQ(read_register(t.host, 7, reg::kTorqueEnable, 1), 0);
}

TEST(ServoBus, RefusesTwoServosWithOneId) {
  ServoBus bus;
  bus.add(servo_at(1));
  EXPECT_THROW(bus.add(servo_at(1)), ArmlabError);
}

}  // namespace
}  // namespace armlab::sim
