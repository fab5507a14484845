#pragma once
// Straight-line moves of the tool point (approach and retreat): the tool point moves along the
// line from where the start joints put it to a goal point, with a jerk-limited rest-to-rest speed
// profile, while the approach pitch psi and the wrist rotate (see kinematics/inverse.hpp) are held
// (or blended linearly to the goal's). The line is sampled through the analytic IK before anything
// moves: every point at most `check_step_m` apart must be reachable, inside the joint limits and on
// the same IK branch as the start without a jump. The joint motion is a clamped cubic spline
// through IK solutions at (up to 128) knots in time: continuous in position, velocity and
// acceleration, starting and ending at rest. If it would exceed a joint's velocity, acceleration
// or jerk limit, the whole move is slowed down uniformly (time_scale) until it does not. The
// spline's tool point is checked against the line with forward kinematics.
//
// Frames: positions in the base frame, metres. Not for the control tick (it runs hundreds of IK
// solutions), but allocation-free; the result is an ordinary Trajectory (kind kCartesianLine).

#include "armlab/kinematics/inverse.hpp"
#include "armlab/trajectory/plan_result.hpp"
#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory {

// Limits of the tool point's motion along the line.
struct CartesianLimits {
  double speed_m_s = 0.1;
  double acceleration_m_s2 = 0.5;
  double jerk_m_s3 = 5.0;
};

struct CartesianLineInput {
  JointArray start_rad{};  // at rest, inside the joint limits
  Vec3 goal_position_m = Vec3::Zero();
  // false: blend psi and wrist rotate from the start's to these.
  bool keep_orientation = true;
  double goal_psi_rad = 0.0;
  double goal_wrist_rotate_rad = 0.0;
  CartesianLimits limits{};
  double check_step_m = 0.001;       // IK is checked at least this densely along the line
  double max_joint_step_rad = 0.05;  // more than this between neighbouring checks is a jump
  double path_tolerance_m = 0.0002;  // the planned tool point stays this close to the line

  Status validate() const;
};

struct CartesianLineReport {
  double length_m = 0.0;
  double duration_s = 0.0;
  double time_scale = 1.0;        // > 1 when joint limits slowed the move down
  int checked_points = 0;         // IK solutions checked along the line
  double max_path_error_m = 0.0;  // largest distance of the planned tool point from the line
  double fail_distance_m = -1.0;  // on an error: how far along the line it happened (else -1)
  int fail_joint = -1;            // on a joint-limit error: which joint
};

// Plans into `out` (overwritten; cleared on an error). Joint limits come from `model`.
PlanResult plan_cartesian_line(const kinematics::RobotModel& model, const CartesianLineInput& input,
                               Trajectory& out, CartesianLineReport* report = nullptr);

// The point `distance_m` along the tool's approach axis (its x axis) from the tool point at joints
// q: positive approaches, negative retreats. Base frame, metres.
Vec3 point_along_tool_axis(const kinematics::RobotModel& model, const JointArray& q_rad,
                           double distance_m);

}  // namespace armlab::trajectory
