// The e-Manual test vectors of facts/dynamixel.md, both directions, plus round trips of what the
// table does not cover (fast sync replies, bulk instructions, stuffing at random).

#include <gtest/gtest.h>

#include <random>

#include "armlab/dynamixel/codec.hpp"
#include "hex.hpp"
#include "support/property.hpp"

namespace armlab::dynamixel {
namespace {

using testing::hex;
using testing::to_hex;

class Vectors : public ::testing::Test {
 protected:
  // The frame an encoder wrote, as hex, or the encoder's error.
  std::string wire(Encoded e) {
    if (!e.ok()) return "encode error " + std::to_string(static_cast<int>(e.error));
    return to_hex(std::span<const std::uint8_t>(buf_.data(), e.size));
  }
  Packet decode(std::string_view text) {
    const auto bytes = hex(text);
    Packet p;
    EXPECT_EQ(decode_packet(bytes, p), DecodeStatus::kOk) << text;
    return p;
  }
  std::span<std::uint8_t> out() { return buf_; }
  // A status vector carrying one 4-byte value: encoding matches, decoding gives the value.
  void expect_value_status(const char* v, std::uint8_t id, std::uint32_t value) {
    std::uint8_t data[4];
    put_u32(data, value);
    EXPECT_EQ(wire(encode_status(id, ErrorByte{}, data, out())), v);
    const Packet p = decode(v);
    EXPECT_TRUE(p.is_status());
    EXPECT_EQ(p.id, id);
    ASSERT_EQ(p.param_count, 4);
    EXPECT_EQ(get_u32(p.params().data()), value);
  }

  std::array<std::uint8_t, kMaxFrameBytes> buf_{};
};

TEST(Crc16, MatchesTheCheckValueOfTheAsciiDigits) {
  const std::string digits = "123456789";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(digits.data()),
                                            digits.size());
  EXPECT_EQ(crc16(bytes), 0xFEE8);
}

TEST(Crc16, ContinuesARunningValueAcrossSplits) {
  const auto bytes = hex("FF FF FD 00 01 03 00 01");
  const auto span = std::span<const std::uint8_t>(bytes);
  EXPECT_EQ(crc16(span.subspan(3), crc16(span.first(3))), crc16(span));
  EXPECT_EQ(crc16(span), 0x4E19);
}

TEST_F(Vectors, PingOfId1) {
  const char* v = "FF FF FD 00 01 03 00 01 19 4E";
  EXPECT_EQ(wire(encode_ping(1, out())), v);
  const Packet p = decode(v);
  EXPECT_EQ(p.id, 1);
  EXPECT_EQ(p.instruction_code(), Instruction::kPing);
  EXPECT_FALSE(p.is_status());
  EXPECT_EQ(p.param_count, 0);
}

TEST_F(Vectors, PingReplyCarriesModelAndFirmware) {
  const char* v = "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D";
  const std::uint8_t params[] = {0x06, 0x04, 0x26};
  EXPECT_EQ(wire(encode_status(1, ErrorByte{}, params, out())), v);
  const Packet p = decode(v);
  EXPECT_TRUE(p.is_status());
  EXPECT_EQ(p.id, 1);
  EXPECT_TRUE(p.error.ok());
  PingReply reply;
  ASSERT_TRUE(parse_ping_reply(p, reply));
  EXPECT_EQ(reply.model_number, 0x0406);
  EXPECT_EQ(reply.firmware, 0x26);
}

TEST_F(Vectors, BroadcastPingAndAReplyFromId2) {
  const char* ping = "FF FF FD 00 FE 03 00 01 31 42";
  EXPECT_EQ(wire(encode_ping(kBroadcastId, out())), ping);
  EXPECT_EQ(decode(ping).id, kBroadcastId);

  const char* reply = "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D";
  const std::uint8_t params[] = {0x06, 0x04, 0x26};
  EXPECT_EQ(wire(encode_status(2, ErrorByte{}, params, out())), reply);
  const Packet p = decode(reply);
  EXPECT_EQ(p.id, 2);
  PingReply r;
  ASSERT_TRUE(parse_ping_reply(p, r));
  EXPECT_EQ(r.model_number, 1030);
}

TEST_F(Vectors, ReadPresentPositionAndItsReply) {
  const char* read = "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15";
  EXPECT_EQ(wire(encode_read(1, 132, 4, out())), read);
  ReadParams rp;
  ASSERT_TRUE(parse_read(decode(read), rp));
  EXPECT_EQ(rp.address, 132);
  EXPECT_EQ(rp.length, 4);

  expect_value_status("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0", 1, 166);
}

TEST_F(Vectors, WriteGoalPositionAndThePlainOkStatus) {
  const char* write = "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89";
  std::uint8_t value[4];
  put_u32(value, 512);
  EXPECT_EQ(wire(encode_write(1, 116, value, out())), write);
  WriteParams wp;
  const Packet p = decode(write);
  ASSERT_TRUE(parse_write(p, wp));
  EXPECT_EQ(p.instruction_code(), Instruction::kWrite);
  EXPECT_EQ(wp.address, 116);
  ASSERT_EQ(wp.data.size(), 4u);
  EXPECT_EQ(get_u32(wp.data.data()), 512u);

  const char* ok = "FF FF FD 00 01 04 00 55 00 A1 0C";
  EXPECT_EQ(wire(encode_status(1, ErrorByte{}, {}, out())), ok);
  const Packet s = decode(ok);
  EXPECT_TRUE(s.is_status());
  EXPECT_TRUE(s.error.ok());
  EXPECT_EQ(s.param_count, 0);
}

TEST_F(Vectors, RegWriteAndAction) {
  const char* reg = "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E";
  std::uint8_t value[4];
  put_u32(value, 200);
  EXPECT_EQ(wire(encode_reg_write(1, 104, value, out())), reg);
  const Packet p = decode(reg);
  EXPECT_EQ(p.instruction_code(), Instruction::kRegWrite);
  WriteParams wp;
  ASSERT_TRUE(parse_write(p, wp));
  EXPECT_EQ(wp.address, 104);
  EXPECT_EQ(get_u32(wp.data.data()), 200u);

  const char* action = "FF FF FD 00 01 03 00 05 02 CE";
  EXPECT_EQ(wire(encode_action(1, out())), action);
  EXPECT_EQ(decode(action).instruction_code(), Instruction::kAction);
}

TEST_F(Vectors, FactoryResetIsBuiltOnlyWhenAllowed) {
  EXPECT_EQ(encode_factory_reset(1, ResetScope::kKeepId, FactoryReset::kRefused, out()).error,
            EncodeError::kRefused);
  const char* v = "FF FF FD 00 01 04 00 06 01 A1 E6";
  EXPECT_EQ(wire(encode_factory_reset(1, ResetScope::kKeepId, FactoryReset::kAllowed, out())), v);
  const Packet p = decode(v);
  EXPECT_EQ(p.instruction_code(), Instruction::kFactoryReset);
  ASSERT_EQ(p.param_count, 1);
  EXPECT_EQ(p.params()[0], 0x01);
  EXPECT_EQ(
      encode_factory_reset(kBroadcastId, ResetScope::kEverything, FactoryReset::kAllowed, out())
          .error,
      EncodeError::kInvalidId);
}

TEST_F(Vectors, Reboot) {
  const char* v = "FF FF FD 00 01 03 00 08 2F 4E";
  EXPECT_EQ(wire(encode_reboot(1, out())), v);
  EXPECT_EQ(decode(v).instruction_code(), Instruction::kReboot);
}

TEST_F(Vectors, SyncReadOfTwoServosAndTheSecondReply) {
  const char* v = "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA";
  const std::uint8_t ids[] = {1, 2};
  EXPECT_EQ(wire(encode_sync_read(132, 4, ids, out())), v);
  SyncReadParams sp;
  const Packet decoded = decode(v);
  ASSERT_TRUE(parse_sync_read(decoded, sp));
  EXPECT_EQ(sp.address, 132);
  EXPECT_EQ(sp.length, 4);
  EXPECT_EQ(to_hex(sp.ids), "01 02");

  expect_value_status("FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE", 2, 2079);
}

TEST_F(Vectors, SyncWriteOfTwoGoals) {
  const char* v = "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87";
  const std::uint8_t ids[] = {1, 2};
  std::uint8_t data[8];
  put_u32(data, 150);
  put_u32(data + 4, 170);
  EXPECT_EQ(wire(encode_sync_write(116, 4, ids, data, out())), v);
  SyncWriteParams sw;
  const Packet decoded = decode(v);
  ASSERT_TRUE(parse_sync_write(decoded, sw));
  EXPECT_EQ(sw.address, 116);
  EXPECT_EQ(sw.length, 4);
  ASSERT_EQ(sw.count(), 2u);
  EXPECT_EQ(sw.id(0), 1);
  EXPECT_EQ(get_u32(sw.data(0).data()), 150u);
  EXPECT_EQ(get_u32(sw.find(2).data()), 170u);
  EXPECT_TRUE(sw.find(3).empty());
}

TEST_F(Vectors, FastSyncReadOfThreeServos) {
  const char* v = "FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2";
  const std::uint8_t ids[] = {3, 7, 4};
  EXPECT_EQ(wire(encode_fast_sync_read(132, 4, ids, out())), v);
  const Packet p = decode(v);
  EXPECT_EQ(p.instruction_code(), Instruction::kFastSyncRead);
  SyncReadParams sp;
  ASSERT_TRUE(parse_sync_read(p, sp));
  EXPECT_EQ(to_hex(sp.ids), "03 07 04");
}

TEST_F(Vectors, StuffingOfAHeaderPatternInTheData) {
  const char* v = "FF FF FD 00 01 0A 00 03 74 00 FF FF FD FD 00 21 E7";
  const std::uint8_t data[] = {0xFF, 0xFF, 0xFD, 0x00};
  EXPECT_EQ(wire(encode_write(1, 116, data, out())), v);
  WriteParams wp;
  const Packet decoded = decode(v);
  ASSERT_TRUE(parse_write(decoded, wp));
  EXPECT_EQ(to_hex(wp.data), "FF FF FD 00");
}

TEST_F(Vectors, ClearCarriesTheMultiTurnKey) {
  const Encoded e = encode_clear(1, out());
  ASSERT_TRUE(e.ok());
  Packet p;
  ASSERT_EQ(decode_packet(std::span(buf_).first(e.size), p), DecodeStatus::kOk);
  EXPECT_EQ(p.instruction_code(), Instruction::kClear);
  EXPECT_EQ(to_hex(p.params()), "01 44 58 4C 22");
}

TEST(ErrorByteTest, SplitsAlertAndErrorNumber) {
  const ErrorByte e{0x87};
  EXPECT_TRUE(e.alert());
  EXPECT_EQ(e.error(), ServoError::kAccess);
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(ErrorByte::make(ServoError::kDataRange, true).raw, 0x84);
  const ErrorByte alert_only{0x80};
  EXPECT_TRUE(alert_only.ok());
  EXPECT_TRUE(alert_only.alert());
  EXPECT_EQ(to_string(ServoError::kCrc), "CRC error");
}

TEST_F(Vectors, StatusWithErrorAndAlertDecodes) {
  const Encoded e = encode_status(4, ErrorByte::make(ServoError::kAccess, true), {}, out());
  ASSERT_TRUE(e.ok());
  Packet p;
  ASSERT_EQ(decode_packet(std::span(buf_).first(e.size), p), DecodeStatus::kOk);
  EXPECT_EQ(p.id, 4);
  EXPECT_TRUE(p.error.alert());
  EXPECT_EQ(p.error.error(), ServoError::kAccess);
}

TEST_F(Vectors, FastSyncReplyRoundTripsWithRunningCrcs) {
  const std::uint8_t d3[] = {0xA6, 0, 0, 0};
  const std::uint8_t d7[] = {0x1F, 0x08, 0, 0};
  const std::uint8_t d4[] = {0xFF, 0xFF, 0xFD, 0};  // not stuffed in fast replies
  const FastStatusPart parts[] = {{3, ErrorByte{}, d3},
                                  {7, ErrorByte::make(ServoError::kDataRange), d7},
                                  {4, ErrorByte{0x80}, d4}};
  const Encoded e = encode_fast_sync_status(parts, out());
  ASSERT_TRUE(e.ok());
  // 7 prefix + 55 + 3 x (ERR ID 4 data) + 2 x 2 intermediate CRC + final CRC
  EXPECT_EQ(e.size, 7u + 1 + 3 * 6 + 4 + 2);
  const auto frame = std::span<const std::uint8_t>(buf_.data(), e.size);
  // The first intermediate CRC is the CRC of everything up to ID 3's data.
  const std::size_t first_crc_at = kPrefixBytes + 1 + 6;
  EXPECT_EQ(get_u16(&frame[first_crc_at]), crc16(frame.first(first_crc_at)));

  Packet p;
  ASSERT_EQ(decode_packet(frame, p), DecodeStatus::kOk);
  EXPECT_EQ(p.id, kBroadcastId);
  FastStatusReader reader(p, 4);
  ASSERT_EQ(reader.count(), 3u);
  EXPECT_EQ(reader.part(0).id, 3);
  EXPECT_EQ(get_u32(reader.part(0).data.data()), 166u);
  EXPECT_EQ(reader.part(1).id, 7);
  EXPECT_EQ(reader.part(1).error.error(), ServoError::kDataRange);
  EXPECT_EQ(reader.part(2).id, 4);
  EXPECT_TRUE(reader.part(2).error.alert());
  EXPECT_EQ(to_hex(reader.part(2).data), "FF FF FD 00");
  EXPECT_EQ(FastStatusReader(p, 5).count(), 0u);
}

// Fast bulk read: each part is as long as its own servo's request.
TEST_F(Vectors, FastBulkReplyCarriesEachPartsOwnLength) {
  const std::uint8_t d1[] = {0xA6, 0, 0, 0};
  const std::uint8_t d2[] = {0x2A};
  const std::uint8_t d5[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const FastStatusPart parts[] = {{1, ErrorByte{}, d1}, {2, ErrorByte{}, d2}, {5, ErrorByte{}, d5}};
  const Encoded e = encode_fast_sync_status(parts, out());
  ASSERT_TRUE(e.ok());
  // 7 prefix + 55 + (ERR ID 4 data CRC) + (ERR ID 1 data CRC) + (ERR ID 10 data) + CRC
  EXPECT_EQ(e.size, 7u + 1 + 8 + 5 + 12 + 2);
  const auto frame = std::span<const std::uint8_t>(buf_.data(), e.size);
  const std::size_t second_crc_at = kPrefixBytes + 1 + 8 + 3;
  EXPECT_EQ(frame[second_crc_at - 2], 2);     // ID 2
  EXPECT_EQ(frame[second_crc_at - 1], 0x2A);  // its one byte
  EXPECT_EQ(get_u16(&frame[second_crc_at]), crc16(frame.first(second_crc_at)));
  Packet p;
  EXPECT_EQ(decode_packet(frame, p), DecodeStatus::kOk);
  const FastStatusPart empty[] = {{1, ErrorByte{}, d1}, {2, ErrorByte{}, {}}};
  EXPECT_EQ(encode_fast_sync_status(empty, out()).error, EncodeError::kInvalidArgument);
}

TEST_F(Vectors, BulkReadAndBulkWriteRoundTrip) {
  const BulkReadItem reads[] = {{1, 132, 4}, {7, 126, 10}};
  Encoded e = encode_bulk_read(reads, out());
  ASSERT_TRUE(e.ok());
  Packet p;
  ASSERT_EQ(decode_packet(std::span(buf_).first(e.size), p), DecodeStatus::kOk);
  BulkReadParams br;
  ASSERT_TRUE(parse_bulk_read(p, br));
  ASSERT_EQ(br.count(), 2u);
  EXPECT_EQ(br.item(1).id, 7);
  EXPECT_EQ(br.item(1).address, 126);
  EXPECT_EQ(br.item(1).length, 10);

  const std::uint8_t goal[] = {0x00, 0x08, 0, 0};
  const std::uint8_t led[] = {1};
  const BulkWriteItem writes[] = {{2, 116, goal}, {5, 65, led}};
  e = encode_bulk_write(writes, out());
  ASSERT_TRUE(e.ok());
  ASSERT_EQ(decode_packet(std::span(buf_).first(e.size), p), DecodeStatus::kOk);
  BulkWriteReader reader(p.params());
  BulkWriteItem item;
  ASSERT_TRUE(reader.next(item));
  EXPECT_EQ(item.id, 2);
  EXPECT_EQ(item.address, 116);
  EXPECT_EQ(get_u32(item.data.data()), 2048u);
  ASSERT_TRUE(reader.next(item));
  EXPECT_EQ(item.id, 5);
  EXPECT_EQ(to_hex(item.data), "01");
  EXPECT_FALSE(reader.next(item));
  EXPECT_FALSE(reader.malformed());
}

TEST_F(Vectors, BuildersRejectBadArguments) {
  const std::uint8_t dup[] = {1, 1};
  const std::uint8_t bad[] = {253};
  EXPECT_EQ(encode_sync_read(132, 4, dup, out()).error, EncodeError::kInvalidId);
  EXPECT_EQ(encode_sync_read(132, 4, bad, out()).error, EncodeError::kInvalidId);
  EXPECT_EQ(encode_sync_read(132, 4, {}, out()).error, EncodeError::kInvalidArgument);
  EXPECT_EQ(encode_read(kBroadcastId, 132, 4, out()).error, EncodeError::kInvalidId);
  const std::uint8_t ids[] = {1, 2};
  const std::uint8_t short_data[7] = {};
  EXPECT_EQ(encode_sync_write(116, 4, ids, short_data, out()).error, EncodeError::kInvalidArgument);
  std::array<std::uint8_t, 9> tiny{};
  EXPECT_EQ(encode_ping(1, tiny).error, EncodeError::kBufferTooSmall);
  std::array<std::uint8_t, 10> exact{};
  EXPECT_TRUE(encode_ping(1, exact).ok());
  std::vector<std::uint8_t> huge(kMaxFrameBytes, 0);
  std::vector<std::uint8_t> big_out(2 * kMaxFrameBytes);
  EXPECT_EQ(encode_write(1, 0, huge, big_out).error, EncodeError::kTooLarge);
}

TEST(Decode, RejectsEachKindOfBrokenFrame) {
  Packet p;
  EXPECT_EQ(decode_packet(hex("FF FF FD 00 01 03 00 01 19"), p), DecodeStatus::kIncomplete);
  EXPECT_EQ(decode_packet(hex("FF FF FD 00 01 03 00 01 19 4F"), p), DecodeStatus::kBadCrc);
  EXPECT_EQ(decode_packet(hex("FF FE FD 00 01 03 00 01 19 4E"), p), DecodeStatus::kBadHeader);
  EXPECT_EQ(decode_packet(hex("FF FF FD 00 FF 03 00 01 19 4E"), p), DecodeStatus::kBadId);
  EXPECT_EQ(decode_packet(hex("FF FF FD 00 01 02 00 01 19"), p), DecodeStatus::kBadLength);
  EXPECT_EQ(decode_packet(hex("FF FF FD 00 01 03 00 55 00 00"), p), DecodeStatus::kBadLength);
  EXPECT_EQ(decode_packet(hex("FF FF FD 00 01 FF 7F 01"), p), DecodeStatus::kBadLength);
}

// Random instruction frames: encode, decode, compare; the stuffed region never holds FF FF FD
// followed by anything but FD.
TEST(Property, RandomWritesRoundTripThroughStuffing) {
  std::mt19937_64 rng(armlab::testing::property_seed());
  const auto count = armlab::testing::property_count(2000);
  std::array<std::uint8_t, kMaxFrameBytes> buf{};
  std::uniform_int_distribution<int> size_dist(1, 40);
  std::uniform_int_distribution<int> byte_dist(0, 5);
  const std::uint8_t alphabet[] = {0xFF, 0xFF, 0xFD, 0xFD, 0x00, 0x42};
  for (std::uint64_t n = 0; n < count; ++n) {
    std::vector<std::uint8_t> data(static_cast<std::size_t>(size_dist(rng)));
    for (auto& b : data) b = alphabet[byte_dist(rng)];
    const auto id = static_cast<std::uint8_t>(rng() % 253);
    const Encoded e = encode_write(id, 116, data, buf);
    ASSERT_TRUE(e.ok());
    const auto frame = std::span<const std::uint8_t>(buf.data(), e.size);
    for (std::size_t i = kPrefixBytes + 2; i + 1 < e.size - 2; ++i) {
      if (frame[i - 2] == 0xFF && frame[i - 1] == 0xFF && frame[i] == 0xFD) {
        ASSERT_EQ(frame[i + 1], 0xFD) << to_hex(frame);
      }
    }
    Packet p;
    ASSERT_EQ(decode_packet(frame, p), DecodeStatus::kOk) << to_hex(frame);
    WriteParams wp;
    ASSERT_TRUE(parse_write(p, wp));
    ASSERT_EQ(to_hex(wp.data), to_hex(data)) << "seed " << armlab::testing::property_seed();
    std::array<std::uint8_t, 128> stuffed{};
    std::array<std::uint8_t, 128> back{};
    const std::size_t s = stuff(data, stuffed);
    ASSERT_GT(s, 0u);
    const std::size_t u = unstuff(std::span(stuffed).first(s), back);
    ASSERT_EQ(to_hex(std::span(back).first(u)), to_hex(data));
  }
}

}  // namespace
}  // namespace armlab::dynamixel
