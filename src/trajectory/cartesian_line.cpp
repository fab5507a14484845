#include "armlab/trajectory/cartesian_line.hpp"

#include <algorithm>
#include <cmath>

#include "armlab/core/units.hpp"
#include "armlab/kinematics/forward.hpp"
#include "input_check.hpp"
#include "joint_profile.hpp"
#include "track_sample.hpp"

namespace armlab::trajectory {
namespace {

using kinematics::IkSolution;
using kinematics::IkTarget;
using kinematics::RobotModel;

constexpr double kKnotSpacing_s = 0.005;  // one knot a 200 Hz tick, up to kMaxSegments knots

double largest_difference(const JointArray& a, const JointArray& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < kJoints; ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

// The IK target that reproduces q, and which side the waist is on (forward or reaching back).
bool start_target(const RobotModel& model, const JointArray& q, IkTarget& target, bool& forward) {
  const Vec3 p = kinematics::fk_pox(model, q).translation();
  const double pitch =
      q[kinematics::kShoulder] + q[kinematics::kElbow] + q[kinematics::kWristAngle];
  for (int side = 0; side < 2; ++side) {
    IkTarget t;
    t.position_m = p;
    t.psi_rad = side == 0 ? pitch : kPi - pitch;
    t.wrist_rotate_rad =
        side == 0 ? q[kinematics::kWristRotate] : wrap_angle(q[kinematics::kWristRotate] - kPi);
    const kinematics::IkSolutions solutions = kinematics::solve_ik(model, t);
    for (const IkSolution& s : solutions.solutions) {
      if (s.reachable && largest_difference(s.q_rad, q) < 1e-6) {
        target = t;
        forward = s.forward;
        return true;
      }
    }
  }
  return false;
}

enum class IkStatus { kOk, kUnreachable, kLimit };

// The solution on the start's waist side nearest `previous` (the elbow label can flip when the
// wrist passes over the shoulder, so nearness, not the label, follows the branch).
IkStatus solve_near(const RobotModel& model, const IkTarget& target, bool forward,
                    const JointArray& previous, JointArray& q, int& bad_joint) {
  const kinematics::IkSolutions solutions = kinematics::solve_ik(model, target);
  const IkSolution* best = nullptr;
  double best_distance = 0.0;
  for (const IkSolution& s : solutions.solutions) {
    if (s.forward != forward || !s.reachable) continue;
    const double d = largest_difference(s.q_rad, previous);
    if (best == nullptr || d < best_distance) {
      best = &s;
      best_distance = d;
    }
  }
  if (best == nullptr) return IkStatus::kUnreachable;
  if (!best->within_limits) {
    bad_joint = best->first_violating_joint;
    return IkStatus::kLimit;
  }
  q = best->q_rad;
  return IkStatus::kOk;
}

struct Line {
  IkTarget start;
  IkTarget goal;
  double length_m = 0.0;
  IkTarget at(double u) const {
    IkTarget t;
    t.position_m = start.position_m + u * (goal.position_m - start.position_m);
    t.psi_rad = start.psi_rad + u * (goal.psi_rad - start.psi_rad);
    t.wrist_rotate_rad =
        start.wrist_rotate_rad + u * (goal.wrist_rotate_rad - start.wrist_rotate_rad);
    return t;
  }
  double distance_to(const Vec3& p) const {
    const Vec3 d = goal.position_m - start.position_m;
    const double u = std::clamp((p - start.position_m).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p - (start.position_m + u * d)).norm();
  }
};

detail::InputProblem check(const CartesianLineInput& in) {
  if (auto p = detail::check_finite("start_rad", in.start_rad); !p.ok) return p;
  if (!in.goal_position_m.allFinite())
    return {false, "goal_position_m", -1, 0.0, 0.0, "must be finite"};
  const struct {
    const char* name;
    double value;
  } positive[] = {{"limits.speed_m_s", in.limits.speed_m_s},
                  {"limits.acceleration_m_s2", in.limits.acceleration_m_s2},
                  {"limits.jerk_m_s3", in.limits.jerk_m_s3},
                  {"check_step_m", in.check_step_m},
                  {"max_joint_step_rad", in.max_joint_step_rad},
                  {"path_tolerance_m", in.path_tolerance_m}};
  for (const auto& f : positive) {
    if (!(f.value > 0.0) || !std::isfinite(f.value))
      return {false, f.name, -1, f.value, 0.0, "must be positive and finite"};
  }
  if (!std::isfinite(in.goal_psi_rad) || !std::isfinite(in.goal_wrist_rotate_rad)) {
    return {false, "goal_psi_rad / goal_wrist_rotate_rad", -1, 0.0, 0.0, "must be finite"};
  }
  return {};
}

// Second derivatives of the clamped cubic spline through q[0..n] at spacing h, zero end slopes.
void clamped_spline(const std::array<double, kMaxSegments>& q, int n, double h,
                    std::array<double, kMaxSegments>& m) {
  std::array<double, kMaxSegments> c{};  // modified super-diagonal (Thomas algorithm)
  std::array<double, kMaxSegments> d{};
  auto rhs = [&](int k) {
    if (k == 0) return 6.0 / h * ((q[1] - q[0]) / h);
    if (k == n) return 6.0 / h * (-(q[n] - q[n - 1]) / h);
    return 6.0 / (h * h) * (q[k + 1] - 2.0 * q[k] + q[k - 1]);
  };
  for (int k = 0; k <= n; ++k) {
    const double sub = k == 0 ? 0.0 : 1.0;
    const double diag = (k == 0 || k == n) ? 2.0 : 4.0;
    const double sup = k == n ? 0.0 : 1.0;
    const double denom = diag - sub * (k == 0 ? 0.0 : c[k - 1]);
    c[k] = sup / denom;
    d[k] = (rhs(k) - sub * (k == 0 ? 0.0 : d[k - 1])) / denom;
  }
  m[n] = d[n];
  for (int k = n - 1; k >= 0; --k) m[k] = d[k] - c[k] * m[k + 1];
}

}  // namespace

Status CartesianLineInput::validate() const {
  return detail::to_status(check(*this), "fix the Cartesian line's input (SI units: m, m/s, rad)");
}

Vec3 point_along_tool_axis(const RobotModel& model, const JointArray& q_rad, double distance_m) {
  const Transform T = kinematics::fk_pox(model, q_rad);
  return T.translation() + distance_m * T.linear().col(0);
}

PlanResult plan_cartesian_line(const RobotModel& model, const CartesianLineInput& in,
                               Trajectory& out, CartesianLineReport* report_out) {
  CartesianLineReport local;
  CartesianLineReport& report = report_out != nullptr ? *report_out : local;
  report = CartesianLineReport{};
  return detail::plan_fresh(out, ProfileKind::kCartesianLine, [&]() -> PlanResult {
    const JointLimitsArray limits = limits_of(model);
    if (!check(in).ok || !limits_ok(limits)) return PlanResult::kErrorInvalidInput;
    if (!detail::check_in_position_limits("start_rad", in.start_rad, limits).ok)
      return PlanResult::kErrorInvalidInput;

    Line line;
    bool forward = true;
    if (!start_target(model, in.start_rad, line.start, forward))
      return PlanResult::kErrorUnreachable;
    line.goal.position_m = in.goal_position_m;
    line.goal.psi_rad = in.keep_orientation ? line.start.psi_rad : in.goal_psi_rad;
    line.goal.wrist_rotate_rad =
        in.keep_orientation ? line.start.wrist_rotate_rad : in.goal_wrist_rotate_rad;
    line.length_m = (line.goal.position_m - line.start.position_m).norm();
    report.length_m = line.length_m;
    // A line needs a length; an orientation change on the spot is a joint-space move.
    if (line.length_m < 1e-9) return PlanResult::kErrorInvalidInput;

    // 1. The speed profile along the line, and knots evenly spaced in time.
    detail::JointProblem along;
    along.setup(0.0, 0.0, 0.0, line.length_m, 0.0,
                {in.limits.speed_m_s, in.limits.acceleration_m_s2, in.limits.jerk_m_s3});
    detail::Profile1 profile;
    if (!along.build(along.min_duration(), profile)) return PlanResult::kErrorSynchronization;
    JointTrack s_track;
    double s = 0.0;
    double sv = 0.0;
    double sa = 0.0;
    if (!detail::append_pieces(profile, 0.0, s, sv, sa, s_track)) return PlanResult::kErrorCapacity;
    s_track.end_s = profile.duration_s;
    s_track.end_position_rad = line.length_m;
    const double duration = profile.duration_s;
    const int n =
        std::clamp(static_cast<int>(std::ceil(duration / kKnotSpacing_s)), 4, kMaxSegments - 1);
    const double h = duration / n;
    std::array<double, kMaxSegments> knot_u{};
    double widest_step_m = 0.0;
    for (int k = 1; k <= n; ++k) {
      double s_k = 0.0;
      double unused_v = 0.0;
      double unused_a = 0.0;
      detail::sample_track(s_track, k * h, s_k, unused_v, unused_a);
      knot_u[k] = k == n ? 1.0 : std::clamp(s_k / line.length_m, 0.0, 1.0);
      widest_step_m = std::max(widest_step_m, (knot_u[k] - knot_u[k - 1]) * line.length_m);
    }

    // 2. Every point of the line, densely, before anything moves: the knots themselves when they
    // are that dense (the usual case: one IK solve a point), else a separate walk first. A point
    // that is unreachable, outside the joint limits, or a jump from its neighbour fails the plan.
    std::array<std::array<double, kMaxSegments>, kJoints> knots{};
    // `keep`: store the solutions as knots (then the knots may be sparser than the check step, and
    // only a dense walk judges jumps).
    auto walk = [&](int count, auto&& u_of, bool keep, bool judge_jumps) -> PlanResult {
      JointArray previous = in.start_rad;
      for (int k = 1; k <= count; ++k) {
        const double u = u_of(k);
        JointArray q{};
        const IkStatus status =
            solve_near(model, line.at(u), forward, previous, q, report.fail_joint);
        ++report.checked_points;
        if (status != IkStatus::kOk ||
            (judge_jumps && largest_difference(q, previous) > in.max_joint_step_rad)) {
          report.fail_distance_m = u * line.length_m;
          if (status == IkStatus::kUnreachable) return PlanResult::kErrorUnreachable;
          if (status == IkStatus::kLimit) return PlanResult::kErrorPositionLimit;
          // A jump is often the singular stretch just before the edge of the reach or a joint
          // limit: report that edge if the rest of the line has one, it says more.
          for (int rest = k + 1; rest <= count; ++rest) {
            const double ur = u_of(rest);
            JointArray qr{};
            const IkStatus sr = solve_near(model, line.at(ur), forward, q, qr, report.fail_joint);
            if (sr == IkStatus::kOk) continue;
            report.fail_distance_m = ur * line.length_m;
            return sr == IkStatus::kUnreachable ? PlanResult::kErrorUnreachable
                                                : PlanResult::kErrorPositionLimit;
          }
          report.fail_joint = -1;
          return PlanResult::kErrorJointJump;
        }
        if (keep) {
          for (std::size_t i = 0; i < kJoints; ++i) knots[i][k] = q[i];
        }
        previous = q;
      }
      return PlanResult::kOk;
    };
    for (std::size_t i = 0; i < kJoints; ++i) knots[i][0] = in.start_rad[i];
    const bool knots_dense = widest_step_m <= in.check_step_m;
    if (!knots_dense) {
      const int checks = std::max(1, static_cast<int>(std::ceil(line.length_m / in.check_step_m)));
      const PlanResult r = walk(
          checks, [checks](int k) { return static_cast<double>(k) / checks; }, false, true);
      if (r != PlanResult::kOk) return r;
    }
    if (const PlanResult r = walk(
            n, [&knot_u](int k) { return knot_u[k]; }, true, knots_dense);
        r != PlanResult::kOk) {
      return r;
    }

    // 3. A clamped cubic spline per joint; slow the whole move down if a joint limit needs it.
    double scale = 1.0;
    for (std::size_t i = 0; i < kJoints; ++i) {
      std::array<double, kMaxSegments> m{};
      clamped_spline(knots[i], n, h, m);
      JointTrack& track = out.joints[i];
      double v_peak = 0.0;
      double a_peak = 0.0;
      double j_peak = 0.0;
      for (int k = 0; k < n; ++k) {
        const double q0 = knots[i][k];
        const double v0 = (knots[i][k + 1] - q0) / h - h * (2.0 * m[k] + m[k + 1]) / 6.0;
        const double jerk = (m[k + 1] - m[k]) / h;
        track.segments[k] = {k * h, q0, v0, m[k], jerk};
        a_peak = std::max({a_peak, std::fabs(m[k]), std::fabs(m[k + 1])});
        j_peak = std::max(j_peak, std::fabs(jerk));
        v_peak = std::max(v_peak, std::fabs(v0));
        const double v1 = v0 + m[k] * h + jerk * h * h / 2.0;
        v_peak = std::max(v_peak, std::fabs(v1));
        if (jerk != 0.0) {
          const double tau = -m[k] / jerk;
          if (tau > 0.0 && tau < h)
            v_peak = std::max(v_peak, std::fabs(v0 + m[k] * tau + jerk * tau * tau / 2.0));
        }
      }
      track.count = n;
      track.end_s = duration;
      track.end_position_rad = knots[i][n];
      track.end_velocity_rad_s = 0.0;
      const JointLimits& l = limits[i];
      scale = std::max({scale, v_peak / l.velocity_rad_s, std::sqrt(a_peak / l.acceleration_rad_s2),
                        std::cbrt(j_peak / l.jerk_rad_s3)});
    }
    if (scale > 1.0) {
      scale *= 1.0 + 1e-9;  // so rounding never leaves a sample a hair over a limit
      for (JointTrack& track : out.joints) {
        for (int k = 0; k < track.count; ++k) {
          Segment& seg = track.segments[k];
          seg.start_s *= scale;
          seg.velocity_rad_s /= scale;
          seg.acceleration_rad_s2 /= scale * scale;
          seg.jerk_rad_s3 /= scale * scale * scale;
        }
        track.end_s *= scale;
      }
    }
    out.duration_s = duration * scale;
    report.time_scale = scale;
    report.duration_s = out.duration_s;

    // 4. Position limits between the knots, and the tool point against the line.
    for (std::size_t i = 0; i < kJoints; ++i) {
      double lo = in.start_rad[i];
      double hi = lo;
      detail::position_range(out.joints[i], 0, out.duration_s, lo, hi);
      if (lo < limits[i].min_rad - 1e-9 || hi > limits[i].max_rad + 1e-9) {
        report.fail_joint = static_cast<int>(i);
        return PlanResult::kErrorPositionLimit;
      }
    }
    // Knot k starts segment k of every joint: evaluate the cubics there directly (no search).
    JointArray q{};
    for (int k = 0; k < n; ++k) {
      for (double f : {0.25, 0.5, 0.75}) {
        const double tau = f * h * scale;
        for (std::size_t i = 0; i < kJoints; ++i) {
          const Segment& seg = out.joints[i].segments[k];
          q[i] = seg.position_rad +
                 tau * (seg.velocity_rad_s +
                        tau * (seg.acceleration_rad_s2 / 2.0 + tau * seg.jerk_rad_s3 / 6.0));
        }
        const Vec3 p = kinematics::fk_pox(model, q).translation();
        report.max_path_error_m = std::max(report.max_path_error_m, line.distance_to(p));
      }
    }
    if (report.max_path_error_m > in.path_tolerance_m) return PlanResult::kErrorPathDeviation;
    return PlanResult::kOk;
  });
}

}  // namespace armlab::trajectory
