#include "joint_profile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "root_finding.hpp"

namespace armlab::trajectory::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// |g(0)| below this (rad) means the joint can stop at vc = 0 and wait there.
constexpr double kZeroGap = 1e-12;
// Two durations closer than this (s) are the same duration.
constexpr double kTimeTol = 1e-10;
constexpr int kSubdivisions =
    3;  // extra samples of g inside each smooth piece, to catch twin roots

}  // namespace

void JointProblem::setup(double p0, double v0, double a0, double pf, double vf,
                         const Limits1& limits) {
  lim_ = limits;
  const double j = lim_.j_max;
  x_plateau_ = lim_.a_max * lim_.a_max / j;
  inv_j_ = 1.0 / j;
  inv_a_ = 1.0 / lim_.a_max;
  a_over_j_ = lim_.a_max / j;

  double p = p0;
  double v = v0;
  double a = a0;
  recover(p, v, a);
  v0_ = v;
  a0_ = a;
  d_ = pf - p;
  vf_ = vf;

  const double half_a2_j = a * a / (2.0 * j);
  v_stop_ = v + (a >= 0.0 ? half_a2_j : -half_a2_j);
  w_plus_ = v - half_a2_j;
  tau_plus_ = a / j;
  skip_plus_ = w_plus_ * tau_plus_ + j * tau_plus_ * tau_plus_ * tau_plus_ / 6.0;
  w_minus_ = v + half_a2_j;
  tau_minus_ = -a / j;
  skip_minus_ = w_minus_ * tau_minus_ - j * tau_minus_ * tau_minus_ * tau_minus_ / 6.0;
  // The dip family needs the change after the dip to continue in a0's direction.
  dip_max_ = 0.0;
  if ((a > 0.0 && vf_ >= v_stop_) || (a < 0.0 && vf_ <= v_stop_)) dip_max_ = std::fabs(a) / j;
  analyse();
}

void JointProblem::add_pre(double duration, double jerk, double& p, double& v, double& a) {
  if (duration <= 0.0) return;
  pre_[pre_count_++] = {duration, jerk};
  t_pre_ += duration;
  const double t = duration;
  p += v * t + a * t * t / 2.0 + jerk * t * t * t / 6.0;
  v += a * t + jerk * t * t / 2.0;
  a += jerk * t;
}

void JointProblem::recover(double& p, double& v, double& a) {
  const double j = lim_.j_max;
  const double amax = lim_.a_max;
  const double vmax = lim_.v_max;
  pre_count_ = 0;
  t_pre_ = 0.0;
  if (std::fabs(a) > amax) {
    const double s = a > 0.0 ? 1.0 : -1.0;
    add_pre((std::fabs(a) - amax) / j, -s * j, p, v, a);
    a = s * amax;  // exactly at the limit, not a rounding off it
  }
  // Braking the acceleration alone ends at v_stop; past the limit, brake harder (in the frame
  // where the overshoot is upwards): jerk -j until the velocity is back at the limit or the
  // deceleration reaches the limit, then hold it until the velocity is back.
  const double v_stop = v + a * std::fabs(a) / (2.0 * j);
  if (std::fabs(v_stop) <= vmax) return;
  const double s = v_stop > 0.0 ? 1.0 : -1.0;
  const double vs = s * v;
  const double as = s * a;
  const double t_cross = (as + std::sqrt(std::max(0.0, as * as + 2.0 * j * (vs - vmax)))) / j;
  const double t_ramp = (as + amax) / j;
  if (t_cross <= t_ramp) {
    add_pre(t_cross, -s * j, p, v, a);
  } else {
    add_pre(t_ramp, -s * j, p, v, a);
    a = -s * amax;
    add_pre((s * v - vmax) / amax, 0.0, p, v, a);
  }
  v = s * vmax;  // on the limit (rounding could leave it a hair above)
}

// Time of a symmetric velocity change by x >= 0 from zero to zero acceleration.
inline double JointProblem::change_time(double x) const {
  if (x <= x_plateau_) return 2.0 * std::sqrt(x * inv_j_);
  return x * inv_a_ + a_over_j_;
}

JointProblem::Eval JointProblem::eval(double vc) const {
  double s1 = 0.0;
  double t1 = 0.0;
  if (vc >= v_stop_) {
    const double f = change_time(std::max(0.0, vc - w_plus_));
    s1 = 0.5 * (w_plus_ + vc) * f - skip_plus_;
    t1 = f - tau_plus_;
  } else {
    const double f = change_time(std::max(0.0, w_minus_ - vc));
    s1 = 0.5 * (w_minus_ + vc) * f - skip_minus_;
    t1 = f - tau_minus_;
  }
  const double f3 = change_time(std::fabs(vf_ - vc));
  return {s1 + 0.5 * (vc + vf_) * f3, t1 + f3};
}

double JointProblem::duration_at(double vc) const {
  const Eval e = eval(vc);
  return e.tp + std::max(0.0, (d_ - e.s) / vc);
}

double JointProblem::solve_root(double lo, double glo, double hi, double ghi) const {
  return bracketed_root([this](double v) { return gap(v); }, lo, glo, hi, ghi);
}

bool JointProblem::twin_roots(double x0, double g0, double x1, double g1, double x2, double g2,
                              std::array<double, 2>& roots) const {
  if (g0 == 0.0 || g1 == 0.0 || g2 == 0.0 || (g0 < 0.0) != (g1 < 0.0) || (g1 < 0.0) != (g2 < 0.0))
    return false;
  const double s = g1 > 0.0 ? 1.0 : -1.0;
  // The parabola through the samples: only a dip towards zero (s * g convex, its vertex inside,
  // at most half the smallest sample) is worth a search.
  const double f01 = (g1 - g0) / (x1 - x0);
  const double f12 = (g2 - g1) / (x2 - x1);
  const double f012 = (f12 - f01) / (x2 - x0);
  if (!(s * f012 > 0.0)) return false;
  const double xv = 0.5 * (x0 + x1) - f01 / (2.0 * f012);
  if (!(xv > x0 && xv < x2)) return false;
  const double pv = g0 + f01 * (xv - x0) + f012 * (xv - x0) * (xv - x1);
  const double smallest = std::min({s * g0, s * g1, s * g2});
  if (!(s * pv < 0.5 * smallest)) return false;
  // g at the vertex usually settles it; only a near miss there is worth a golden-section search
  // for the minimum of s * g.
  double xm = xv;
  double gm = gap(xv);
  if (s * gm > 0.0) {
    if (!(s * gm < 0.25 * smallest)) return false;
    constexpr double kInvPhi = 0.6180339887498949;
    double a = x0;
    double b = x2;
    double c = b - kInvPhi * (b - a);
    double d = a + kInvPhi * (b - a);
    double gc = s * gap(c);
    double gd = s * gap(d);
    for (int it = 0; it < 48 && std::min(gc, gd) > 0.0 && b - a > 1e-13; ++it) {
      if (gc < gd) {
        b = d;
        d = c;
        gd = gc;
        c = b - kInvPhi * (b - a);
        gc = s * gap(c);
      } else {
        a = c;
        c = d;
        gc = gd;
        d = a + kInvPhi * (b - a);
        gd = s * gap(d);
      }
    }
    xm = gc < gd ? c : d;
    gm = gap(xm);
  }
  if (!(s * gm < 0.0)) return false;
  roots[0] = solve_root(x0, g0, xm, gm);
  roots[1] = solve_root(xm, gm, x2, g2);
  return true;
}

void JointProblem::analyse() {
  const double vmax = lim_.v_max;
  // Breakpoints of S: where a velocity change switches direction or reaches the acceleration limit.
  std::array<double, 10> bp{};
  int nb = 0;
  const double candidates[] = {-vmax,
                               vmax,
                               0.0,
                               v_stop_,
                               w_plus_ + x_plateau_,
                               w_minus_ - x_plateau_,
                               vf_ - x_plateau_,
                               vf_,
                               vf_ + x_plateau_};
  for (double c : candidates) {
    // 0 must stay exactly 0 (it splits the components), so drop breakpoints that round to it.
    if (c >= -vmax && c <= vmax && (c == 0.0 || std::fabs(c) > 1e-12)) bp[nb++] = c;
  }
  std::sort(bp.begin(), bp.begin() + nb);
  int unique = 0;
  for (int i = 0; i < nb; ++i) {
    if (unique == 0 || bp[i] - bp[unique - 1] > 1e-12) {
      bp[unique++] = bp[i];
    } else if (bp[i] == 0.0) {
      bp[unique - 1] = 0.0;
    }
  }
  nb = unique;

  // Walk g over the pieces (each subdivided) and collect the boundaries of the components: +-vmax,
  // 0 and the roots of g.
  // bound_sign[k]: the sign of g between bound[k] and bound[k + 1], known from the walk.
  std::array<double, 48> bound{};
  std::array<int, 48> bound_sign{};
  int n_bound = 0;
  bound[n_bound++] = -vmax;
  const double g0 = gap(0.0);
  const bool zero_gap = std::fabs(g0) <= kZeroGap;
  double v_prev = -vmax;
  double g_prev = gap(v_prev);
  auto sign_of = [](double g) -> int { return g < 0.0 ? -1 : (g > 0.0 ? 1 : 0); };
  bound_sign[0] = sign_of(g_prev);
  auto add_bound = [&](double v, int sign_after) {
    if (v - bound[n_bound - 1] > 1e-15 && n_bound + 1 < static_cast<int>(bound.size())) {
      bound[n_bound] = v;
      bound_sign[n_bound] = sign_after;
      ++n_bound;
    } else if (sign_after != 0) {
      bound_sign[n_bound - 1] = sign_after;
    }
  };
  double v_pp = v_prev;
  double g_pp = g_prev;
  bool have_pp = false;
  std::array<double, 2> twin{};
  for (int i = 0; i + 1 < nb; ++i) {
    for (int k = 1; k <= kSubdivisions + 1; ++k) {
      const double v =
          k == kSubdivisions + 1
              ? bp[i + 1]
              : bp[i] + (bp[i + 1] - bp[i]) * static_cast<double>(k) / (kSubdivisions + 1);
      const double gv = v == 0.0 ? g0 : gap(v);
      if (g_prev == 0.0) {
        add_bound(v_prev, sign_of(gv));
      } else if ((g_prev < 0.0) != (gv < 0.0) && gv != 0.0) {
        add_bound(solve_root(v_prev, g_prev, v, gv), sign_of(gv));
      } else if (have_pp && !(v_pp < 0.0 && v > 0.0) &&
                 twin_roots(v_pp, g_pp, v_prev, g_prev, v, gv, twin)) {
        add_bound(twin[0], -sign_of(gv));
        add_bound(twin[1], sign_of(gv));
      } else if (bound_sign[n_bound - 1] == 0) {
        bound_sign[n_bound - 1] = sign_of(gv);
      }
      if (v == 0.0) add_bound(0.0, sign_of(gv));
      // Three samples of one sign, not across 0, can hide a pair of roots between them.
      have_pp = true;
      v_pp = v_prev;
      g_pp = g_prev;
      v_prev = v;
      g_prev = gv;
    }
  }
  if (g_prev == 0.0) add_bound(v_prev, 0);
  add_bound(vmax, 0);
  if (bound[n_bound - 1] < vmax) bound[n_bound - 1] = vmax;

  interval_count_ = 0;
  min_duration_ = kInf;
  auto push = [&](const DurationInterval& iv) {
    if (interval_count_ < kMaxIntervals) intervals_[interval_count_++] = iv;
    min_duration_ = std::min(min_duration_, iv.lo);
  };
  for (int i = 0; i + 1 < n_bound; ++i) {
    const double l = bound[i];
    const double r = bound[i + 1];
    const double m = 0.5 * (l + r);
    // The sign inside, from the walk; 0 only where g vanished at both sampled ends, then look.
    const int sg = bound_sign[i] != 0 ? bound_sign[i] : sign_of(gap(m));
    const bool valid = (m > 0.0 && sg >= 0) || (m < 0.0 && sg <= 0);
    if (!valid) continue;
    // Duration at each end: +inf at vc = 0 (an ever slower cruise); excluded when g(0) = 0, where
    // the wait interval below covers the long durations.
    double lo = kInf;
    double hi = -kInf;
    for (double e : {l, r}) {
      double t = 0.0;
      if (e == 0.0) {
        if (zero_gap) continue;
        t = kInf;
      } else {
        t = duration_at(e);
      }
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    if (lo > hi) continue;
    push({lo + t_pre_, hi + t_pre_, l, r, false, false});
  }
  if (zero_gap) push({eval(0.0).tp + t_pre_, kInf, 0.0, 0.0, true, false});
  add_dip_roots();
  fill_gaps();
}

double JointProblem::miss(double vc, double t) const {
  const Eval e = eval(vc);
  return vc * (t - e.tp) - (d_ - e.s);
}

JointProblem::Eval JointProblem::dip_eval(double tau) const {
  const double j = lim_.j_max;
  const double sd = a0_ > 0.0 ? -1.0 : 1.0;
  const double a = a0_ + sd * j * tau;
  const double v = v0_ + a0_ * tau + sd * j * tau * tau / 2.0;
  const double s_dip = v0_ * tau + a0_ * tau * tau / 2.0 + sd * j * tau * tau * tau / 6.0;
  // The rest of a symmetric change from w at zero acceleration, entered tau_in into its ramp.
  const double half_a2_j = a * a / (2.0 * j);
  const double w = a >= 0.0 ? v - half_a2_j : v + half_a2_j;
  const double tau_in = std::fabs(a) / j;
  const double skip = a >= 0.0 ? w * tau_in + j * tau_in * tau_in * tau_in / 6.0
                               : w * tau_in - j * tau_in * tau_in * tau_in / 6.0;
  const double f = change_time(std::fabs(vf_ - w));
  return {s_dip + 0.5 * (w + vf_) * f - skip, tau + f - tau_in};
}

void JointProblem::add_dip_roots() {
  if (!has_dip()) return;
  constexpr int kSamples = 8;
  double t_prev = 0.0;
  double g_prev = d_ - dip_eval(0.0).s;
  for (int k = 1; k <= kSamples; ++k) {
    const double tau = dip_max_ * k / kSamples;
    const double g = d_ - dip_eval(tau).s;
    double root = -1.0;
    if (g == 0.0) {
      root = tau;
    } else if ((g < 0.0) != (g_prev < 0.0) && g_prev != 0.0) {
      root =
          bracketed_root([this](double x) { return d_ - dip_eval(x).s; }, t_prev, g_prev, tau, g);
    }
    if (root >= 0.0 && interval_count_ < kMaxIntervals) {
      const double t = dip_eval(root).tp + t_pre_;
      intervals_[interval_count_++] = {t, t, root, root, false, false, true};
      min_duration_ = std::min(min_duration_, t);
    }
    t_prev = tau;
    g_prev = g;
  }
}

int JointProblem::representatives(double t, Representatives& out) const {
  int n = 0;
  const int cap = static_cast<int>(out.size());
  auto cruise_member = [&](double vc) {
    if (n < cap && eval(vc).tp <= t) out[n++] = {false, vc, miss(vc, t)};
  };
  auto dip = [&](double tau) {
    const Eval e = dip_eval(tau);
    if (n < cap && e.tp <= t) out[n++] = {true, tau, e.s + vf_ * (t - e.tp) - d_};
  };
  cruise_member(v_stop_);
  cruise_member(vf_);
  // The members that meet the target exactly at the ends of the exact intervals, with the rest of
  // t as cruise: they stay close to it just past those ends.
  for (int i = 0; i < interval_count_; ++i) {
    const DurationInterval& iv = intervals_[i];
    if (iv.blend || iv.wait) continue;
    if (iv.dip) {
      dip(iv.v_lo);
      continue;
    }
    if (iv.v_lo != 0.0) cruise_member(iv.v_lo);
    if (iv.v_hi != 0.0) cruise_member(iv.v_hi);
  }
  if (has_dip()) {
    constexpr int kSamples = 8;
    for (int k = 1; k <= kSamples; ++k) dip(dip_max_ * k / kSamples);
  }
  return n;
}

bool JointProblem::straddles(double t) const {
  Representatives reps{};
  const int count = representatives(t, reps);
  bool above = false;
  bool below = false;
  for (int k = 0; k < count; ++k) {
    above = above || reps[k].miss > 0.0;
    below = below || reps[k].miss < 0.0;
  }
  return above && below;
}

void JointProblem::build_representative(const Representative& r, double t, Profile1& out) const {
  if (r.dip) {
    dip_member(r.param, std::max(0.0, t - dip_eval(r.param).tp), out);
  } else {
    member(r.param, std::max(0.0, t - eval(r.param).tp), out);
  }
}

void JointProblem::fill_gaps() {
  // Candidate durations: the ends of the intervals met exactly. Between two of them, test the
  // midpoint: representatives on either side of the target fill that stretch.
  std::array<double, 2 * kMaxIntervals> cuts{};
  int n = 0;
  for (int i = 0; i < interval_count_; ++i) {
    cuts[n++] = intervals_[i].lo - t_pre_;
    if (std::isfinite(intervals_[i].hi)) cuts[n++] = intervals_[i].hi - t_pre_;
  }
  std::sort(cuts.begin(), cuts.begin() + n);
  for (int i = 0; i + 1 < n; ++i) {
    const double lo = cuts[i];
    const double hi = cuts[i + 1];
    if (hi - lo <= kTimeTol) continue;
    const double mid = 0.5 * (lo + hi);
    if (can_meet(mid + t_pre_) || !straddles(mid)) continue;
    // Met from the midpoint out as far as representatives straddle the target (near an end they
    // may run out): bisect each end that does not.
    auto reach = [this](double from, double to) {
      if (straddles(to)) return to;
      double ok = from;
      double bad = to;
      for (int it = 0; it < 24; ++it) {
        const double m = 0.5 * (ok + bad);
        (straddles(m) ? ok : bad) = m;
      }
      return ok;
    };
    const double first = reach(mid, lo + 1e-12);
    const double last = reach(mid, hi - 1e-12);
    if (interval_count_ < kMaxIntervals) {
      intervals_[interval_count_++] = {first + t_pre_, last + t_pre_, 0.0, 0.0, false, true, false};
    }
  }
}

bool JointProblem::can_meet(double duration_s) const {
  for (int i = 0; i < interval_count_; ++i) {
    if (duration_s >= intervals_[i].lo - kTimeTol && duration_s <= intervals_[i].hi + kTimeTol)
      return true;
  }
  return false;
}

bool JointProblem::solve_for(const DurationInterval& iv, double t, double& vc) const {
  if (iv.wait) {
    vc = 0.0;
    return true;
  }
  // At each end, the end itself if its duration is t.
  for (double e : {iv.v_lo, iv.v_hi}) {
    if (e != 0.0 && std::fabs(duration_at(e) - t) <= kTimeTol) {
      vc = e;
      return true;
    }
  }
  // Otherwise a root of r(vc) = g(vc) - vc (t - Tp(vc)), which is vc (T(vc) - t) inside a component
  // and g(0) at vc = 0: finite everywhere, opposite signs at the ends.
  auto r = [this, t](double v) {
    const Eval e = eval(v);
    return (d_ - e.s) - v * (t - e.tp);
  };
  const double r_lo = r(iv.v_lo);
  const double r_hi = r(iv.v_hi);
  if (r_lo == 0.0 && iv.v_lo != 0.0) {
    vc = iv.v_lo;
    return true;
  }
  if (r_hi == 0.0 && iv.v_hi != 0.0) {
    vc = iv.v_hi;
    return true;
  }
  if ((r_lo < 0.0) == (r_hi < 0.0)) return false;
  vc = bracketed_root(r, iv.v_lo, r_lo, iv.v_hi, r_hi);
  return true;
}

static inline void push_piece(Profile1& out, double duration, double jerk) {
  if (duration > 0.0 && out.count < kMaxPieces) {
    out.pieces[out.count++] = {duration, jerk};
    out.duration_s += duration;
  }
}

// Pieces of the change from `tau` into a symmetric change by x (direction s) to zero acceleration.
static inline void push_change(Profile1& out, double s, double x, double tau, const Limits1& lim,
                               double x_plateau) {
  const double ap = x <= x_plateau ? std::sqrt(lim.j_max * x) : lim.a_max;
  const double hold = x <= x_plateau ? 0.0 : x / lim.a_max - lim.a_max / lim.j_max;
  const double ramp = ap / lim.j_max;
  push_piece(out, std::max(0.0, ramp - tau), s * lim.j_max);
  push_piece(out, hold, 0.0);
  push_piece(out, ramp, -s * lim.j_max);
}

void JointProblem::member(double vc, double cruise, Profile1& out) const {
  out = Profile1{};
  for (int i = 0; i < pre_count_; ++i) push_piece(out, pre_[i].duration_s, pre_[i].jerk);
  if (vc >= v_stop_) {
    push_change(out, 1.0, std::max(0.0, vc - w_plus_), tau_plus_, lim_, x_plateau_);
  } else {
    push_change(out, -1.0, std::max(0.0, w_minus_ - vc), tau_minus_, lim_, x_plateau_);
  }
  push_piece(out, cruise, 0.0);
  push_change(out, vf_ >= vc ? 1.0 : -1.0, std::fabs(vf_ - vc), 0.0, lim_, x_plateau_);
}

void JointProblem::dip_member(double tau, double cruise, Profile1& out) const {
  out = Profile1{};
  for (int i = 0; i < pre_count_; ++i) push_piece(out, pre_[i].duration_s, pre_[i].jerk);
  const double j = lim_.j_max;
  const double sd = a0_ > 0.0 ? -1.0 : 1.0;
  push_piece(out, tau, sd * j);
  const double a = a0_ + sd * j * tau;
  const double v = v0_ + a0_ * tau + sd * j * tau * tau / 2.0;
  const double half_a2_j = a * a / (2.0 * j);
  const double w = a >= 0.0 ? v - half_a2_j : v + half_a2_j;
  const double dir = a0_ > 0.0 ? 1.0 : -1.0;
  push_change(out, dir, std::fabs(vf_ - w), std::fabs(a) / j, lim_, x_plateau_);
  push_piece(out, cruise, 0.0);
}

// lambda * x + (1 - lambda) * y, piece by piece over the union of their breakpoints (same total
// duration): the state is linear in the jerk, so the blend starts where both start and ends
// between their ends.
static void blend(const Profile1& x, const Profile1& y, double lambda, Profile1& out) {
  out = Profile1{};
  int ix = 0;
  int iy = 0;
  double left_x = x.count > 0 ? x.pieces[0].duration_s : 0.0;
  double left_y = y.count > 0 ? y.pieces[0].duration_s : 0.0;
  while (ix < x.count && iy < y.count) {
    const double d = std::min(left_x, left_y);
    push_piece(out, d, lambda * x.pieces[ix].jerk + (1.0 - lambda) * y.pieces[iy].jerk);
    left_x -= d;
    left_y -= d;
    if (left_x <= 1e-15 && ++ix < x.count) left_x += x.pieces[ix].duration_s;
    if (left_y <= 1e-15 && ++iy < y.count) left_y += y.pieces[iy].duration_s;
  }
}

bool JointProblem::build_blend(double t, Profile1& out) const {
  Representatives reps{};
  const int count = representatives(t, reps);
  int above = -1;
  int below = -1;
  for (int k = 0; k < count; ++k) {
    if (reps[k].miss > 0.0 && (above < 0 || reps[k].miss < reps[above].miss)) above = k;
    if (reps[k].miss < 0.0 && (below < 0 || reps[k].miss > reps[below].miss)) below = k;
  }
  if (above < 0 || below < 0) return false;
  Profile1 x;
  Profile1 y;
  build_representative(reps[above], t, x);
  build_representative(reps[below], t, y);
  blend(x, y, reps[below].miss / (reps[below].miss - reps[above].miss), out);
  return true;
}

bool JointProblem::build(double duration_s, Profile1& out) const {
  out = Profile1{};
  const double t = duration_s - t_pre_;
  bool in_some = false;
  for (int i = 0; i < interval_count_; ++i) {
    const DurationInterval& iv = intervals_[i];
    if (duration_s < iv.lo - kTimeTol || duration_s > iv.hi + kTimeTol) continue;
    in_some = true;
    if (iv.dip) {
      dip_member(iv.v_lo, 0.0, out);
      return true;
    }
    if (iv.blend) {
      if (build_blend(t, out)) return true;
      continue;
    }
    double vc = 0.0;
    if (!solve_for(iv, t, vc)) continue;
    const double cruise = t - eval(vc).tp;
    if (cruise < -1e-9) continue;
    member(vc, std::max(0.0, cruise), out);
    return true;
  }
  // A component whose duration is not monotone in vc can hide its member from the bracket; two
  // motions either side of the target still give one.
  return in_some && build_blend(t, out);
}

bool append_pieces(const Profile1& profile, double t0_s, double& p, double& v, double& a,
                   JointTrack& track) {
  double t = t0_s;
  for (int i = 0; i < profile.count; ++i) {
    if (track.count >= kMaxSegments) return false;
    const Piece& piece = profile.pieces[i];
    track.segments[track.count++] = {t, p, v, a, piece.jerk};
    const double d = piece.duration_s;
    p += v * d + a * d * d / 2.0 + piece.jerk * d * d * d / 6.0;
    v += a * d + piece.jerk * d * d / 2.0;
    a += piece.jerk * d;
    t += d;
  }
  return true;
}

void position_range(const JointTrack& track, int first, double end_s, double& lo, double& hi) {
  auto consider = [&](double q) {
    lo = std::min(lo, q);
    hi = std::max(hi, q);
  };
  for (int i = first; i < track.count; ++i) {
    const Segment& s = track.segments[i];
    const double stop = i + 1 < track.count ? track.segments[i + 1].start_s : end_s;
    const double dur = std::max(0.0, stop - s.start_s);
    auto q_at = [&s](double tau) {
      return s.position_rad + s.velocity_rad_s * tau + s.acceleration_rad_s2 * tau * tau / 2.0 +
             s.jerk_rad_s3 * tau * tau * tau / 6.0;
    };
    consider(q_at(0.0));
    consider(q_at(dur));
    // Interior extremes: v + a tau + j tau^2 / 2 = 0.
    const double qa = s.jerk_rad_s3 / 2.0;
    const double qb = s.acceleration_rad_s2;
    const double qc = s.velocity_rad_s;
    if (qa == 0.0) {
      if (qb != 0.0) {
        const double tau = -qc / qb;
        if (tau > 0.0 && tau < dur) consider(q_at(tau));
      }
      continue;
    }
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0.0) continue;
    const double sq = std::sqrt(disc);
    for (double tau : {(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)}) {
      if (tau > 0.0 && tau < dur) consider(q_at(tau));
    }
  }
}

}  // namespace armlab::trajectory::detail
