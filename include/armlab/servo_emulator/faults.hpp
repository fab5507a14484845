#pragma once
// Faults the emulated servo bus injects, set once per run and seeded, so a failing run replays.
//
//   --faults "drop=1%,corrupt=1%,delay=2%:5ms,hwerror=7:overload@3s,unplug=10s:2s,seed=7"
//
// drop      fraction of status packets never sent
// corrupt   fraction of status packets with one bit flipped in one byte (the host must catch
//           them by CRC); per reply, like drop
// corrupt_byte      fraction of reply bytes with one bit flipped (per byte: a 20-byte reply at
//           1% is corrupted 18% of the time)
// corrupt_requests  fraction of instruction bytes flipped on the way in (servos answer CRC Error)
// delay     fraction of replies held back, and by how long
// hwerror   a servo ID, the hardware error (overload, overheating, voltage, encoder, shock) and
//           when (bus time) it latches
// unplug    when the pty closes, and for how long before it is plugged back (pty server only)
// seed      of the one random generator all of the above draw from
//
// Fractions are "0.01" or "1%". Times take units ("5 ms") or are seconds.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "armlab/core/result.hpp"

namespace armlab::sim {

struct HardwareErrorFault {
  std::uint8_t id = 0;
  std::uint8_t bits = 0;  // Hardware Error Status bits (dynamixel::kHw*)
  double at_s = 0.0;
};

struct UnplugFault {
  double at_s = 0.0;
  double duration_s = 0.0;
};

struct FaultConfig {
  std::uint64_t seed = 1;
  double drop_reply_fraction = 0.0;
  double corrupt_reply_fraction = 0.0;  // per status packet
  double corrupt_byte_fraction = 0.0;   // per status byte
  double corrupt_request_byte_fraction = 0.0;
  double delay_reply_fraction = 0.0;
  double delay_s = 0.0;
  std::optional<HardwareErrorFault> hardware_error;
  std::optional<UnplugFault> unplug;

  bool any() const;
  // A message naming the field and the accepted range, or success.
  Status validate() const;
  // "drop=1%, corrupt=1%, ..." (the syntax parse_faults reads), or "none".
  std::string describe() const;
};

// Parses the --faults syntax above; errors name the item and what is accepted.
Result<FaultConfig> parse_faults(std::string_view text);

}  // namespace armlab::sim
