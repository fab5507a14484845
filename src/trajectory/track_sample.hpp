#pragma once
// Sampling one joint's track (internal; Trajectory::sample and the Cartesian planner use it).
// Realtime-safe.

#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory::detail {

inline void sample_track(const JointTrack& track, double t, double& q, double& v, double& a) {
  if (track.count == 0 || t >= track.end_s) {
    q = track.end_position_rad + track.end_velocity_rad_s * (t - track.end_s);
    v = track.end_velocity_rad_s;
    a = 0.0;
    return;
  }
  // The last segment starting at or before t (segment 0 starts at 0 <= t).
  int lo = 0;
  int hi = track.count - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (track.segments[mid].start_s <= t) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  const Segment& s = track.segments[lo];
  const double tau = t - s.start_s;
  q = s.position_rad +
      tau * (s.velocity_rad_s + tau * (s.acceleration_rad_s2 / 2.0 + tau * s.jerk_rad_s3 / 6.0));
  v = s.velocity_rad_s + tau * (s.acceleration_rad_s2 + tau * s.jerk_rad_s3 / 2.0);
  a = s.acceleration_rad_s2 + tau * s.jerk_rad_s3;
}

}  // namespace armlab::trajectory::detail
