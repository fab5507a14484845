#include "armlab/dynamixel/parser.hpp"

#include <algorithm>
#include <cstring>

namespace armlab::dynamixel {

std::string_view to_string(ParseEvent event) {
  switch (event) {
    case ParseEvent::kPacket:
      return "packet";
    case ParseEvent::kNeedMore:
      return "need more bytes";
    case ParseEvent::kBadCrc:
      return "bad CRC";
    case ParseEvent::kBadLength:
      return "bad length";
    case ParseEvent::kBadId:
      return "bad ID";
  }
  return "unknown parse event";
}

std::size_t PacketParser::feed(std::span<const std::uint8_t> bytes) {
  if (end_ + bytes.size() > kCapacity && begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  const std::size_t n = std::min(bytes.size(), kCapacity - end_);
  std::copy_n(bytes.begin(), n, buffer_.begin() + static_cast<std::ptrdiff_t>(end_));
  end_ += n;
  stats_.overflow_bytes += bytes.size() - n;
  return n;
}

void PacketParser::skip(std::size_t n, bool garbage) {
  begin_ += n;
  if (garbage) stats_.garbage_bytes += n;
  if (begin_ == end_) begin_ = end_ = 0;
}

ParseEvent PacketParser::next(Packet& out) {
  // Find the first position that starts a header, or a header cut off by the end of the buffer.
  std::size_t p = begin_;
  for (; p < end_; ++p) {
    if (buffer_[p] != kHeader[0]) continue;
    const std::size_t avail = std::min(end_ - p, kHeader.size());
    if (std::equal(buffer_.begin() + static_cast<std::ptrdiff_t>(p),
                   buffer_.begin() + static_cast<std::ptrdiff_t>(p + avail), kHeader.begin())) {
      break;
    }
  }
  skip(p - begin_, true);
  if (buffered() == 0) return ParseEvent::kNeedMore;

  const std::span<const std::uint8_t> view{buffer_.data() + begin_, buffered()};
  const FrameCheck check = check_frame(view);
  switch (check.status) {
    case DecodeStatus::kIncomplete:
      return ParseEvent::kNeedMore;
    case DecodeStatus::kBadId:
      ++stats_.bad_id;
      skip(1, true);
      return ParseEvent::kBadId;
    case DecodeStatus::kBadCrc:
      ++stats_.bad_crc;
      last_bad_crc_id_ = view[4];
      skip(1, true);
      return ParseEvent::kBadCrc;
    case DecodeStatus::kOk:
      if (decode_packet(view, out) == DecodeStatus::kOk) {
        ++stats_.packets;
        skip(check.frame_size, false);
        return ParseEvent::kPacket;
      }
      break;
    case DecodeStatus::kBadLength:
    case DecodeStatus::kBadHeader:
      break;
  }
  ++stats_.bad_length;
  skip(1, true);
  return ParseEvent::kBadLength;
}

bool PacketParser::drop_partial() {
  if (buffered() == 0) return false;
  ++stats_.dropped_partials;
  skip(1, true);
  return true;
}

void PacketParser::clear() {
  skip(buffered(), true);
}

}  // namespace armlab::dynamixel
