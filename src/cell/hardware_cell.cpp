#include "armlab/cell/hardware_cell.hpp"

#include <cstdio>

#include "armlab/cell/realtime_arm.hpp"
#include "armlab/core/errors.hpp"

namespace armlab::cell {
namespace {

class HardwareCell final : public Cell {
 public:
  HardwareCell(const kinematics::RobotModel& robot, std::unique_ptr<camera::FrameSource> camera,
               const HardwareCellOptions& o)
      : robot_(robot), camera_(std::move(camera)) {
    if (!camera_) throw ArmlabError("the hardware cell needs a camera frame source");
    RealtimeArmOptions arm_options;
    arm_options.stack = o.stack;
    arm_options.reply_margin = o.reply_margin;
    arm_ = std::make_unique<RealtimeArm>(robot_, o.port, arm_options);
  }
  ~HardwareCell() override { (void)stop(); }

  TimePoint now() const override { return arm_->clock().now(); }
  void advance() override { arm_->advance(); }
  control::Controller& controller() override { return arm_->controller(); }
  camera::FrameSource& camera() override { return *camera_; }
  const kinematics::RobotModel& robot() const override { return robot_; }
  std::string stop() override { return arm_->stop(); }
  std::optional<control::LoopReport> loop_report() const override {
    return arm_->stack().loop_report();
  }
  std::string describe() const override {
    char line[200];
    std::snprintf(line, sizeof line, "hardware at %.0f Hz, servos on %s", arm_->stack().rate_hz(),
                  arm_->port().c_str());
    return line;
  }

 private:
  kinematics::RobotModel robot_;
  std::unique_ptr<camera::FrameSource> camera_;
  std::unique_ptr<RealtimeArm> arm_;
};

}  // namespace

std::unique_ptr<Cell> make_hardware_cell(const kinematics::RobotModel& robot,
                                         std::unique_ptr<camera::FrameSource> camera,
                                         const HardwareCellOptions& options) {
  return std::make_unique<HardwareCell>(robot, std::move(camera), options);
}

}  // namespace armlab::cell
