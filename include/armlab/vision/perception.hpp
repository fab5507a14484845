#pragma once
// The vision pipeline on one camera: the board's tags calibrate the camera (at the start of a run,
// or whenever asked), then every frame gives the blocks on the board, with the arm masked out by
// its forward kinematics at the frame's time. One object owns the tag detector (libapriltag's
// decode tables are built once, here), the block detector and the arm mask, so the vision thread,
// `armlabd detect` and `armlabd eval vision` run the same code.
//
// Vision-thread work; not thread-safe (one per thread). calibrate() and detect() never throw for a
// bad frame: a calibration refusal is a Result error, a detection problem is
// BlockDetections::problem.

#include <optional>
#include <span>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/core/result.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/vision/arm_mask.hpp"
#include "armlab/vision/block_detector.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/tag_detector.hpp"

namespace armlab::vision {

struct PerceptionOptions {
  TagDetectorOptions tags;
  CalibrationOptions calibration;
  BlockDetectorOptions blocks;
  ArmMaskOptions arm_mask;
};

class Perception {
 public:
  Perception(const kinematics::RobotModel& robot, const camera::BoardConfig& board,
             const PerceptionOptions& options = {});

  // Detects the board's tags in `frame` and solves the camera pose; on success it is the pose
  // detect() uses from now on.
  Result<ExtrinsicCalibration> calibrate(const camera::Frame& frame);
  void set_calibration(const ExtrinsicCalibration& calibration) { calibration_ = calibration; }
  const std::optional<ExtrinsicCalibration>& calibration() const { return calibration_; }

  // The blocks in `frame` (needs a calibration: without one, the result's problem says so).
  // `joints_rad`: the arm's joint angles at the frame's time, waist first; empty for no mask.
  const BlockDetections& detect(const camera::Frame& frame, std::span<const double> joints_rad);

  const TagDetections& tags() const { return tags_found_; }
  const cv::Mat& arm_mask() const { return mask_; }
  const BlockDetector& blocks() const { return blocks_; }
  const camera::BoardConfig& board() const { return board_; }

 private:
  camera::BoardConfig board_;
  PerceptionOptions options_;
  TagDetector tags_;
  BlockDetector blocks_;
  ArmMask arm_;
  std::optional<ExtrinsicCalibration> calibration_;
  TagDetections tags_found_;
  BlockDetections found_;
  cv::Mat mask_;
};

}  // namespace armlab::vision
