#pragma once
// The X430 firmware's own motion profile: what it writes to the Position and Velocity Trajectory
// registers between a Goal Position (or Goal Velocity) write and arrival. Velocity-based (limits
// from Profile Velocity/Acceleration) and time-based (move time and acceleration time) trapezoids;
// triangular when the move is too short to reach the velocity; a new goal re-plans from the
// present trajectory position and velocity, so the velocity never jumps while acceleration is
// limited; an acceleration of 0 means unlimited (rectangular velocity profile) and a velocity of 0
// means no profile at all (the trajectory steps to the goal).
//
// Units: servo counts (4096 a turn) and counts/s, counts/s^2, as doubles; time in s.
// Realtime-safe: fixed storage, no allocation.

#include <array>
#include <cstdint>

namespace armlab::sim {

// Moving Status bits 4-5.
enum class ProfileType : std::uint8_t {
  kStep = 0,
  kRectangular = 1,
  kTriangular = 2,
  kTrapezoidal = 3
};

class ServoProfile {
 public:
  // At rest at `position`.
  void hold(double position);
  // Velocity-based: peak speed `velocity_limit` (> 0) and `acceleration` (0 = unlimited).
  void plan_velocity_based(double goal, double velocity_limit, double acceleration);
  // Time-based: the move takes `move_time_s` (> 0) with `accel_time_s` of acceleration (0 =
  // rectangular; clamped to half the move time) at each end.
  void plan_time_based(double goal, double move_time_s, double accel_time_s);
  // No profile: the trajectory is the goal from now on.
  void step_to(double goal);
  // Velocity control: ramp to `velocity` with `acceleration` (0 = unlimited) and keep it.
  void plan_velocity(double velocity, double acceleration);

  void advance(double dt_s);

  double position() const { return position_; }
  double velocity() const { return velocity_; }
  double goal() const { return goal_; }
  // True while a position profile has not yet arrived (or a velocity ramp is ongoing).
  bool in_progress() const;
  ProfileType type() const { return type_; }
  // Time left until arrival (0 when not in progress; a velocity ramp reports its ramp time left).
  double remaining_s() const;

 private:
  struct Segment {
    double duration_s = 0.0;  // < 0: endless (velocity control after its ramp)
    double start_position = 0.0;
    double start_velocity = 0.0;
    double acceleration = 0.0;
  };
  void begin();
  void add(double duration_s, double acceleration);
  void sample();

  std::array<Segment, 5> segments_{};
  std::size_t count_ = 0;
  std::size_t index_ = 0;
  double elapsed_s_ = 0.0;  // in the current segment
  double position_ = 0.0;
  double velocity_ = 0.0;
  double goal_ = 0.0;
  double end_position_ = 0.0;
  double end_velocity_ = 0.0;
  ProfileType type_ = ProfileType::kStep;
};

}  // namespace armlab::sim
