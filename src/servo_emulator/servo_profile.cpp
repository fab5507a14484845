#include "armlab/servo_emulator/servo_profile.hpp"

#include <algorithm>
#include <cmath>

namespace armlab::sim {
namespace {

constexpr double kEpsilonCounts = 1e-9;

double sign(double x) {
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

}  // namespace

void ServoProfile::begin() {
  count_ = 0;
  index_ = 0;
  elapsed_s_ = 0.0;
  end_position_ = position_;
  end_velocity_ = velocity_;
}

void ServoProfile::add(double duration_s, double acceleration) {
  if (count_ == segments_.size()) return;  // plans use at most 4 segments; 5 is headroom
  if (duration_s >= 0.0 && duration_s < 1e-12) return;
  Segment& s = segments_[count_++];
  s.duration_s = duration_s;
  s.start_position = end_position_;
  s.start_velocity = end_velocity_;
  s.acceleration = acceleration;
  if (duration_s >= 0.0) {
    end_position_ += end_velocity_ * duration_s + 0.5 * acceleration * duration_s * duration_s;
    end_velocity_ += acceleration * duration_s;
  }
}

void ServoProfile::hold(double position) {
  position_ = position;
  velocity_ = 0.0;
  goal_ = position;
  begin();
  type_ = ProfileType::kStep;
}

void ServoProfile::step_to(double goal) {
  hold(goal);
}

void ServoProfile::plan_velocity_based(double goal, double velocity_limit, double acceleration) {
  begin();
  goal_ = goal;
  const double vmax = velocity_limit;
  double d = goal - position_;
  if (acceleration <= 0.0) {
    type_ = ProfileType::kRectangular;
    if (std::abs(d) > kEpsilonCounts) {
      end_velocity_ = sign(d) * vmax;
      add(std::abs(d) / vmax, 0.0);
    }
  } else {
    const double a = acceleration;
    double v = velocity_;
    const double stop = v * std::abs(v) / (2.0 * a);
    if (v != 0.0 && (v * d < 0.0 || std::abs(stop) > std::abs(d))) {
      // Moving away from the goal, or too fast to stop before it: brake to rest first.
      add(std::abs(v) / a, -sign(v) * a);
      v = 0.0;
      d = goal - end_position_;
    }
    const double s = sign(d);
    double distance = std::abs(d);
    double u = std::abs(v);
    double peak = 0.0;
    if (u > vmax) {
      add((u - vmax) / a, -s * a);
      distance -= (u * u - vmax * vmax) / (2.0 * a);
      peak = vmax;
    } else {
      peak = std::min(vmax, std::sqrt((2.0 * a * distance + u * u) / 2.0));
      add((peak - u) / a, s * a);
      distance -= (peak * peak - u * u) / (2.0 * a);
    }
    const double cruise = distance - peak * peak / (2.0 * a);
    if (cruise > kEpsilonCounts && peak > 0.0) add(cruise / peak, 0.0);
    if (peak > 0.0) add(peak / a, -s * a);
    type_ = cruise > 1e-6 ? ProfileType::kTrapezoidal : ProfileType::kTriangular;
  }
  end_position_ = goal;
  end_velocity_ = 0.0;
  sample();
}

void ServoProfile::plan_time_based(double goal, double move_time_s, double accel_time_s) {
  begin();
  goal_ = goal;
  const double total = move_time_s;
  const double ta = std::clamp(accel_time_s, 0.0, total / 2.0);
  const double d = goal - position_;
  if (ta <= 0.0) {
    type_ = ProfileType::kRectangular;
    end_velocity_ = d / total;
    add(total, 0.0);
  } else {
    // Accelerate from the present velocity to the cruise velocity in ta, cruise, brake in ta:
    // the areas sum to d, which fixes the cruise velocity.
    const double cruise_velocity = (d - velocity_ * ta / 2.0) / (total - ta);
    add(ta, (cruise_velocity - velocity_) / ta);
    const double cruise = total - 2.0 * ta;
    add(cruise, 0.0);
    add(ta, -cruise_velocity / ta);
    type_ = cruise > 1e-9 ? ProfileType::kTrapezoidal : ProfileType::kTriangular;
  }
  end_position_ = goal;
  end_velocity_ = 0.0;
  sample();
}

void ServoProfile::plan_velocity(double velocity, double acceleration) {
  begin();
  goal_ = position_;
  if (acceleration <= 0.0) {
    type_ = ProfileType::kRectangular;
    end_velocity_ = velocity;
  } else {
    type_ = ProfileType::kTrapezoidal;
    add(std::abs(velocity - velocity_) / acceleration, sign(velocity - velocity_) * acceleration);
  }
  add(-1.0, 0.0);
  sample();
}

void ServoProfile::advance(double dt_s) {
  elapsed_s_ += dt_s;
  while (index_ < count_ && segments_[index_].duration_s >= 0.0 &&
         elapsed_s_ >= segments_[index_].duration_s) {
    elapsed_s_ -= segments_[index_].duration_s;
    ++index_;
  }
  sample();
  if (index_ < count_ && segments_[index_].duration_s < 0.0) goal_ = position_;
}

void ServoProfile::sample() {
  if (index_ < count_) {
    const Segment& s = segments_[index_];
    const double t = elapsed_s_;
    position_ = s.start_position + s.start_velocity * t + 0.5 * s.acceleration * t * t;
    velocity_ = s.start_velocity + s.acceleration * t;
  } else {
    position_ = end_position_;
    velocity_ = end_velocity_;
  }
}

bool ServoProfile::in_progress() const {
  return index_ < count_ && segments_[index_].duration_s >= 0.0;
}

double ServoProfile::remaining_s() const {
  double left = 0.0;
  for (std::size_t i = index_; i < count_ && segments_[i].duration_s >= 0.0; ++i) {
    left += segments_[i].duration_s;
  }
  return std::max(0.0, left - (in_progress() ? elapsed_s_ : 0.0));
}

}  // namespace armlab::sim
