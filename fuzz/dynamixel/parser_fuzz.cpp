// libFuzzer: random bytes into the streaming parser, fed in slices whose size the first input
// byte picks. Any crash, sanitizer report or broken invariant is a finding:
//   - every packet the parser returns re-encodes and decodes to the same fields;
//   - the parameter readers stay inside the packet;
//   - after giving up partials at the end, nothing is left buffered.

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/parser.hpp"

namespace dx = armlab::dynamixel;

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

void exercise_readers(const dx::Packet& p) {
  dx::ReadParams rp;
  dx::WriteParams wp;
  dx::SyncReadParams sr;
  dx::SyncWriteParams sw;
  dx::BulkReadParams br;
  dx::PingReply ping;
  unsigned sum = 0;
  if (dx::parse_read(p, rp)) sum += rp.length;
  if (dx::parse_write(p, wp)) sum += wp.data.size();
  if (dx::parse_sync_read(p, sr)) sum += sr.ids.size();
  if (dx::parse_sync_write(p, sw)) {
    for (std::size_t i = 0; i < sw.count(); ++i) sum += sw.id(i) + sw.data(i).size();
    sum += sw.find(1).size();
  }
  if (dx::parse_bulk_read(p, br)) {
    for (std::size_t i = 0; i < br.count(); ++i) sum += br.item(i).length;
  }
  dx::BulkWriteReader bw(p.params());
  dx::BulkWriteItem item;
  while (bw.next(item)) sum += item.data.size();
  if (dx::parse_ping_reply(p, ping)) sum += ping.firmware;
  for (std::uint16_t len = 1; len <= 8; ++len) {
    const dx::FastStatusReader fast(p, len);
    for (std::size_t i = 0; i < fast.count(); ++i) sum += fast.part(i).data.size();
  }
  require(sum < (1u << 30));
}

void check_round_trip(const dx::Packet& p) {
  require(p.param_count <= dx::kMaxParamBytes);
  if (p.is_status() && p.id == dx::kBroadcastId) return;  // fast replies are not stuffed
  static std::uint8_t frame[dx::kMaxFrameBytes];
  const dx::Encoded e = p.is_status()
                            ? dx::encode_status(p.id, p.error, p.params(), frame)
                            : dx::encode_instruction(p.id, p.instruction_code(), p.params(), frame);
  if (!e.ok()) {
    // Only a frame that grows past the limit when stuffed properly may fail to re-encode.
    require(e.error == dx::EncodeError::kTooLarge);
    return;
  }
  static dx::Packet again;
  require(dx::decode_packet(std::span<const std::uint8_t>(frame, e.size), again) ==
          dx::DecodeStatus::kOk);
  require(again.id == p.id && again.instruction == p.instruction && again.error == p.error &&
          again.param_count == p.param_count);
  for (std::size_t i = 0; i < p.param_count; ++i)
    require(again.param_storage[i] == p.param_storage[i]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t slice = (data[0] & 0x1F) + 1;
  const std::span<const std::uint8_t> input(data + 1, size - 1);

  static dx::PacketParser parser;
  static dx::Packet packet;
  parser = dx::PacketParser{};
  auto drain = [&] {
    for (;;) {
      const dx::ParseEvent e = parser.next(packet);
      if (e == dx::ParseEvent::kNeedMore) return;
      if (e == dx::ParseEvent::kPacket) {
        check_round_trip(packet);
        exercise_readers(packet);
      }
    }
  };
  for (std::size_t pos = 0; pos < input.size(); pos += slice) {
    const auto part = input.subspan(pos, std::min(slice, input.size() - pos));
    require(parser.feed(part) == part.size());
    drain();
  }
  while (parser.drop_partial()) drain();
  require(parser.buffered() == 0);

  if (dx::decode_packet(input, packet) == dx::DecodeStatus::kOk) check_round_trip(packet);
  return 0;
}
