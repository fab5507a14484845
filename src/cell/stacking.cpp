#include "armlab/cell/stacking.hpp"

#include <Eigen/Geometry>
#include <optional>

#include "armlab/cell/motion.hpp"
#include "armlab/cell/task_run.hpp"
#include "armlab/planner/block_tracker.hpp"
#include "armlab/planner/stack_plan.hpp"
#include "armlab/planner/stack_task.hpp"

namespace armlab::cell {
namespace {

std::string colour_of(const CellVision& vision, int colour) {
  const auto& classes = vision.perception().blocks().options().colours;
  if (colour < 0 || static_cast<std::size_t>(colour) >= classes.size()) return "unknown colour";
  return classes[static_cast<std::size_t>(colour)].name;
}

planner::BoardBlock board_block(const vision::WorldBlock& seen, double large_side_m) {
  const planner::BlockPose pose = planner::pose_of(seen);
  planner::BoardBlock b;
  b.T_world_block = Transform::Identity();
  b.T_world_block.translate(pose.centre_m);
  b.T_world_block.rotate(Eigen::AngleAxisd(pose.yaw_rad, Vec3::UnitZ()));
  b.side_m = seen.side_m;
  b.large = seen.side_m >= large_side_m - 1e-6;
  return b;
}

}  // namespace

StackingResult run_stacking(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                            const StackingRequest& request, const CellDriver& driver) {
  StackingResult result;
  // From where the arm is (sleep, at the start) and from the look pose.
  result.status = survey(cell, vision, ids, driver, request.looks_before, "pick");
  if (!result.status.empty()) return result;
  const auto& sides = vision.perception().blocks().options().block_sides_m;
  const double large_side = sides.empty() ? 0.0 : *std::max_element(sides.begin(), sides.end());

  // What the camera trusts now is what the planner plans with; the tracker follows the same list.
  std::vector<vision::WorldBlock> seen;
  for (const vision::WorldBlock& b : vision.world().blocks()) {
    if (planner::trusted(b, request.sightings_to_plan)) seen.push_back(b);
  }
  std::vector<planner::BoardBlock> board;
  planner::BlockTracker tracker;
  for (const vision::WorldBlock& b : seen) {
    board.push_back(board_block(b, large_side));
    tracker.follow(b);
  }
  auto stacks = planner::plan_stacks(board, request.tags_m, request.height,
                                     cell.robot().T_world_base.translation());
  result.stacks_planned = stacks.size();
  driver.say("the camera sees " + std::to_string(seen.size()) + " blocks; " +
             std::to_string(stacks.size()) + " stack" + (stacks.size() == 1 ? "" : "s") +
             " to build");
  if (stacks.empty()) {
    result.status = "no stack to build: fewer than " + std::to_string(request.height) +
                    " large blocks seen standing on the board, or no free tag";
    return result;
  }

  result.ok = true;
  planner::ArmSag sag;  // measured at each settle, leads the next descent (pick_place.hpp)
  for (std::size_t k = 0; k < stacks.size() && result.ok; ++k) {
    std::string which;
    for (const std::size_t b : stacks[k].blocks) {
      which += (which.empty() ? "" : ", ") + colour_of(vision, seen[b].colour) + " at " +
               format_mm(seen[b].top_centre_world_m);
    }
    driver.say("stack " + std::to_string(k + 1) + " of " + std::to_string(stacks.size()) +
               " on the tag at " + format_mm(stacks[k].base_m) + ": " + which);
    planner::StackTask task(cell.robot(), ids, tracker, stacks[k], {}, &sag);
    const std::string stopped = drive_task(cell, vision, tracker, task, ids, driver);
    result.blocks_placed += task.placed();
    result.placed_unseen += task.placed_unseen();
    stacks[k].blocks = task.order();  // its top is the block it took last
    result.retries.insert(result.retries.end(), task.retries().begin(), task.retries().end());
    result.landing_misses_m.insert(result.landing_misses_m.end(), task.landing_misses_m().begin(),
                                   task.landing_misses_m().end());
    result.ok = task.succeeded();
    result.status = stopped.empty() ? task.status() : stopped;
  }
  if (!result.ok) return result;

  if (const std::string failed =
          move_joints(cell, ids.take(), driver, cell.robot().sleep_rad, "back to the sleep pose");
      !failed.empty()) {
    result.ok = false;
    result.status = "the stacks are built but going to the sleep pose failed: " + failed;
    return result;
  }
  result.parked = true;

  // From the sleep pose the camera sees the tags (the look pose's upper arm may hide one): each
  // stack's top block where it was put.
  if (!vision.look(cell, driver.keep_going, driver.advance, request.looks_after)) {
    result.ok = false;
    result.status = "interrupted: while looking at the stacks, after the last place";
    return result;
  }
  tracker.update(vision.world().blocks());
  for (std::size_t k = 0; k < stacks.size(); ++k) {
    const std::size_t top = stacks[k].blocks.back();
    const auto pose = tracker.locate(top);
    const double expected_top =
        stacks[k].base_m.z() + static_cast<double>(stacks[k].blocks.size()) * seen[top].side_m;
    const bool standing = tracker.confirmed(top) && pose &&
                          std::abs(pose->centre_m.z() + pose->side_m / 2 - expected_top) <=
                              planner::kStackedTolerance_m &&
                          (pose->centre_m - stacks[k].base_m).head<2>().norm() <=
                              planner::kStackedTolerance_m + 0.5 * pose->side_m;
    if (standing) {
      ++result.stacks_seen_standing;
    } else {
      result.ok = false;
      result.status = "stack " + std::to_string(k + 1) + " on the tag at " +
                      format_mm(stacks[k].base_m) + " is not standing: its top block is " +
                      (pose ? "at " + format_mm(pose->centre_m) : std::string("not seen"));
    }
  }
  driver.say("the camera sees " + std::to_string(result.stacks_seen_standing) + " of " +
             std::to_string(stacks.size()) + " stacks standing");
  if (result.ok) {
    result.status = "stacked " + std::to_string(result.blocks_placed) + " blocks in " +
                    std::to_string(stacks.size()) + " stack" + (stacks.size() == 1 ? "" : "s") +
                    ", each seen standing";
  }
  return result;
}

}  // namespace armlab::cell
