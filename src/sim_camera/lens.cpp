#include "sim_camera/lens.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace armlab::sim::detail {

LensMaps::LensMaps(const camera::Intrinsics& out) {
  const int W = out.width_px, H = out.height_px;
  cv::Mat map_x(H, W, CV_32FC1), map_y(H, W, CV_32FC1);
  // Undistorting every pixel (an iteration each) takes a good part of a second; the map is smooth,
  // so it is solved exactly every kStep pixels and interpolated bilinearly in between (under
  // 0.001 px off for camera.yaml's lens).
  constexpr int kStep = 4;
  const int gw = (W - 1) / kStep + 2, gh = (H - 1) / kStep + 2;
  std::vector<Eigen::Vector2d> grid(static_cast<std::size_t>(gw) * gh);
  for (int j = 0; j < gh; ++j) {
    for (int i = 0; i < gw; ++i) {
      const Eigen::Vector2d ideal = out.normalised(i * kStep, j * kStep);
      grid[static_cast<std::size_t>(j) * gw + i] = {out.fx_px * ideal.x() + out.cx_px,
                                                    out.fy_px * ideal.y() + out.cy_px};
    }
  }
  double lo_x = 0.0, hi_x = W - 1.0, lo_y = 0.0, hi_y = H - 1.0;
  for (int v = 0; v < H; ++v) {
    const int j = v / kStep;
    const double b = static_cast<double>(v - j * kStep) / kStep;
    for (int u = 0; u < W; ++u) {
      const int i = u / kStep;
      const double a = static_cast<double>(u - i * kStep) / kStep;
      const Eigen::Vector2d* g = grid.data() + static_cast<std::size_t>(j) * gw + i;
      const Eigen::Vector2d p =
          (1.0 - b) * ((1.0 - a) * g[0] + a * g[1]) + b * ((1.0 - a) * g[gw] + a * g[gw + 1]);
      map_x.at<float>(v, u) = static_cast<float>(p.x());
      map_y.at<float>(v, u) = static_cast<float>(p.y());
      lo_x = std::min(lo_x, p.x());
      hi_x = std::max(hi_x, p.x());
      lo_y = std::min(lo_y, p.y());
      hi_y = std::max(hi_y, p.y());
    }
  }
  // One pixel beyond the farthest ray on every side, so a bilinear sample has its neighbours.
  const int left = static_cast<int>(std::ceil(-lo_x)) + (out.distortion.any() ? 1 : 0);
  const int top = static_cast<int>(std::ceil(-lo_y)) + (out.distortion.any() ? 1 : 0);
  const int right = static_cast<int>(std::ceil(hi_x - (W - 1.0))) + 1;
  const int bottom = static_cast<int>(std::ceil(hi_y - (H - 1.0))) + 1;
  scratch_ = out;
  scratch_.distortion = camera::Distortion{};
  scratch_.width_px = W + left + right;
  scratch_.height_px = H + top + bottom;
  scratch_.cx_px = out.cx_px + left;
  scratch_.cy_px = out.cy_px + top;

  index_.resize(static_cast<std::size_t>(W) * H);
  fraction_x_.resize(index_.size());
  fraction_y_.resize(index_.size());
  for (int v = 0; v < H; ++v) {
    float* mx = map_x.ptr<float>(v);
    float* my = map_y.ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      mx[u] += static_cast<float>(left);
      my[u] += static_cast<float>(top);
      const int x0 = std::clamp(static_cast<int>(std::floor(mx[u])), 0, scratch_.width_px - 2);
      const int y0 = std::clamp(static_cast<int>(std::floor(my[u])), 0, scratch_.height_px - 2);
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      index_[i] = y0 * scratch_.width_px + x0;
      fraction_x_[i] = std::clamp(mx[u] - static_cast<float>(x0), 0.0f, 1.0f);
      fraction_y_[i] = std::clamp(my[u] - static_cast<float>(y0), 0.0f, 1.0f);
    }
  }
  cv::convertMaps(map_x, map_y, map_xy_, map_fraction_, CV_16SC2, false);
}

}  // namespace armlab::sim::detail
