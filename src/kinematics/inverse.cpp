#include "armlab/kinematics/inverse.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "armlab/core/fast_math.hpp"

namespace armlab::kinematics {
namespace {

// The wrist-angle axis in the arm's plane, relative to the shoulder: L back along the tool axis
// from the tool point at signed radius r (negative reaching over the back) and height z.
struct PlanarPoint {
  double r = 0.0;
  double z = 0.0;
};
PlanarPoint wrist_from_shoulder(const RobotModel& model, double r, double z, double cos_pitch,
                                double sin_pitch) {
  return {r - model.tool_length_m * cos_pitch,
          z + model.tool_length_m * sin_pitch - model.chain.shoulder_z_m};
}

void check_limits(const RobotModel& model, IkSolution& s) {
  s.within_limits = true;
  s.first_violating_joint = -1;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const auto& l = model.joints[i].limits;
    if (s.q_rad[i] < l.min_rad || s.q_rad[i] > l.max_rad) {
      s.within_limits = false;
      s.first_violating_joint = static_cast<int>(i);
      return;
    }
  }
}

double largest_move(const JointArray& a, const JointArray& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < kNumJoints; ++i) m = std::max(m, std::abs(wrap_angle(a[i] - b[i])));
  return m;
}

std::string mm(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f) mm", p.x() * 1e3, p.y() * 1e3, p.z() * 1e3);
  return buf;
}

const char* branch_name(const IkSolution& s) {
  if (s.forward) return s.elbow_up ? "forward elbow-up" : "forward elbow-down";
  return s.elbow_up ? "backward elbow-up" : "backward elbow-down";
}

}  // namespace

int IkSolutions::valid_count() const {
  return static_cast<int>(
      std::count_if(solutions.begin(), solutions.end(), [](const auto& s) { return s.valid(); }));
}

IkSolutions solve_ik(const RobotModel& model, const IkTarget& target) {
  const PlanarChain& c = model.chain;
  const Vec3& p = target.position_m;
  const double radius = std::hypot(p.x(), p.y());
  // On the waist axis the heading is free; 0 is as good as any.
  const double heading = radius > 1e-12 ? std::atan2(p.y(), p.x()) : 0.0;
  const double A = c.upper_length_m, B = c.fore_length_m;
  const SinCos psi = fast_sincos(target.psi_rad);

  IkSolutions out;
  for (int branch = 0; branch < 2; ++branch) {
    const bool forward = branch == 0;
    // Pitch of the tool below the arm's own forward axis: psi forward, pi - psi reaching over the
    // back (same sine, opposite cosine).
    const double pitch = forward ? target.psi_rad : kPi - target.psi_rad;
    const double cos_pitch = forward ? psi.cos : -psi.cos;
    const PlanarPoint w =
        wrist_from_shoulder(model, forward ? radius : -radius, p.z(), cos_pitch, psi.sin);
    const double dr = w.r, dz = w.z;
    const double cos_gamma = (dr * dr + dz * dz - A * A - B * B) / (2.0 * A * B);
    // Rounding can push a target exactly at full reach just past it.
    const bool reachable = cos_gamma <= 1.0 + 1e-12 && cos_gamma >= -1.0 - 1e-12;
    const double cg = std::clamp(cos_gamma, -1.0, 1.0);
    const double gamma = reachable ? std::acos(cg) : 0.0;
    // With the elbow bent by +-gamma, the shoulder-to-wrist vector points at
    // upper_angle -+ atan2(B sin gamma, A + B cos gamma) - q2; it must point at atan2(dz, dr).
    const double bend = reachable ? std::atan2(B * std::sqrt(1.0 - cg * cg), A + B * cg) : 0.0;
    const double base = c.upper_angle_rad - std::atan2(dz, dr);

    for (int elbow = 0; elbow < 2; ++elbow) {
      const double sign = elbow == 0 ? 1.0 : -1.0;
      IkSolution& s =
          out.solutions[static_cast<std::size_t>(branch) * 2 + static_cast<std::size_t>(elbow)];
      s.forward = forward;
      s.q_rad[kWaist] = forward ? heading : wrap_angle(heading + kPi);
      s.q_rad[kWristRotate] =
          wrap_angle(forward ? target.wrist_rotate_rad : target.wrist_rotate_rad + kPi);
      // The +gamma bend puts the elbow counter-clockwise of the shoulder-wrist line in the arm's
      // plane: above it when the arm leans forward, below when it leans back.
      s.elbow_up = (elbow == 0) == (dr >= 0.0);
      s.reachable = reachable;
      if (!reachable) continue;
      const double q2 = base - sign * bend;
      const double q3 = sign * gamma - (c.upper_angle_rad - c.fore_angle_rad);
      s.q_rad[kShoulder] = wrap_angle(q2);
      s.q_rad[kElbow] = wrap_angle(q3);
      s.q_rad[kWristAngle] = wrap_angle(pitch - q2 - q3);
      check_limits(model, s);
    }
    // Elbow up first.
    if (!out.solutions[static_cast<std::size_t>(branch) * 2].elbow_up) {
      std::swap(out.solutions[static_cast<std::size_t>(branch) * 2],
                out.solutions[static_cast<std::size_t>(branch) * 2 + 1]);
    }
  }
  return out;
}

std::string describe(const RobotModel& model, const IkTarget& target, const IkSolution& s) {
  char buf[256];
  if (!s.reachable) {
    const Vec3& p = target.position_m;
    const double radius = std::hypot(p.x(), p.y());
    const PlanarPoint w = wrist_from_shoulder(model, s.forward ? radius : -radius, p.z(),
                                              (s.forward ? 1.0 : -1.0) * std::cos(target.psi_rad),
                                              std::sin(target.psi_rad));
    const double d = std::hypot(w.r, w.z);
    const double lo = std::abs(model.chain.upper_length_m - model.chain.fore_length_m);
    const double hi = model.chain.upper_length_m + model.chain.fore_length_m;
    std::snprintf(buf, sizeof buf,
                  "%s: out of reach (wrist %.1f mm from the shoulder; reach %.1f to %.1f mm)",
                  branch_name(s), d * 1e3, lo * 1e3, hi * 1e3);
    return buf;
  }
  if (!s.within_limits) {
    const auto i = static_cast<std::size_t>(s.first_violating_joint);
    const auto& l = model.joints[i].limits;
    const bool above = s.q_rad[i] > l.max_rad;
    std::snprintf(buf, sizeof buf, "%s: %s at %.1f deg is beyond its %s %.1f deg", branch_name(s),
                  model.joints[i].name.c_str(), rad_to_deg(s.q_rad[i]), above ? "max" : "min",
                  rad_to_deg(above ? l.max_rad : l.min_rad));
    return buf;
  }
  return std::string(branch_name(s)) + ": valid";
}

namespace {
// Elbow up preferred, then the smallest largest-joint move; nullptr when nothing is valid.
const IkSolution* pick(const IkSolutions& solutions, const JointArray& current_rad) {
  const IkSolution* best = nullptr;
  for (const auto& s : solutions.solutions) {
    if (!s.valid()) continue;
    if (!best || (s.elbow_up && !best->elbow_up) ||
        (s.elbow_up == best->elbow_up &&
         largest_move(s.q_rad, current_rad) < largest_move(best->q_rad, current_rad))) {
      best = &s;
    }
  }
  return best;
}
}  // namespace

Result<IkSolution> choose_solution(const RobotModel& model, const IkTarget& target,
                                   const IkSolutions& solutions, const JointArray& current_rad) {
  if (const IkSolution* best = pick(solutions, current_rad)) return *best;
  char head[160];
  std::snprintf(head, sizeof head, "no valid IK solution for the tool at %s with psi %.1f deg: ",
                mm(target.position_m).c_str(), rad_to_deg(target.psi_rad));
  std::string msg = head;
  for (std::size_t i = 0; i < solutions.solutions.size(); ++i) {
    msg += (i ? "; " : "") + describe(model, target, solutions.solutions[i]);
  }
  msg += ". Try another target or approach angle (solve_reachable tilts the approach).";
  return make_error(msg);
}

Result<ReachableSolution> solve_reachable(const RobotModel& model, const Vec3& position_m,
                                          double preferred_psi_rad, double wrist_rotate_rad,
                                          const JointArray& current_rad) {
  auto attempt = [&](double psi) -> std::optional<IkSolution> {
    const IkSolutions solutions = solve_ik(model, {position_m, psi, wrist_rotate_rad});
    const IkSolution* best = pick(solutions, current_rad);
    return best ? std::optional<IkSolution>(*best) : std::nullopt;
  };
  if (auto first = attempt(preferred_psi_rad)) return ReachableSolution{*first, preferred_psi_rad};

  // Tilt toward horizontal first (vertical grasps are preferred, so tilt as little as possible),
  // then, if that fails, steeper than preferred. 1 degree steps, then bisection to 1e-4 rad.
  constexpr double kStep = kPi / 180.0;
  const double toward_horizontal = preferred_psi_rad > 0.0 ? -1.0 : 1.0;
  for (const double direction : {toward_horizontal, -toward_horizontal}) {
    double invalid = preferred_psi_rad;
    for (int k = 1; k <= 180; ++k) {
      const double psi = preferred_psi_rad + direction * k * kStep;
      if (psi > kPi / 2 + 1e-12 || psi < -kPi / 2 - 1e-12) break;
      if (!attempt(psi)) {
        invalid = psi;
        continue;
      }
      double valid = psi;
      while (std::abs(valid - invalid) > 1e-4) {
        const double mid = 0.5 * (valid + invalid);
        (attempt(mid) ? valid : invalid) = mid;
      }
      return ReachableSolution{*attempt(valid), valid};
    }
  }
  const IkTarget preferred{position_m, preferred_psi_rad, wrist_rotate_rad};
  auto refusal = choose_solution(model, preferred, solve_ik(model, preferred), current_rad);
  return make_error(refusal.error().message +
                    " No approach angle from -90 to 90 deg reaches it either.");
}

}  // namespace armlab::kinematics
