#include "armlab/planner/pick_place.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <sstream>

#include "armlab/arm/arm_config.hpp"
#include "armlab/arm/conversions.hpp"
#include "armlab/control/telemetry_writer.hpp"
#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "armlab/trajectory/jerk_limited.hpp"

namespace armlab::planner {
namespace {

using control::ControlCommand;
using control::ControllerState;
using control::SafetyState;
using Phase = PickPlace::Phase;

constexpr double kVertical = kPi / 2;

// A block whose bottom is higher than this above the board sits on another.
constexpr double kOnBoard_m = 0.010;
// The joints that carry the arm's weight: what they rest off their goals by is the sag.
constexpr std::array kLoadBearing = {kinematics::kShoulder, kinematics::kElbow,
                                     kinematics::kWristAngle};

// Into [-pi/4, pi/4): a cube's yaw is only defined modulo a quarter turn.
double quarter_turn_residue(double angle_rad) {
  const double q = kPi / 2;
  return angle_rad - q * std::floor(angle_rad / q + 0.5);
}

// Yaw (about world z) of the direction the fingers close along, at joints q.
double finger_yaw_world(const kinematics::RobotModel& model, const JointArray& q) {
  const Transform T = model.T_world_base * kinematics::fk_pox(model, q);
  const Vec3 across = T.linear().col(1);
  return std::atan2(across.y(), across.x());
}

bool move_finished(const ControllerState& s, std::uint32_t id) {
  return s.finished_move_id == id;
}

}  // namespace

bool rests_on_board(const BlockPose& pose) {
  return pose.centre_m.z() - pose.side_m / 2 <= kOnBoard_m;
}

const char* to_string(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return "idle";
    case Phase::kOpen:
      return "opening the gripper";
    case Phase::kToPick:
      return "moving above the block";
    case Phase::kDescendPick:
      return "going down to the block";
    case Phase::kGrasp:
      return "grasping";
    case Phase::kLiftPick:
      return "lifting the block";
    case Phase::kToPlace:
      return "moving above the place";
    case Phase::kDescendPlace:
      return "going down to the place";
    case Phase::kRelease:
      return "letting go";
    case Phase::kLiftPlace:
      return "lifting away";
    case Phase::kClearView:
      return "moving out of the camera's view";
    case Phase::kDone:
      return "done";
    case Phase::kFailed:
      return "failed";
  }
  return "?";
}

namespace {

// For a vertical grasp at `tool_base_m`: the world yaw the fingers close along at wrist rotate 0,
// and which way turning the wrist turns them (+-1). From the kinematics rather than a convention
// kept by hand. None where the grasp is out of reach.
struct FingerTurn {
  double yaw0_rad;
  double sign;
};
std::optional<FingerTurn> finger_turn(const kinematics::RobotModel& model,
                                      const Vec3& tool_base_m) {
  const auto at = [&](double r) -> std::optional<JointArray> {
    const auto solutions = kinematics::solve_ik(model, {tool_base_m, kVertical, r});
    for (const auto& s : solutions.solutions) {
      if (s.reachable && s.forward) return s.q_rad;
    }
    return std::nullopt;
  };
  const auto q0 = at(0.0);
  const auto q1 = at(0.1);
  if (!q0 || !q1) return std::nullopt;
  const double yaw0 = finger_yaw_world(model, *q0);
  return FingerTurn{yaw0, wrap_angle(finger_yaw_world(model, *q1) - yaw0) > 0 ? 1.0 : -1.0};
}

}  // namespace

std::optional<ControlCommand> stop_if_moving(const ControllerState& state, CommandIds& ids) {
  if (state.safety != SafetyState::kMoving) return std::nullopt;
  ControlCommand stop;
  stop.kind = ControlCommand::Kind::kStop;
  stop.id = ids.take();
  return stop;
}

double wrist_rotate_for_yaw(const kinematics::RobotModel& model, const Vec3& tool_base_m,
                            double yaw_world_rad) {
  const auto turn = finger_turn(model, tool_base_m);
  if (!turn) return 0.0;
  return turn->sign * quarter_turn_residue(yaw_world_rad - turn->yaw0_rad);
}

double usual_grasp_axis_rad(const kinematics::RobotModel& model, const Vec3& tool_base_m,
                            double yaw_world_rad) {
  const auto turn = finger_turn(model, tool_base_m);
  if (!turn) return yaw_world_rad;
  return turn->yaw0_rad + quarter_turn_residue(yaw_world_rad - turn->yaw0_rad);
}

PickPlace::PickPlace(const kinematics::RobotModel& model, CommandIds& ids, PickPlaceConfig config,
                     ArmSag* sag)
    : model_(model), ids_(ids), config_(config), sag_(sag != nullptr ? sag : &own_sag_) {}

Result<PickPlace::Pose> PickPlace::solve_pose(const Want& want, const JointArray& near) {
  const char* what = want.what;
  const Vec3& tool_world = want.at;
  Pose pose;
  pose.tool_base_m = model_.T_world_base.inverse() * tool_world;
  pose.wrist_rotate_rad = wrist_rotate_for_yaw(model_, pose.tool_base_m, want.yaw);
  // The other pair of faces: a quarter turn more, towards zero's other side (within +-135 deg).
  if (want.other_faces) pose.wrist_rotate_rad += pose.wrist_rotate_rad <= 0.0 ? kPi / 2 : -kPi / 2;
  auto solved =
      kinematics::solve_reachable(model_, pose.tool_base_m, kVertical, pose.wrist_rotate_rad, near);
  if (!solved)
    return make_error(std::string(what) + " at " + format_mm(tool_world) + ": " +
                      solved.error().message);
  pose.psi_rad = solved->psi_rad;
  pose.q_rad = solved->solution.q_rad;
  return pose;
}

Result<PickPlace::Pose> PickPlace::solve_above(const Want& want, const JointArray& near) {
  // Down from the transit height in steps until the arm reaches it (far out, a high pose is out of
  // reach; the hover height itself is the last try).
  constexpr double kStep_m = 0.02;
  Want raised = want;
  for (double z = transit_z_m_; z > want.at.z(); z -= kStep_m) {
    raised.at.z() = z;
    if (auto pose = solve_pose(raised, near)) return pose;
  }
  return solve_pose(want, near);
}

Status PickPlace::solve_chain(std::span<const Want> wants, JointArray near) {
  for (const Want& w : wants) {
    auto pose = w.above ? solve_above(w, near) : solve_pose(w, near);
    if (!pose) return make_error("cannot reach " + pose.error().message);
    *w.out = *pose;
    near = pose->q_rad;
  }
  return Status::success();
}

void PickPlace::restart(bool backing_off) {
  error_.clear();
  began_at_.reset();
  leg_started_ = false;
  corrected_ = false;
  settled_at_ = TimePoint{0};
  failed_in_ = Phase::kIdle;
  lost_block_ = false;
  backing_off_ = backing_off;
}

Status PickPlace::start(const PickPlaceRequest& r, const JointArray& current_rad) {
  restart(false);
  const Vec3 up(0, 0, 1);
  const Vec3 pick = r.pick.centre_m + config_.grasp_above_centre_m * up;
  const Want wants[] = {{"above the block", pick + config_.hover_m * up, r.pick.yaw_rad,
                         &above_pick_, r.pick_other_faces, true},
                        {"the grasp", pick, r.pick.yaw_rad, &at_pick_, r.pick_other_faces}};
  block_side_m_ = r.pick.side_m;
  pick_on_block_ = !rests_on_board(r.pick);
  transit_z_m_ = r.transit_z_m;
  Status st = solve_chain(wants, current_rad);
  place_other_faces_ = r.place_other_faces;
  if (st) st = solve_place(r.place_centre_m, r.place_yaw_rad);
  if (!st) {
    phase_ = Phase::kFailed;
    error_ = st.error().message;
    return st;
  }
  phase_ = Phase::kOpen;
  return Status::success();
}

Status PickPlace::solve_place(const Vec3& place_centre_m, double place_yaw_rad) {
  const Vec3 up(0, 0, 1);
  const Vec3 place = place_centre_m + (config_.grasp_above_centre_m + config_.release_drop_m) * up;
  Pose above, at;
  const Want wants[] = {{"above the place", place + config_.hover_m * up, place_yaw_rad, &above,
                         place_other_faces_, true},
                        {"the place", place, place_yaw_rad, &at, place_other_faces_}};
  if (Status st = solve_chain(wants, above_pick_.q_rad); !st) return st;
  above_place_ = above;
  at_place_ = at;
  return Status::success();
}

Status PickPlace::retarget_place(const Vec3& place_centre_m, double place_yaw_rad) {
  const bool placing_begun =
      phase_ > Phase::kToPlace || (phase_ == Phase::kToPlace && leg_started_);
  if (finished() || phase_ == Phase::kIdle || placing_begun)
    return make_error("the place can only move before the arm heads for it");
  return solve_place(place_centre_m, place_yaw_rad);
}

Status PickPlace::back_off(const JointArray& current_rad, const JointArray& clear_rad) {
  const Vec3 up_base = model_.T_world_base.linear().transpose() * Vec3::UnitZ();
  Pose up;
  up.tool_base_m =
      kinematics::fk_pox(model_, current_rad).translation() + config_.hover_m * up_base;
  up.wrist_rotate_rad = current_rad[kinematics::kNumJoints - 1];
  auto solved = kinematics::solve_reachable(model_, up.tool_base_m, kVertical, up.wrist_rotate_rad,
                                            current_rad);
  if (!solved) return make_error("cannot lift the fingers clear: " + solved.error().message);
  up.psi_rad = solved->psi_rad;
  up.q_rad = solved->solution.q_rad;
  above_place_ = up;
  at_place_ = Pose{};  // the lift's start: where the fingers are now
  at_place_.tool_base_m = up.tool_base_m - config_.hover_m * up_base;
  clear_ = Pose{};
  clear_.q_rad = clear_rad;
  restart(true);
  phase_ = Phase::kRelease;
  return Status::success();
}

std::optional<ControlCommand> PickPlace::fail(std::string message, const ControllerState& state) {
  error_ = std::string("while ") + to_string(phase_) + ": " + std::move(message);
  failed_in_ = phase_;
  phase_ = Phase::kFailed;
  return stop_if_moving(state, ids_);
}

double PickPlace::time_risen(const trajectory::Trajectory& lift, double rise_m) const {
  constexpr double kStep_s = 0.005;
  trajectory::JointState at;
  lift.sample(0.0, at);
  const double z0 = kinematics::fk_pox(model_, at.position_rad).translation().z();
  for (double t = kStep_s; t < lift.duration_s; t += kStep_s) {
    lift.sample(t, at);
    if (kinematics::fk_pox(model_, at.position_rad).translation().z() - z0 >= rise_m) return t;
  }
  return lift.duration_s;
}

bool PickPlace::settled(TimePoint now, const ControllerState& state, bool* still_out) {
  if (settled_at_ == TimePoint{0}) {
    settled_at_ = now + from_seconds(config_.settle_s);
    still_since_ = TimePoint{0};
  }
  double fastest = 0.0;
  for (const double v : state.measured.velocity_rad_s) fastest = std::max(fastest, std::abs(v));
  if (fastest >= config_.settle_speed_rad_s) {
    still_since_ = TimePoint{0};
  } else if (still_since_ == TimePoint{0}) {
    still_since_ = now;
  }
  const bool still =
      still_since_ != TimePoint{0} && now - still_since_ >= from_seconds(config_.settle_min_s);
  if (still_out != nullptr) *still_out = still;
  return still || now >= settled_at_;
}

PickPlace::Pose PickPlace::led(const Pose& target, const std::optional<JointArray>& sag) {
  if (!config_.lead_sag || !sag) return target;
  JointArray sagged = target.q_rad;
  for (std::size_t j = 0; j < kinematics::kNumJoints; ++j) sagged[j] += (*sag)[j];
  const Vec3 lead = kinematics::fk_pox(model_, sagged).translation() - target.tool_base_m;
  Pose aimed = target;
  aimed.tool_base_m = target.tool_base_m - lead;
  const auto solved = kinematics::solve_reachable(model_, aimed.tool_base_m, target.psi_rad,
                                                  target.wrist_rotate_rad, target.q_rad);
  if (!solved) return target;  // at the edge of reach: as asked, sag and all
  aimed.psi_rad = solved->psi_rad;
  aimed.q_rad = solved->solution.q_rad;
  return aimed;
}

std::optional<ControlCommand> PickPlace::correct_sag(TimePoint now, const ControllerState& state) {
  if (phase_ != Phase::kDescendPick || !pick_on_block_ || !(config_.correct_sag_above_m > 0.0))
    return std::nullopt;
  const JointArray& measured = state.measured.position_rad;
  const double low = kinematics::fk_pox(model_, state.commanded.position_rad).translation().z() -
                     kinematics::fk_pox(model_, measured).translation().z();
  if (low < config_.correct_sag_above_m) return std::nullopt;
  // A servo holding a load rests as far from a goal a little away as from this one: the goal
  // moved by the error lands the joint on this one.
  JointArray q = state.commanded.position_rad;
  for (const std::size_t j : kLoadBearing) q[j] += state.commanded.position_rad[j] - measured[j];
  ControlCommand c;
  if (plan_joint_move(c, state, q) != trajectory::PlanResult::kOk)
    return std::nullopt;  // past a joint's limit: as it is
  take_leg(c, now);
  track_move(c, now);
  return c;
}

void PickPlace::take_leg(ControlCommand& c, TimePoint now) {
  c.issued_at = now;
  c.id = ids_.take();
  leg_command_id_ = c.id;
  leg_move_id_ = 0;
  blend_at_ = TimePoint{0};
  settled_at_ = TimePoint{0};
}

trajectory::PlanResult PickPlace::plan_joint_move(ControlCommand& c, const ControllerState& state,
                                                  const JointArray& to_rad) const {
  // Planned from the goal of the tick the state is from (the arm may still be on a lift that
  // blends into this move): the controller takes it over from that time on.
  c.start_at = state.time;
  return trajectory::plan_jerk_limited_move(model_, state.commanded, to_rad, c.trajectory);
}

void PickPlace::track_move(ControlCommand& c, TimePoint now) {
  c.kind = ControlCommand::Kind::kMove;
  leg_move_id_ = c.id;
  leg_deadline_ = now + from_seconds(c.trajectory.duration_s + config_.move_timeout_margin_s);
}

// Plans and issues the command of the current phase.
std::optional<ControlCommand> PickPlace::begin_leg(TimePoint now, const ControllerState& state) {
  ControlCommand c;
  take_leg(c, now);
  if (!began_at_) began_at_ = now;
  leg_started_ = true;
  const auto gripper = [&](ControlCommand::Kind kind) {
    c.kind = kind;
    c.gripper_effort = config_.gripper_effort;
    leg_deadline_ = now + from_seconds(config_.gripper_timeout_s);
    return c;
  };
  const auto joint_move = [&](const Pose& to) -> std::optional<ControlCommand> {
    if (const auto r = plan_joint_move(c, state, to.q_rad); r != trajectory::PlanResult::kOk) {
      return fail(std::string("planning the move failed: ") + trajectory::to_string(r), state);
    }
    track_move(c, now);
    return c;
  };
  const auto line = [&](const Pose& to) -> std::optional<ControlCommand> {
    trajectory::CartesianLineInput in;
    in.start_rad = state.commanded.position_rad;
    in.goal_position_m = to.tool_base_m;
    in.keep_orientation = false;
    in.goal_psi_rad = to.psi_rad;
    in.goal_wrist_rotate_rad = to.wrist_rotate_rad;
    in.limits = config_.line_limits;
    trajectory::CartesianLineReport report;
    if (const auto r = trajectory::plan_cartesian_line(model_, in, c.trajectory, &report);
        r != trajectory::PlanResult::kOk) {
      // A line that leaves the IK branch (near a singularity) still has a joint-space way there.
      return joint_move(to);
    }
    track_move(c, now);
    if (phase_ == Phase::kLiftPick || phase_ == Phase::kLiftPlace) {
      const Pose& from = phase_ == Phase::kLiftPick ? at_pick_ : at_place_;
      const double rise = to.tool_base_m.z() - from.tool_base_m.z();
      const double t = time_risen(c.trajectory, rise - config_.lift_blend_m);
      blend_at_ = now + from_seconds(t);
    }
    return c;
  };
  switch (phase_) {
    case Phase::kOpen:
      return gripper(ControlCommand::Kind::kGripperOpen);
    case Phase::kToPick:
      return joint_move(above_pick_);
    case Phase::kDescendPick:
      return line(led(at_pick_, sag_->empty_rad));
    case Phase::kGrasp:
      return gripper(ControlCommand::Kind::kGripperClose);
    case Phase::kLiftPick:
      return line(above_pick_);
    case Phase::kToPlace:
      return joint_move(above_place_);
    case Phase::kDescendPlace:
      return line(led(at_place_, sag_->loaded_rad));
    case Phase::kRelease:
      return gripper(ControlCommand::Kind::kGripperOpen);
    case Phase::kLiftPlace:
      return line(above_place_);
    case Phase::kClearView:
      return joint_move(clear_);
    default:
      return std::nullopt;
  }
}

std::optional<ControlCommand> PickPlace::step(TimePoint now, const ControllerState& state) {
  if (finished() || phase_ == Phase::kIdle) return std::nullopt;
  if (!leg_started_) return begin_leg(now, state);
  // Anything but idle or moving means someone else stopped the arm (a fault, an e-stop, a stop
  // from armlabctl, torque off): the task ends there and says why. A hold from before this motion
  // began (the stop that ended the one before, a block skipped) is ready for the next move.
  const bool earlier_hold =
      state.safety == SafetyState::kHolding && began_at_ && state.last_transition.time < *began_at_;
  if (state.safety != SafetyState::kIdle && state.safety != SafetyState::kMoving && !earlier_hold) {
    return fail("the arm was stopped: " +
                    control::TelemetryWriter::describe(state.last_transition, model_.joint_names()),
                state);
  }
  if (state.refused_command_id == leg_command_id_) {
    return fail(std::string("the controller refused the command: ") +
                    control::to_string(state.last_refusal.reason),
                state);
  }
  const bool carrying = phase_ >= Phase::kLiftPick && phase_ <= Phase::kDescendPlace;
  if (carrying && state.gripper == arm::GripperStatus::kClosed) {
    lost_block_ = true;
    return fail("the block slipped out of the gripper: the fingers closed", state);
  }

  bool leg_done = false;
  if (leg_move_id_ != 0) {
    leg_done =
        move_finished(state, leg_move_id_) ||
        (blend_at_ != TimePoint{0} && now >= blend_at_ && state.safety == SafetyState::kMoving);
  } else if (phase_ == Phase::kGrasp) {
    if (state.gripper == arm::GripperStatus::kClosed) {
      lost_block_ = true;
      return fail("the fingers closed on nothing: the block is not there", state);
    }
    leg_done = state.gripper == arm::GripperStatus::kHolding;
  } else {
    leg_done = state.gripper == arm::GripperStatus::kOpen;
    if (phase_ == Phase::kRelease && state.gripper == arm::GripperStatus::kMoving) {
      const double finger = arm::finger_from_servo_rad(arm::gripper_geometry(model_.gripper),
                                                       state.measured.gripper_position_rad);
      leg_done = finger - model_.gripper.pad_m >= block_side_m_ / 2 + config_.release_clearance_m;
    }
  }
  if (!leg_done) {
    if (now > leg_deadline_) {
      return fail(leg_move_id_ != 0 ? "the move did not finish in time"
                                    : "the gripper did not stall or open in time",
                  state);
    }
    return std::nullopt;
  }
  if (phase_ == Phase::kDescendPick || phase_ == Phase::kDescendPlace) {
    bool still = false;
    if (!settled(now, state, &still)) return std::nullopt;
    // At rest, the arm's error from its goal is the sag (not yet, while it still moves: the lag).
    // The waist and the wrist's rotate carry no weight: what they miss by is friction, either way.
    if (still && config_.lead_sag) {
      JointArray sag{};
      for (const std::size_t j : kLoadBearing)
        sag[j] = state.measured.position_rad[j] - state.commanded.position_rad[j];
      (phase_ == Phase::kDescendPick ? sag_->empty_rad : sag_->loaded_rad) = sag;
    }
    if (still && !corrected_) {
      corrected_ = true;
      if (auto correction = correct_sag(now, state)) return correction;
    }
  }
  corrected_ = false;

  phase_ = static_cast<Phase>(static_cast<int>(phase_) + 1);
  if (phase_ == Phase::kClearView && !backing_off_) phase_ = Phase::kDone;
  leg_started_ = false;
  if (phase_ == Phase::kDone) return std::nullopt;
  return begin_leg(now, state);
}

}  // namespace armlab::planner
