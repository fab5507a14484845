#pragma once
// sin and cos together, for the kinematics hot paths. glibc's sin and cos cost about 20 ns each;
// forward kinematics needs five pairs, so they would spend the whole FK budget on trig.
// Accuracy: within 3e-16 (two ulps near 1) of std::sin/std::cos for |x| <= 1e5 (tested).
// Realtime-safe.

#include <cmath>
#include <cstdint>

namespace armlab {

struct SinCos {
  double sin = 0.0;
  double cos = 1.0;
};

inline SinCos fast_sincos(double x) {
  // Cody-Waite reduction by pi/2 in three parts; the first two have 33 significant bits, so k *
  // part is exact for |k| < 2^20.
  constexpr double kTwoOverPi = 0.6366197723675814;
  constexpr double kHalfPi1 = 1.5707963267341256;
  constexpr double kHalfPi2 = 6.077100506303966e-11;
  constexpr double kHalfPi3 = 2.0222662487959506e-21;
  // Round to nearest by adding and removing 1.5 * 2^52 (exact for |x| < 2^50); std::nearbyint is
  // a library call here.
  constexpr double kRound = 6755399441055744.0;
  const double k = (x * kTwoOverPi + kRound) - kRound;
  const double r = ((x - k * kHalfPi1) - k * kHalfPi2) - k * kHalfPi3;
  const double r2 = r * r;
  // Taylor series on |r| <= pi/4; the first omitted terms are below 1e-17.
  const double s =
      r + r * r2 *
              (-1.0 / 6 +
               r2 * (1.0 / 120 + r2 * (-1.0 / 5040 +
                                       r2 * (1.0 / 362880 +
                                             r2 * (-1.0 / 39916800 +
                                                   r2 * (1.0 / 6227020800 +
                                                         r2 * (-1.0 / 1307674368000 +
                                                               r2 * (1.0 / 355687428096000))))))));
  const double c =
      1.0 +
      r2 * (-0.5 +
            r2 * (1.0 / 24 +
                  r2 * (-1.0 / 720 +
                        r2 * (1.0 / 40320 +
                              r2 * (-1.0 / 3628800 + r2 * (1.0 / 479001600 +
                                                           r2 * (-1.0 / 87178291200 +
                                                                 r2 * (1.0 / 20922789888000))))))));
  // Quadrant k mod 4 without branches (so loops over joints vectorise): odd quadrants swap sin
  // and cos, quadrants 2 and 3 negate both.
  const auto quadrant = static_cast<std::int64_t>(k);
  const bool odd = (quadrant & 1) != 0;
  const double sign = (quadrant & 2) != 0 ? -1.0 : 1.0;
  return {sign * (odd ? c : s), sign * (odd ? -s : c)};
}

}  // namespace armlab
