// Bus operations against scripted replies on an in-memory link: values, and each typed error.

#include "armlab/dynamixel/bus.hpp"

#include <gtest/gtest.h>

#include "armlab/dynamixel/control_table.hpp"
#include "hex.hpp"
#include "scripted_peer.hpp"

namespace armlab::dynamixel {
namespace {

using testing::hex;
using testing::ScriptedPeer;
using testing::status;
using testing::u32_bytes;

class BusTest : public ::testing::Test {
 protected:
  VirtualClock clock_;
  MemoryLink link_{clock_, 1'000'000};
  ScriptedPeer peer_{link_.device};
  Bus bus_{link_.host};
};

std::vector<std::uint8_t> cat(std::vector<std::uint8_t> a, const std::vector<std::uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST_F(BusTest, PingReturnsModelAndFirmware) {
  peer_.script = [](const Packet& p) { return status(p.id, ErrorByte{}, {0xFC, 0x03, 0x2E}); };
  PingReply reply;
  const BusResult r = bus_.ping(4, &reply);
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_EQ(reply.model_number, 1020);
  EXPECT_EQ(reply.firmware, 46);
  EXPECT_EQ(bus_.stats().replies, 1u);
}

TEST_F(BusTest, ReadReturnsTheValue) {
  peer_.script = [](const Packet& p) {
    ReadParams rp;
    EXPECT_TRUE(parse_read(p, rp));
    EXPECT_EQ(rp.address, reg::kPresentPosition);
    return status(p.id, ErrorByte{}, u32_bytes(2079));
  };
  std::int64_t value = 0;
  ASSERT_TRUE(bus_.read_value(2, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(value, 2079);
}

TEST_F(BusTest, NoReplyIsATimeout) {
  std::int64_t value = -7;
  const BusResult r = bus_.read_value(3, reg::kPresentPosition, 4, value);
  EXPECT_EQ(r.error, BusError::kTimeout);
  EXPECT_EQ(r.id, 3);
  EXPECT_EQ(value, -7);  // untouched: never a made-up position
  EXPECT_EQ(bus_.stats().timeouts, 1u);
}

TEST_F(BusTest, AReplyWithABadCrcIsACrcError) {
  peer_.script = [](const Packet& p) {
    auto bytes = status(p.id, ErrorByte{}, u32_bytes(1234));
    bytes[10] ^= 0x40;
    return bytes;
  };
  std::int64_t value = 0;
  EXPECT_EQ(bus_.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kCrc);
  EXPECT_EQ(bus_.stats().crc_errors, 1u);
  EXPECT_EQ(bus_.parser_stats().bad_crc, 1u);
}

TEST_F(BusTest, AReplyFromAnotherIdIsRejected) {
  peer_.script = [](const Packet&) { return status(9, ErrorByte{}, u32_bytes(5)); };
  std::int64_t value = 0;
  EXPECT_EQ(bus_.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kWrongId);
  EXPECT_EQ(bus_.stats().wrong_id, 1u);
}

TEST_F(BusTest, TheRightReplyBehindAStrayOneIsAccepted) {
  peer_.script = [](const Packet& p) {
    return cat(cat(hex("00 FF 12"), status(9, ErrorByte{}, u32_bytes(5))),
               status(p.id, ErrorByte{}, u32_bytes(77)));
  };
  std::int64_t value = 0;
  ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(value, 77);
}

TEST_F(BusTest, AReplyOfTheWrongSizeIsMalformed) {
  peer_.script = [](const Packet& p) { return status(p.id, ErrorByte{}, {1, 2}); };
  std::int64_t value = 0;
  EXPECT_EQ(bus_.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kBadReply);
}

TEST_F(BusTest, TheServosErrorNumberAndAlertAreReported) {
  peer_.script = [](const Packet& p) {
    return status(p.id, ErrorByte::make(ServoError::kAccess, true));
  };
  const BusResult r = bus_.write_value(1, reg::kOperatingMode, 1, 3);
  EXPECT_EQ(r.error, BusError::kServoError);
  EXPECT_EQ(r.servo_error(), ServoError::kAccess);
  EXPECT_TRUE(r.alert());
  EXPECT_EQ(bus_.stats().servo_errors, 1u);
  EXPECT_EQ(bus_.stats().alerts, 1u);
}

TEST_F(BusTest, AnAlertOnAGoodReplyStillReturnsTheValue) {
  peer_.script = [](const Packet& p) { return status(p.id, ErrorByte{0x80}, u32_bytes(100)); };
  std::int64_t value = 0;
  const BusResult r = bus_.read_value(1, reg::kPresentPosition, 4, value);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.alert());
  EXPECT_EQ(value, 100);
}

TEST_F(BusTest, BroadcastAndLowStatusReturnLevelDoNotWait) {
  int calls = 0;
  peer_.script = [&](const Packet&) {
    ++calls;
    return std::vector<std::uint8_t>{};
  };
  EXPECT_TRUE(bus_.write_value(kBroadcastId, reg::kLed, 1, 1).ok());
  bus_.set_options(BusOptions{Duration{0}, 1});
  EXPECT_TRUE(bus_.write_value(3, reg::kLed, 1, 1).ok());
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(bus_.stats().timeouts, 0u);
}

TEST_F(BusTest, FactoryResetIsRefusedWithoutSendingAByte) {
  const BusResult r = bus_.factory_reset(1, ResetScope::kEverything, FactoryReset::kRefused);
  EXPECT_EQ(r.error, BusError::kRefused);
  EXPECT_EQ(link_.host.traffic().bytes_sent, 0u);
  peer_.script = [](const Packet& p) { return status(p.id, ErrorByte{}); };
  EXPECT_TRUE(bus_.factory_reset(1, ResetScope::kKeepId, FactoryReset::kAllowed).ok());
  ASSERT_EQ(peer_.received.size(), 1u);
  EXPECT_EQ(peer_.received[0], static_cast<std::uint8_t>(Instruction::kFactoryReset));
}

TEST_F(BusTest, RebootClearRegWriteAndActionAreSentAndAnswered) {
  peer_.script = [](const Packet& p) { return status(p.id, ErrorByte{}); };
  EXPECT_TRUE(bus_.reboot(2).ok());
  EXPECT_TRUE(bus_.clear(2).ok());
  const std::uint8_t v[] = {1};
  EXPECT_TRUE(bus_.reg_write(2, reg::kLed, v).ok());
  EXPECT_TRUE(bus_.action(2).ok());
  ASSERT_EQ(peer_.received.size(), 4u);
  EXPECT_EQ(peer_.received[0], static_cast<std::uint8_t>(Instruction::kReboot));
  EXPECT_EQ(peer_.received[1], static_cast<std::uint8_t>(Instruction::kClear));
  EXPECT_EQ(peer_.received[2], static_cast<std::uint8_t>(Instruction::kRegWrite));
  EXPECT_EQ(peer_.received[3], static_cast<std::uint8_t>(Instruction::kAction));
}

// Answers a sync read like servos do: one status per listed ID, in order, except `silent`.
ScriptedPeer::Script sync_servos(std::uint8_t silent, std::uint8_t corrupt = 0) {
  return [=](const Packet& p) {
    SyncReadParams sp;
    std::vector<std::uint8_t> out;
    if (!parse_sync_read(p, sp)) return out;
    for (std::uint8_t id : sp.ids) {
      if (id == silent) continue;
      std::vector<std::uint8_t> data(sp.length);
      for (std::size_t i = 0; i < data.size(); ++i)
        data[i] = static_cast<std::uint8_t>(id * 10 + i);
      auto frame = status(id, ErrorByte{}, data);
      if (id == corrupt) frame[9] ^= 0xFF;
      out.insert(out.end(), frame.begin(), frame.end());
    }
    return out;
  };
}

TEST_F(BusTest, SyncReadReturnsEveryServosBlock) {
  peer_.script = sync_servos(0);
  const std::uint8_t ids[] = {1, 2, 4};
  std::array<std::uint8_t, 30> data{};
  std::array<BusResult, 3> results{};
  const SyncResult s = bus_.sync_read(126, 10, ids, data, results);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(data[0], 10);
  EXPECT_EQ(data[10], 20);
  EXPECT_EQ(data[29], 49);
  for (const BusResult& r : results) EXPECT_TRUE(r.ok());
}

TEST_F(BusTest, SyncReadThatMissesOneServoNamesItAndKeepsTheOthers) {
  peer_.script = sync_servos(2);
  const std::uint8_t ids[] = {1, 2, 4};
  std::array<std::uint8_t, 12> data{};
  data.fill(0xEE);
  std::array<BusResult, 3> results{};
  const SyncResult s = bus_.sync_read(132, 4, ids, data, results);
  EXPECT_EQ(s.error, BusError::kTimeout);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(s.first_failed_id, 2);
  EXPECT_TRUE(results[0].ok());
  EXPECT_EQ(results[1].error, BusError::kTimeout);
  EXPECT_EQ(results[1].id, 2);
  EXPECT_TRUE(results[2].ok());
  EXPECT_EQ(data[0], 10);
  EXPECT_EQ(data[4], 0xEE);  // the missing servo's block is left alone
  EXPECT_EQ(data[8], 40);
}

TEST_F(BusTest, SyncReadAttributesACorruptReplyToItsServo) {
  peer_.script = sync_servos(0, 4);
  const std::uint8_t ids[] = {1, 4, 5};
  std::array<std::uint8_t, 12> data{};
  std::array<BusResult, 3> results{};
  const SyncResult s = bus_.sync_read(132, 4, ids, data, results);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(results[1].error, BusError::kCrc);
  EXPECT_TRUE(results[2].ok());
  EXPECT_EQ(data[8], 50);
}

TEST_F(BusTest, FastSyncReadSplitsTheChainedReply) {
  peer_.script = [](const Packet& p) {
    SyncReadParams sp;
    std::vector<std::uint8_t> out;
    if (!parse_sync_read(p, sp)) return out;
    std::vector<std::vector<std::uint8_t>> blocks;
    std::vector<FastStatusPart> parts;
    for (std::uint8_t id : sp.ids) blocks.push_back(u32_bytes(1000u + id));
    for (std::size_t i = 0; i < sp.ids.size(); ++i) {
      parts.push_back({sp.ids[i], ErrorByte{}, blocks[i]});
    }
    out.resize(kMaxFrameBytes);
    out.resize(encode_fast_sync_status(parts, out).size);
    return out;
  };
  const std::uint8_t ids[] = {3, 7, 4};
  std::array<std::uint8_t, 12> data{};
  std::array<BusResult, 3> results{};
  ASSERT_TRUE(bus_.fast_sync_read(132, 4, ids, data, results).ok());
  EXPECT_EQ(get_u32(&data[0]), 1003u);
  EXPECT_EQ(get_u32(&data[4]), 1007u);
  EXPECT_EQ(get_u32(&data[8]), 1004u);
}

TEST_F(BusTest, FastSyncReadWithNoReplyFailsEveryServo) {
  const std::uint8_t ids[] = {1, 2};
  std::array<std::uint8_t, 8> data{};
  std::array<BusResult, 2> results{};
  const SyncResult s = bus_.fast_sync_read(132, 4, ids, data, results);
  EXPECT_EQ(s.failed, 2);
  EXPECT_EQ(results[1].error, BusError::kTimeout);
}

TEST_F(BusTest, BulkReadPlacesBlocksOfDifferentLengths) {
  peer_.script = [](const Packet& p) {
    BulkReadParams br;
    std::vector<std::uint8_t> out;
    if (!parse_bulk_read(p, br)) return out;
    for (std::size_t i = 0; i < br.count(); ++i) {
      const BulkReadItem item = br.item(i);
      const auto frame =
          status(item.id, ErrorByte{}, std::vector<std::uint8_t>(item.length, item.id));
      out.insert(out.end(), frame.begin(), frame.end());
    }
    return out;
  };
  const BulkReadItem items[] = {{1, 132, 4}, {7, 70, 1}, {2, 126, 10}};
  std::array<std::uint8_t, 15> data{};
  std::array<BusResult, 3> results{};
  ASSERT_TRUE(bus_.bulk_read(items, data, results).ok());
  EXPECT_EQ(data[3], 1);
  EXPECT_EQ(data[4], 7);
  EXPECT_EQ(data[5], 2);
  EXPECT_EQ(data[14], 2);
}

TEST_F(BusTest, SyncAndBulkWritesPutExactlyTheFrameOnTheWire) {
  peer_.script = [](const Packet&) { return std::vector<std::uint8_t>{}; };
  const std::uint8_t ids[] = {1, 2};
  std::uint8_t goals[8];
  put_u32(goals, 150);
  put_u32(goals + 4, 170);
  ASSERT_TRUE(bus_.sync_write(116, 4, ids, goals).ok());
  EXPECT_EQ(link_.host.traffic().bytes_sent, 24u);  // the e-Manual vector's length
  const std::uint8_t led[] = {1};
  const BulkWriteItem items[] = {{1, 116, {goals, 4}}, {2, 65, led}};
  ASSERT_TRUE(bus_.bulk_write(items).ok());
  ASSERT_EQ(peer_.received.size(), 2u);
  EXPECT_EQ(peer_.received[1], static_cast<std::uint8_t>(Instruction::kBulkWrite));
}

TEST_F(BusTest, ALateReplyFromTheLastTransactionIsNotTakenForTheNext) {
  int n = 0;
  peer_.script = [&](const Packet& p) {
    ++n;
    // The first request gets two answers; the second none.
    if (n == 1)
      return cat(status(p.id, ErrorByte{}, u32_bytes(1)), status(p.id, ErrorByte{}, u32_bytes(2)));
    return std::vector<std::uint8_t>{};
  };
  std::int64_t value = 0;
  ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(value, 1);
  EXPECT_EQ(bus_.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kTimeout);
  EXPECT_EQ(value, 1);
}

TEST_F(BusTest, BroadcastPingCollectsEveryAnswer) {
  peer_.script = [](const Packet&) {
    return cat(status(1, ErrorByte{}, {0x24, 0x04, 0x2E}),
               status(7, ErrorByte{}, {0xFC, 0x03, 0x2C}));
  };
  std::array<std::uint8_t, 8> ids{};
  std::array<PingReply, 8> replies{};
  ASSERT_EQ(bus_.ping_all(ids, replies), 2u);
  EXPECT_EQ(ids[1], 7);
  EXPECT_EQ(replies[0].model_number, 1060);
}

TEST_F(BusTest, AClosedPortIsATransportError) {
  link_.host.connect(nullptr);
  const std::uint8_t ids[] = {1};
  std::array<std::uint8_t, 4> data{};
  std::array<BusResult, 1> results{};
  EXPECT_EQ(bus_.sync_read(132, 4, ids, data, results).error, BusError::kTransport);
  EXPECT_EQ(bus_.ping(1).error, BusError::kTransport);
  EXPECT_EQ(bus_.stats().transport_errors, 2u);
}

TEST_F(BusTest, BadArgumentsAreRejectedBeforeTheWire) {
  const std::uint8_t ids[] = {1, 2};
  std::array<std::uint8_t, 4> small{};
  std::array<BusResult, 2> results{};
  EXPECT_EQ(bus_.sync_read(132, 4, ids, small, results).error, BusError::kInvalidArgument);
  std::int64_t v = 0;
  EXPECT_EQ(bus_.read_value(1, 132, 3, v).error, BusError::kInvalidArgument);
  EXPECT_EQ(link_.host.traffic().bytes_sent, 0u);
}

}  // namespace
}  // namespace armlab::dynamixel
