#include "armlab/trajectory/trajectory.hpp"

#include <algorithm>

#include "track_sample.hpp"

namespace armlab::trajectory {

void Trajectory::sample(double t_s, JointState& out) const {
  const double t = std::max(0.0, t_s);
  for (std::size_t i = 0; i < kJoints; ++i) {
    detail::sample_track(joints[i], t, out.position_rad[i], out.velocity_rad_s[i],
                         out.acceleration_rad_s2[i]);
  }
}

JointState Trajectory::start_state() const {
  JointState s;
  sample(0.0, s);
  return s;
}

JointState Trajectory::end_state() const {
  JointState s;
  sample(duration_s, s);
  return s;
}

void Trajectory::clear() {
  for (JointTrack& track : joints) {
    track.count = 0;
    track.end_s = 0.0;
    track.end_position_rad = 0.0;
    track.end_velocity_rad_s = 0.0;
  }
  duration_s = 0.0;
  kind = ProfileKind::kNone;
}

}  // namespace armlab::trajectory
