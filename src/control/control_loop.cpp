#include "armlab/control/control_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace armlab::control {
namespace {

TimePoint monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return TimePoint{static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

void sleep_until(TimePoint t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t.count() % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

ControlLoop::ControlLoop(Controller& controller, const ControlLoopOptions& options)
    : controller_(controller),
      options_(options),
      period_(from_seconds(1.0 / options.rate_hz)),
      stats_(std::make_unique<LoopStatistics>(period_)) {}

ControlLoop::~ControlLoop() {
  stop();
}

std::string ControlLoop::start() {
  if (running_.exchange(true)) return "already running";
  stop_requested_ = false;
  failed_ = false;
  error_ = nullptr;
  stats_->clear();
  cycles_ = 0;
  std::string status;
  if (options_.realtime && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    status += std::string("memory not locked (mlockall: ") + std::strerror(errno) + "); ";
  } else if (options_.realtime) {
    status += "memory locked; ";
  }
  thread_ = std::thread([this] { run(); });
  if (options_.realtime) {
    sched_param p{};
    p.sched_priority = options_.priority;
    const int rc = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &p);
    status += rc == 0 ? "SCHED_FIFO priority " + std::to_string(options_.priority)
                      : std::string("normal priority (SCHED_FIFO refused: ") + std::strerror(rc) +
                            "; grant CAP_SYS_NICE or run under the systemd unit)";
  } else {
    status += "normal priority (realtime off in config)";
  }
  return status;
}

void ControlLoop::stop() {
  stop_requested_ = true;
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

void ControlLoop::tick_once(TimePoint& deadline, Duration& previous_cycle) {
  sleep_until(deadline);
  const TimePoint woke = monotonic_now();
  controller_.note_timing(previous_cycle, woke - deadline);
  controller_.tick(woke);
  const TimePoint finished = monotonic_now();
  stats_->record(deadline, woke, finished);
  cycles_.fetch_add(1, std::memory_order_relaxed);
  last_tick_ns_.store(finished.count(), std::memory_order_relaxed);
  previous_cycle = finished - woke;
  deadline += period_;
  // An overrun: skip the deadlines already missed instead of bursting to catch up.
  while (deadline <= finished) deadline += period_;
}

void ControlLoop::run() {
  TimePoint deadline = monotonic_now();
  Duration previous_cycle{0};
  try {
    while (!stop_requested_.load(std::memory_order_relaxed)) {
      tick_once(deadline, previous_cycle);
      if (options_.after_tick) options_.after_tick();
    }
  } catch (...) {
    error_ = std::current_exception();
    brake_after_failure(deadline, previous_cycle);
    failed_.store(true, std::memory_order_release);
  }
}

void ControlLoop::brake_after_failure(TimePoint deadline, Duration previous_cycle) noexcept {
  // The loop thread cannot read the published state (its reader is the owner's), so it ticks for
  // the longest brake any joint can need: full speed down at its braking rate, plus a margin.
  const ControllerConfig& c = controller_.config();
  double brake_s = 0.0;
  for (const auto& limit : c.limits) {
    const double rate = std::min(c.safety.estop_deceleration_rad_s2, limit.acceleration_rad_s2);
    if (rate > 0.0)
      brake_s = std::max(brake_s, limit.velocity_rad_s * (1.0 + c.safety.velocity_margin) / rate);
  }
  constexpr double kMargin_s = 0.25;
  const auto ticks =
      static_cast<std::uint64_t>(std::ceil((brake_s + kMargin_s) * options_.rate_hz));
  (void)controller_.request_estop();
  try {
    for (std::uint64_t i = 0; i < ticks; ++i) tick_once(deadline, previous_cycle);
  } catch (...) {
    // The arm layer itself fails: nothing more the loop can do; the owner's torque policy follows.
  }
}

void ControlLoop::rethrow_if_failed() const {
  if (failed()) std::rethrow_exception(error_);
}

std::string ControlLoop::failure() const {
  if (!failed()) return {};
  try {
    std::rethrow_exception(error_);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "an exception of unknown type";
  }
}

LoopReport ControlLoop::report() const {
  return stats_->report();
}

}  // namespace armlab::control
