#include "armlab/trajectory/jerk_limited.hpp"

#include <cmath>
#include <limits>

#include "input_check.hpp"
#include "joint_profile.hpp"
#include "synchronise.hpp"

namespace armlab::trajectory {
namespace {

constexpr double kEndTol = 1e-8;       // rad, rad/s, rad/s^2: a built profile must land this close
constexpr double kPositionTol = 1e-9;  // rad over a position limit still counts as inside

detail::InputProblem check(const JerkLimitedInput& in) {
  if (!limits_ok(in.limits))
    return {false, "limits", -1, 0.0, 0.0, "are not valid (see validate(limits))"};
  if (auto p = detail::check_finite("current.position_rad", in.current.position_rad); !p.ok)
    return p;
  if (auto p = detail::check_finite("current.velocity_rad_s", in.current.velocity_rad_s); !p.ok)
    return p;
  if (auto p = detail::check_finite("current.acceleration_rad_s2", in.current.acceleration_rad_s2);
      !p.ok)
    return p;
  if (auto p = detail::check_in_position_limits("target_position_rad", in.target_position_rad,
                                                in.limits);
      !p.ok) {
    return p;
  }
  if (auto p = detail::check_velocity("target_velocity_rad_s", in.target_velocity_rad_s, in.limits);
      !p.ok)
    return p;
  if (!std::isfinite(in.min_duration_s) || in.min_duration_s < 0.0) {
    return {false, "min_duration_s", -1, in.min_duration_s, 0.0, "must be finite and not negative"};
  }
  return {};
}

}  // namespace

Status JerkLimitedInput::validate() const {
  return detail::validate_input(*this, limits, check,
                                "targets must lie inside the joint limits from the robot config");
}

namespace detail {

PlanResult synchronise(const JerkLimitedInput& in, Synchronised& sync) {
  if (!check(in).ok) return PlanResult::kErrorInvalidInput;
  sync.t_lower = in.min_duration_s;
  sync.limiting = 0;
  double slowest = -1.0;
  for (std::size_t i = 0; i < kJoints; ++i) {
    const JointLimits& l = in.limits[i];
    sync.problems[i].setup(in.current.position_rad[i], in.current.velocity_rad_s[i],
                           in.current.acceleration_rad_s2[i], in.target_position_rad[i],
                           in.target_velocity_rad_s[i],
                           {l.velocity_rad_s, l.acceleration_rad_s2, l.jerk_rad_s3});
    const double t_min = sync.problems[i].min_duration();
    if (t_min > slowest) {
      slowest = t_min;
      sync.limiting = static_cast<int>(i);
    }
    sync.t_lower = std::max(sync.t_lower, t_min);
  }
  // The smallest duration >= t_lower every joint can meet: step over blocked intervals, each step
  // to the start of a joint's next interval, until all agree.
  double t = sync.t_lower;
  for (int guard = 0; guard < 4 * kMaxIntervals * static_cast<int>(kJoints) && std::isfinite(t);
       ++guard) {
    bool all = true;
    for (std::size_t i = 0; i < kJoints && all; ++i) {
      const JointProblem& p = sync.problems[i];
      if (p.can_meet(t)) continue;
      all = false;
      double next = std::numeric_limits<double>::infinity();
      for (int k = 0; k < p.interval_count(); ++k) {
        if (p.interval(k).lo > t) next = std::min(next, p.interval(k).lo);
      }
      t = next;
    }
    if (all) break;
  }
  sync.duration_s = t;
  return std::isfinite(t) ? PlanResult::kOk : PlanResult::kErrorSynchronization;
}

}  // namespace detail

PlanResult append_jerk_limited(const JerkLimitedInput& in, double t_offset_s, Trajectory& out,
                               JerkLimitedReport* report) {
  detail::Synchronised sync;
  if (const PlanResult r = detail::synchronise(in, sync); r != PlanResult::kOk) return r;
  const auto& problems = sync.problems;
  const double t = sync.duration_s;

  std::array<int, kJoints> first{};
  for (std::size_t i = 0; i < kJoints; ++i) first[i] = out.joints[i].count;
  auto fail = [&](PlanResult r) {
    for (std::size_t i = 0; i < kJoints; ++i) out.joints[i].count = first[i];
    return r;
  };

  for (std::size_t i = 0; i < kJoints; ++i) {
    detail::Profile1 profile;
    if (!problems[i].build(t, profile)) return fail(PlanResult::kErrorSynchronization);
    JointTrack& track = out.joints[i];
    double p = in.current.position_rad[i];
    double v = in.current.velocity_rad_s[i];
    double a = in.current.acceleration_rad_s2[i];
    if (!detail::append_pieces(profile, t_offset_s, p, v, a, track))
      return fail(PlanResult::kErrorCapacity);
    const double pf = in.target_position_rad[i];
    const double vf = in.target_velocity_rad_s[i];
    if (std::fabs(p - pf) > kEndTol || std::fabs(v - vf) > kEndTol || std::fabs(a) > kEndTol ||
        std::fabs(profile.duration_s - t) > 1e-9) {
      return fail(PlanResult::kErrorSynchronization);
    }
    double lo = in.current.position_rad[i];
    double hi = lo;
    detail::position_range(track, first[i], t_offset_s + t, lo, hi);
    const JointLimits& l = in.limits[i];
    if (lo < std::min(l.min_rad, in.current.position_rad[i]) - kPositionTol ||
        hi > std::max(l.max_rad, in.current.position_rad[i]) + kPositionTol) {
      return fail(PlanResult::kErrorPositionLimit);
    }
  }
  for (std::size_t i = 0; i < kJoints; ++i) {
    JointTrack& track = out.joints[i];
    track.end_s = t_offset_s + t;
    track.end_position_rad = in.target_position_rad[i];
    track.end_velocity_rad_s = in.target_velocity_rad_s[i];
  }
  out.duration_s = t_offset_s + t;
  if (report != nullptr) {
    for (std::size_t i = 0; i < kJoints; ++i)
      report->min_duration_s[i] = problems[i].min_duration();
    report->duration_s = t;
    report->limiting_joint = sync.limiting;
    report->blocked = t > sync.t_lower + 1e-9;
  }
  return PlanResult::kOk;
}

PlanResult plan_jerk_limited_move(const kinematics::RobotModel& model, const JointState& current,
                                  const JointArray& target_rad, Trajectory& out) {
  JerkLimitedInput in;
  in.current = current;
  in.target_position_rad = target_rad;
  in.limits = limits_of(model);
  return plan_jerk_limited(in, out);
}

PlanResult plan_jerk_limited(const JerkLimitedInput& input, Trajectory& out,
                             JerkLimitedReport* report) {
  return detail::plan_fresh(out, ProfileKind::kJerkLimited,
                            [&] { return append_jerk_limited(input, 0.0, out, report); });
}

}  // namespace armlab::trajectory
