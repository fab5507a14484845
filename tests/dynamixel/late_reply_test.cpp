// A reply that comes after its request timed out must not be taken for the reply to the next
// request (Protocol 2.0 has no sequence number). On the in-memory link the peer decides exactly
// when the late reply shows up; on a pty a device thread sends it late for real.

#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <thread>

#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "pty_fixture.hpp"
#include "scripted_peer.hpp"

namespace armlab::dynamixel {
namespace {

using namespace std::chrono_literals;
using testing::Pty;
using testing::ScriptedPeer;
using testing::status;

// What a servo holds at `address`: distinct per register and servo, so a reply names its request.
std::uint32_t register_value(std::uint8_t id, std::uint16_t address) {
  return 1000u * address + id;
}

// A reply to a read of `length` bytes at `address`: the register's value, padded with 0xEE.
std::vector<std::uint8_t> block(std::uint8_t id, std::uint16_t address, std::uint16_t length) {
  std::array<std::uint8_t, 4> value{};
  put_u32(value.data(), register_value(id, address));
  std::vector<std::uint8_t> data(length, 0xEE);
  std::copy_n(value.begin(), std::min<std::size_t>(length, value.size()), data.begin());
  return data;
}

std::vector<std::uint8_t> cat(std::vector<std::uint8_t> a, const std::vector<std::uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Servos that answer reads (plain and sync) from register_value(). Requests whose number is in
// `silent_requests` go unanswered, and whatever is in `late` is sent just before the next answer.
class LateReplyTest : public ::testing::Test {
 protected:
  LateReplyTest() {
    peer_.script = [this](const Packet& p) {
      const int n = ++requests_;
      std::vector<std::uint8_t> out;
      ReadParams rp;
      SyncReadParams sp;
      if (parse_read(p, rp)) {
        lengths_.push_back(rp.length);
        if (p.id != silent_id_) out = status(p.id, ErrorByte{}, block(p.id, rp.address, rp.length));
      } else if (parse_sync_read(p, sp)) {
        lengths_.push_back(sp.length);
        for (std::uint8_t id : sp.ids) {
          if (id != silent_id_)
            out = cat(out, status(id, ErrorByte{}, block(id, sp.address, sp.length)));
        }
      }
      if (n == silent_request_) return std::vector<std::uint8_t>{};
      out = cat(late_, out);
      late_.clear();
      return out;
    };
  }

  // Reads 4 bytes at `address` from `id` unanswered; the answer is queued in late_, to come just
  // ahead of the next answer.
  void time_out(std::uint8_t id, std::uint16_t address) {
    silent_request_ = requests_ + 1;
    std::int64_t value = -1;
    ASSERT_EQ(bus_.read_value(id, address, 4, value).error, BusError::kTimeout);
    EXPECT_EQ(value, -1);
    late_ = status(id, ErrorByte{}, block(id, address, 4));
  }

  VirtualClock clock_;
  MemoryLink link_{clock_, 1'000'000};
  ScriptedPeer peer_{link_.device};
  Bus bus_{link_.host};
  int requests_ = 0;
  int silent_request_ = 0;      // this request (1-based) gets no answer at all
  std::uint8_t silent_id_ = 0;  // this servo never answers
  std::vector<std::uint8_t> late_;
  std::vector<std::uint16_t> lengths_;  // the read length of every request, as sent
};

TEST_F(LateReplyTest, CleanTransactionsNeitherDrainNorWiden) {
  std::int64_t value = 0;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  }
  EXPECT_EQ(value, register_value(1, reg::kPresentPosition));
  EXPECT_EQ(lengths_, (std::vector<std::uint16_t>{4, 4, 4}));
  EXPECT_EQ(bus_.stats().drains, 0u);
  EXPECT_EQ(bus_.stats().widened_reads, 0u);
  EXPECT_EQ(bus_.stats().stale_replies, 0u);
  EXPECT_EQ(bus_.stats().stale_bytes, 0u);
}

TEST_F(LateReplyTest, AReadAfterATimeoutIsSentLongerSoTheLateReplyCannotPassForIt) {
  // The answer to the first read turns up just ahead of the answer to the second: same servo,
  // same size as the first read asked for.
  time_out(1, reg::kPresentPosition);
  std::int64_t value = -1;
  const BusResult r = bus_.read_value(1, reg::kVelocityLimit, 4, value);
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_EQ(value, register_value(1, reg::kVelocityLimit));
  ASSERT_EQ(lengths_.size(), 2u);
  EXPECT_EQ(lengths_[1], 5u);
  EXPECT_EQ(bus_.stats().widened_reads, 1u);
  EXPECT_EQ(bus_.stats().stale_replies, 1u);
  EXPECT_EQ(bus_.stats().wrong_id, 0u);
  // The late reply settled the debt: the next read goes out at its own length again.
  ASSERT_TRUE(bus_.read_value(1, reg::kMaxPositionLimit, 4, value).ok());
  EXPECT_EQ(value, register_value(1, reg::kMaxPositionLimit));
  EXPECT_EQ(lengths_[2], 4u);
}

TEST_F(LateReplyTest, ALateReplyOfAnotherSizeIsDroppedAndTheWaitGoesOn) {
  time_out(1, reg::kPresentPosition);
  std::int64_t value = -1;
  const BusResult r = bus_.read_value(1, reg::kModelNumber, 2, value);
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_EQ(value, register_value(1, reg::kModelNumber) & 0xFFFF);
  EXPECT_EQ(lengths_[1], 2u);  // 2 bytes are not owed: no need to widen
  EXPECT_EQ(bus_.stats().stale_replies, 1u);
  EXPECT_EQ(bus_.stats().bad_replies, 0u);
}

TEST_F(LateReplyTest, ALateReplyFromAnotherServoIsCountedStaleNotStray) {
  time_out(3, reg::kPresentPosition);
  std::int64_t value = -1;
  ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(value, register_value(1, reg::kPresentPosition));
  EXPECT_EQ(bus_.stats().stale_replies, 1u);
  EXPECT_EQ(bus_.stats().wrong_id, 0u);
}

TEST_F(LateReplyTest, ALateReplyAlreadyWaitingIsDrainedAndCounted) {
  time_out(1, reg::kPresentPosition);
  // It arrives between the two requests.
  const std::vector<std::uint8_t> frame = std::move(late_);
  late_.clear();
  ASSERT_EQ(link_.device.write(frame), TransportStatus::kOk);
  std::int64_t value = -1;
  ASSERT_TRUE(bus_.read_value(1, reg::kVelocityLimit, 4, value).ok());
  EXPECT_EQ(value, register_value(1, reg::kVelocityLimit));
  EXPECT_EQ(bus_.stats().drains, 1u);
  EXPECT_EQ(bus_.stats().stale_bytes, frame.size());
  EXPECT_EQ(bus_.stats().stale_replies, 1u);
  EXPECT_EQ(lengths_[1], 4u);  // the drain settled it before the request was made
}

TEST_F(LateReplyTest, ASyncReadAfterATimeoutKeepsTheLateReplyOutOfTheServosBlock) {
  const std::uint8_t ids[] = {1, 2, 4};
  std::array<std::uint8_t, 12> data{};
  std::array<BusResult, 3> results{};
  silent_id_ = 2;
  SyncResult s = bus_.sync_read(reg::kPresentPosition, 4, ids, data, results);
  ASSERT_EQ(s.failed, 1);
  EXPECT_EQ(results[1].error, BusError::kTimeout);
  // Servo 2's answer to the first sync read comes first in the next one.
  silent_id_ = 0;
  late_ = status(2, ErrorByte{}, block(2, reg::kPresentPosition, 4));
  s = bus_.sync_read(reg::kPresentVelocity, 4, ids, data, results);
  ASSERT_TRUE(s.ok()) << to_string(s.error);
  EXPECT_EQ(get_u32(&data[0]), register_value(1, reg::kPresentVelocity));
  EXPECT_EQ(get_u32(&data[4]), register_value(2, reg::kPresentVelocity));
  EXPECT_EQ(get_u32(&data[8]), register_value(4, reg::kPresentVelocity));
  EXPECT_EQ(lengths_[1], 5u);
  EXPECT_EQ(bus_.stats().stale_replies, 1u);
}

TEST_F(LateReplyTest, AReplyThatNeverCameIsForgottenAfterTheHorizon) {
  time_out(1, reg::kPresentPosition);
  late_.clear();  // it never comes
  std::int64_t value = -1;
  ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(value, register_value(1, reg::kPresentPosition));
  EXPECT_EQ(lengths_[1], 5u);  // the first answer may still come
  clock_.advance(bus_.options().late_reply_horizon);
  ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(lengths_[2], 4u);
  EXPECT_EQ(bus_.stats().stale_replies, 0u);
}

TEST_F(LateReplyTest, EveryOwedLengthStillGetsADistinctReply) {
  // Eight reads in a row go unanswered, each at the next free length; the ninth cannot avoid
  // every owed size and takes the one given up on soonest, never one owed later.
  silent_id_ = 1;
  std::int64_t value = -1;
  for (int i = 0; i < 8; ++i) {
    clock_.advance(1ms);
    ASSERT_EQ(bus_.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kTimeout);
  }
  EXPECT_EQ(lengths_, (std::vector<std::uint16_t>{4, 5, 6, 7, 8, 9, 10, 11}));
  silent_id_ = 0;
  ASSERT_TRUE(bus_.read_value(1, reg::kPresentPosition, 4, value).ok());
  EXPECT_EQ(lengths_[8], 4u);
  EXPECT_EQ(value, register_value(1, reg::kPresentPosition));
}

// The chained reply of a fast sync read of `length` bytes at `address` from `ids`.
std::vector<std::uint8_t> chained(std::span<const std::uint8_t> ids, std::uint16_t address,
                                  std::uint16_t length) {
  std::vector<std::vector<std::uint8_t>> blocks;
  for (std::uint8_t id : ids) blocks.push_back(block(id, address, length));
  std::vector<FastStatusPart> parts;
  for (std::size_t i = 0; i < ids.size(); ++i) parts.push_back({ids[i], ErrorByte{}, blocks[i]});
  std::vector<std::uint8_t> out(kMaxFrameBytes);
  out.resize(encode_fast_sync_status(parts, out).size);
  return out;
}

TEST(LateFastSyncReply, IsDroppedAndTheNextReadWidened) {
  VirtualClock clock;
  MemoryLink link(clock, 1'000'000);
  ScriptedPeer peer(link.device);
  std::vector<std::uint16_t> lengths;
  const std::uint8_t ids[] = {3, 7};
  peer.script = [&](const Packet& p) {
    SyncReadParams sp;
    if (!parse_sync_read(p, sp)) return std::vector<std::uint8_t>{};
    lengths.push_back(sp.length);
    if (lengths.size() == 1) return std::vector<std::uint8_t>{};
    // The first request's answer, then the second's.
    return cat(chained(ids, reg::kPresentPosition, 4), chained(sp.ids, sp.address, sp.length));
  };
  Bus bus(link.host);
  std::array<std::uint8_t, 8> data{};
  std::array<BusResult, 2> results{};
  ASSERT_EQ(bus.fast_sync_read(reg::kPresentPosition, 4, ids, data, results).error,
            BusError::kTimeout);
  const SyncResult s = bus.fast_sync_read(reg::kMaxPositionLimit, 4, ids, data, results);
  ASSERT_TRUE(s.ok()) << to_string(s.error);
  EXPECT_EQ(get_u32(&data[0]), register_value(3, reg::kMaxPositionLimit));
  EXPECT_EQ(get_u32(&data[4]), register_value(7, reg::kMaxPositionLimit));
  EXPECT_EQ(lengths, (std::vector<std::uint16_t>{4, 5}));
  EXPECT_EQ(bus.stats().stale_replies, 1u);
}

// A device on a pty master that leaves the first read unanswered and sends that answer late.
class LatePty : public Pty {
 protected:
  void TearDown() override {
    stop_ = true;
    if (device_.joinable()) device_.join();
    Pty::TearDown();
  }
  // Answers every read but the first; that answer goes out once `release_` is set.
  void start_device() {
    device_ = std::thread([this] {
      PacketParser parser;
      Packet p;
      std::uint8_t buf[256];
      std::vector<std::uint8_t> held;
      int reads = 0;
      while (!stop_) {
        if (!held.empty() && release_) {
          (void)::write(master_, held.data(), held.size());
          held.clear();
        }
        pollfd pfd{master_, POLLIN, 0};
        if (poll(&pfd, 1, 1) <= 0) continue;
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n <= 0) break;
        (void)parser.feed({buf, static_cast<std::size_t>(n)});
        for (ParseEvent e = parser.next(p); e != ParseEvent::kNeedMore; e = parser.next(p)) {
          ReadParams rp;
          if (e != ParseEvent::kPacket || !parse_read(p, rp)) continue;
          const auto reply = status(p.id, ErrorByte{}, block(p.id, rp.address, rp.length));
          if (++reads == 1) {
            held = reply;
            continue;
          }
          if (!held.empty()) {  // not released yet: it goes out just ahead of this answer
            (void)::write(master_, held.data(), held.size());
            held.clear();
          }
          (void)::write(master_, reply.data(), reply.size());
        }
      }
    });
  }
  SerialOptions late_options() {
    SerialOptions o = options();
    o.margin = 20ms;
    return o;
  }

  std::thread device_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> release_{false};
};

TEST_F(LatePty, TheLateAnswerArrivingBeforeTheNextRequestIsDrained) {
  start_device();
  SerialTransport port(path_, late_options(), clock_);
  BusOptions bo;
  bo.drain_quiet = 200ms;  // long enough for the device thread on a loaded host
  bo.drain_limit = 400ms;
  Bus bus(port, bo);
  std::int64_t value = -1;
  ASSERT_EQ(bus.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kTimeout);
  release_ = true;
  const BusResult r = bus.read_value(1, reg::kVelocityLimit, 4, value);
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_EQ(value, register_value(1, reg::kVelocityLimit));
  EXPECT_EQ(bus.stats().drains, 1u);
  EXPECT_EQ(bus.stats().stale_bytes, 15u);  // the 4-byte status frame
  EXPECT_EQ(bus.stats().stale_replies, 1u);
}

TEST_F(LatePty, TheLateAnswerArrivingAfterTheNextRequestIsToldApartBySize) {
  start_device();
  SerialTransport port(path_, late_options(), clock_);
  Bus bus(port);
  std::int64_t value = -1;
  ASSERT_EQ(bus.read_value(1, reg::kPresentPosition, 4, value).error, BusError::kTimeout);
  const BusResult r = bus.read_value(1, reg::kVelocityLimit, 4, value);
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_EQ(value, register_value(1, reg::kVelocityLimit));
  EXPECT_EQ(bus.stats().widened_reads, 1u);
  EXPECT_EQ(bus.stats().stale_replies, 1u);
}

}  // namespace
}  // namespace armlab::dynamixel
