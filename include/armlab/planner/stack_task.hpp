#pragma once
// Stacks blocks one on another: picks each block in turn (PickPlace) and puts it on the one placed
// before, the first on a given spot on the board. Where a block is comes from a locator, asked
// right before its pick and again for the block below before each place, so a block that moved
// (nudged, or the stack settled) is taken where it is now. In the simulator the locator reads the
// ground truth; on the arm it is the vision's world model.
//
// World frame, metres. Not for the control tick (see task.hpp).

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/task.hpp"

namespace armlab::planner {

// Where block `index` is now, or nothing when it cannot be found.
using BlockLocator = std::function<std::optional<BlockPose>(std::size_t index)>;

struct StackRequest {
  std::vector<std::size_t> blocks;  // bottom first
  Vec3 base_m = Vec3::Zero();  // the spot on the board under the stack (z: the board's surface)
  double yaw_rad = 0.0;        // of the bottom block
};

class StackTask final : public Task {
 public:
  StackTask(const kinematics::RobotModel& model, CommandIds& ids, BlockLocator locate,
            StackRequest request, PickPlaceConfig config = {});

  std::optional<control::ControlCommand> step(TimePoint now,
                                              const control::ControllerState& state) override;
  bool finished() const override { return done_ || failed_; }
  bool succeeded() const override { return done_; }
  std::string status() const override;

  std::size_t placed() const { return next_; }
  std::size_t size() const { return request_.blocks.size(); }
  // The block being moved now (while not finished).
  std::size_t current_block() const { return request_.blocks[next_]; }
  const PickPlace& motion() const { return motion_; }

 private:
  bool start_next(const control::ControllerState& state);
  std::string which() const;  // "block 2 of 3"

  const kinematics::RobotModel& model_;
  BlockLocator locate_;
  StackRequest request_;
  PickPlace motion_;
  std::size_t next_ = 0;           // blocks placed so far
  Vec3 placing_m_ = Vec3::Zero();  // where the block being moved goes
  bool moving_ = false;
  bool done_ = false;
  bool failed_ = false;
  std::string error_;
};

}  // namespace armlab::planner
