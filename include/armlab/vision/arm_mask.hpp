#pragma once
// Where the arm is in a camera image, from its forward kinematics at the frame's time stamp: the
// links as capsules around the joint axes (base column, upper arm, forearm, wrist and gripper),
// projected and drawn as a mask that block detection ignores. Geometry, not appearance: a block
// the same colour as a link, or a link at block height, is told apart by where the arm is.
//
// Frames and units: joint angles in rad (the arm's measured joints, interpolated to the frame's
// time by the caller), world metres, T_world_camera the calibrated optical frame in the world.
// Vision-thread work: draw() does not allocate once `mask` has the frame's size.

#include <opencv2/core.hpp>

#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::vision {

struct ArmMaskOptions {
  // Radii of the capsules drawn around the links (the RX200's widest housings) and the margin
  // added to every one of them (calibration and timing error, cables).
  double base_radius_m = 0.065;
  double base_height_m = 0.11;
  double link_radius_m = 0.035;
  double gripper_radius_m = 0.05;
  double margin_m = 0.012;
  // The gripper's fingers reach past the tool point by this much.
  double finger_reach_m = 0.02;

  // Throws ArmlabError naming the field.
  void validate() const;
};

class ArmMask {
 public:
  ArmMask(const kinematics::RobotModel& robot, const ArmMaskOptions& options = {});

  // Sets `mask` (CV_8UC1, the intrinsics' size) to 255 where the arm at `q_rad` may be seen, 0
  // elsewhere.
  void draw(const kinematics::JointArray& q_rad, const camera::Intrinsics& intrinsics,
            const Transform& T_world_camera, cv::Mat& mask) const;

  const ArmMaskOptions& options() const { return options_; }

 private:
  kinematics::RobotModel robot_;
  ArmMaskOptions options_;
};

}  // namespace armlab::vision
