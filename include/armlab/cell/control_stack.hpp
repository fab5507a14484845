#pragma once
// The control stack every body runs, assembled in one place: on an arm that has started, the
// controller (its config from the robot model and the arm's servo map, then the safety config and
// the rate), and in realtime the telemetry writer (every safety transition with its reason
// becomes a log line on the writer's thread; an optional CSV) and the fixed-rate control loop.
// In lockstep the caller ticks the controller itself on its virtual clock.
//
// Set-up only; the realtime loop's thread is RAII (stop() or the destructor joins it).

#include <spdlog/logger.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "armlab/arm/arm.hpp"
#include "armlab/control/control_loop.hpp"
#include "armlab/control/controller.hpp"
#include "armlab/control/telemetry_writer.hpp"

namespace armlab::cell {

struct ControlStackOptions {
  double rate_hz = 200.0;
  std::optional<control::SafetyConfig> safety;  // empty: the controller's defaults
  // Last edits to the controller's config (tests: policies, margins).
  std::function<void(control::ControllerConfig&)> configure;

  // Realtime only.
  bool realtime_scheduling = false;  // SCHED_FIFO and mlockall for the control thread, if allowed
  int priority = 80;                 // its SCHED_FIFO priority
  std::filesystem::path telemetry_csv;  // the loop's telemetry (empty: none)
  // Where the loop's events become log lines (null: spdlog's default logger).
  std::shared_ptr<spdlog::logger> logger;
  // Every telemetry record, on the writer's thread (run summaries).
  std::function<void(const control::TelemetryRecord&)> telemetry_observer;
  // Called on the control thread after every tick (tests throw from it mid-move).
  std::function<void()> control_tick_hook;
};

class ControlStack {
 public:
  enum class Mode { kLockstep, kRealtime };

  // `arm` must have started (Arm::start_or_throw) and outlive the stack. Realtime: the writer and
  // the loop start here. Throws ArmlabError when the telemetry file cannot be created.
  ControlStack(const kinematics::RobotModel& model, arm::Arm& arm, Mode mode,
               const ControlStackOptions& options);
  ~ControlStack();
  ControlStack(const ControlStack&) = delete;
  ControlStack& operator=(const ControlStack&) = delete;

  control::Controller& controller() { return *controller_; }
  const control::Controller& controller() const { return *controller_; }
  Mode mode() const { return mode_; }
  double rate_hz() const { return rate_hz_; }

  // Realtime, until stop(): the control loop's timing so far (from any thread). Lockstep: none.
  std::optional<control::LoopReport> loop_report() const;

  // Realtime: rethrows what stopped the loop (after the loop braked the arm), if anything did.
  void rethrow_if_failed() const;

  // Stops the loop and drains the writer (realtime; idempotent); the torque is the arm owner's to
  // turn off. Returns the loop's timing table, what stopped it if it failed, and the bus counters.
  std::string stop();

 private:
  Mode mode_;
  double rate_hz_;
  std::unique_ptr<control::Controller> controller_;
  std::unique_ptr<control::TelemetryWriter> writer_;
  std::unique_ptr<control::ControlLoop> loop_;
  std::string loop_status_;
  std::string report_;
  std::exception_ptr failed_;  // the loop's exception, kept once stop() has let the loop go
  bool stopped_ = false;
};

// "bus: N reads, N partial, N timeouts, N write errors".
std::string bus_line(const control::ControllerState& state);

}  // namespace armlab::cell
