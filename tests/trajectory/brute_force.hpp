#pragma once
// A brute-force minimum-time search for one joint, independent of the planner's profile family:
// jerk is piecewise +-j / 0 in 7 pieces with signs (s1, 0, -s1, 0, s2, 0, -s2) for s1, s2 = +-1
// (any piece may last zero, so every profile of up to 7 alternating pieces is one of these). The
// search runs over four of the durations on a grid (plus the values at which the acceleration
// reaches +-a_max or 0), solves the other three from the end state (exactly: a linear and a
// quadratic equation), keeps the candidates that stay within |v| and |a|, and refines the best ones
// by a compass search. Every duration it returns is that of a profile that exists, so the true
// optimum is never above it. Slow (tens of milliseconds a case): for tests on small cases only.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace armlab::trajectory::testing {

struct BruteLimits {
  double v_max = 0.0;
  double a_max = 0.0;
  double j_max = 0.0;
};

class BruteForce {
 public:
  BruteForce(double p0, double v0, double a0, double pf, double vf, const BruteLimits& l)
      : p0_(p0), v0_(v0), a0_(a0), pf_(pf), vf_(vf), l_(l) {}

  // The shortest duration found that is at most `t_cap` (+inf if none).
  double min_duration(double t_cap) {
    best_.clear();
    const double jerk_span = 2.0 * l_.a_max / l_.j_max;
    constexpr int kJerkSteps = 10;
    constexpr int kHoldSteps = 16;
    for (int s1 : {1, -1}) {
      for (int s2 : {1, -1}) {
        std::vector<double> g0 = grid(jerk_span, kJerkSteps);
        for (double a : {l_.a_max, -l_.a_max}) add_if_positive(g0, (a - a0_) / (s1 * l_.j_max));
        const std::vector<double> g1 = grid(t_cap, kHoldSteps);
        for (double t0 : g0) {
          const double a1 = a0_ + s1 * l_.j_max * t0;
          if (std::fabs(a1) > l_.a_max * (1 + 1e-12)) continue;
          std::vector<double> g2 = grid(jerk_span, kJerkSteps);
          for (double a : {l_.a_max, -l_.a_max, 0.0})
            add_if_positive(g2, (a1 - a) / (s1 * l_.j_max));
          for (double t2 : g2) {
            const double a3 = a1 - s1 * l_.j_max * t2;
            if (std::fabs(a3) > l_.a_max * (1 + 1e-12)) continue;
            std::vector<double> g4 = grid(jerk_span, kJerkSteps);
            for (double a : {l_.a_max, -l_.a_max, 0.0})
              add_if_positive(g4, (a - a3) / (s2 * l_.j_max));
            for (double t4 : g4) {
              for (int mode = 0; mode < 3; ++mode) {
                for (double h : g1) consider({s1, s2, mode, {t0, t2, t4, h}}, t_cap);
              }
              // The first hold that brings the velocity to +-v_max (a cruise at the limit).
              const double v1 = v0_ + a0_ * t0 + s1 * l_.j_max * t0 * t0 / 2;
              const double dv2 = a1 * t2 - s1 * l_.j_max * t2 * t2 / 2;
              if (a1 != 0.0) {
                for (double v : {l_.v_max, -l_.v_max}) {
                  const double h = (v - v1 - dv2) / a1;
                  if (h > 0.0) consider({s1, s2, 0, {t0, t2, t4, h}}, t_cap);
                }
              }
            }
          }
        }
      }
    }
    double result = std::numeric_limits<double>::infinity();
    std::sort(best_.begin(), best_.end(),
              [](const Found& a, const Found& b) { return a.duration < b.duration; });
    for (std::size_t i = 0; i < best_.size() && i < 24; ++i) {
      Free x = best_[i].x;
      const double d = refine(x);
      if (d < result) {
        result = d;
        complete(x, &best_pieces_);
        best_jerk_ = {x.s1 * l_.j_max, 0.0, -x.s1 * l_.j_max, 0.0,
                      x.s2 * l_.j_max, 0.0, -x.s2 * l_.j_max};
      }
    }
    return result;
  }

  // The durations and jerks of the best profile min_duration found (for failure messages).
  const std::array<double, 7>& best_durations() const { return best_pieces_; }
  const std::array<double, 7>& best_jerks() const { return best_jerk_; }

 private:
  struct Free {
    int s1 = 1;
    int s2 = 1;
    int mode = 0;               // which zero-jerk piece (1, 3 or 5) is given: 0, 1, 2
    std::array<double, 4> t{};  // t0, t2, t4 and the given zero-jerk duration
  };
  struct Found {
    Free x;
    double duration = 0.0;
  };

  static std::vector<double> grid(double span, int steps) {
    std::vector<double> g;
    for (int k = 0; k <= steps; ++k) g.push_back(span * k / steps);
    return g;
  }
  static void add_if_positive(std::vector<double>& g, double t) {
    if (t > 0.0) g.push_back(t);
  }

  // The end state after the 7 pieces.
  void simulate(const std::array<double, 7>& t, const std::array<double, 7>& jerk, double& p,
                double& v, double& a) const {
    p = p0_;
    v = v0_;
    a = a0_;
    for (int k = 0; k < 7; ++k) {
      const double d = t[k];
      p += v * d + a * d * d / 2 + jerk[k] * d * d * d / 6;
      v += a * d + jerk[k] * d * d / 2;
      a += jerk[k] * d;
    }
  }

  bool within_limits(const std::array<double, 7>& t, const std::array<double, 7>& jerk) const {
    double v = v0_;
    double a = a0_;
    const double v_lim = l_.v_max * (1 + 1e-9) + 1e-12;
    const double a_lim = l_.a_max * (1 + 1e-9) + 1e-12;
    for (int k = 0; k < 7; ++k) {
      const double d = t[k];
      if (jerk[k] != 0.0) {
        const double tau = -a / jerk[k];
        if (tau > 0.0 && tau < d && std::fabs(v + a * tau + jerk[k] * tau * tau / 2) > v_lim)
          return false;
      }
      v += a * d + jerk[k] * d * d / 2;
      a += jerk[k] * d;
      if (std::fabs(v) > v_lim || std::fabs(a) > a_lim) return false;
    }
    return true;
  }

  // Completes `x` with the other two zero-jerk durations and t6 from the end state; the shortest
  // valid completion, or +inf.
  double complete(const Free& x, std::array<double, 7>* out = nullptr) const {
    const double j = l_.j_max;
    const std::array<double, 7> jerk = {x.s1 * j, 0.0, -x.s1 * j, 0.0, x.s2 * j, 0.0, -x.s2 * j};
    for (double d : x.t) {
      if (d < 0.0) return kInf;
    }
    const double a1 = a0_ + x.s1 * j * x.t[0];
    const double a3 = a1 - x.s1 * j * x.t[1];
    const double a4 = a3 + x.s2 * j * x.t[2];
    const double t6 = a4 / (x.s2 * j);
    if (t6 < 0.0) return kInf;
    std::array<double, 7> t = {x.t[0], 0.0, x.t[1], 0.0, x.t[2], 0.0, t6};
    const std::array<int, 3> hold_piece = {1, 3, 5};
    const std::array<double, 3> hold_accel = {a1, a3, a4};
    t[hold_piece[x.mode]] = x.t[3];
    const int i1 = (x.mode + 1) % 3;
    const int i2 = (x.mode + 2) % 3;
    double p00 = 0.0;
    double v00 = 0.0;
    double a_end = 0.0;
    simulate(t, jerk, p00, v00, a_end);
    // v is affine in the two unknown holds (slopes: their accelerations); solve it for the one with
    // the larger slope and the position (quadratic along that line) for the other.
    const bool first = std::fabs(hold_accel[i1]) >= std::fabs(hold_accel[i2]);
    const int by_v = first ? i1 : i2;
    const int free = first ? i2 : i1;
    if (hold_accel[by_v] == 0.0) return kInf;
    auto set_pair = [&](double u) {
      t[hold_piece[free]] = u;
      t[hold_piece[by_v]] = (vf_ - v00 - hold_accel[free] * u) / hold_accel[by_v];
    };
    auto f = [&](double u) {
      set_pair(u);
      double p = 0.0;
      double v = 0.0;
      double a = 0.0;
      simulate(t, jerk, p, v, a);
      return p - pf_;
    };
    const double f0 = f(0.0);
    const double f1 = f(1.0);
    const double fm = f(-1.0);
    const double qa = 0.5 * (f1 + fm) - f0;
    const double qb = 0.5 * (f1 - fm);
    std::array<double, 2> roots{kInf, kInf};
    if (std::fabs(qa) < 1e-14 * (std::fabs(qb) + std::fabs(f0) + 1.0)) {
      if (qb != 0.0) roots[0] = -f0 / qb;
    } else {
      const double disc = qb * qb - 4 * qa * f0;
      if (disc < 0.0) return kInf;
      const double sq = std::sqrt(disc);
      roots = {(-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)};
    }
    double best = kInf;
    for (double u : roots) {
      if (!std::isfinite(u)) continue;
      set_pair(u);
      if (t[hold_piece[free]] < -1e-12 || t[hold_piece[by_v]] < -1e-12) continue;
      t[hold_piece[free]] = std::max(0.0, t[hold_piece[free]]);
      t[hold_piece[by_v]] = std::max(0.0, t[hold_piece[by_v]]);
      double p = 0.0;
      double v = 0.0;
      double a = 0.0;
      simulate(t, jerk, p, v, a);
      if (std::fabs(p - pf_) > 1e-9 || std::fabs(v - vf_) > 1e-9 || std::fabs(a) > 1e-9) continue;
      if (!within_limits(t, jerk)) continue;
      double total = 0.0;
      for (double d : t) total += d;
      if (total < best) {
        best = total;
        if (out != nullptr) *out = t;
      }
    }
    return best;
  }

  void consider(const Free& x, double t_cap) {
    const double d = complete(x);
    if (!(d <= t_cap)) return;
    constexpr std::size_t kKeep = 64;
    if (best_.size() < kKeep) {
      best_.push_back({x, d});
      return;
    }
    auto worst = std::max_element(best_.begin(), best_.end(), [](const Found& a, const Found& b) {
      return a.duration < b.duration;
    });
    if (d < worst->duration) *worst = {x, d};
  }

  double refine(Free& x) const {
    double best = complete(x);
    double step = 2.0 * l_.a_max / l_.j_max / 10;
    while (step > 1e-11) {
      bool improved = false;
      // Axis steps and diagonal pairs (optima often lie on a curved edge of the feasible set).
      for (int k = 0; k < 4; ++k) {
        for (int m = k; m < 4; ++m) {
          for (double sk : {1.0, -1.0}) {
            for (double sm : {1.0, -1.0}) {
              if (m == k && sm < 0.0) continue;
              Free y = x;
              y.t[k] += sk * step;
              if (m != k) y.t[m] += sm * step;
              const double d = complete(y);
              if (d < best) {
                best = d;
                x = y;
                improved = true;
              }
            }
          }
        }
      }
      if (!improved) step *= 0.5;
    }
    return best;
  }

  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double p0_, v0_, a0_, pf_, vf_;
  BruteLimits l_;
  std::vector<Found> best_;
  std::array<double, 7> best_pieces_{};
  std::array<double, 7> best_jerk_{};
};

}  // namespace armlab::trajectory::testing
