#include "armlab/cell/control_stack.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

namespace armlab::cell {

ControlStack::ControlStack(const kinematics::RobotModel& model, arm::Arm& arm, Mode mode,
                           const ControlStackOptions& o)
    : mode_(mode), rate_hz_(o.rate_hz) {
  control::ControllerConfig config = control::ControllerConfig::from(model, arm.config());
  config.rate_hz = o.rate_hz;
  if (o.safety) config.safety = *o.safety;
  if (o.configure) o.configure(config);
  rate_hz_ = config.rate_hz;
  controller_ = std::make_unique<control::Controller>(config, arm);
  if (mode_ == Mode::kLockstep) return;
  // Always a writer: the loop posts its safety transitions to a ring, the writer logs them.
  writer_ = std::make_unique<control::TelemetryWriter>(
      *controller_, o.telemetry_csv, o.logger ? o.logger : spdlog::default_logger(),
      model.joint_names());
  if (o.telemetry_observer) writer_->set_observer(o.telemetry_observer);
  writer_->start();
  loop_ = std::make_unique<control::ControlLoop>(
      *controller_, control::ControlLoopOptions{rate_hz_, o.realtime_scheduling, o.priority,
                                                o.control_tick_hook});
  loop_status_ = loop_->start();
}

ControlStack::~ControlStack() {
  (void)stop();
}

void ControlStack::rethrow_if_failed() const {
  if (loop_)
    loop_->rethrow_if_failed();
  else if (failed_)
    std::rethrow_exception(failed_);
}

std::optional<control::LoopReport> ControlStack::loop_report() const {
  if (!loop_) return std::nullopt;
  return loop_->report();
}

std::string ControlStack::stop() {
  if (stopped_) return report_;
  stopped_ = true;
  const control::ControllerState s = controller_->state();
  if (mode_ == Mode::kLockstep) {
    char line[120];
    std::snprintf(line, sizeof line, "lockstep: %llu control ticks, %.2f s simulated\n",
                  static_cast<unsigned long long>(s.ticks), to_seconds(s.time));
    report_ = line + bus_line(s) + "\n";
    return report_;
  }
  loop_->stop();
  writer_->stop();
  writer_->drain();
  failed_ = loop_->error();
  const std::string failure = loop_->failed()
                                  ? "control loop stopped by an exception (" + loop_->failure() +
                                        "): the arm was e-stopped and braked to rest\n"
                                  : "";
  report_ = "realtime: control loop " + loop_status_ + "\n" + failure + loop_->report().table() +
            bus_line(s) + "\n";
  loop_.reset();
  return report_;
}

std::string bus_line(const control::ControllerState& s) {
  char line[160];
  std::snprintf(
      line, sizeof line, "bus: %llu reads, %llu partial, %llu timeouts, %llu write errors",
      static_cast<unsigned long long>(s.bus.reads), static_cast<unsigned long long>(s.bus.partial),
      static_cast<unsigned long long>(s.bus.timeouts),
      static_cast<unsigned long long>(s.bus.write_errors));
  return line;
}

}  // namespace armlab::cell
