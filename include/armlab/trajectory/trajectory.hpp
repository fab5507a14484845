#pragma once
// A planned joint-space motion as a value: per joint, a list of constant-jerk pieces in local time
// (t = 0 at the start). Fixed-size and trivially copyable, so a planner thread can hand it to the
// control thread through a lock-free queue. Every planner in this module fills one of these.
//
// Units: s, rad, rad/s, rad/s^2, rad/s^3. Sampling is realtime-safe (no allocation, no locks, no
// exceptions) and O(log segments) per joint.

#include <array>
#include <cstdint>
#include <type_traits>

#include "armlab/trajectory/joint_state.hpp"

namespace armlab::trajectory {

// Enough for a 16-waypoint jerk-limited sequence (up to 7 pieces a leg, more after a recovery or
// for a leg met by a blend, up to 16: a long run of those ends in kErrorCapacity) or a 127-piece
// Cartesian line.
inline constexpr int kMaxSegments = 128;

// One piece of a joint's motion, starting at `start_s`: with tau = t - start_s,
// q = position + velocity tau + acceleration tau^2/2 + jerk tau^3/6.
struct Segment {
  double start_s = 0.0;
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double acceleration_rad_s2 = 0.0;
  double jerk_rad_s3 = 0.0;
};

struct JointTrack {
  std::array<Segment, kMaxSegments> segments{};
  int count = 0;
  // When this joint's motion ends (<= the trajectory's duration) and the state it ends in. After
  // `end_s` the joint moves at end_velocity_rad_s with zero acceleration (zero for a stop).
  double end_s = 0.0;
  double end_position_rad = 0.0;
  double end_velocity_rad_s = 0.0;
};

enum class ProfileKind : std::uint8_t { kNone, kSeed, kJerkLimited, kWaypoints, kCartesianLine };

struct Trajectory {
  std::array<JointTrack, kJoints> joints{};
  double duration_s = 0.0;  // every joint has arrived by then
  ProfileKind kind = ProfileKind::kNone;

  // The state at local time t (clamped below at 0). At and after duration_s the end state exactly.
  // Realtime-safe.
  void sample(double t_s, JointState& out) const;
  // The state the trajectory starts in (t = 0).
  JointState start_state() const;
  // The state it ends in (t = duration_s).
  JointState end_state() const;
  bool empty() const { return kind == ProfileKind::kNone; }
  // Resets to an empty trajectory. Realtime-safe.
  void clear();
};

static_assert(std::is_trivially_copyable_v<Trajectory>,
              "Trajectory must pass through a lock-free queue");

}  // namespace armlab::trajectory
