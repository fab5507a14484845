#pragma once
// One joint's jerk-limited motion: the analysis behind plan_jerk_limited (internal to the module).
//
// Recovery first: an acceleration beyond the limit is ramped back at full jerk, and a state that
// must overshoot the velocity limit (braking the acceleration alone would pass it) brakes at full
// jerk, then at full deceleration, until the velocity is back at the limit: the shortest time above
// it. The rest starts inside the limits.
//
// The family: from (p0, v0, a0) change velocity as fast as the limits allow to a cruise velocity vc
// (acceleration back to zero), cruise for tc >= 0, then change to the target velocity vf, also as
// fast as allowed. Each velocity change is at most jerk / hold / jerk. The time-optimal profile is
// a member: it either cruises at +-v_max or has tc = 0, i.e. vc is a root of g(vc) = D - S(vc),
// where S is the distance the two velocity changes cover.
//
// For a given vc the duration is T(vc) = Tp(vc) + g(vc)/vc (Tp: the two changes' time), valid when
// g(vc)/vc >= 0. The valid vc form a few intervals ("components") split by the roots of g and by 0
// (found on samples between the breakpoints of S; a pair of roots between three samples of one
// sign is caught from the parabola through them); T over each is continuous, so the durations the
// family meets are the union of the T-ranges of its components.

// A second family covers the time-optimal profiles whose halves do not pass through zero
// acceleration: from a0 != 0, a "dip" (jerk against a0 for tau <= |a0|/j, the start of braking the
// acceleration, which leaves v_stop unchanged), then the direct velocity change on to vf in a0's
// direction, then a cruise at vf. Its zero-cruise members that end on the target are candidates
// for the shortest duration.
//
// Durations neither family meets exactly are filled by convexity: for a fixed duration T, the
// motions within the limits from the start state to (vf, 0) form a convex set, so the end positions
// they reach form an interval. Members of duration T that end on either side of the target (the
// representatives: cruise members at v_stop, vf and the exact intervals' ends, dip members, each
// with the rest of T as cruise) are blended, jerk by jerk, into one that ends on it (the jerks stay
// within the limit; the profile has more pieces, with jerks between the limits). Between
// consecutive ends of exact intervals, a stretch is met from its midpoint out as far as
// representatives straddle the target; the rest stays blocked. So every duration can_meet accepts
// is one build makes (the property tests check it); the blocked stretches may hide a few
// durations the convex set would allow.

#include <array>

#include "armlab/trajectory/trajectory.hpp"

namespace armlab::trajectory::detail {

struct Limits1 {
  double v_max = 0.0;
  double a_max = 0.0;
  double j_max = 0.0;
};

// A constant-jerk piece of a 1-D profile.
struct Piece {
  double duration_s = 0.0;
  double jerk = 0.0;
};

inline constexpr int kMaxPrePieces = 3;
inline constexpr int kMaxPieces = 16;  // recovery, then up to 13 for a blend of two 7-piece members
inline constexpr int kMaxIntervals = 12;

struct Profile1 {
  std::array<Piece, kMaxPieces> pieces{};
  int count = 0;
  double duration_s = 0.0;
};

// Durations in [lo, hi] (hi may be +inf) reachable on one component of cruise velocities.
struct DurationInterval {
  double lo = 0.0;
  double hi = 0.0;
  double v_lo = 0.0;  // the component's cruise-velocity bounds, for solving T(vc) = T
  double v_hi = 0.0;
  bool wait = false;   // vc = 0 with g(0) = 0: stop, wait, go
  bool blend = false;  // met by blending two representatives that end on either side
  bool dip = false;    // a zero-cruise dip member; v_lo holds its tau
};

class JointProblem {
 public:
  // Sets up the problem. Realtime-safe. Requires positive limits and |vf| <= v_max.
  void setup(double p0, double v0, double a0, double pf, double vf, const Limits1& limits);

  // The shortest duration (including the acceleration recovery, if any).
  double min_duration() const { return min_duration_; }
  // Durations this joint can meet, as intervals in total time.
  int interval_count() const { return interval_count_; }
  const DurationInterval& interval(int i) const { return intervals_[i]; }
  bool can_meet(double duration_s) const;

  // Builds the profile with exactly `duration_s` (must satisfy can_meet). False if the result does
  // not check out (the caller reports a synchronisation error).
  bool build(double duration_s, Profile1& out) const;

  // Internals exposed for tests: the distance and time of the two velocity changes for cruise vc.
  // (After the recovery, from the state it leaves.)
  struct Eval {
    double s = 0.0;
    double tp = 0.0;
  };
  Eval eval(double vc) const;
  double gap(double vc) const { return d_ - eval(vc).s; }
  double pre_duration() const { return t_pre_; }
  double v_max() const { return lim_.v_max; }

 private:
  double change_time(double x) const;
  void recover(double& p, double& v, double& a);
  void add_pre(double duration, double jerk, double& p, double& v, double& a);
  double miss(double vc, double t) const;  // end position minus target for cruise vc, duration t
  void member(double vc, double cruise, Profile1& out) const;
  // The dip family (see above): time and distance of the zero-cruise member with dip tau.
  bool has_dip() const { return dip_max_ > 0.0; }
  Eval dip_eval(double tau) const;
  void dip_member(double tau, double cruise, Profile1& out) const;
  void add_dip_roots();
  // A member of duration t (excluding the recovery) ending `miss` past the target.
  struct Representative {
    bool dip = false;
    double param = 0.0;  // vc, or the dip's tau
    double miss = 0.0;
  };
  using Representatives = std::array<Representative, 2 * kMaxIntervals + 10>;
  int representatives(double t, Representatives& out) const;
  bool straddles(double t) const;
  void build_representative(const Representative& r, double t, Profile1& out) const;
  bool build_blend(double t, Profile1& out) const;
  void fill_gaps();
  double duration_at(double vc) const;  // T(vc) excluding the recovery, for a valid vc != 0
  double solve_root(double lo, double glo, double hi, double ghi) const;
  // Two roots of g hidden between three samples of one sign (a dip through zero), if any.
  bool twin_roots(double x0, double g0, double x1, double g1, double x2, double g2,
                  std::array<double, 2>& roots) const;
  bool solve_for(const DurationInterval& iv, double t, double& vc) const;
  void analyse();

  Limits1 lim_{};
  double x_plateau_ = 0.0;  // velocity change at which the acceleration limit is reached
  double inv_j_ = 0.0;
  double inv_a_ = 0.0;
  double a_over_j_ = 0.0;
  // Recovery pieces (acceleration ramp, velocity brake ramp and hold) and their total time.
  std::array<Piece, kMaxPrePieces> pre_{};
  int pre_count_ = 0;
  double t_pre_ = 0.0;
  // State after the recovery, and the remaining displacement.
  double v0_ = 0.0;
  double a0_ = 0.0;
  double d_ = 0.0;
  double vf_ = 0.0;
  // Velocity change from (v0, a0) to (vc, 0), seen as part of a symmetric change from (w, 0):
  // vc >= v_stop: w = w_plus, starting tau_plus into a +j ramp; otherwise w_minus, tau_minus, -j.
  double v_stop_ = 0.0;
  double w_plus_ = 0.0;
  double w_minus_ = 0.0;
  double tau_plus_ = 0.0;
  double tau_minus_ = 0.0;
  double skip_plus_ = 0.0;  // distance of the part of the symmetric change not travelled
  double skip_minus_ = 0.0;
  double dip_max_ = 0.0;  // the longest dip (0: no dip family)

  double min_duration_ = 0.0;
  std::array<DurationInterval, kMaxIntervals> intervals_{};
  int interval_count_ = 0;
};

// Appends the pieces of `profile`, started at `t0_s` from (p, v, a), to `track`; returns false on
// overflow. Updates (p, v, a) to the state at the end.
bool append_pieces(const Profile1& profile, double t0_s, double& p, double& v, double& a,
                   JointTrack& track);

// Extremes of the position over `track`'s segments from index `first` on; false if a NaN shows up.
void position_range(const JointTrack& track, int first, double end_s, double& lo, double& hi);

}  // namespace armlab::trajectory::detail
