#pragma once
// Test helper for bus tests: the device end of a MemoryLink that hands every instruction packet
// to a script, which answers with whatever bytes the test wants (good replies, corrupt ones,
// none). It models no servo; arm-level tests use the emulator (module servo_emulator).

#include <functional>
#include <vector>

#include "armlab/dynamixel/codec.hpp"
#include "armlab/dynamixel/memory_transport.hpp"
#include "armlab/dynamixel/parser.hpp"

namespace armlab::dynamixel::testing {

class ScriptedPeer final : public MemoryListener {
 public:
  using Script = std::function<std::vector<std::uint8_t>(const Packet&)>;

  explicit ScriptedPeer(MemoryEndpoint& device) : device_(device) { device.set_listener(this); }
  ~ScriptedPeer() override { device_.set_listener(nullptr); }

  void on_receive(MemoryEndpoint& endpoint) override {
    std::uint8_t buf[256];
    for (;;) {
      const ReadResult r = endpoint.read(buf, TimePoint{0});
      if (r.size == 0) break;
      parser_.feed({buf, r.size});
    }
    Packet p;
    for (;;) {
      const ParseEvent e = parser_.next(p);
      if (e == ParseEvent::kNeedMore) break;
      if (e != ParseEvent::kPacket) continue;
      received.push_back(p.instruction);
      if (!script) continue;
      const std::vector<std::uint8_t> reply = script(p);
      if (!reply.empty()) (void)endpoint.write(reply);
    }
  }

  Script script;
  std::vector<std::uint8_t> received;  // instruction codes, in order

 private:
  MemoryEndpoint& device_;
  PacketParser parser_;
};

// A status frame as bytes.
inline std::vector<std::uint8_t> status(std::uint8_t id, ErrorByte error,
                                        std::vector<std::uint8_t> params = {}) {
  std::vector<std::uint8_t> out(kMaxFrameBytes);
  const Encoded e = encode_status(id, error, params, out);
  out.resize(e.size);
  return out;
}

inline std::vector<std::uint8_t> u32_bytes(std::uint32_t v) {
  std::vector<std::uint8_t> b(4);
  put_u32(b.data(), v);
  return b;
}

}  // namespace armlab::dynamixel::testing
