#pragma once
// Serves an emulated servo bus on the device end of a dynamixel::MemoryLink, for lockstep runs:
// the host's write() is answered inside the call (every reply of the transaction is delivered
// before it returns, as if the host had waited out the wire time the bus models; ServoBus::
// last_transaction() says how long), and step(dt) advances the servos and delivers replies a
// fault delayed. The line
// rate is the host end's baud(), so a servo at another baud rate stays silent as on a real bus.
//
// Realtime-safe after construction. Not thread-safe: lockstep runs use one thread.

#include <array>

#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/servo_emulator/servo_bus.hpp"

namespace armlab::sim {

class MemoryServoLink final : public dynamixel::MemoryListener {
 public:
  // Listens on `device` (the device end of the link) until destroyed; both must outlive it.
  MemoryServoLink(ServoBus& bus, dynamixel::MemoryEndpoint& device);
  ~MemoryServoLink() override;
  MemoryServoLink(const MemoryServoLink&) = delete;
  MemoryServoLink& operator=(const MemoryServoLink&) = delete;

  void on_receive(dynamixel::MemoryEndpoint& endpoint) override;
  // Advances the bus by dt seconds, then sends whatever became due on the endpoint's clock.
  void step(double dt_s);

 private:
  void flush(TimePoint now);
  std::uint32_t line_baud() const;

  ServoBus& bus_;
  dynamixel::MemoryEndpoint& device_;
  std::array<std::uint8_t, 4096> buffer_{};
};

}  // namespace armlab::sim
