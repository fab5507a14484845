#pragma once
// The realtime thread around Controller::tick: a fixed rate with absolute-deadline sleeps on
// CLOCK_MONOTONIC (no drift), SCHED_FIFO and mlockall when permitted. When they are not (no
// CAP_SYS_NICE, a container), it runs at normal priority and says why once, from start(), never
// from the loop. A cycle that wakes after its next deadline is an overrun; the loop then skips to
// the next deadline in the future rather than bursting to catch up.
//
// An exception inside the loop (the arm layer, a hook) never leaves the thread, where it would
// terminate the process: the loop records it, e-stops the controller and keeps ticking it, hooks
// off, for as long as the slowest joint's brake takes (then the e-stop's torque policy applies),
// and stops. failed() says so; rethrow_if_failed() hands the exception to the owner.

#include <atomic>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "armlab/control/controller.hpp"
#include "armlab/control/loop_statistics.hpp"

namespace armlab::control {

struct ControlLoopOptions {
  double rate_hz = 200.0;
  bool realtime = true;  // try SCHED_FIFO and mlockall
  int priority = 80;     // SCHED_FIFO priority
  // Called on the loop's thread after every tick (tests use it to throw mid-move); must not
  // allocate, lock or log. Empty: none.
  std::function<void()> after_tick{};
};

class ControlLoop {
 public:
  ControlLoop(Controller& controller, const ControlLoopOptions& options);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // Starts the thread. Returns what the realtime set-up achieved ("SCHED_FIFO 80, memory locked" or
  // the reason it could not), for the caller to log.
  std::string start();
  // Stops and joins the thread (idempotent).
  void stop();
  bool running() const { return running_.load(); }

  // True once an exception stopped the loop and the brake that followed has ended.
  bool failed() const { return failed_.load(std::memory_order_acquire); }
  // The exception that stopped the loop (null when none did), to keep past the loop's life.
  [[nodiscard]] std::exception_ptr error() const { return failed() ? error_ : nullptr; }
  // Rethrows the exception that stopped the loop, if one did (from the owner's thread).
  void rethrow_if_failed() const;
  // What the exception said ("" when none stopped the loop); valid once failed().
  std::string failure() const;

  // CLOCK_MONOTONIC time of the last completed tick: the watchdog's heartbeat.
  TimePoint last_tick() const { return TimePoint{last_tick_ns_.load(std::memory_order_relaxed)}; }
  // Timing figures so far, from any thread (live while it runs).
  LoopReport report() const;

 private:
  void run();
  void tick_once(TimePoint& deadline, Duration& previous_cycle);
  // After an exception: e-stop, tick until the slowest joint's brake has ended. Never throws.
  void brake_after_failure(TimePoint deadline, Duration previous_cycle) noexcept;

  Controller& controller_;
  ControlLoopOptions options_;
  Duration period_;
  std::unique_ptr<LoopStatistics> stats_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::int64_t> last_tick_ns_{0};
  std::atomic<std::uint64_t> cycles_{0};
  std::exception_ptr error_;  // written by the loop thread before failed_ is set
  std::atomic<bool> failed_{false};
  std::thread thread_;
};

}  // namespace armlab::control
