#include "armlab/cell/realtime_arm.hpp"

#include <thread>

namespace armlab::cell {

RealtimeArm::RealtimeArm(const kinematics::RobotModel& model, const std::string& port,
                         const RealtimeArmOptions& o)
    : model_(&model), port_(port) {
  dynamixel::SerialOptions serial;
  serial.baud = static_cast<std::uint32_t>(model.bus.baud);
  serial.margin = o.reply_margin;
  serial_ = std::make_unique<arm::SerialArm>(model, port, clock_, serial);
  report_ = serial_->arm().start_or_throw(clock_.now());
  if (o.on_started) o.on_started();
  stack_ =
      std::make_unique<ControlStack>(model, serial_->arm(), ControlStack::Mode::kRealtime, o.stack);
  period_ = from_seconds(1.0 / stack_->rate_hz());
  next_ = clock_.now();
}

RealtimeArm::~RealtimeArm() {
  (void)stop();
}

void RealtimeArm::advance() {
  next_ += period_;
  const Duration wait = next_ - clock_.now();
  if (wait > Duration{0})
    std::this_thread::sleep_for(wait);
  else
    next_ = clock_.now();  // fell behind (a snapshot, a slow plan): don't try to catch up
  stack_->rethrow_if_failed();
}

void RealtimeArm::restart_stack(const ControlStackOptions& options) {
  (void)stack_->stop();
  stack_.reset();
  stack_ = std::make_unique<ControlStack>(*model_, serial_->arm(), ControlStack::Mode::kRealtime,
                                          options);
  period_ = from_seconds(1.0 / stack_->rate_hz());
}

std::string RealtimeArm::stop() {
  if (stopped_) return report_text_;
  stopped_ = true;
  report_text_ = stack_->stop();
  (void)serial_->arm().set_torque(false);
  return report_text_;
}

}  // namespace armlab::cell
