#include "armlab/trajectory/waypoints.hpp"

#include <algorithm>
#include <cmath>

#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/trajectory/seed_profile.hpp"
#include "input_check.hpp"
#include "synchronise.hpp"

namespace armlab::trajectory {
namespace {

constexpr int kViaRounds = 4;  // estimates of the via velocities (see plan_jerk_legs)

detail::InputProblem check(const WaypointInput& in) {
  if (!limits_ok(in.limits))
    return {false, "limits", -1, 0.0, 0.0, "are not valid (see validate(limits))"};
  if (in.count < 1 || in.count > kMaxWaypoints) {
    return {false,
            "count",
            -1,
            static_cast<double>(in.count),
            static_cast<double>(kMaxWaypoints),
            "must be at least 1 and at most"};
  }
  if (auto p = detail::check_finite("start.position_rad", in.start.position_rad); !p.ok) return p;
  if (auto p = detail::check_finite("start.velocity_rad_s", in.start.velocity_rad_s); !p.ok)
    return p;
  if (auto p = detail::check_finite("start.acceleration_rad_s2", in.start.acceleration_rad_s2);
      !p.ok)
    return p;
  for (int k = 0; k < in.count; ++k) {
    if (auto p =
            detail::check_in_position_limits("waypoints_rad[k]", in.waypoints_rad[k], in.limits);
        !p.ok) {
      p.field = "a waypoint (waypoints_rad)";
      return p;
    }
    if (!in.given_via_velocities) continue;
    if (auto p =
            detail::check_velocity("via_velocity_rad_s[k]", in.via_velocity_rad_s[k], in.limits);
        !p.ok) {
      p.field = "a via velocity (via_velocity_rad_s)";
      return p;
    }
  }
  return {};
}

// The state a leg starts from: the start, or the previous waypoint at its via velocity.
JointState leg_start(const WaypointInput& in, const std::array<JointArray, kMaxWaypoints>& via,
                     int k) {
  if (k == 0) return in.start;
  JointState s;
  s.position_rad = in.waypoints_rad[k - 1];
  s.velocity_rad_s = via[k - 1];
  return s;
}

PlanResult plan_seed_legs(const WaypointInput& in, Trajectory& out, WaypointReport* report) {
  for (double v : in.start.velocity_rad_s) {
    if (v != 0.0) return PlanResult::kErrorNotAtRest;
  }
  SeedProfileInput leg;
  leg.limits = in.limits;
  leg.max_velocity_rad_s = in.seed_max_velocity_rad_s;
  leg.start_rad = in.start.position_rad;
  for (int k = 0; k < in.count; ++k) {
    leg.target_rad = in.waypoints_rad[k];
    if (const PlanResult r = append_seed_profile(leg, out.duration_s, out); r != PlanResult::kOk)
      return r;
    if (report != nullptr) {
      report->arrival_s[k] = out.duration_s;
      report->via_velocity_rad_s[k] = {};
    }
    leg.start_rad = leg.target_rad;
  }
  return PlanResult::kOk;
}

PlanResult plan_jerk_legs(const WaypointInput& in, Trajectory& out, WaypointReport* report) {
  // Via velocities: a joint keeps moving through a waypoint where it goes on the same way, at the
  // slower of the two legs' mean speeds. The legs' durations depend on the via velocities, so
  // estimate them a few times: first stop-to-stop, then through the previous estimate (the mean
  // speeds only grow, and the via speeds with them, up to the velocity limits).
  std::array<double, kMaxWaypoints> leg_time{};
  std::array<JointArray, kMaxWaypoints> via{};
  JerkLimitedInput leg;
  leg.limits = in.limits;
  detail::Synchronised sync;
  const int rounds = in.stop_at_each || in.given_via_velocities ? 0 : kViaRounds;
  for (int k = 0; in.given_via_velocities && !in.stop_at_each && k + 1 < in.count; ++k)
    via[k] = in.via_velocity_rad_s[k];
  for (int round = 0; round < rounds; ++round) {
    for (int k = 0; k < in.count; ++k) {
      leg.current = leg_start(in, via, k);
      leg.target_position_rad = in.waypoints_rad[k];
      leg.target_velocity_rad_s = via[k];
      if (const PlanResult r = detail::synchronise(leg, sync); r != PlanResult::kOk) return r;
      leg_time[k] = sync.duration_s;
    }
    for (int k = 0; k + 1 < in.count; ++k) {
      via[k] = {};
      if (leg_time[k] <= 0.0 || leg_time[k + 1] <= 0.0) continue;
      for (std::size_t i = 0; i < kJoints; ++i) {
        const double before = in.waypoints_rad[k][i] -
                              (k == 0 ? in.start.position_rad[i] : in.waypoints_rad[k - 1][i]);
        const double after = in.waypoints_rad[k + 1][i] - in.waypoints_rad[k][i];
        if (before * after <= 0.0) continue;
        const double speed =
            std::min({std::fabs(before) / leg_time[k], std::fabs(after) / leg_time[k + 1],
                      in.limits[i].velocity_rad_s});
        via[k][i] = std::copysign(speed, before);
      }
    }
  }
  // Pass 2: plan the legs through the via states. A leg that would cross a position limit is
  // re-planned to stop at its end; if it still does, the leg before it stops too.
  std::array<std::array<int, kJoints>, kMaxWaypoints> first{};
  std::array<double, kMaxWaypoints> arrival{};
  for (int k = 0; k < in.count;) {
    for (std::size_t i = 0; i < kJoints; ++i) first[k][i] = out.joints[i].count;
    const double t0 = k == 0 ? 0.0 : arrival[k - 1];
    leg.current = leg_start(in, via, k);
    leg.target_position_rad = in.waypoints_rad[k];
    leg.target_velocity_rad_s = via[k];
    PlanResult r = append_jerk_limited(leg, t0, out);
    if (r == PlanResult::kErrorPositionLimit && via[k] != JointArray{}) {
      via[k] = {};
      if (report != nullptr) ++report->limit_stops;
      leg.target_velocity_rad_s = via[k];
      r = append_jerk_limited(leg, t0, out);
    }
    if (r == PlanResult::kErrorPositionLimit && k > 0 && via[k - 1] != JointArray{}) {
      via[k - 1] = {};
      if (report != nullptr) ++report->limit_stops;
      --k;
      for (std::size_t i = 0; i < kJoints; ++i) out.joints[i].count = first[k][i];
      continue;
    }
    if (r != PlanResult::kOk) return r;
    arrival[k] = out.duration_s;
    if (report != nullptr) {
      report->arrival_s[k] = out.duration_s;
      report->via_velocity_rad_s[k] = via[k];
    }
    ++k;
  }
  return PlanResult::kOk;
}

}  // namespace

Status WaypointInput::validate() const {
  return detail::validate_input(*this, limits, check,
                                "waypoints must lie inside the joint limits from the robot config");
}

PlanResult plan_waypoints(const WaypointInput& input, Trajectory& out, WaypointReport* report) {
  return detail::plan_fresh(out, ProfileKind::kWaypoints, [&] {
    if (!check(input).ok) return PlanResult::kErrorInvalidInput;
    if (report != nullptr) {
      *report = WaypointReport{};
      report->count = input.count;
    }
    return input.profile == Profile::kSeed ? plan_seed_legs(input, out, report)
                                           : plan_jerk_legs(input, out, report);
  });
}

}  // namespace armlab::trajectory
