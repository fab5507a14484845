#pragma once
// What the cell believes is on the board, across frames: each block detection is matched to a
// tracked block (same size, near where it was), whose position and yaw are averaged over its
// sightings, colour decided by vote, confidence grown with agreement; a tracked block keeps its ID
// for as long as it is seen. A block that is not seen where it should be counts a miss only when
// the camera could have seen it: under the arm's mask (or outside the image) it is kept, marked
// hidden, until a frame shows its place empty.
//
// This is what the planner queries (by colour, size, region, nearest to a point) instead of the
// ground truth. Units: world metres, radians. Vision-thread work: update() allocates only while the
// track list grows.

#include <functional>
#include <optional>
#include <vector>

#include "armlab/camera/frame.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/vision/block_detector.hpp"

namespace armlab::vision {

struct WorldModelOptions {
  double match_distance_m = 0.015;  // a detection this near a tracked block (horizontally) is it
  double match_height_m = 0.012;    // and this near its height
  int averaging_frames = 8;         // position and yaw average over the last n sightings at most
  int misses_to_forget = 3;         // frames in a row that show its place empty
  // A block seen in this many frames is trusted fully (confidence grows towards 1 with each).
  int sightings_to_trust = 3;

  // Throws ArmlabError naming the field.
  void validate() const;
};

struct WorldBlock {
  int id = 0;  // stable while tracked; never reused
  Vec3 top_centre_world_m = Vec3::Zero();
  double yaw_rad = 0.0;  // [-pi/4, pi/4)
  int size_class = 0;
  double side_m = 0.0;
  int level = 1;
  int colour = -1;
  // Its top face's colour over the board's, averaged over every sighting: the evidence the vote
  // came from, for a planner that must tell two blocks of one reading apart.
  LinearColour colour_relative{0.0, 0.0, 0.0};
  double confidence = 0.0;  // 0..1
  int sightings = 0;
  int misses = 0;       // frames in a row its place was seen empty
  bool hidden = false;  // not seen in the last frame because the arm (or the image edge) hid it
  TimePoint last_seen{0};
  Vec3 bottom_centre_world_m() const { return top_centre_world_m - Vec3(0.0, 0.0, 0.5 * side_m); }
};

class WorldModel {
 public:
  explicit WorldModel(const WorldModelOptions& options = {});

  // One frame's detections. `arm_mask` (may be empty), the intrinsics and the camera pose say
  // which tracked blocks the camera could not have seen.
  void update(const BlockDetections& detections, const cv::Mat& arm_mask,
              const camera::Intrinsics& intrinsics, const Transform& T_world_camera);
  // Forgets everything (a new scene, a recalibration).
  void clear();

  const std::vector<WorldBlock>& blocks() const { return blocks_; }
  const WorldBlock* find(int id) const;
  // The tracked block nearest to `point` (horizontally) among those `accept` takes, if any.
  std::optional<WorldBlock> nearest(const Vec3& point,
                                    const std::function<bool(const WorldBlock&)>& accept) const;
  TimePoint last_update() const { return last_update_; }

 private:
  struct Track {
    WorldBlock block;
    std::vector<int> colour_votes;
    LinearColour colour_sum{0.0, 0.0, 0.0};  // over the sightings that voted
    Vec3 position_sum = Vec3::Zero();
    double yaw_sum_cos = 0.0;
    double yaw_sum_sin = 0.0;
    double confidence_sum = 0.0;
    int averaged = 0;
  };
  void absorb(Track& track, const DetectedBlock& detection, TimePoint time);
  void publish();

  WorldModelOptions options_;
  std::vector<Track> tracks_;
  std::vector<WorldBlock> blocks_;
  std::vector<bool> used_;
  int next_id_ = 1;
  TimePoint last_update_{0};
};

}  // namespace armlab::vision
