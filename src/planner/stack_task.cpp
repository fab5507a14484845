#include "armlab/planner/stack_task.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

namespace armlab::planner {
namespace {

// How far a placed block may sit from where it was put (the arm's few mm of sag, the drop on
// release) before the stack counts as not standing.
constexpr double kPlaceTolerance_m = 0.010;

}  // namespace

StackTask::StackTask(const kinematics::RobotModel& model, CommandIds& ids, BlockLocator locate,
                     StackRequest request, PickPlaceConfig config)
    : model_(model),
      locate_(std::move(locate)),
      request_(std::move(request)),
      motion_(model, ids, config) {
  done_ = request_.blocks.empty();
}

bool StackTask::start_next(const control::ControllerState& state) {
  const std::size_t index = request_.blocks[next_];
  const auto block = locate_(index);
  if (!block) {
    failed_ = true;
    error_ = which() + " cannot be found";
    return false;
  }
  PickPlaceRequest r;
  r.pick = *block;
  r.place_yaw_rad = request_.yaw_rad;
  r.place_centre_m = request_.base_m + Vec3(0, 0, block->side_m / 2);
  if (next_ > 0) {
    // On the block placed before, where it is now.
    const std::size_t below_index = request_.blocks[next_ - 1];
    const auto below = locate_(below_index);
    const double expected_top = request_.base_m.z() + static_cast<double>(next_) * block->side_m;
    if (!below ||
        std::abs(below->centre_m.z() + below->side_m / 2 - expected_top) > kPlaceTolerance_m) {
      failed_ = true;
      error_ = which() + ": the block placed before is " +
               (below ? "at " + format_mm(below->centre_m) : std::string("gone")) +
               ", its top not at " + std::to_string(static_cast<int>(expected_top * 1e3)) +
               " mm: the stack fell or was moved; clear it and run again";
      return false;
    }
    r.place_centre_m = below->centre_m + Vec3(0, 0, (below->side_m + block->side_m) / 2);
    r.place_yaw_rad = below->yaw_rad;
  }
  placing_m_ = r.place_centre_m;
  if (const Status st = motion_.start(r, state.commanded.position_rad); !st) {
    failed_ = true;
    error_ = which() + ": " + st.error().message;
    return false;
  }
  moving_ = true;
  return true;
}

std::optional<control::ControlCommand> StackTask::step(TimePoint now,
                                                       const control::ControllerState& state) {
  if (finished()) return std::nullopt;
  if (!moving_ && !start_next(state)) return std::nullopt;
  auto command = motion_.step(now, state);
  if (motion_.succeeded()) {
    // Look again: the block must be where it was put (the last one too).
    moving_ = false;
    const auto placed = locate_(request_.blocks[next_]);
    if (!placed || (placed->centre_m - placing_m_).norm() > kPlaceTolerance_m) {
      failed_ = true;
      error_ = which() + ": let go at " + format_mm(placing_m_) + " but it is " +
               (placed ? "at " + format_mm(placed->centre_m) : std::string("gone")) +
               ": it slid or fell";
      return command;
    }
    if (++next_ == request_.blocks.size()) done_ = true;
  } else if (motion_.phase() == PickPlace::Phase::kFailed) {
    failed_ = true;
    error_ = which() + ": " + motion_.error();
  }
  return command;
}

std::string StackTask::which() const {
  return "block " + std::to_string(next_ + 1) + " of " + std::to_string(request_.blocks.size());
}

std::string StackTask::status() const {
  if (failed_) return "failed: " + error_;
  if (done_) return "stacked " + std::to_string(request_.blocks.size()) + " blocks";
  if (!moving_)
    return std::to_string(next_) + " of " + std::to_string(request_.blocks.size()) + " placed";
  return which() + ": " + to_string(motion_.phase());
}

}  // namespace armlab::planner
