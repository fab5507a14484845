#pragma once
// The byte pipe under the Dynamixel bus: write bytes, read with a deadline. Implementations: a
// serial port (serial_transport.hpp: a USB adapter or the emulator's pty) and an in-memory link
// for lockstep runs (memory_transport.hpp).
//
// write/read/discard_input are the wire path: they never throw and never allocate. Whether they
// block depends on the implementation (the serial port blocks until the deadline; the in-memory
// link never waits).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "armlab/core/clock.hpp"
#include "armlab/core/errors.hpp"

namespace armlab::dynamixel {

enum class TransportStatus : std::uint8_t {
  kOk,
  kTimeout,  // the deadline passed with nothing (more) to read
  kClosed,   // the other end went away (adapter unplugged, pty closed)
  kIoError,  // any other OS error
};
std::string_view to_string(TransportStatus status);

struct [[nodiscard]] ReadResult {
  TransportStatus status = TransportStatus::kOk;
  std::size_t size = 0;  // bytes stored in the caller's buffer
};

// Time to send `bytes` over 8N1 serial at `baud`: 10 bits a byte.
constexpr Duration wire_time(std::uint32_t baud, std::size_t bytes) {
  return baud == 0 ? Duration{0}
                   : Duration{static_cast<std::int64_t>(bytes) * 10 * 1'000'000'000LL / baud};
}

// Opening or configuring a transport failed (set-up only). Carries the device path.
class TransportError : public ArmlabError {
 public:
  TransportError(std::string path, const std::string& message)
      : ArmlabError(path + ": " + message), path_(std::move(path)) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class Transport {
 public:
  virtual ~Transport() = default;

  // Sends every byte. Wire path.
  [[nodiscard]] virtual TransportStatus write(std::span<const std::uint8_t> bytes) = 0;
  // Stores up to out.size() bytes: returns as soon as some are there, or timeout when `deadline`
  // (on clock()) passes first. Wire path.
  virtual ReadResult read(std::span<std::uint8_t> out, TimePoint deadline) = 0;
  // Drops bytes received but not read yet (a late reply to an earlier request). Wire path.
  virtual void discard_input() = 0;

  // The clock deadlines are measured on.
  virtual const Clock& clock() const = 0;
  // The line rate in bits per second.
  virtual std::uint32_t baud() const = 0;
  // Changes the line rate (set-up and scanning only). Throws TransportError if it cannot.
  virtual void set_baud(std::uint32_t baud) = 0;
  // How long past the pure wire time a reply may take to show up (USB latency timer, scheduling).
  virtual Duration response_margin() const = 0;

  // A read deadline for a transaction that sends `bytes_out` and expects `bytes_in` back:
  // the wire time of both at baud() plus response_margin() plus `extra` (the servos' Return
  // Delay Time, for instance). Realtime-safe.
  Duration reply_timeout(std::size_t bytes_out, std::size_t bytes_in,
                         Duration extra = Duration{0}) const {
    return wire_time(baud(), bytes_out + bytes_in) + response_margin() + extra;
  }
};

}  // namespace armlab::dynamixel
