#include "input_check.hpp"

#include <cmath>

namespace armlab::trajectory::detail {

InputProblem check_finite(const char* field, const JointArray& values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      return {false, field, static_cast<int>(i), values[i], 0.0, "must be finite"};
  }
  return {};
}

InputProblem check_in_position_limits(const char* field, const JointArray& q,
                                      const JointLimitsArray& limits) {
  if (InputProblem p = check_finite(field, q); !p.ok) return p;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (q[i] < limits[i].min_rad)
      return {false, field, static_cast<int>(i), q[i], limits[i].min_rad, "is below min_rad"};
    if (q[i] > limits[i].max_rad)
      return {false, field, static_cast<int>(i), q[i], limits[i].max_rad, "is above max_rad"};
  }
  return {};
}

InputProblem check_velocity(const char* field, const JointArray& v,
                            const JointLimitsArray& limits) {
  if (InputProblem p = check_finite(field, v); !p.ok) return p;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::fabs(v[i]) > limits[i].velocity_rad_s) {
      return {false,
              field,
              static_cast<int>(i),
              v[i],
              limits[i].velocity_rad_s,
              "is above the velocity limit"};
    }
  }
  return {};
}

Status to_status(const InputProblem& problem, const char* hint) {
  if (problem.ok) return Status::success();
  std::string message = std::string(problem.field);
  if (problem.joint >= 0) message += "[" + std::to_string(problem.joint) + "]";
  message += " = " + std::to_string(problem.value) + " " + problem.what;
  if (std::isfinite(problem.bound) && problem.bound != 0.0)
    message += " " + std::to_string(problem.bound);
  message += "; ";
  message += hint;
  return make_error(message);
}

}  // namespace armlab::trajectory::detail
