#include "armlab/planner/stack_task.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "armlab/kinematics/forward.hpp"

namespace armlab::planner {
namespace {

// Room enough for the open fingers: past the pads' few mm of positioning error (vision, sag).
constexpr double kGraspRoom_m = 0.010;
// A block seen farther than this from where it was aimed was moved, not misplaced: no correction.
constexpr double kMaxPlaceCorrection_m = 0.010;

}  // namespace

StackTask::StackTask(const kinematics::RobotModel& model, CommandIds& ids, BlockTracker& blocks,
                     StackRequest request, PickPlaceConfig config, ArmSag* sag)
    : model_(model),
      ids_(ids),
      blocks_(blocks),
      request_(std::move(request)),
      motion_(model, ids, config, sag) {
  done_ = request_.blocks.empty();
}

bool StackTask::check_below(const std::optional<BlockPose>& below) {
  const double expected_top = expected_top_m();
  if (below &&
      std::abs(below->centre_m.z() + below->side_m / 2 - expected_top) <= kStackedTolerance_m)
    return true;
  failed_ = true;
  error_ = which() + ": the block placed before is " +
           (below ? "at " + format_mm(below->centre_m) : std::string("gone")) +
           ", its top not at " + std::to_string(static_cast<int>(std::lround(expected_top * 1e3))) +
           " mm: the stack fell or was moved; clear it and run again";
  return false;
}

GraspClearance StackTask::grasp_for(const BlockPose& block, std::size_t index) const {
  const std::vector<BlockPose> around = blocks_.others(index);
  const double usual_axis =
      usual_grasp_axis_rad(model_, model_.T_world_base.inverse() * block.centre_m, block.yaw_rad);
  return choose_grasp(block, usual_axis, around, model_.gripper);
}

double StackTask::transit_z_for(const BlockPose& block, std::size_t index,
                                const Vec3& place_centre_m,
                                const control::ControllerState& state) const {
  const PickPlaceConfig& c = motion_.config();
  const Vec3 up = Vec3::UnitZ();
  const Vec3 tool_now =
      model_.T_world_base * kinematics::fk_pox(model_, state.commanded.position_rad).translation();
  const Vec3 above_pick = block.centre_m + (c.grasp_above_centre_m + c.hover_m) * up;
  const Vec3 above_place =
      place_centre_m + (c.grasp_above_centre_m + c.release_drop_m + c.hover_m) * up;
  // On the way to the block the open fingers' tips hang lowest; carrying it, the block's bottom.
  TransitSpec empty;
  empty.base_m = model_.T_world_base.translation();
  empty.hang_below_m = finger_tips_below_tool_m();
  empty.reach_m = finger_reach_m(model_.gripper);
  TransitSpec carrying = empty;
  carrying.hang_below_m = c.grasp_above_centre_m + block.side_m / 2;
  carrying.reach_m = std::max(block.side_m * std::sqrt(0.5), empty.reach_m);
  const std::vector<BlockPose> around = blocks_.others(index);
  return std::max(transit_height(tool_now, above_pick, around, empty).value_or(0.0),
                  transit_height(above_pick, above_place, around, carrying).value_or(0.0));
}

void StackTask::take_roomiest_next() {
  std::vector<std::size_t>& order = request_.blocks;
  const auto planned = blocks_.locate(order[next_]);
  if (!planned) return;  // start_next says it is gone
  std::size_t best = next_;
  double best_room = -1.0;
  for (std::size_t k = next_; k < order.size(); ++k) {
    const auto block = blocks_.locate(order[k]);
    if (!block || std::abs(block->side_m - planned->side_m) > 1e-3) continue;
    const GraspClearance g = grasp_for(*block, order[k]);
    const double room = std::max(g.usual_m, g.other_m);
    if (room >= kGraspRoom_m) {
      best = k;
      break;
    }
    if (room > best_room) {
      best = k;
      best_room = room;
    }
  }
  std::swap(order[next_], order[best]);
}

bool StackTask::start_next(TimePoint now, const control::ControllerState& state) {
  if (request_.any_order) take_roomiest_next();
  const std::size_t index = request_.blocks[next_];
  const auto block = blocks_.locate(index);
  if (!block) {
    const auto last = blocks_.last_known(index);
    // Knocked over (by the arm, or by a block falling): found again from a fresh look, if it is
    // still on the board.
    if (last && look_again(now, state,
                           "not where it was last seen, at " + format_mm(last->centre_m) +
                               ": looking for it on the whole board"))
      return true;
    failed_ = true;
    error_ = which() + " cannot be found" +
             (last ? " where it was last seen, at " + format_mm(last->centre_m) : std::string()) +
             ": it was moved or knocked over; put it back or clear the board and run again";
    return false;
  }
  PickPlaceRequest r;
  r.pick = *block;
  r.pick_other_faces = grasp_for(*block, index).take_other;
  r.place_yaw_rad = request_.yaw_rad;
  r.place_centre_m = request_.base_m + Vec3(0, 0, block->side_m / 2);
  aimed_ = next_ == 0;
  if (next_ > 0) {
    // On the block placed before, where it was put: aim_at_below() moves the place onto it as
    // seen, once the camera has looked at it again.
    const auto below = blocks_.locate(request_.blocks[next_ - 1]);
    if (!check_below(below)) return false;
    r.place_centre_m = below->centre_m + Vec3(0, 0, (below->side_m + block->side_m) / 2);
    r.place_yaw_rad = below->yaw_rad;
  }
  if (request_.neighbours_along_rad) {
    // The fingers close along the usual axis at the place unless that runs toward the neighbours.
    const double usual = usual_grasp_axis_rad(
        model_, model_.T_world_base.inverse() * r.place_centre_m, r.place_yaw_rad);
    r.place_other_faces =
        std::abs(std::cos(usual - *request_.neighbours_along_rad)) > std::sqrt(0.5);
  }
  r.transit_z_m = transit_z_for(*block, index, r.place_centre_m, state);
  placing_m_ = r.place_centre_m;
  placing_yaw_rad_ = r.place_yaw_rad;
  side_m_ = block->side_m;
  if (const Status st = motion_.start(r, state.commanded.position_rad); !st) {
    failed_ = true;
    error_ = which() + ": " + st.error().message;
    return false;
  }
  blocks_.carrying(index);
  moving_ = true;
  return true;
}

bool StackTask::aim_at_below() {
  const auto below = blocks_.locate(request_.blocks[next_ - 1]);
  if (!check_below(below)) return false;
  // Where the block below came to rest against where it was aimed: the arm's placing error here
  // (its sag, the servos' lag), which the next place, a block higher on the same spot, repeats.
  // Aiming that much the other way lands it centred; left to grow, a 4 mm lean a level topples a
  // stack of five.
  Vec3 miss = below->centre_m - put_m_;
  miss.z() = 0.0;
  landing_misses_m_.push_back(miss.norm());
  if (miss.norm() <= kMaxPlaceCorrection_m) place_correction_m_ = -miss;
  const Vec3 centre =
      below->centre_m + Vec3(0, 0, (below->side_m + side_m_) / 2) + place_correction_m_;
  if (const Status st = motion_.retarget_place(centre, below->yaw_rad); !st) {
    failed_ = true;
    error_ = which() + ": on the block below as seen now: " + st.error().message;
    return false;
  }
  placing_m_ = centre;
  placing_yaw_rad_ = below->yaw_rad;
  aimed_ = true;
  return true;
}

bool StackTask::retry_grasp(TimePoint now, const control::ControllerState& state) {
  if (!motion_.lost_block()) return false;
  return look_again(now, state, motion_.error());
}

bool StackTask::look_again(TimePoint now, const control::ControllerState& state, std::string why) {
  if (block_retries_ >= kMaxGraspRetries) return false;
  if (!motion_.back_off(state.commanded.position_rad, model_.look_rad)) return false;
  // It is beside the pick, or wherever it fell from the fingers: only a frame taken from now on
  // says where it came to rest.
  blocks_.fell(request_.blocks[next_], now);
  ++block_retries_;
  retries_.push_back(which() + ": " + std::move(why));
  retry_ = Retry::kBackingOff;
  moving_ = true;
  return true;
}

std::optional<control::ControlCommand> StackTask::step(TimePoint now,
                                                       const control::ControllerState& state) {
  if (finished()) return std::nullopt;
  if (retry_ == Retry::kLooking) {
    if (blocks_.confirmed(request_.blocks[next_])) {
      retry_ = Retry::kNone;
      moving_ = false;
    } else if (now - looking_since_ > from_seconds(kRefindTimeout_s)) {
      failed_ = true;
      error_ = which() + " is not seen again (" + retries_.back() +
               "): it fell out of reach or off the board; put it back and run again";
      return std::nullopt;
    } else {
      return std::nullopt;
    }
  }
  if (!moving_ && !start_next(now, state)) return std::nullopt;
  // The block is in the gripper and the arm has not yet headed for the place: look at the block
  // below again (seen since it was put) and aim at it as it is.
  if (!aimed_ && motion_.phase() >= PickPlace::Phase::kGrasp &&
      motion_.phase() <= PickPlace::Phase::kLiftPick &&
      blocks_.confirmed(request_.blocks[next_ - 1]) && !aim_at_below()) {
    return stop_if_moving(state, ids_);
  }
  auto command = motion_.step(now, state);
  if (retry_ == Retry::kBackingOff) {
    if (motion_.succeeded()) {
      retry_ = Retry::kLooking;
      looking_since_ = now;
    } else if (motion_.phase() == PickPlace::Phase::kFailed) {
      failed_ = true;
      error_ = which() + ": backing off after a failed grasp: " + motion_.error();
    }
    return command;
  }
  if (motion_.succeeded()) {
    moving_ = false;
    block_retries_ = 0;
    if (!aimed_) ++placed_unseen_;
    BlockPose put;
    put.centre_m = placing_m_;
    put_m_ = placing_m_;
    put.yaw_rad = placing_yaw_rad_;
    put.side_m = side_m_;
    blocks_.released(request_.blocks[next_], put, now);
    placed_height_m_ += side_m_;
    if (++next_ == request_.blocks.size()) done_ = true;
  } else if (motion_.phase() == PickPlace::Phase::kFailed) {
    if (!retry_grasp(now, state)) {
      failed_ = true;
      error_ = which() + ": " + motion_.error();
    }
  }
  return command;
}

std::string StackTask::which() const {
  return "block " + std::to_string(next_ + 1) + " of " + std::to_string(request_.blocks.size());
}

std::string StackTask::status() const {
  if (failed_) return "failed: " + error_;
  if (done_) return "stacked " + std::to_string(request_.blocks.size()) + " blocks";
  if (retry_ == Retry::kLooking) return which() + ": looking for it again";
  if (retry_ == Retry::kBackingOff)
    return which() + ": to try again, " + to_string(motion_.phase());
  if (!moving_)
    return std::to_string(next_) + " of " + std::to_string(request_.blocks.size()) + " placed";
  return which() + ": " + to_string(motion_.phase());
}

}  // namespace armlab::planner
