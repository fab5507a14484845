#include "armlab/vision/world_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "armlab/core/errors.hpp"
#include "armlab/vision/projection.hpp"

namespace armlab::vision {

void WorldModelOptions::validate() const {
  auto fail = [](const std::string& what) { throw ArmlabError("vision: world_model." + what); };
  if (!(match_distance_m > 0.0)) fail("match_distance must be > 0 m");
  if (!(match_height_m > 0.0)) fail("match_height must be > 0 m");
  if (averaging_frames < 1) fail("averaging_frames must be >= 1");
  if (misses_to_forget < 1) fail("misses_to_forget must be >= 1");
  if (sightings_to_trust < 1) fail("sightings_to_trust must be >= 1");
}

namespace {

// True when the camera sees every part of `b`'s top face: its centre and the corners of a square
// half again its size (any yaw), in the image and off the arm's mask.
bool face_in_view(const WorldBlock& b, const cv::Mat& arm_mask,
                  const camera::Intrinsics& intrinsics, const Transform& T_world_camera) {
  const double r = 0.75 * b.side_m;
  const Vec3 offsets[] = {{0, 0, 0}, {r, r, 0}, {r, -r, 0}, {-r, r, 0}, {-r, -r, 0}};
  for (const Vec3& o : offsets) {
    const auto px = world_to_pixel(b.top_centre_world_m + o, intrinsics, T_world_camera);
    if (!px || !in_image(*px, intrinsics)) return false;
    if (arm_mask.empty()) continue;
    const int u = static_cast<int>(std::lround(px->x()));
    const int v = static_cast<int>(std::lround(px->y()));
    if (u < 0 || v < 0 || u >= arm_mask.cols || v >= arm_mask.rows) return false;
    if (arm_mask.at<std::uint8_t>(v, u) != 0) return false;
  }
  return true;
}

}  // namespace

WorldModel::WorldModel(const WorldModelOptions& options) : options_(options) {
  options_.validate();
}

void WorldModel::clear() {
  tracks_.clear();
  blocks_.clear();
  last_update_ = TimePoint{0};
}

void WorldModel::absorb(Track& t, const DetectedBlock& d, TimePoint time) {
  // A running mean over the last `averaging_frames` sightings: old sightings fade by scaling the
  // sums down once the window is full.
  if (t.averaged >= options_.averaging_frames) {
    const double keep = static_cast<double>(options_.averaging_frames - 1) / t.averaged;
    t.position_sum *= keep;
    t.yaw_sum_cos *= keep;
    t.yaw_sum_sin *= keep;
    t.confidence_sum *= keep;
    t.averaged = options_.averaging_frames - 1;
  }
  t.position_sum += d.top_centre_world_m;
  // Yaw is defined mod 90 deg: average e^{4 i yaw}.
  t.yaw_sum_cos += std::cos(4.0 * d.yaw_rad);
  t.yaw_sum_sin += std::sin(4.0 * d.yaw_rad);
  t.confidence_sum += d.confidence;
  ++t.averaged;
  if (d.colour >= 0) {
    if (t.colour_votes.size() <= static_cast<std::size_t>(d.colour))
      t.colour_votes.resize(static_cast<std::size_t>(d.colour) + 1, 0);
    ++t.colour_votes[static_cast<std::size_t>(d.colour)];
    for (std::size_t k = 0; k < 3; ++k) t.colour_sum[k] += d.colour_relative[k];
  }
  WorldBlock& b = t.block;
  b.top_centre_world_m = t.position_sum / t.averaged;
  b.yaw_rad = std::atan2(t.yaw_sum_sin, t.yaw_sum_cos) / 4.0;
  if (b.yaw_rad >= M_PI / 4.0) b.yaw_rad -= M_PI / 2.0;
  b.size_class = d.size_class;
  b.side_m = d.side_m;
  b.level = d.level;
  if (!t.colour_votes.empty()) {
    b.colour = static_cast<int>(std::max_element(t.colour_votes.begin(), t.colour_votes.end()) -
                                t.colour_votes.begin());
    const int votes = std::accumulate(t.colour_votes.begin(), t.colour_votes.end(), 0);
    for (std::size_t k = 0; k < 3; ++k) b.colour_relative[k] = t.colour_sum[k] / votes;
  }
  ++b.sightings;
  b.misses = 0;
  b.hidden = false;
  b.last_seen = time;
  const double agreement =
      std::min(1.0, static_cast<double>(b.sightings) / options_.sightings_to_trust);
  b.confidence = std::clamp(agreement * t.confidence_sum / t.averaged, 0.0, 1.0);
}

void WorldModel::update(const BlockDetections& detections, const cv::Mat& arm_mask,
                        const camera::Intrinsics& intrinsics, const Transform& T_world_camera) {
  last_update_ = detections.time;
  if (!detections.problem.empty()) return;  // a frame that saw nothing says nothing
  // Nearest pairs first, each detection and track used once.
  struct Pair {
    double distance;
    std::size_t track;
    std::size_t detection;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    const WorldBlock& b = tracks_[t].block;
    for (std::size_t d = 0; d < detections.blocks.size(); ++d) {
      const DetectedBlock& det = detections.blocks[d];
      if (det.size_class != b.size_class) continue;
      const Vec3 e = det.top_centre_world_m - b.top_centre_world_m;
      const double distance = std::hypot(e.x(), e.y());
      if (distance <= options_.match_distance_m && std::abs(e.z()) <= options_.match_height_m)
        pairs.push_back({distance, t, d});
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.distance < b.distance; });
  std::vector<bool> track_seen(tracks_.size(), false);
  used_.assign(detections.blocks.size(), false);
  for (const Pair& p : pairs) {
    if (track_seen[p.track] || used_[p.detection]) continue;
    track_seen[p.track] = true;
    used_[p.detection] = true;
    absorb(tracks_[p.track], detections.blocks[p.detection], detections.time);
  }
  // Tracks not seen: hidden when the camera could not see all of their top face (the arm's mask
  // over part of it leaves a sliver the detector refuses), else one more miss.
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    if (track_seen[t]) continue;
    WorldBlock& b = tracks_[t].block;
    if (face_in_view(b, arm_mask, intrinsics, T_world_camera)) {
      ++b.misses;
      b.hidden = false;
    } else {
      b.hidden = true;
    }
  }
  tracks_.erase(
      std::remove_if(tracks_.begin(), tracks_.end(),
                     [&](const Track& t) { return t.block.misses >= options_.misses_to_forget; }),
      tracks_.end());
  for (std::size_t d = 0; d < detections.blocks.size(); ++d) {
    if (used_[d]) continue;
    Track t;
    t.block.id = next_id_++;
    absorb(t, detections.blocks[d], detections.time);
    tracks_.push_back(std::move(t));
  }
  publish();
}

void WorldModel::publish() {
  blocks_.clear();
  for (const Track& t : tracks_) blocks_.push_back(t.block);
}

const WorldBlock* WorldModel::find(int id) const {
  for (const auto& b : blocks_) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

std::optional<WorldBlock> WorldModel::nearest(
    const Vec3& point, const std::function<bool(const WorldBlock&)>& accept) const {
  std::optional<WorldBlock> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const auto& b : blocks_) {
    if (accept && !accept(b)) continue;
    const double d =
        std::hypot(b.top_centre_world_m.x() - point.x(), b.top_centre_world_m.y() - point.y());
    if (d < best_distance) {
      best_distance = d;
      best = b;
    }
  }
  return best;
}

}  // namespace armlab::vision
