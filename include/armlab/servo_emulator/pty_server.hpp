#pragma once
// Serves an emulated servo bus on a pseudo-terminal, so a Dynamixel client opens the pty's slave
// path (/dev/pts/N) exactly as it opens /dev/ttyUSB0: the project's serial transport, the vendor
// SDK, a Python script. The line rate is whatever the client set on the tty (termios), and only
// servos at that baud rate answer. One thread polls the pty, feeds the bus, steps the servos on
// the given clock in fixed steps, and writes a transaction's replies when the last of them is due
// (after each servo's Return Delay Time and the wire time at the tty's line rate, see ReplyTiming
// in servo_bus.hpp): one wake-up per transaction, the way a USB adapter hands over its bytes in
// chunks, and never earlier than the line could carry them.
//
// unplug() closes the pty as a pulled USB cable would (clients see a hang-up); plug() opens a new
// one. The kernel picks a new /dev/pts/N each time; give `link_path` for a stable name, a symlink
// that follows the current pty (like /dev/serial/by-id). FaultConfig::unplug does the same on a
// schedule.
//
// Owns its descriptors and thread (RAII). Construction throws ArmlabError when no pty can be made.
// Not realtime: it is the emulator, not the control loop.

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "armlab/core/clock.hpp"
#include "armlab/servo_emulator/servo_bus.hpp"

namespace armlab::sim {

struct PtyServerOptions {
  std::string link_path;                         // optional stable symlink to the pty
  Duration step = std::chrono::milliseconds(1);  // servo step (also the poll period)
  ReplyTiming timing{};  // wire time and Return Delay Time; ReplyTiming::instant() for neither
  // Runs on the server thread after every servo step, with the step: what the servos drive (the
  // MuJoCo world) advances here, in step with them. It runs under the server's lock (with_bus()
  // holds it off, and calling with_bus() from it would deadlock), its time delays every reply, and
  // it must not throw (the server thread would end the process).
  std::function<void(Duration)> after_step;
  // > 0: run the server thread SCHED_FIFO at this priority, if the system allows (a realtime
  // control thread must not starve the emulated servos, which on the arm have their own MCUs;
  // and with wire time on, a reply is due at a set time, which a busy host's normal scheduling
  // misses by milliseconds). On by default, above a control loop's usual 80; 0: normal threads.
  int realtime_priority = 81;
};

struct PtyStats {
  std::uint64_t unplugs = 0;
  std::uint64_t bytes_dropped = 0;  // replies the client never read and the pty could not hold
  std::uint64_t steps_skipped = 0;  // servo steps dropped because the thread fell behind by > 1 s
};

class PtyServer {
 public:
  PtyServer(std::unique_ptr<ServoBus> bus, const Clock& clock, PtyServerOptions options = {});
  ~PtyServer();
  PtyServer(const PtyServer&) = delete;
  PtyServer& operator=(const PtyServer&) = delete;

  // What a client opens: link_path if one was given, else the current /dev/pts/N.
  std::string path() const;
  // The current /dev/pts/N ("" while unplugged).
  std::string device_path() const;

  void unplug();
  void plug();
  bool plugged() const;

  // Runs `f` on the bus with the server thread held off (inspect servos, inject a fault).
  void with_bus(const std::function<void(ServoBus&)>& f);
  PtyStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::sim
