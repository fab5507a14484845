// The streaming parser on noisy streams: each fault is detected, counted and recovered from
// without losing the good packet after it.

#include "armlab/dynamixel/parser.hpp"

#include <gtest/gtest.h>

#include <random>

#include "hex.hpp"
#include "support/property.hpp"

namespace armlab::dynamixel {
namespace {

using testing::hex;
using testing::to_hex;

const char* const kPing = "FF FF FD 00 01 03 00 01 19 4E";
const char* const kReply166 = "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0";
const char* const kReply2079 = "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE";

std::vector<std::uint8_t> concat(std::initializer_list<std::vector<std::uint8_t>> parts) {
  std::vector<std::uint8_t> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Feeds everything, then drains: the events in order, with each packet's ID.
struct Drained {
  std::vector<ParseEvent> events;
  std::vector<std::uint8_t> ids;
};
Drained drain(PacketParser& parser) {
  Drained d;
  Packet p;
  for (;;) {
    const ParseEvent e = parser.next(p);
    if (e == ParseEvent::kNeedMore) break;
    d.events.push_back(e);
    if (e == ParseEvent::kPacket) d.ids.push_back(p.id);
  }
  return d;
}

TEST(Parser, SkipsGarbageBeforeAHeaderAndCountsIt) {
  PacketParser parser;
  const auto stream = concat({hex("00 13 FF FF 42 FD 00"), hex(kReply166)});
  parser.feed(stream);
  Packet p;
  ASSERT_EQ(parser.next(p), ParseEvent::kPacket);
  EXPECT_EQ(p.id, 1);
  EXPECT_EQ(get_u32(p.params().data()), 166u);
  EXPECT_EQ(parser.stats().garbage_bytes, 7u);
  EXPECT_EQ(parser.next(p), ParseEvent::kNeedMore);
  EXPECT_EQ(parser.buffered(), 0u);
}

TEST(Parser, AssemblesAPacketSplitAcrossManyReads) {
  PacketParser parser;
  const auto bytes = concat({hex(kReply166), hex(kReply2079)});
  Packet p;
  std::vector<std::uint8_t> ids;
  for (std::uint8_t b : bytes) {
    parser.feed({&b, 1});
    while (true) {
      const ParseEvent e = parser.next(p);
      if (e == ParseEvent::kNeedMore) break;
      ASSERT_EQ(e, ParseEvent::kPacket);
      ids.push_back(p.id);
    }
  }
  EXPECT_EQ(to_hex(ids), "01 02");
  EXPECT_EQ(parser.stats().garbage_bytes, 0u);
}

TEST(Parser, AHeaderCutAtTheEndOfAReadIsKept) {
  PacketParser parser;
  const auto bytes = hex(kPing);
  parser.feed(std::span(bytes).first(2));
  Packet p;
  EXPECT_EQ(parser.next(p), ParseEvent::kNeedMore);
  EXPECT_EQ(parser.buffered(), 2u);
  parser.feed(std::span(bytes).subspan(2));
  EXPECT_EQ(parser.next(p), ParseEvent::kPacket);
  EXPECT_EQ(p.instruction_code(), Instruction::kPing);
}

TEST(Parser, ABadCrcIsReportedAndTheNextPacketSurvives) {
  PacketParser parser;
  auto bad = hex(kReply166);
  bad[10] ^= 0x01;
  parser.feed(concat({bad, hex(kReply2079)}));
  const Drained d = drain(parser);
  ASSERT_EQ(d.events.size(), 2u);
  EXPECT_EQ(d.events[0], ParseEvent::kBadCrc);
  EXPECT_EQ(d.events[1], ParseEvent::kPacket);
  EXPECT_EQ(to_hex(d.ids), "02");
  EXPECT_EQ(parser.stats().bad_crc, 1u);
  EXPECT_EQ(parser.stats().packets, 1u);
}

TEST(Parser, ALengthTooLongSwallowsTheNextPacketOnlyUntilItsCrcFails) {
  PacketParser parser;
  auto bad = hex(kReply166);
  bad[5] = 0x20;  // LEN 32: the frame now reaches into the next packet and beyond
  const auto good = hex(kReply2079);
  parser.feed(concat({bad, good}));
  Packet p;
  EXPECT_EQ(parser.next(p), ParseEvent::kNeedMore);  // waiting for 39 bytes
  // More traffic arrives: the false frame completes, fails its CRC, and the parser rescans.
  parser.feed(concat({good, good}));
  const Drained d = drain(parser);
  EXPECT_EQ(d.events.front(), ParseEvent::kBadCrc);
  EXPECT_EQ(to_hex(d.ids), "02 02 02");
}

TEST(Parser, ALengthTooLongIsGivenUpAtTheDeadlineAndTheHiddenPacketFound) {
  PacketParser parser;
  auto bad = hex(kReply166);
  bad[5] = 0x40;
  parser.feed(concat({bad, hex(kReply2079)}));
  Packet p;
  ASSERT_EQ(parser.next(p), ParseEvent::kNeedMore);
  ASSERT_TRUE(parser.drop_partial());
  const Drained d = drain(parser);
  EXPECT_EQ(to_hex(d.ids), "02");
  EXPECT_EQ(parser.stats().dropped_partials, 1u);
}

TEST(Parser, ImpossibleLengthsAndIdsAreRejectedAtOnce) {
  PacketParser parser;
  parser.feed(concat({hex("FF FF FD 00 01 01 00 55"),  // LEN 1
                      hex("FF FF FD 00 01 FF FF 55"),  // LEN 65535
                      hex("FF FF FD 00 01 03 00 55"),  // a status needs LEN >= 4
                      hex("FF FF FD 00 FD 03 00 01"),  // ID 253
                      hex(kPing)}));
  const Drained d = drain(parser);
  ASSERT_EQ(d.events.size(), 5u);
  EXPECT_EQ(d.events[0], ParseEvent::kBadLength);
  EXPECT_EQ(d.events[1], ParseEvent::kBadLength);
  EXPECT_EQ(d.events[2], ParseEvent::kBadLength);
  EXPECT_EQ(d.events[3], ParseEvent::kBadId);
  EXPECT_EQ(d.events[4], ParseEvent::kPacket);
  EXPECT_EQ(parser.stats().bad_length, 3u);
  EXPECT_EQ(parser.stats().bad_id, 1u);
}

TEST(Parser, ParsesInstructionsAndStatusesAlike) {
  PacketParser parser;
  parser.feed(concat({hex("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"), hex(kReply166)}));
  Packet p;
  ASSERT_EQ(parser.next(p), ParseEvent::kPacket);
  EXPECT_EQ(p.instruction_code(), Instruction::kSyncRead);
  ASSERT_EQ(parser.next(p), ParseEvent::kPacket);
  EXPECT_TRUE(p.is_status());
}

TEST(Parser, FeedRefusesWhatDoesNotFitAndCountsIt) {
  PacketParser parser;
  std::vector<std::uint8_t> noise(PacketParser::kCapacity + 10, 0x11);
  EXPECT_EQ(parser.feed(noise), PacketParser::kCapacity);
  EXPECT_EQ(parser.stats().overflow_bytes, 10u);
  Packet p;
  EXPECT_EQ(parser.next(p), ParseEvent::kNeedMore);
  EXPECT_EQ(parser.buffered(), 0u);
  EXPECT_EQ(parser.feed(hex(kPing)), 10u);
  EXPECT_EQ(parser.next(p), ParseEvent::kPacket);
}

// Random streams: good packets, corrupted packets (one byte changed) and noise, fed in random
// slices. Every good packet comes out, in order; no corrupted one is ever accepted.
TEST(Property, EveryGoodPacketSurvivesANoisyStream) {
  const auto seed = armlab::testing::property_seed();
  std::mt19937_64 rng(seed);
  const auto count = armlab::testing::property_count(300);
  std::array<std::uint8_t, kMaxFrameBytes> buf{};
  for (std::uint64_t run = 0; run < count; ++run) {
    std::vector<std::uint8_t> stream;
    std::vector<std::uint32_t> expected;  // the value carried by each good packet
    std::uint32_t next_value = 1;
    const int items = 20;
    for (int i = 0; i < items; ++i) {
      const int kind = static_cast<int>(rng() % 4);
      if (kind == 0) {
        const std::size_t n = rng() % 12;
        for (std::size_t k = 0; k < n; ++k) {
          const std::uint8_t noisy[] = {0xFF, 0xFD, 0x00, 0x55, static_cast<std::uint8_t>(rng())};
          stream.push_back(noisy[rng() % 5]);
        }
        continue;
      }
      std::uint8_t value[4];
      put_u32(value, next_value);
      const auto id = static_cast<std::uint8_t>(1 + rng() % 7);
      const Encoded e = encode_status(id, ErrorByte{}, value, buf);
      ASSERT_TRUE(e.ok());
      std::vector<std::uint8_t> frame(buf.begin(),
                                      buf.begin() + static_cast<std::ptrdiff_t>(e.size));
      if (kind == 1) {
        const std::size_t at = rng() % frame.size();
        frame[at] = static_cast<std::uint8_t>(frame[at] ^ (1 + rng() % 255));
      } else {
        expected.push_back(next_value);
      }
      ++next_value;
      stream.insert(stream.end(), frame.begin(), frame.end());
    }

    PacketParser parser;
    std::vector<std::uint32_t> got;
    Packet p;
    auto take = [&] {
      for (;;) {
        const ParseEvent ev = parser.next(p);
        if (ev == ParseEvent::kNeedMore) return;
        if (ev == ParseEvent::kPacket && p.param_count == 4)
          got.push_back(get_u32(p.params().data()));
      }
    };
    std::size_t pos = 0;
    while (pos < stream.size()) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 16, stream.size() - pos);
      ASSERT_EQ(parser.feed(std::span(stream).subspan(pos, n)), n);
      pos += n;
      take();
    }
    while (parser.drop_partial()) take();
    ASSERT_EQ(got, expected) << "seed " << seed << " run " << run << ": " << to_hex(stream);
  }
}

}  // namespace
}  // namespace armlab::dynamixel
