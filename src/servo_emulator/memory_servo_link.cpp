#include "armlab/servo_emulator/memory_servo_link.hpp"

#include <algorithm>

namespace armlab::sim {

MemoryServoLink::MemoryServoLink(ServoBus& bus, dynamixel::MemoryEndpoint& device)
    : bus_(bus), device_(device) {
  device_.set_listener(this);
}

MemoryServoLink::~MemoryServoLink() {
  device_.set_listener(nullptr);
}

std::uint32_t MemoryServoLink::line_baud() const {
  return device_.peer() != nullptr ? device_.peer()->baud() : device_.baud();
}

void MemoryServoLink::on_receive(dynamixel::MemoryEndpoint& endpoint) {
  const TimePoint now = endpoint.clock().now();
  for (;;) {
    const dynamixel::ReadResult r = endpoint.read(buffer_, now);
    if (r.status != dynamixel::TransportStatus::kOk || r.size == 0) break;
    bus_.receive(std::span(buffer_.data(), r.size), line_baud(), now);
  }
  // The host's read would wait until the transaction's last reply is in: deliver everything due
  // by then, but not what a fault holds back past it.
  flush(std::max(now, bus_.transaction_end()));
}

void MemoryServoLink::step(double dt_s) {
  bus_.step(dt_s);
  flush(device_.clock().now());
}

void MemoryServoLink::flush(TimePoint now) {
  for (;;) {
    const std::size_t n = bus_.transmit(buffer_, now);
    if (n == 0) break;
    if (device_.write(std::span(buffer_.data(), n)) != dynamixel::TransportStatus::kOk) break;
  }
}

}  // namespace armlab::sim
