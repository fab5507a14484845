#include "armlab/trajectory/limits.hpp"

#include <cmath>
#include <string>

namespace armlab::trajectory {

JointLimitsArray limits_of(const kinematics::RobotModel& model) {
  JointLimitsArray out{};
  for (std::size_t i = 0; i < kJoints; ++i) out[i] = model.joints[i].limits;
  return out;
}

bool limits_ok(const JointLimitsArray& limits) {
  for (const JointLimits& l : limits) {
    if (!std::isfinite(l.min_rad) || !std::isfinite(l.max_rad) || !(l.min_rad < l.max_rad))
      return false;
    if (!(l.velocity_rad_s > 0.0) || !(l.acceleration_rad_s2 > 0.0) || !(l.jerk_rad_s3 > 0.0))
      return false;
    if (!std::isfinite(l.velocity_rad_s) || !std::isfinite(l.acceleration_rad_s2) ||
        !std::isfinite(l.jerk_rad_s3)) {
      return false;
    }
  }
  return true;
}

Status validate(const JointLimitsArray& limits) {
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const JointLimits& l = limits[i];
    const std::string where = "limits of joint " + std::to_string(i) + ": ";
    if (!std::isfinite(l.min_rad) || !std::isfinite(l.max_rad) || !(l.min_rad < l.max_rad)) {
      return make_error(where + "min_rad " + std::to_string(l.min_rad) + " must be below max_rad " +
                        std::to_string(l.max_rad) +
                        " (both finite); fix the joint's limits in the robot config");
    }
    const struct {
      const char* name;
      double value;
    } rates[] = {{"velocity_rad_s", l.velocity_rad_s},
                 {"acceleration_rad_s2", l.acceleration_rad_s2},
                 {"jerk_rad_s3", l.jerk_rad_s3}};
    for (const auto& rate : rates) {
      if (!(rate.value > 0.0) || !std::isfinite(rate.value)) {
        return make_error(where + rate.name + " is " + std::to_string(rate.value) +
                          "; it must be a positive finite number (set it in the robot config)");
      }
    }
  }
  return Status::success();
}

}  // namespace armlab::trajectory
