#pragma once
// Vision against the truth: which of a snapshot's true blocks the camera should report (the top of
// every stack, at its level), the detections matched to them with each error, random scenes that
// are hard for vision (lighting, stacks, touching blocks, distractors, camera mount), and the
// figures `armlabd eval vision` and `armlabd detect` print. Here, not in vision: vision never reads
// the truth.
//
// Units: metres and radians (printers convert). Allocates; tooling, not the vision thread.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/snapshot.hpp"
#include "armlab/vision/block_detector.hpp"
#include "armlab/world/scene.hpp"

namespace armlab::cell {

// A true block whose top face is open to the camera, as vision should report it.
struct VisibleBlock {
  std::string name;
  std::string colour;
  double side_m = 0.0;
  Vec3 top_centre_m = Vec3::Zero();
  double yaw_rad = 0.0;  // in [-pi/4, pi/4)
  int level = 1;
  // Its whole top face inside the image. A block cut by the frame's edge is not expected of vision
  // (its centre cannot be measured): not a miss when unseen, and no false positive when reported.
  bool in_view = true;
};

// The blocks of `truth` that lie flat with nothing on them. Blocks that are tipped over or covered
// are counted in `hidden` (not expected of vision in one frame).
std::vector<VisibleBlock> visible_blocks(const camera::SnapshotTruth& truth, int* hidden = nullptr);
// The same, each marked in view or not through the snapshot's intrinsics and true camera pose.
std::vector<VisibleBlock> visible_blocks(const camera::Snapshot& snapshot, int* hidden = nullptr);

struct BlockMatch {
  int truth = -1;                 // index into the visible blocks
  int detection = -1;             // index into detections.blocks
  double position_error_m = 0.0;  // top centre, horizontal and vertical together
  double yaw_error_rad = 0.0;     // mod 90 deg
  bool colour_right = false;
  bool size_right = false;
  bool level_right = false;
};

struct FrameMatches {
  std::vector<BlockMatch> matched;
  std::vector<int> missed;           // visible blocks nothing was matched to
  std::vector<int> false_positives;  // detections that match no visible block
  std::vector<int> out_of_view;      // detections matched to a block not wholly in view: unscored
};

// Nearest pairs first, within `max_distance_m` horizontally.
FrameMatches match_blocks(const std::vector<VisibleBlock>& truth,
                          const vision::BlockDetections& detections,
                          const std::vector<vision::ColourClass>& colours,
                          double max_distance_m = 0.02);

// A scene for judging vision, drawn from `seed`: 4 to 12 blocks of both sizes and all colours,
// some in stacks up to 4 high, some touching, 0 to 2 distractors, a random camera mount
// (vision::random_camera_mount) and lighting from dim to bright, warm to cool. The arm stays at
// its sleep pose; blocks keep clear of it and of the tags.
sim::Scene random_vision_scene(std::uint64_t seed, const camera::BoardConfig& board);

// Figures over many frames.
class VisionScore {
 public:
  explicit VisionScore(std::vector<std::string> colour_names);
  void add(const std::vector<VisibleBlock>& truth, const vision::BlockDetections& detections,
           const FrameMatches& matches);
  void add_calibration(double camera_position_error_m, double tag_error_m);
  void add_frame_time(double ms);
  // The keys `armlabd eval vision --json` promises (issue 11).
  nlohmann::json json(int scenes) const;
  std::size_t truth_count() const { return truth_; }

 private:
  std::vector<std::string> colours_;
  std::size_t truth_ = 0, detected_ = 0, false_positives_ = 0, reported_ = 0;
  std::size_t colour_right_ = 0, size_right_ = 0, level_right_ = 0;
  std::vector<double> position_mm_, yaw_deg_, camera_mm_, tag_mm_, frame_ms_;
  std::vector<std::vector<int>> confusion_;  // [truth][detected]
};

}  // namespace armlab::cell
