#include "armlab/cell/cell_vision.hpp"

#include <chrono>
#include <optional>
#include <utility>

namespace armlab::cell {

CellVision::CellVision(const kinematics::RobotModel& robot, const camera::BoardConfig& board,
                       const CellVisionOptions& options)
    : perception_(robot, board, options.perception),
      world_(options.world),
      look_period_(from_seconds(options.look_period_s)) {}

bool CellVision::grab(Cell& cell) {
  switch (cell.camera().grab(cell.now(), frame_)) {
    case camera::GrabResult::kFrame:
      return true;
    case camera::GrabResult::kError:
      last_error_ = cell.camera().last_error();
      return false;
    case camera::GrabResult::kNotReady:
    case camera::GrabResult::kEnd:
      return false;
  }
  return false;
}

Result<vision::ExtrinsicCalibration> CellVision::calibrate(Cell& cell,
                                                           const std::function<void()>& advance,
                                                           int attempts) {
  std::optional<Result<vision::ExtrinsicCalibration>> result;
  // A frame every camera period; give up after a second's worth of control periods per attempt.
  for (int tries = 0, waited = 0; tries < attempts && waited < attempts * 1000; ++waited) {
    if (grab(cell)) {
      ++tries;
      result = perception_.calibrate(frame_);
      if (*result) break;
    }
    advance();
  }
  // (Said after the wait, so a camera error met during it is in the message.)
  if (!result)
    return make_error("no camera frame came: " +
                      (last_error_.empty() ? "the camera is silent" : last_error_));
  if (*result) world_.clear();
  return std::move(*result);
}

bool CellVision::poll(Cell& cell) {
  if (cell.now() < next_look_ || !perception_.calibration()) return false;
  if (!grab(cell)) return false;
  next_look_ = cell.now() + look_period_;
  const control::ControllerState& state = cell.controller().state();
  const auto& q = state.measured.position_rad;
  // (Wall time, for the metrics only: nothing decides on it, so lockstep stays deterministic.)
  const auto t0 = std::chrono::steady_clock::now();
  const vision::BlockDetections& found = perception_.detect(frame_, q);
  world_.update(found, perception_.arm_mask(), frame_.intrinsics,
                perception_.calibration()->T_world_camera);
  detect_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++looks_;
  return true;
}

bool CellVision::watch(Cell& cell) {
  if (perception_.calibration()) return poll(cell);
  if (cell.now() < next_look_ || !grab(cell)) return false;
  next_look_ = cell.now() + look_period_;
  if (perception_.calibrate(frame_)) world_.clear();
  return true;
}

bool CellVision::look(Cell& cell, const std::function<bool()>& keep_going,
                      const std::function<void()>& advance, int frames) {
  // Each look waits for the next frame and the look period (a bounded wait: 2 s of periods).
  for (int seen = 0, waited = 0; seen < frames && waited < frames * 400; ++waited) {
    if (!keep_going()) return false;
    if (poll(cell)) ++seen;
    advance();
  }
  return true;
}

std::vector<std::string> CellVision::colour_names() const {
  std::vector<std::string> names;
  for (const auto& colour : perception_.blocks().options().colours) names.push_back(colour.name);
  return names;
}

}  // namespace armlab::cell
