#pragma once
// Analytic inverse kinematics of the 5-joint arm. A target is a tool position, an approach pitch
// psi and a wrist-rotate angle; a 5-joint arm cannot take any orientation, so these three name the
// ones it can. There are up to four solutions: waist toward the target or turned away (reaching
// over the back), each elbow up or down.
//
// psi is the angle of the tool axis below horizontal, in the arm's vertical plane, pointing away
// from the waist axis: 90 deg is a vertical grasp, 0 horizontal. wrist_rotate is the wrist-rotate
// joint for the forward solutions; backward ones use wrist_rotate + pi, the same gripper
// orientation in space. Positions in the base frame, metres; angles in rad.
// solve_ik is realtime-safe; the others build messages and allocate.

#include <string>

#include "armlab/core/result.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::kinematics {

struct IkTarget {
  Vec3 position_m = Vec3::Zero();  // tool point, base frame
  double psi_rad = 0.0;
  double wrist_rotate_rad = 0.0;
};

struct IkSolution {
  JointArray q_rad{};
  bool forward = true;  // waist turned toward the target
  bool elbow_up = true;
  bool reachable = false;  // the geometry closes (wrist point within the arm's reach)
  bool within_limits = false;
  int first_violating_joint = -1;  // when reachable but not within limits
  bool valid() const { return reachable && within_limits; }
};

// Order: forward elbow-up, forward elbow-down, backward elbow-up, backward elbow-down.
struct IkSolutions {
  std::array<IkSolution, 4> solutions{};
  int valid_count() const;
};

IkSolutions solve_ik(const RobotModel& model, const IkTarget& target);

// Picks one valid solution: elbow up preferred, then the one nearest `current_rad`
// (largest single-joint move). The error names every solution and why it was refused.
Result<IkSolution> choose_solution(const RobotModel& model, const IkTarget& target,
                                   const IkSolutions& solutions, const JointArray& current_rad);

// Like solve_ik + choose_solution, but when the preferred psi has no valid solution it tilts the
// approach toward horizontal (vertical grasps preferred) and returns the nearest psi that works.
struct ReachableSolution {
  IkSolution solution;
  double psi_rad = 0.0;  // the approach actually used
};
Result<ReachableSolution> solve_reachable(const RobotModel& model, const Vec3& position_m,
                                          double preferred_psi_rad, double wrist_rotate_rad,
                                          const JointArray& current_rad);

// Human-readable description of a solution's refusal ("wrist_angle 131.0 deg > max 123.0 deg").
std::string describe(const RobotModel& model, const IkTarget& target, const IkSolution& solution);

}  // namespace armlab::kinematics
