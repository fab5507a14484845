#include "armlab/dynamixel/memory_transport.hpp"

#include <algorithm>

namespace armlab::dynamixel {

std::string_view to_string(TransportStatus status) {
  switch (status) {
    case TransportStatus::kOk:
      return "ok";
    case TransportStatus::kTimeout:
      return "timeout";
    case TransportStatus::kClosed:
      return "closed";
    case TransportStatus::kIoError:
      return "I/O error";
  }
  return "unknown transport status";
}

void MemoryEndpoint::connect(MemoryEndpoint* peer) {
  if (peer_ == peer) return;
  MemoryEndpoint* old = peer_;
  peer_ = peer;
  if (old != nullptr) old->connect(nullptr);
  if (peer != nullptr) peer->connect(this);
}

TransportStatus MemoryEndpoint::write(std::span<const std::uint8_t> bytes) {
  if (peer_ == nullptr) return TransportStatus::kClosed;
  traffic_.bytes_sent += bytes.size();
  ++traffic_.writes;
  peer_->deliver(bytes);
  return TransportStatus::kOk;
}

void MemoryEndpoint::deliver(std::span<const std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) {
    if (size_ == kCapacity) {
      ++traffic_.bytes_dropped;
      continue;
    }
    ring_[(head_ + size_) % kCapacity] = b;
    ++size_;
  }
  if (listener_ != nullptr && !bytes.empty()) listener_->on_receive(*this);
}

ReadResult MemoryEndpoint::read(std::span<std::uint8_t> out, TimePoint /*deadline*/) {
  if (size_ == 0) {
    return {peer_ == nullptr ? TransportStatus::kClosed : TransportStatus::kTimeout, 0};
  }
  const std::size_t n = std::min(out.size(), size_);
  for (std::size_t i = 0; i < n; ++i) out[i] = ring_[(head_ + i) % kCapacity];
  head_ = (head_ + n) % kCapacity;
  size_ -= n;
  return {TransportStatus::kOk, n};
}

void MemoryEndpoint::discard_input() {
  head_ = 0;
  size_ = 0;
}

}  // namespace armlab::dynamixel
