#pragma once
// The camera's view of a cell, kept up to date from the thread that drives the cell: frames from
// the cell's camera, the board's tags to calibrate it, the blocks in each frame (the arm masked at
// the joints the controller measured when the frame was due) into the world model. What the
// planner reads instead of any ground truth: the same on every body (lockstep, realtime sim,
// hardware), since all it sees of the cell is Cell (cell.hpp), never SimTruth.
//
// poll() looks at most once a `look_period_s` of the cell's clock (a vision thread keeping up at
// that rate; in lockstep, rendering and detecting every 30 Hz frame would cost more than the rest
// of the run). Planner side; allocates; not thread-safe.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/cell/cell.hpp"
#include "armlab/core/result.hpp"
#include "armlab/vision/perception.hpp"
#include "armlab/vision/world_model.hpp"

namespace armlab::cell {

struct CellVisionOptions {
  vision::PerceptionOptions perception;
  vision::WorldModelOptions world;
  double look_period_s = 0.2;
};

class CellVision {
 public:
  CellVision(const kinematics::RobotModel& robot, const camera::BoardConfig& board,
             const CellVisionOptions& options = {});

  // The camera pose from the tags in the cell's newest frame; advances the cell (with `advance`)
  // until a frame comes, at most `attempts` frames until one calibrates. The world model starts
  // over (its blocks were placed with the old pose).
  Result<vision::ExtrinsicCalibration> calibrate(Cell& cell, const std::function<void()>& advance,
                                                 int attempts = 3);
  // Looks when a look is due: grabs the cell's frame, detects the blocks, updates the world model.
  // True when the world model changed. A camera error is kept (last_error()) and the look skipped.
  bool poll(Cell& cell);
  // Looks `frames` times in a row (advancing the cell in between), so the world model has seen
  // each block that often: what a task does before it plans. Stops early, returning false, when
  // `keep_going` says so (a stop asked: Ctrl-C, SIGTERM).
  bool look(Cell& cell, const std::function<bool()>& keep_going,
            const std::function<void()>& advance, int frames);
  // What a live view does between tasks: when a look is due, takes the frame without waiting for
  // one, and calibrates from its tags while there is no calibration, else looks as poll() does.
  // True when it took a frame (frame() is new).
  bool watch(Cell& cell);

  const vision::WorldModel& world() const { return world_; }
  const vision::Perception& perception() const { return perception_; }
  const camera::Frame& frame() const { return frame_; }
  std::size_t looks() const { return looks_; }
  // Wall time spent detecting and updating the world model, over all looks (for the metrics).
  double detect_seconds() const { return detect_seconds_; }
  // The detector's colour names: WorldBlock::colour indexes these.
  std::vector<std::string> colour_names() const;
  const std::string& last_error() const { return last_error_; }

 private:
  // Grabs the frame due now; false when there is none (not ready, or the camera failed).
  bool grab(Cell& cell);

  vision::Perception perception_;
  vision::WorldModel world_;
  Duration look_period_;
  TimePoint next_look_{0};
  camera::Frame frame_;
  std::size_t looks_ = 0;
  double detect_seconds_ = 0.0;
  std::string last_error_;
};

}  // namespace armlab::cell
