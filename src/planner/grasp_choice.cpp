#include "armlab/planner/grasp_choice.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armlab::planner {
namespace {

// A finger pad's thickness past the finger's travel, and its half width across it (the RX200's
// pads, as the simulator's gripper has them: world/arm_geometry.hpp).
constexpr double kPadThickness_m = 0.008;
constexpr double kPadHalfWidth_m = 0.012;
// The finger tips reach this far past the tool point, along the approach.
constexpr double kTipPastTool_m = 0.005;
// The other grasp is taken only when it clears the blocks around by this much more.
constexpr double kPreferMargin_m = 0.003;

// Nearest other block to the two open fingers, closing along `axis_rad` through the block.
double clearance(const BlockPose& block, std::span<const BlockPose> others, double axis_rad,
                 const kinematics::GripperSpec& gripper) {
  const Eigen::Vector2d u(std::cos(axis_rad), std::sin(axis_rad));
  const Eigen::Vector2d across(-u.y(), u.x());
  const double reach = finger_reach_m(gripper);
  double nearest = std::numeric_limits<double>::infinity();
  for (const double side : {-1.0, 1.0}) {
    for (const double w : {-kPadHalfWidth_m, 0.0, kPadHalfWidth_m}) {
      const Eigen::Vector2d finger = block.centre_m.head<2>() + side * reach * u + w * across;
      for (const BlockPose& other : others)
        nearest = std::min(nearest, distance_to_footprint(finger, other));
    }
  }
  return nearest;
}

}  // namespace

double finger_tips_below_tool_m() {
  return kTipPastTool_m;
}

double finger_reach_m(const kinematics::GripperSpec& gripper) {
  return gripper.finger_max_m - gripper.pad_m + kPadThickness_m;
}

double distance_to_footprint(const Eigen::Vector2d& p, const BlockPose& block) {
  const Eigen::Vector2d d = p - block.centre_m.head<2>();
  const double c = std::cos(block.yaw_rad);
  const double s = std::sin(block.yaw_rad);
  const Eigen::Vector2d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  const Eigen::Vector2d outside = (local.cwiseAbs().array() - block.side_m / 2).max(0.0).matrix();
  return outside.norm();
}

GraspClearance choose_grasp(const BlockPose& block, double usual_axis_rad,
                            std::span<const BlockPose> others,
                            const kinematics::GripperSpec& gripper) {
  GraspClearance g;
  g.usual_m = clearance(block, others, usual_axis_rad, gripper);
  g.other_m = clearance(block, others, usual_axis_rad + kPi / 2, gripper);
  g.take_other = g.other_m > g.usual_m + kPreferMargin_m;
  return g;
}

}  // namespace armlab::planner
