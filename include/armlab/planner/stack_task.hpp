#pragma once
// Stacks blocks one on another: picks each block in turn (PickPlace) and puts it on the one placed
// before, the first on a given spot on the board. Where a block is comes from the block tracker
// (what the camera sees, block_tracker.hpp), asked right before its pick, and for the block below
// again once the next block is in the gripper (the arm is away from the stack then, so the camera
// has looked at it since it was put): a block that moved (nudged, or the stack settled) is taken
// where it is now, and a stack that fell is seen to have fallen before anything goes on it.
// A grasp that closes on nothing, a block that slips from the fingers on the way, or a block no
// longer where it was seen (knocked over) is tried again, at most kMaxGraspRetries times a block:
// the fingers open and lift, the arm moves out of the camera's view (the look pose), and once a
// frame has seen the block again, anywhere on the board, it is picked where it is now.
//
// World frame, metres. Not for the control tick (see task.hpp).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armlab/planner/block_tracker.hpp"
#include "armlab/planner/grasp_choice.hpp"
#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/task.hpp"
#include "armlab/planner/transit.hpp"

namespace armlab::planner {

struct StackRequest {
  std::vector<std::size_t> blocks;  // bottom first
  Vec3 base_m = Vec3::Zero();  // the spot on the board under the stack (z: the board's surface)
  double yaw_rad = 0.0;        // of the bottom block
  // The blocks may go in any order among those of one size (no colour order asked): a block the
  // fingers cannot reach freely on either pair of faces then waits until a neighbour has gone.
  bool any_order = false;
  // The stack's neighbours lie along this world direction (a block of a line; empty: none near):
  // the fingers let go closing across it, so they go down beside the block, not into the gaps.
  std::optional<double> neighbours_along_rad;
};

// How far a placed block may sit from where it was put (the arm's few mm of sag, the drop on
// release) before the stack counts as not standing.
inline constexpr double kStackedTolerance_m = 0.010;
inline constexpr int kMaxGraspRetries = 2;
// How long the camera has, from the look pose, to see a block again after a failed grasp.
inline constexpr double kRefindTimeout_s = 3.0;

class StackTask final : public Task {
 public:
  // The request's indices are the tracker's.
  // `sag`: the run's (PickPlace), or nullptr for the task's own.
  StackTask(const kinematics::RobotModel& model, CommandIds& ids, BlockTracker& blocks,
            StackRequest request, PickPlaceConfig config = {}, ArmSag* sag = nullptr);

  std::optional<control::ControlCommand> step(TimePoint now,
                                              const control::ControllerState& state) override;
  bool finished() const override { return done_ || failed_; }
  bool succeeded() const override { return done_; }
  std::string status() const override;

  std::size_t placed() const { return next_; }
  // Places made on a block below that no frame had seen since it was put (the arm hid it).
  std::size_t placed_unseen() const { return placed_unseen_; }
  // How far (horizontally) each block placed came to rest from where it was aimed, as the camera
  // saw it before the next block went on it: the arm's placing error.
  const std::vector<double>& landing_misses_m() const { return landing_misses_m_; }
  // Every grasp tried again, and why ("block 1 of 3: while grasping: the fingers closed on ...").
  const std::vector<std::string>& retries() const { return retries_; }
  std::size_t size() const { return request_.blocks.size(); }
  // The blocks bottom first, in the order they go (with any_order, as taken so far).
  const std::vector<std::size_t>& order() const { return request_.blocks; }
  // The block being moved now (while not finished).
  std::size_t current_block() const { return request_.blocks[next_]; }
  const PickPlace& motion() const { return motion_; }

 private:
  bool start_next(TimePoint now, const control::ControllerState& state);
  // After a grasp on nothing or a slip: backs off to try again, if tries are left; false
  // otherwise.
  bool retry_grasp(TimePoint now, const control::ControllerState& state);
  // Backs off out of the camera's view and searches the board for the block again (`why` goes
  // in the retries), if tries are left; false otherwise.
  bool look_again(TimePoint now, const control::ControllerState& state, std::string why);
  // With any_order: of the blocks still to go of the next one's size, the first whose better
  // grasp has room, else the roomiest, is swapped in to go next.
  void take_roomiest_next();
  // How high the moves to block `block` (tracker index `index`) and from it to `place_centre_m`
  // must pass over the blocks around (transit.hpp); 0 when the hover height clears them.
  double transit_z_for(const BlockPose& block, std::size_t index, const Vec3& place_centre_m,
                       const control::ControllerState& state) const;
  // The two grasps of `block` (tracker index `index`) among the blocks around it.
  GraspClearance grasp_for(const BlockPose& block, std::size_t index) const;
  // Once the block is in the gripper: the block below as seen now, and the place moved onto it.
  bool aim_at_below();
  // Where the top of the stack should be before block next_ goes on it: the base plus the sides of
  // the blocks placed (a small block on two large ones goes on at 76 mm, not at 3 x 25).
  double expected_top_m() const { return request_.base_m.z() + placed_height_m_; }
  // True when `below` tops the stack where it should; otherwise fails the task, saying so.
  bool check_below(const std::optional<BlockPose>& below);
  std::string which() const;  // "block 2 of 3"

  const kinematics::RobotModel& model_;
  CommandIds& ids_;
  BlockTracker& blocks_;
  StackRequest request_;
  PickPlace motion_;
  std::size_t next_ = 0;           // blocks placed so far
  double placed_height_m_ = 0.0;   // their sides, summed
  Vec3 placing_m_ = Vec3::Zero();  // where the block being moved goes
  Vec3 put_m_ = Vec3::Zero();      // where the last block placed was aimed
  // Added to each place on the block below: minus how far the last one landed from its aim.
  Vec3 place_correction_m_ = Vec3::Zero();
  double placing_yaw_rad_ = 0.0;
  double side_m_ = 0.0;  // of the block being moved
  bool moving_ = false;
  // A grasp failed: backing off (motion_ runs PickPlace::back_off), then waiting to see the block.
  enum class Retry : std::uint8_t { kNone, kBackingOff, kLooking };
  Retry retry_ = Retry::kNone;
  TimePoint looking_since_{0};
  int block_retries_ = 0;  // of the block being moved
  std::vector<std::string> retries_;
  std::vector<double> landing_misses_m_;
  bool aimed_ = false;  // the place was set from a look at the block below since it was put
  std::size_t placed_unseen_ = 0;
  bool done_ = false;
  bool failed_ = false;
  std::string error_;
};

}  // namespace armlab::planner
