#include "armlab/planner/block_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armlab::planner {

bool trusted(const vision::WorldBlock& block, int sightings) {
  return block.sightings >= sightings;
}

BlockPose pose_of(const vision::WorldBlock& block) {
  BlockPose pose;
  pose.centre_m = block.top_centre_world_m - Vec3(0.0, 0.0, 0.5 * block.side_m);
  pose.yaw_rad = block.yaw_rad;
  pose.side_m = block.side_m;
  return pose;
}

BlockTracker::BlockTracker(const BlockTrackerOptions& options) : options_(options) {}

std::size_t BlockTracker::follow(const vision::WorldBlock& seen) {
  Followed f;
  f.pose = pose_of(seen);
  f.colour = seen.colour;
  f.colour_relative = seen.colour_relative;
  f.world_id = seen.id;
  followed_.push_back(f);
  return followed_.size() - 1;
}

bool BlockTracker::taken_by_another(const Followed& f, int id) const {
  return std::any_of(followed_.begin(), followed_.end(), [&](const Followed& other) {
    return &other != &f && !other.carried && !other.lost && other.world_id == id;
  });
}

std::optional<double> BlockTracker::match(const Followed& f, const vision::WorldBlock& b) const {
  if (std::abs(b.side_m - f.pose.side_m) > 1e-4) return std::nullopt;
  // Another colour is another block, unless it is the same world track: its colour vote
  // changed (a block shaded by the arm in some looks reads a neighbouring colour).
  if (f.colour >= 0 && b.colour >= 0 && b.colour != f.colour && b.id != f.world_id)
    return std::nullopt;
  // Just let go of (or fallen): only a sighting after that says where it came to rest.
  if (!f.confirmed && b.last_seen <= f.released_at) return std::nullopt;
  const Vec3 top = f.pose.centre_m + Vec3(0.0, 0.0, 0.5 * f.pose.side_m);
  const Vec3 e = b.top_centre_world_m - top;
  const double distance = std::hypot(e.x(), e.y());
  if (f.fallen) {
    // Anywhere, on the board or on other blocks, but not a block another one is.
    if (taken_by_another(f, b.id)) return std::nullopt;
    return distance;
  }
  if (distance > options_.search_radius_m || std::abs(e.z()) > options_.height_tolerance_m)
    return std::nullopt;
  return distance;
}

void BlockTracker::update(std::span<const vision::WorldBlock> blocks) {
  for (Followed& f : followed_) {
    if (f.carried) continue;
    const vision::WorldBlock* best = nullptr;
    double best_distance = std::numeric_limits<double>::infinity();
    for (const vision::WorldBlock& b : blocks) {
      const auto distance = match(f, b);
      if (distance && *distance < best_distance) {
        best_distance = *distance;
        best = &b;
      }
    }
    if (best != nullptr) {
      f.pose = pose_of(*best);
      if (best->colour >= 0) {
        f.colour = best->colour;
        f.colour_relative = best->colour_relative;
      }
      f.world_id = best->id;
      f.lost = false;
      f.confirmed = true;
      f.fallen = false;
    } else if (f.confirmed) {
      f.lost = true;  // seen before, and the world no longer has it there
    }
  }
}

void BlockTracker::follow_new(std::span<const vision::WorldBlock> blocks, int sightings) {
  for (const vision::WorldBlock& b : blocks) {
    // A block the arm hides now but the camera saw often enough counts: a survey ends at the look
    // pose, whose arm hides a block near the base (its world track, not its place, marks it known
    // when it is one that is followed, carried or just put down).
    if (!trusted(b, sightings) || b.misses > 0 || ghost(b)) continue;
    const BlockPose seen = pose_of(b);
    const bool known = std::any_of(followed_.begin(), followed_.end(), [&](const Followed& f) {
      if (f.world_id == b.id) return true;
      if (f.lost || f.carried) return false;
      const Vec3 e = seen.centre_m - f.pose.centre_m;
      return std::hypot(e.x(), e.y()) <= options_.search_radius_m &&
             std::abs(e.z()) <= options_.height_tolerance_m;
    });
    if (!known) follow(b);
  }
}

int BlockTracker::colour(std::size_t index) const {
  return index < followed_.size() ? followed_[index].colour : -1;
}

vision::LinearColour BlockTracker::colour_relative(std::size_t index) const {
  return index < followed_.size() ? followed_[index].colour_relative : vision::LinearColour{};
}

std::optional<BlockPose> BlockTracker::locate(std::size_t index) const {
  if (index >= followed_.size() || followed_[index].lost) return std::nullopt;
  return followed_[index].pose;
}

std::vector<BlockPose> BlockTracker::others(std::size_t index) const {
  std::vector<BlockPose> out;
  for (std::size_t i = 0; i < followed_.size(); ++i) {
    const Followed& f = followed_[i];
    if (i != index && !f.carried && !f.lost) out.push_back(f.pose);
  }
  return out;
}

std::optional<BlockPose> BlockTracker::last_known(std::size_t index) const {
  if (index >= followed_.size()) return std::nullopt;
  return followed_[index].pose;
}

void BlockTracker::carrying(std::size_t index) {
  if (index < followed_.size()) followed_[index].carried = true;
}

bool BlockTracker::ghost(const vision::WorldBlock& b) const {
  return std::any_of(vacated_.begin(), vacated_.end(),
                     [&](const Vacated& v) { return v.world_id == b.id && b.last_seen <= v.at; });
}

BlockTracker::Followed* BlockTracker::let_go(std::size_t index, TimePoint time, bool fallen) {
  if (index >= followed_.size()) return nullptr;
  Followed& f = followed_[index];
  // Its track until now stays in the world model a while where the block was (the arm hides the
  // spot from the camera): a frame taken from now on that sees it there is a block, not this one.
  vacated_.push_back({f.world_id, time});
  f.carried = false;
  f.lost = false;
  f.confirmed = false;
  f.fallen = fallen;
  f.released_at = time;
  return &f;
}

void BlockTracker::released(std::size_t index, const BlockPose& where, TimePoint time) {
  if (Followed* f = let_go(index, time, false)) f->pose = where;
}

void BlockTracker::fell(std::size_t index, TimePoint time) {
  let_go(index, time, true);
}

bool BlockTracker::confirmed(std::size_t index) const {
  return index < followed_.size() && followed_[index].confirmed && !followed_[index].lost;
}

}  // namespace armlab::planner
