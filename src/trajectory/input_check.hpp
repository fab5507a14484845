#pragma once
// Allocation-free checks of planner inputs (internal). A failed check names the field, the joint,
// the value and the bound, which `validate()` turns into a message off the realtime path.

#include <string>

#include "armlab/core/result.hpp"
#include "armlab/trajectory/limits.hpp"
#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory::detail {

struct InputProblem {
  bool ok = true;
  const char* field = "";
  int joint = -1;
  double value = 0.0;
  double bound = 0.0;
  const char* what = "";  // "must be finite", "is above the limit", ...
};

// The first problem with a state's positions (finite) and velocities (finite), if any.
InputProblem check_finite(const char* field, const JointArray& values);
// A target position outside [min_rad, max_rad].
InputProblem check_in_position_limits(const char* field, const JointArray& q,
                                      const JointLimitsArray& limits);
// A target velocity above the joint's velocity limit.
InputProblem check_velocity(const char* field, const JointArray& v, const JointLimitsArray& limits);

Status to_status(const InputProblem& problem, const char* hint);

// validate(): the limits' own message if they are bad, else the first problem `check` found.
template <class Input, class Check>
Status validate_input(const Input& input, const JointLimitsArray& limits, Check&& check,
                      const char* hint) {
  if (!limits_ok(limits)) return trajectory::validate(limits);
  return to_status(check(input), hint);
}

// plan_*(): clear `out`, append at t = 0, mark its kind; clear again on failure.
template <class Append>
auto plan_fresh(Trajectory& out, ProfileKind kind, Append&& append) {
  out.clear();
  const auto r = append();
  if (r != decltype(r)::kOk) {
    out.clear();
    return r;
  }
  out.kind = kind;
  return r;
}

}  // namespace armlab::trajectory::detail
