#include "sim_camera/lens.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace armlab::sim::detail {

LensMaps::LensMaps(const camera::Intrinsics& out) {
  const int W = out.width_px, H = out.height_px;
  cv::Mat map_x(H, W, CV_32FC1), map_y(H, W, CV_32FC1);
  double lo_x = 0.0, hi_x = W - 1.0, lo_y = 0.0, hi_y = H - 1.0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector2d ideal = out.normalised(u, v);
      const double x = out.fx_px * ideal.x() + out.cx_px;
      const double y = out.fy_px * ideal.y() + out.cy_px;
      map_x.at<float>(v, u) = static_cast<float>(x);
      map_y.at<float>(v, u) = static_cast<float>(y);
      lo_x = std::min(lo_x, x);
      hi_x = std::max(hi_x, x);
      lo_y = std::min(lo_y, y);
      hi_y = std::max(hi_y, y);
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
