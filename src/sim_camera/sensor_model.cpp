#include "sim_camera/sensor_model.hpp"

#include <algorithm>

namespace armlab::sim::detail {
namespace {

double planck(double wavelength_m, double kelvin) {
  constexpr double kC2 = 1.438777e-2;  // second radiation constant, m K
  return 1.0 / (std::pow(wavelength_m, 5) * (std::exp(kC2 / (wavelength_m * kelvin)) - 1.0));
}

}  // namespace

LinearRgb black_body_rgb(double kelvin) {
  const double g = planck(550e-9, kelvin);
  return {static_cast<float>(planck(610e-9, kelvin) / g), 1.0f,
          static_cast<float>(planck(465e-9, kelvin) / g)};
}

NormalQuantiles::NormalQuantiles() {
  // Invert the normal CDF, 0.5 erfc(-x / sqrt 2), by bisection: set-up only.
  for (std::size_t k = 0; k < table_.size(); ++k) {
    const double p = (static_cast<double>(k) + 0.5) / static_cast<double>(table_.size());
    double lo = -10.0, hi = 10.0;
    for (int i = 0; i < 80; ++i) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
    }
    table_[k] = static_cast<float>(0.5 * (lo + hi));
  }
}

StereoQuantiser::StereoQuantiser() {
  for (int k = 1; k < kMaxSteps; ++k) depth_[k] = kFB / static_cast<float>(k);
  depth_[0] = depth_[1];
}

SrgbEncoder::SrgbEncoder(double black_level) {
  for (int i = 0; i < kSize; ++i) {
    const double c =
        std::max(0.0, (static_cast<double>(i) / (kSize - 1) - black_level) / (1.0 - black_level));
    const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    table_[i] = static_cast<std::uint8_t>(std::lround(std::clamp(s, 0.0, 1.0) * 255.0));
  }
}

}  // namespace armlab::sim::detail
