#pragma once
// Which pair of a block's faces the fingers close on. A cube can be taken across either pair; the
// open fingers stand out past the block on two sides, and a neighbour a few centimetres away on one
// of those sides is hit by a finger on the way down (it is pushed away, or the fingers close on
// its corner and the block slips). So of the two, the grasp whose open fingers keep farther from
// every other block is taken: the usual one (the fingers closing along `usual_axis_rad`, the face
// axis PickPlace turns the wrist to: usual_grasp_axis_rad()) unless the other clears by a margin
// more.
//
// World frame, metres. Plain geometry; allocates nothing.

#include <span>

#include "armlab/kinematics/robot_model.hpp"
#include "armlab/planner/pick_place.hpp"

namespace armlab::planner {

struct GraspClearance {
  double usual_m = 0.0;  // nearest other block to the open fingers, closing along the usual axis
  double other_m = 0.0;  // ... closing along the other face axis, a quarter turn from it
  bool take_other = false;
};

// How far the open fingers' pads reach out from the grasp's centre, along the axis they close on.
double finger_reach_m(const kinematics::GripperSpec& gripper);
// How far the finger tips reach below the tool point in a grasp straight down.
double finger_tips_below_tool_m();

// Distance (horizontal) from `p` to the footprint of `block`, a square at its yaw; 0 inside.
double distance_to_footprint(const Eigen::Vector2d& p, const BlockPose& block);

// How near the open fingers come to `others` for each grasp of `block`, and which to take.
// `usual_axis_rad`: the world yaw the fingers close along in the usual grasp (one of the block's
// face axes, yaw_rad mod 90 deg).
GraspClearance choose_grasp(const BlockPose& block, double usual_axis_rad,
                            std::span<const BlockPose> others,
                            const kinematics::GripperSpec& gripper);

}  // namespace armlab::planner
