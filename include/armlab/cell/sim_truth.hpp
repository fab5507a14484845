#pragma once
// What only a simulated cell knows: the ground truth, for scoring, snapshots and the errors
// reported against the truth (an estimate's error, never an input to the arm's decisions once
// vision sees the blocks). Cell::truth() gives it, or null on the hardware body.

#include <vector>

#include "armlab/camera/snapshot.hpp"
#include "armlab/world/blocks.hpp"
#include "armlab/world/world.hpp"

namespace armlab::cell {

// The ground truth of a simulated cell, as MuJoCo has it now.
class SimTruth {
 public:
  virtual ~SimTruth() = default;
  virtual std::vector<sim::BlockState> blocks() = 0;
  virtual sim::ArmTruth arm() = 0;
  // What the scene's camera sees now, with the truth (renders one frame: a few ms).
  virtual camera::Snapshot snapshot() = 0;
  // A person's hand moving the arm toward these joints (world/world.hpp, World::set_hand), as
  // someone teaching it would; nothing lets go.
  virtual void guide_arm(const std::optional<kinematics::JointArray>& joints_rad) = 0;
};

}  // namespace armlab::cell
