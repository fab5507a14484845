#pragma once
// The motions of one pick and one place, as a step function: given where a block is and where it
// goes (world frame), PickPlace opens the gripper, moves above the block, goes straight down,
// closes until the fingers stall on the block, lifts straight up, moves above the place, goes
// straight down, lets go and lifts away. Each leg is planned when it starts, from the goal the
// controller holds then (joint moves jerk-limited, vertical legs Cartesian lines), and handed to
// the controller as a command; the next leg starts when the controller reports the move
// finished (and, before the fingers act, the arm has settled). Every IK target is solved in
// start(), so a place the arm cannot reach is refused before anything moves.
//
// The same object runs in lockstep (called once per control tick on the virtual clock) and in
// realtime (a planner thread calling it every few ms on the monotonic clock): step(now, state) is
// all it sees of the world. Not for the control tick (planning a line runs hundreds of IK
// solutions); it allocates only for its error message.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "armlab/control/controller.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/trajectory/cartesian_line.hpp"

namespace armlab::planner {

using kinematics::JointArray;

// One source of command IDs for everything that talks to one controller (the controller echoes
// them back in its state; they must not repeat).
struct CommandIds {
  std::uint32_t next = 1;
  std::uint32_t take() { return next++; }
};

// A motion that ends early never leaves the arm finishing a move nobody is watching: a stop (brake
// to rest) when the arm is moving, nothing otherwise.
std::optional<control::ControlCommand> stop_if_moving(const control::ControllerState& state,
                                                      CommandIds& ids);

// A block's pose on the board (world frame, metres): its centre, and its yaw about z (a cube
// looks the same every quarter turn, so only yaw mod 90 deg matters).
struct BlockPose {
  Vec3 centre_m = Vec3::Zero();
  double yaw_rad = 0.0;
  double side_m = 0.038;
};

// Whether a block rests on the board, not on another block (its bottom within 10 mm of the board).
bool rests_on_board(const BlockPose& pose);

struct PickPlaceRequest {
  BlockPose pick;
  // Close the fingers on the block's other pair of faces, not the usual one
  // (usual_grasp_axis_rad(), grasp_choice.hpp): the wrist turns a quarter more for the pick.
  bool pick_other_faces = false;
  // Where the block's centre goes, and its yaw there.
  Vec3 place_centre_m = Vec3::Zero();
  double place_yaw_rad = 0.0;
  // Let go with the fingers on the block's other pair of faces at the place (a block put between
  // neighbours: the fingers go down on the sides that face away from them).
  bool place_other_faces = false;
  // The moves between blocks (to above the pick, and from there to above the place) pass with the
  // tool at least this high (world z; transit.hpp): the poses above the two are raised to it, as
  // far as the arm reaches. 0: at the hover height above each.
  double transit_z_m = 0.0;
};

struct PickPlaceConfig {
  double hover_m = 0.07;                // approach and retreat: this far above the grasp point
  double grasp_above_centre_m = 0.005;  // the tool point a little above the block's centre
  double release_drop_m = 0.003;        // let go with the block's bottom this far above its support
  double gripper_effort = 1.0;          // fraction of the gripper's grasp PWM
  // Letting go ends, and the lift away starts, once each pad is this far off the block's faces;
  // the fingers open the rest of the way on the way up.
  double release_clearance_m = 0.004;
  // After the moves down, before the fingers close or open: fingers that act while the arm still
  // rings from the move grasp off-centre or drop the block askew. Settled is every joint measured
  // slower than settle_speed for settle_min_s in a row, and at most settle_s after the move
  // ended (a servo whose reading chatters must not hold the task up). The other legs follow each
  // other at once.
  double settle_s = 0.25;
  double settle_min_s = 0.03;
  double settle_speed_rad_s = 0.03;
  double gripper_timeout_s = 3.0;      // the fingers must stall (or open) within this
  double move_timeout_margin_s = 3.0;  // a move must finish within its duration plus this
  trajectory::CartesianLimits line_limits{0.20, 1.0, 10.0};
  // Lead the two descents by the servos' sag: gravity bends the shoulder, elbow and wrist a degree
  // or two below their goals (a P-controlled servo holds a load with a steady error), 10 mm at
  // the tool. Each settle measures it; the next descent of its kind (to a block, or to a place
  // with one in the fingers) aims that much the other way, so the tool ends where it was asked.
  // Off: on the arm with hidden differences (backlash, joint offsets) it stacked worse (35 of 50
  // against 43), and runs with it met velocity faults not yet understood (docs/tasks.md).
  bool lead_sag = false;
  // The final correction: once the descent to a block standing on another has come to rest with
  // the tool more than this far below its goal (the sag, measured where it is: 10-16 mm at a far
  // reach; the fingers would close on the block below too), one small move sets the shoulder,
  // elbow and wrist that far past their goals, and the fingers close after it settles. Only a
  // tool too low is corrected; over the board a low tool costs nothing. Not at places: the block
  // in the fingers rests on the one below by then, and a correction from there tilts it (stack
  // 'em high: 3 of 25 stacked with it, 18 without). 0: none.
  double correct_sag_above_m = 0.004;
  // The last this-much of each lift blends into what follows (the move to the place, or the next
  // block's move), without stopping at the top: by then a carried block's bottom is above the
  // large blocks beside it, and the open fingers are above the block they let go of.
  double lift_blend_m = 0.025;
};

// The arm's sag (measured minus commanded joints, at rest; PickPlaceConfig::lead_sag) at the last
// settle on a block (fingers empty) and on a place (a block in them). One per run, shared by its
// motions, so each descent is led by the last one measured, whichever motion measured it.
struct ArmSag {
  std::optional<JointArray> empty_rad;
  std::optional<JointArray> loaded_rad;
};

class PickPlace {
 public:
  enum class Phase : std::uint8_t {
    kIdle,
    kOpen,
    kToPick,
    kDescendPick,
    kGrasp,
    kLiftPick,
    kToPlace,
    kDescendPlace,
    kRelease,
    kLiftPlace,
    kClearView,  // back_off() only: out of the camera's way
    kDone,
    kFailed
  };

  // `sag`: where the sag is kept (nullptr: in this motion, for its own descents).
  PickPlace(const kinematics::RobotModel& model, CommandIds& ids, PickPlaceConfig config = {},
            ArmSag* sag = nullptr);

  // Solves the four poses (above and at the pick, above and at the place) from `current_rad`.
  // An error names the pose and why (unreachable, which joint limit); nothing has moved then.
  Status start(const PickPlaceRequest& request, const JointArray& current_rad);
  // Moves the place (the block's centre there, and its yaw) of a motion under way, while the arm
  // has not yet headed for it (a stack's top seen again after the pick): re-solves the two place
  // poses. An error keeps the old ones and names the pose.
  Status retarget_place(const Vec3& place_centre_m, double place_yaw_rad);
  // After a failed grasp: opens the fingers, lifts them straight up by the hover height, and moves
  // the arm to `clear_rad` (a pose that hides little of the board), so the camera can find the
  // block again. From `current_rad`, the arm's goal now. An error (the lift out of reach) starts
  // nothing.
  Status back_off(const JointArray& current_rad, const JointArray& clear_rad);

  // Advances the sequence; returns the command to submit now, if any. When the arm is stopped by
  // anything else (fault, e-stop, a stop, torque off), a command is refused, the grasp closes on
  // nothing, the block slips or a leg times out, it goes to kFailed, error() says what happened
  // and where, and if the arm is still moving the command returned is a stop.
  std::optional<control::ControlCommand> step(TimePoint now, const control::ControllerState& state);

  const PickPlaceConfig& config() const { return config_; }
  Phase phase() const { return phase_; }
  bool finished() const { return phase_ == Phase::kDone || phase_ == Phase::kFailed; }
  bool succeeded() const { return phase_ == Phase::kDone; }
  const std::string& error() const { return error_; }
  // The phase the motion failed in (kIdle while it has not failed).
  Phase failed_in() const { return failed_in_; }
  // It failed because the block is not in the fingers: the grasp closed on nothing, or the block
  // slipped out (not a stop, a refusal or a timeout).
  bool lost_block() const { return lost_block_; }

 private:
  struct Pose {
    Vec3 tool_base_m = Vec3::Zero();  // tool point, base frame
    double psi_rad = 0.0;
    double wrist_rotate_rad = 0.0;
    JointArray q_rad{};
  };

  struct Want {
    const char* what;
    Vec3 at;
    double yaw;
    Pose* out;
    bool other_faces = false;  // the wrist a quarter turn more: the other pair of faces
    bool above = false;        // a pose above a block, raised for the transit (solve_above)
  };
  // When (s into it) a lift has raised the tool by rise_m: where it may hand over to the next
  // leg. Its duration when it never does.
  double time_risen(const trajectory::Trajectory& lift, double rise_m) const;
  // After a move down: whether the arm has come to rest (or the settle time is up). `still`: it
  // has come to rest, not run out of time.
  bool settled(TimePoint now, const control::ControllerState& state, bool* still = nullptr);
  // The pose a descent to `target` aims at: moved against the sag measured at the last settle of
  // its kind (`sag`), so the arm, sagging as much, ends at the target.
  Pose led(const Pose& target, const std::optional<JointArray>& sag);
  // The final correction after a descent came to rest (PickPlaceConfig::correct_sag_above_m): the
  // move, or nothing when the tool is where it should be.
  std::optional<control::ControlCommand> correct_sag(TimePoint now,
                                                     const control::ControllerState& state);
  // `c` becomes this leg's command (issued now, a fresh id): no move, blend or settle under way.
  void take_leg(control::ControlCommand& c, TimePoint now);
  // Plans `c`'s trajectory from the state's goal to `to_rad`, taken over from the state's tick.
  trajectory::PlanResult plan_joint_move(control::ControlCommand& c,
                                         const control::ControllerState& state,
                                         const JointArray& to_rad) const;
  // `c` is this leg's move (planned): it is done when the controller finishes it, or times out.
  void track_move(control::ControlCommand& c, TimePoint now);
  // Clears what the last motion left (its error, leg, settle time) for a new one.
  void restart(bool backing_off);
  Result<Pose> solve_pose(const Want& want, const JointArray& near);
  // Solves each pose in turn, each from the one before (the first from `near`).
  Status solve_chain(std::span<const Want> wants, JointArray near);
  // The pose above `want.at` (at the hover height) for a grasp or release: raised to transit_z_,
  // or as near it as the arm reaches.
  Result<Pose> solve_above(const Want& want, const JointArray& near);
  // Above the place and at it, from above the pick.
  Status solve_place(const Vec3& place_centre_m, double place_yaw_rad);
  std::optional<control::ControlCommand> begin_leg(TimePoint now,
                                                   const control::ControllerState& state);
  // Ends the motion with `message`; returns a stop command when the arm is still moving.
  std::optional<control::ControlCommand> fail(std::string message,
                                              const control::ControllerState& state);

  const kinematics::RobotModel& model_;
  CommandIds& ids_;
  PickPlaceConfig config_;
  Phase phase_ = Phase::kIdle;
  Phase failed_in_ = Phase::kIdle;
  bool backing_off_ = false;  // back_off(): the lift ends at clear_, not done
  bool lost_block_ = false;
  bool leg_started_ = false;
  bool corrected_ = false;            // this descent's final correction is done (or was not needed)
  bool pick_on_block_ = false;        // the block picked stands on another
  std::uint32_t leg_command_id_ = 0;  // the current leg's command
  std::uint32_t leg_move_id_ = 0;     // the same, when it is a move (0 for the gripper)
  TimePoint leg_deadline_{0};
  std::optional<TimePoint>
      began_at_;               // this motion's first leg (a hold from before it is not ours)
  TimePoint blend_at_{0};      // a lift hands over to the next leg at this time (0: at its end)
  double block_side_m_ = 0.0;  // of the block picked: how far the fingers open to let go of it
  TimePoint settled_at_{0};    // when the finished move's settle time ends (0: not finished yet)
  TimePoint still_since_{0};   // since when every joint has been measured still (0: moving)
  Pose above_pick_, at_pick_, above_place_, at_place_, clear_;
  ArmSag own_sag_;
  ArmSag* sag_;                     // own_sag_, or the run's
  bool place_other_faces_ = false;  // the request's, kept for retarget_place
  double transit_z_m_ = 0.0;        // the request's, kept for retarget_place
  std::string error_;
};

const char* to_string(PickPlace::Phase phase);

// The wrist rotate that turns the fingers square to a block of yaw `yaw_world_rad` for a vertical
// grasp at `tool_base_m` (base frame): of the equivalent quarter turns, the one nearest zero.
double wrist_rotate_for_yaw(const kinematics::RobotModel& model, const Vec3& tool_base_m,
                            double yaw_world_rad);
// The world yaw the fingers close along with that wrist rotate: of the block's two face axes
// (yaw_world_rad mod 90 deg), the one nearest the arm's own at wrist rotate zero. Not the block's
// yaw itself: which face axis is usual depends on where the block is.
double usual_grasp_axis_rad(const kinematics::RobotModel& model, const Vec3& tool_base_m,
                            double yaw_world_rad);

}  // namespace armlab::planner
