#include "armlab/vision/perception.hpp"

namespace armlab::vision {

Perception::Perception(const kinematics::RobotModel& robot, const camera::BoardConfig& board,
                       const PerceptionOptions& options)
    : board_(board),
      options_(options),
      tags_(board, options.tags),
      blocks_(board, options.blocks),
      arm_(robot, options.arm_mask) {
  options_.calibration.validate();
}

Result<ExtrinsicCalibration> Perception::calibrate(const camera::Frame& frame) {
  tags_.detect(frame, tags_found_);
  auto result = calibrate_extrinsics(tags_found_, board_, frame, options_.calibration);
  if (result) calibration_ = *result;
  return result;
}

const BlockDetections& Perception::detect(const camera::Frame& frame,
                                          std::span<const double> joints_rad) {
  if (!calibration_) {
    found_.clear();
    found_.time = frame.time;
    found_.problem = "the camera is not calibrated: calibrate from the board's tags first";
    return found_;
  }
  const Transform& T_world_camera = calibration_->T_world_camera;
  if (joints_rad.size() == kinematics::kNumJoints) {
    kinematics::JointArray q{};
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = joints_rad[i];
    arm_.draw(q, frame.intrinsics, T_world_camera, mask_);
  } else {
    mask_.release();
  }
  blocks_.detect(frame, T_world_camera, mask_, found_);
  return found_;
}

}  // namespace armlab::vision
