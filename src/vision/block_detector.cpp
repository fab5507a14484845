#include "armlab/vision/block_detector.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "armlab/core/errors.hpp"
#include "armlab/vision/projection.hpp"

namespace armlab::vision {
namespace {

constexpr float kNoHeight = std::numeric_limits<float>::quiet_NaN();
constexpr double kHistogramBinM = 0.002;
constexpr int kHistogramBins = 600;  // 1.2 m: taller than the tallest stack the arm can build
// A face's pixel count below this share of the smallest block's face is a fragment (a corner
// showing between taller neighbours, flying pixels at an edge).
constexpr double kMinFaceShare = 0.3;
// A height combination this much worse than the best still wins if it is all one size (stacks
// are usually of one size, and 2 x 38 mm against 3 x 25 mm differ by 1 mm).
constexpr double kSameSizePreferenceM = 0.004;
// Heights that no combination of blocks explains within this are not a stack of blocks.
constexpr double kMaxStackErrorM = 0.009;
// Two touching blocks whose cores differ by this much (8-bit BGR distance) are split by colour.
constexpr double kColourSplitDn = 40.0;
// The colour edges give the yaw when the best turn's response is this much above the mean over
// every turn (a square on plain paint responds the same at every turn).
constexpr double kEdgeContrast = 1.15;
// How far the colour edges may move a face's centre from the depth's (mm).
constexpr double kMaxEdgeShiftMm = 1.0;
// Face mask marks while it is built: a steep pixel at the face's height, and one that joins it.
constexpr std::uint8_t kSteepNear = 128;
constexpr std::uint8_t kSteepJoined = 200;
// How far a block in a stack may stand off the one under it (each level's own placement).
constexpr double kStackOffsetM = 0.006;
// A larger block's rim shows when flat pixels at its height cover this share of the rim the
// camera could see: 0.57-0.9 for rims on seeds 20000-20999, 0.22-0.24 for the strip of a small
// block set off under another (errors start below 0.25 and above 0.45).
constexpr double kRimShare = 0.35;
// A face with no square in its colour edges and a depth outline this far from square is round.
constexpr double kRoundSquareness = 0.35;

struct FaceShape {
  int pixels = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double side_m = 0.0;
  double elongation = 0.0;
  double squareness = 0.0;
  double yaw_rad = 0.0;
  double pitch_m = 0.0;  // a pixel's footprint on the face
  // The rectangle with the face's second moments: its long and short sides, and how much of it
  // the face's pixels fill (about 1 for a rectangle, less for two squares touching at an angle).
  double long_m = 0.0;
  double short_m = 0.0;
  double fill = 0.0;
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
};

}  // namespace

void BlockDetectorOptions::validate() const {
  auto fail = [](const std::string& what) { throw ArmlabError("vision: blocks." + what); };
  if (block_sides_m.empty()) fail("sizes must list at least one block size");
  for (double s : block_sides_m) {
    if (!(s > 0.005 && s < 0.2)) fail("sizes: " + std::to_string(s) + " m is not a block size");
  }
  if (!(stacked_height_ratio > 0.9 && stacked_height_ratio <= 1.0))
    fail("stacked_height_ratio must be in (0.9, 1]");
  if (!(min_height_m > 0.0)) fail("min_height must be > 0 m");
  if (!(face_tolerance_m > 0.0)) fail("face_tolerance must be > 0 m");
  if (!(max_face_step_m > 0.0)) fail("max_face_step must be > 0 m");
  if (!(side_tolerance_m > 0.0)) fail("side_tolerance must be > 0 m");
  if (!(max_elongation > 0.0 && max_elongation < 1.0)) fail("max_elongation must be in (0, 1)");
  if (!(min_squareness >= 0.0 && min_squareness < 0.6)) fail("min_squareness must be in [0, 0.6)");
  if (!(plane_window_m > 0.0)) fail("plane_window must be > 0 m");
  if (plane_stride_px < 1) fail("plane_stride must be >= 1 px");
  if (!(white_percentile > 0.0 && white_percentile < 1.0))
    fail("white_percentile must be in (0, 1)");
  if (colours.empty()) fail("colours must list at least one colour");
}

struct BlockDetector::Impl {
  camera::BoardConfig board;
  BlockDetectorOptions options;
  ColourClassifier classifier;

  camera::Intrinsics rays_for;
  bool rays_ready = false;
  std::vector<Eigen::Vector2f> rays;        // each pixel's ideal normalised coordinates
  std::vector<Eigen::Vector3f> world_rays;  // the same rays turned into the world
  Eigen::Matrix3d world_rays_for = Eigen::Matrix3d::Zero();
  bool world_rays_ready = false;

  cv::Mat height;  // CV_32FC1: above the fitted board plane (m), NaN without depth
  cv::Mat above;   // CV_8UC1: candidate pixels
  cv::Mat steep;   // CV_8UC1: candidate pixels on a slope (the side of a block)
  cv::Mat blob_labels, blob_stats, blob_centroids;
  cv::Mat face_mask, face_labels, face_stats, face_centroids, eroded, kernel;
  std::vector<Eigen::Vector3f> plane_sample;
  std::array<std::vector<float>, 3> board_sample;
  std::vector<float> histogram, window;
  std::vector<float> zs;
  std::array<std::vector<std::uint8_t>, 3> channel_values;
  cv::Mat grad_x, grad_y, tensor;  // CV_32FC3: the colour gradients round a face
  std::vector<double> peaks;
  std::vector<cv::Point> face_pixels;
  std::vector<std::vector<cv::Point>> parts;

  // This frame's camera.
  Eigen::Matrix3d R;
  Vec3 t;
  const camera::Intrinsics* k = nullptr;

  Impl(const camera::BoardConfig& b, BlockDetectorOptions o)
      : board(b), options(std::move(o)), classifier(options.colours) {
    options.validate();
    kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  }

  bool rays_match(const camera::Intrinsics& in) const {
    return in.width_px == rays_for.width_px && in.height_px == rays_for.height_px &&
           in.fx_px == rays_for.fx_px && in.fy_px == rays_for.fy_px && in.cx_px == rays_for.cx_px &&
           in.cy_px == rays_for.cy_px && in.distortion.k1 == rays_for.distortion.k1 &&
           in.distortion.k2 == rays_for.distortion.k2 &&
           in.distortion.p1 == rays_for.distortion.p1 &&
           in.distortion.p2 == rays_for.distortion.p2 && in.distortion.k3 == rays_for.distortion.k3;
  }

  void build_rays(const camera::Intrinsics& in) {
    if (rays_ready && rays_match(in)) return;
    rays.resize(static_cast<std::size_t>(in.width_px) * in.height_px);
    for (int v = 0; v < in.height_px; ++v) {
      for (int u = 0; u < in.width_px; ++u) {
        const Eigen::Vector2d n = in.normalised(u, v);
        rays[static_cast<std::size_t>(v) * in.width_px + u] = n.cast<float>();
      }
    }
    rays_for = in;
    rays_ready = true;
  }

  bool on_board(double x, double y, double margin) const {
    return x >= board.x_min_m + margin && x <= board.x_max_m - margin &&
           y >= board.y_min_m + margin && y <= board.y_max_m - margin;
  }

  // Each pixel's ray in the world (R times its camera ray, z = 1 in the camera), rebuilt when the
  // camera pose or the intrinsics change: a point at depth d is then t + d * ray, three
  // multiply-adds a pixel.
  void build_world_rays() {
    if (world_rays_ready && R == world_rays_for) return;
    world_rays.resize(rays.size());
    const Eigen::Matrix3f Rf = R.cast<float>();
    for (std::size_t i = 0; i < rays.size(); ++i) {
      world_rays[i] = Rf * Eigen::Vector3f(rays[i].x(), rays[i].y(), 1.0f);
    }
    world_rays_for = R;
    world_rays_ready = true;
  }

  // Steps 1 and 2: the board plane from a sample of the depth, every pixel's height above it, the
  // white reference.
  bool measure_heights(const camera::Frame& frame, const cv::Mat& arm_mask, BlockDetections& out) {
    const int w = k->width_px;
    const int h = k->height_px;
    const cv::Mat& depth = frame.depth_mm;
    const Eigen::Vector3f tf = t.cast<float>();
    const auto unit = static_cast<float>(camera::kDepthUnitM);
    const auto x0 = static_cast<float>(board.x_min_m), x1 = static_cast<float>(board.x_max_m);
    const auto y0 = static_cast<float>(board.y_min_m), y1 = static_cast<float>(board.y_max_m);
    auto world_at = [&](int u, int v, std::uint16_t d) {
      const float z = static_cast<float>(d) * unit;
      return Eigen::Vector3f(tf + z * world_rays[static_cast<std::size_t>(v) * w + u]);
    };
    plane_sample.clear();
    const int stride = options.plane_stride_px;
    for (int v = 0; v < h; v += stride) {
      const auto* d = depth.ptr<std::uint16_t>(v);
      const std::uint8_t* arm = arm_mask.empty() ? nullptr : arm_mask.ptr<std::uint8_t>(v);
      for (int u = 0; u < w; u += stride) {
        if (d[u] == 0 || (arm != nullptr && arm[u] != 0)) continue;
        const Eigen::Vector3f p = world_at(u, v, d[u]);
        if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1) plane_sample.push_back(p);
      }
    }
    if (plane_sample.size() < 100) {
      out.problem = "too little depth on the board (" + std::to_string(plane_sample.size()) +
                    " sampled pixels): is the camera looking at the board, and is depth on?";
      return false;
    }
    // Median height first (the board is most of what is on the board), then least squares on the
    // pixels near the current plane, the window shrinking as the plane firms up.
    zs.clear();
    for (const auto& p : plane_sample) zs.push_back(p.z());
    std::nth_element(zs.begin(), zs.begin() + static_cast<long>(zs.size() / 2), zs.end());
    BoardPlane plane;
    plane.offset_m = zs[zs.size() / 2];
    for (double window : {options.plane_window_m, 0.010, 0.005}) {
      // The normal equations' sums in scalars (an Eigen matrix accumulated in the loop lives in
      // memory: this loop was a fifth of a frame).
      const auto o = static_cast<float>(plane.offset_m);
      const auto sx = static_cast<float>(plane.slope_x);
      const auto sy = static_cast<float>(plane.slope_y);
      const auto win = static_cast<float>(window);
      double xx = 0.0, xy = 0.0, yy = 0.0, sum_x = 0.0, sum_y = 0.0, sum_z = 0.0, xz = 0.0,
             yz = 0.0;
      int n = 0;
      for (const auto& p : plane_sample) {
        if (std::abs(p.z() - (o + sx * p.x() + sy * p.y())) > win) continue;
        const double x = p.x(), y = p.y(), z = p.z();
        xx += x * x;
        xy += x * y;
        yy += y * y;
        sum_x += x;
        sum_y += y;
        sum_z += z;
        xz += x * z;
        yz += y * z;
        ++n;
      }
      if (n < 50) break;
      Eigen::Matrix3d A;
      A << n, sum_x, sum_y, sum_x, xx, xy, sum_y, xy, yy;
      const Eigen::Vector3d b(sum_z, xz, yz);
      const Eigen::Vector3d s = A.ldlt().solve(b);
      plane.offset_m = s[0];
      plane.slope_x = s[1];
      plane.slope_y = s[2];
      plane.pixels = n;
    }
    double sq = 0.0;
    int n = 0;
    for (const auto& p : plane_sample) {
      const double r = p.z() - plane.at(p.x(), p.y());
      if (std::abs(r) > 0.005) continue;
      sq += r * r;
      ++n;
    }
    plane.rms_m = n > 0 ? std::sqrt(sq / n) : 0.0;
    out.plane = plane;

    // Height above the plane: z - (a0 + ax x + ay y) with (x, y, z) = t + d ray.
    height.create(h, w, CV_32FC1);
    above.create(h, w, CV_8UC1);
    const auto a0 = static_cast<float>(plane.offset_m);
    const auto ax = static_cast<float>(plane.slope_x);
    const auto ay = static_cast<float>(plane.slope_y);
    const float h0 = tf.z() - (a0 + ax * tf.x() + ay * tf.y());
    const auto min_height = static_cast<float>(options.min_height_m);
    for (int v = 0; v < h; ++v) {
      const auto* d = depth.ptr<std::uint16_t>(v);
      auto* ph = height.ptr<float>(v);
      auto* pa = above.ptr<std::uint8_t>(v);
      const std::uint8_t* arm = arm_mask.empty() ? nullptr : arm_mask.ptr<std::uint8_t>(v);
      const Eigen::Vector3f* ray = &world_rays[static_cast<std::size_t>(v) * w];
      for (int u = 0; u < w; ++u) {
        pa[u] = 0;
        if (d[u] == 0) {
          ph[u] = kNoHeight;
          continue;
        }
        const float z = static_cast<float>(d[u]) * unit;
        const float x = tf.x() + z * ray[u].x();
        const float y = tf.y() + z * ray[u].y();
        const float hh = h0 + z * (ray[u].z() - ax * ray[u].x() - ay * ray[u].y());
        ph[u] = hh;
        if (hh > min_height && x >= x0 && x <= x1 && y >= y0 && y <= y1 &&
            (arm == nullptr || arm[u] == 0)) {
          pa[u] = 255;
        }
      }
    }
    // The white reference: the board's own pixels (on the plane, on the board, not the arm).
    for (auto& s : board_sample) s.clear();
    for (int v = 0; v < h; v += stride) {
      const auto* d = depth.ptr<std::uint16_t>(v);
      const float* ph = height.ptr<float>(v);
      const std::uint8_t* arm = arm_mask.empty() ? nullptr : arm_mask.ptr<std::uint8_t>(v);
      const cv::Vec3b* colour = frame.color_bgr.ptr<cv::Vec3b>(v);
      for (int u = 0; u < w; u += stride) {
        if (d[u] == 0 || !(std::abs(ph[u]) < 0.003f) || (arm != nullptr && arm[u] != 0)) continue;
        const Eigen::Vector3f p = world_at(u, v, d[u]);
        if (!(p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1)) continue;
        board_sample[0].push_back(static_cast<float>(srgb_to_linear(colour[u][2])));
        board_sample[1].push_back(static_cast<float>(srgb_to_linear(colour[u][1])));
        board_sample[2].push_back(static_cast<float>(srgb_to_linear(colour[u][0])));
      }
    }
    // Sides of blocks seen at an angle: the height changes by several mm a pixel there, while a
    // top face only shows the depth noise. A side's pixels near a lower face's height must not
    // join that face.
    steep.create(h, w, CV_8UC1);
    steep.setTo(0);
    const auto max_step = static_cast<float>(options.max_face_step_m);
    for (int v = 1; v < h - 1; ++v) {
      const auto* pa = above.ptr<std::uint8_t>(v);
      const float* up = height.ptr<float>(v - 1);
      const float* mid = height.ptr<float>(v);
      const float* down = height.ptr<float>(v + 1);
      auto* ps = steep.ptr<std::uint8_t>(v);
      for (int u = 1; u < w - 1; ++u) {
        if (pa[u] == 0) continue;
        // On a slope the height runs through the pixel from one neighbour to the other; at a
        // face's edge it steps once (to the board or a lower face), which is no slope. A
        // neighbour without depth says nothing (NaN compares false).
        auto ramp = [max_step](float a, float b, float c) {
          return (b - a) * (c - b) > 0.0f && std::abs(c - a) > max_step;
        };
        if (ramp(mid[u - 1], mid[u], mid[u + 1]) || ramp(up[u], mid[u], down[u])) ps[u] = 255;
      }
    }
    if (board_sample[0].size() < 50) {
      out.problem = "too little of the board is visible to measure its colour";
      return false;
    }
    for (int c = 0; c < 3; ++c) {
      auto& s = board_sample[c];
      const auto rank = static_cast<long>(options.white_percentile * (s.size() - 1));
      std::nth_element(s.begin(), s.begin() + rank, s.end());
      out.board_colour[c] = std::max(1e-4, static_cast<double>(s[rank]));
    }
    return true;
  }

  // The world point on the horizontal plane z = z_m seen at pixel (u, v).
  Eigen::Vector2d on_plane(int u, int v, double z_m) const {
    const Eigen::Vector2f& n = rays[static_cast<std::size_t>(v) * k->width_px + u];
    const Vec3 dir = R * Vec3(n.x(), n.y(), 1.0);
    const double s = (z_m - t.z()) / dir.z();
    return {t.x() + s * dir.x(), t.y() + s * dir.y()};
  }

  FaceShape shape_of(const std::vector<cv::Point>& pixels, double z_m) const {
    FaceShape f;
    f.pixels = static_cast<int>(pixels.size());
    double sx = 0.0, sy = 0.0, su = 0.0, sv = 0.0;
    for (const auto& p : pixels) {
      const Eigen::Vector2d xy = on_plane(p.x, p.y, z_m);
      sx += xy.x();
      sy += xy.y();
      su += p.x;
      sv += p.y;
    }
    const double n = std::max(1, f.pixels);
    f.x_m = sx / n;
    f.y_m = sy / n;
    f.centre_px = {su / n, sv / n};
    double r2 = 0.0;
    std::complex<double> m2{0.0, 0.0}, m4{0.0, 0.0};
    for (const auto& p : pixels) {
      const Eigen::Vector2d xy = on_plane(p.x, p.y, z_m);
      const std::complex<double> c(xy.x() - f.x_m, xy.y() - f.y_m);
      const std::complex<double> c2 = c * c;
      r2 += std::norm(c);
      m2 += c2;
      m4 += c2 * c2;
    }
    const double mean_r2 = r2 / n;
    // Distance along the optical axis to the face, for the size of a pixel on it.
    const Vec3 centre_camera = R.transpose() * (Vec3(f.x_m, f.y_m, z_m) - t);
    f.pitch_m = centre_camera.z() / k->fx_px;
    // A square of side a has a mean squared radius of a^2 / 6; the boundary's lost half pixel
    // (depth holes at the edge) comes back as one pitch.
    f.side_m = std::sqrt(6.0 * mean_r2) + f.pitch_m;
    f.elongation = r2 > 0.0 ? std::abs(m2) / r2 : 1.0;
    f.squareness = mean_r2 > 0.0 ? std::abs(m4) / (n * mean_r2 * mean_r2) : 0.0;
    // For a square at yaw theta the fourth moment is -C e^{4 i theta}.
    // A rectangle a x b has mean r^2 = (a^2 + b^2) / 12 and |m2| / n = |a^2 - b^2| / 12.
    const double m2n = std::abs(m2) / n;
    f.long_m = std::sqrt(6.0 * (mean_r2 + m2n)) + f.pitch_m;
    f.short_m = std::sqrt(std::max(0.0, 6.0 * (mean_r2 - m2n))) + f.pitch_m;
    f.fill = n * f.pitch_m * f.pitch_m / std::max(1e-9, f.long_m * f.short_m);
    f.yaw_rad = std::arg(-m4) / 4.0;
    if (f.yaw_rad >= M_PI / 4.0) f.yaw_rad -= M_PI / 2.0;
    return f;
  }

  // The stack under a top face at world height z of a block of side `top_side`: how many blocks
  // (the top one included) and how far the best combination is from z.
  std::pair<int, double> stack_level(double z_m, int top_class) const {
    const double ratio = options.stacked_height_ratio;
    const auto& sides = options.block_sides_m;
    const double below = z_m - sides[top_class] * ratio;
    double best_error = std::numeric_limits<double>::infinity();
    int best_count = 1;
    double same_error = std::numeric_limits<double>::infinity();
    int same_count = 1;
    // Two sizes at most in practice; a general search over up to two classes keeps it simple.
    const int classes = static_cast<int>(sides.size());
    const int max_per_class = 30;
    for (int a = 0; a <= max_per_class; ++a) {
      const double ha = classes > 0 ? a * sides[0] * ratio : 0.0;
      if (ha > below + 0.02) break;
      for (int b = 0; b <= (classes > 1 ? max_per_class : 0); ++b) {
        const double hb = classes > 1 ? b * sides[1] * ratio : 0.0;
        if (ha + hb > below + 0.02) break;
        const double error = std::abs(ha + hb - below);
        if (error < best_error) {
          best_error = error;
          best_count = a + b + 1;
        }
        const bool same = (top_class == 0 && b == 0) || (top_class == 1 && a == 0);
        if (same && error < same_error) {
          same_error = error;
          same_count = a + b + 1;
        }
      }
    }
    if (same_error <= best_error + kSameSizePreferenceM) return {same_count, same_error};
    return {best_count, best_error};
  }

  // True when the top face of a larger block (side big_m, its top at z_m) shows as a rim around a
  // face of side top_m centred at (x, y) turned by yaw, with blocks no larger than it standing up
  // to top_z_m: flat pixels at z_m outside the top's square and inside the larger block's (grown
  // by the offsets a stack has) cover a good part of the rim the camera could see. The blocks
  // above hide the rim's far side in perspective (the more, the taller they are), so the share is
  // of the rim's part whose ray to the camera clears them; a same-size block set off under the top
  // shows a strip only as wide as its offset.
  bool rim_below(double x, double y, double yaw, double top_m, double z_m, double big_m,
                 double top_z_m, std::string* why) const {
    const Transform T = T_world_camera();
    const Vec3 centre(x, y, z_m);
    const auto px = world_to_pixel(centre, *k, T);
    if (!px) return false;
    const double distance = (R.transpose() * (centre - t)).z();
    const double pitch = distance / k->fx_px;
    const double c = std::cos(yaw), sn = std::sin(yaw);
    auto local = [&](double dx, double dy) {
      return Eigen::Vector2d(c * dx + sn * dy, -sn * dx + c * dy);
    };
    // The rim the camera could see: a 1 mm grid over the larger square round the top, each
    // point's ray checked against the column of the top's square up to top_z_m.
    const double half = 0.5 * top_m, big_half = 0.5 * big_m;
    const double rise = top_z_m - z_m;
    int open = 0;
    const int steps = static_cast<int>(std::lround(big_m * 1e3));
    for (int i = 0; i < steps; ++i) {
      for (int j = 0; j < steps; ++j) {
        const double lx = -big_half + (i + 0.5) * 1e-3, ly = -big_half + (j + 0.5) * 1e-3;
        if (std::max(std::abs(lx), std::abs(ly)) <= half) continue;
        const Vec3 p(x + c * lx - sn * ly, y + sn * lx + c * ly, z_m);
        const Vec3 to_camera = t - p;
        const Eigen::Vector2d drift =
            local(to_camera.x(), to_camera.y()) * (rise / std::max(1e-6, to_camera.z()));
        bool hidden = false;
        for (int s = 1; s <= 8 && !hidden; ++s) {
          const Eigen::Vector2d q = Eigen::Vector2d(lx, ly) + drift * (s / 8.0);
          hidden = std::abs(q.x()) < half && std::abs(q.y()) < half;
        }
        if (!hidden) ++open;
      }
    }
    const double open_m2 = open * 1e-6;
    const double reach = big_half + kStackOffsetM;
    const int r_px = static_cast<int>(std::ceil(reach * std::sqrt(2.0) / pitch)) + 1;
    const int u0 = std::max(1, static_cast<int>(px->x()) - r_px);
    const int u1 = std::min(k->width_px - 2, static_cast<int>(px->x()) + r_px);
    const int v0 = std::max(1, static_cast<int>(px->y()) - r_px);
    const int v1 = std::min(k->height_px - 2, static_cast<int>(px->y()) + r_px);
    const auto lo = static_cast<float>(z_m - options.face_tolerance_m);
    const auto hi = static_cast<float>(z_m + options.face_tolerance_m);
    int count = 0;
    for (int v = v0; v <= v1; ++v) {
      const float* ph = height.ptr<float>(v);
      const std::uint8_t* pa = above.ptr<std::uint8_t>(v);
      const std::uint8_t* ps = steep.ptr<std::uint8_t>(v);
      for (int u = u0; u <= u1; ++u) {
        if (pa[u] == 0 || ps[u] != 0 || !(ph[u] > lo && ph[u] < hi)) continue;
        const Eigen::Vector2d xy = on_plane(u, v, z_m);
        const Eigen::Vector2d l = local(xy.x() - x, xy.y() - y);
        const double m = std::max(std::abs(l.x()), std::abs(l.y()));
        if (m > half && m < reach) ++count;
      }
    }
    const double share =
        count * pitch * pitch / std::max(open_m2, 0.05 * (big_m * big_m - top_m * top_m));
    const bool rim = share >= kRimShare;
    if (why != nullptr) {
      char line[96];
      std::snprintf(line, sizeof line, " rim at %.0f mm: %.0f of %.0f mm2 open%s", z_m * 1e3,
                    count * pitch * pitch * 1e6, open_m2 * 1e6, rim ? " (a rim);" : ";");
      *why += line;
    }
    return rim;
  }

  // The stack under a top face of class `top_class` at world height z_m. Under each block stands
  // one of its size, or a larger one, whose rim then shows round it. Every choice down to the
  // board is weighed: the stack whose heights add up with the fewest choices against the rims
  // seen (a larger block where no rim shows, or one of the same size where a rim does). A strip
  // of a same-size block set off under the top can pass for a rim; the stack it implies then does
  // not add up (2 x 38 mm and 3 x 25 mm differ by 1 mm), and the rim further down decides. The
  // level (1 on the board) and how far the heights are from adding up; nothing when no choice
  // adds up.
  struct StackGuess {
    int level = 0;
    double error_m = std::numeric_limits<double>::infinity();
    int against_rims = std::numeric_limits<int>::max();
  };
  void walk_stack(double x, double y, double yaw, double top_z_m, double z_m, int cls, int level,
                  int against, StackGuess& best, std::string* why) const {
    const auto& sides = options.block_sides_m;
    const double below = z_m - sides[cls] * options.stacked_height_ratio;
    if (std::abs(below) < options.face_tolerance_m) {
      if (against < best.against_rims ||
          (against == best.against_rims && std::abs(below) < best.error_m)) {
        best = {level, std::abs(below), against};
      }
      return;
    }
    if (below < 0.0 || level >= 40 || against > best.against_rims) return;
    const int classes = static_cast<int>(sides.size());
    std::vector<bool> rim(static_cast<std::size_t>(classes), false);
    bool any_rim = false;
    for (int c = 0; c < classes; ++c) {
      if (sides[c] > sides[cls] + 1e-4) {
        rim[c] = rim_below(x, y, yaw, sides[cls], below, sides[c], top_z_m, why);
        any_rim = any_rim || rim[c];
      }
    }
    for (int c = 0; c < classes; ++c) {
      if (c == cls) {
        walk_stack(x, y, yaw, top_z_m, below, c, level + 1, against + (any_rim ? 1 : 0), best, why);
      } else if (sides[c] > sides[cls] + 1e-4) {
        walk_stack(x, y, yaw, top_z_m, below, c, level + 1, against + (rim[c] ? 0 : 1), best, why);
      }
    }
  }
  std::optional<std::pair<int, double>> level_from_rims(double x, double y, double yaw, double z_m,
                                                        int top_class, std::string* why) const {
    StackGuess best;
    walk_stack(x, y, yaw, z_m, z_m, top_class, 1, 0, best, why);
    if (best.level == 0) return std::nullopt;
    return std::pair{best.level, best.error_m};
  }

  Transform T_world_camera() const {
    Transform T = Transform::Identity();
    T.linear() = R;
    T.translation() = t;
    return T;
  }

  int nearest_class(double side_m) const {
    int best = 0;
    for (int i = 1; i < static_cast<int>(options.block_sides_m.size()); ++i) {
      if (std::abs(options.block_sides_m[i] - side_m) <
          std::abs(options.block_sides_m[best] - side_m)) {
        best = i;
      }
    }
    return best;
  }

  // True when the face's pixels (on the plane of its height) lie in the square of this side,
  // centre and yaw, within a pixel's slack, and fill at least half of it.
  bool inside_square(const std::vector<cv::Point>& pixels, const Vec3& centre, double yaw,
                     double side_m) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const Vec3 camera_centre = R.transpose() * (centre - t);
    const double pitch = camera_centre.z() / k->fx_px;
    const double half = 0.5 * side_m + 1.5 * pitch;
    int outside = 0;
    for (const auto& p : pixels) {
      const Eigen::Vector2d xy = on_plane(p.x, p.y, centre.z());
      const double dx = xy.x() - centre.x(), dy = xy.y() - centre.y();
      if (std::abs(c * dx + s * dy) > half || std::abs(-s * dx + c * dy) > half) ++outside;
    }
    const double area = static_cast<double>(pixels.size()) * pitch * pitch;
    return outside * 20 <= static_cast<int>(pixels.size()) && area > 0.5 * side_m * side_m;
  }

  // The yaw (and the centre) from the colour image's edges: the square of the block's side at the
  // face's height, turned and moved until its four edges lie on the strongest colour edges (the
  // sum, over samples along the middle 80 % of each edge, of each channel's gradient across it).
  // Depth gives the face's outline to a pixel, ragged by the holes at depth steps; the colour edge
  // between the top and what surrounds it is continuous, and a square the block's size fits the
  // top's own edges, not the side's bottom edge, a shadow or a neighbour. The square is projected
  // through the image-to-plane Jacobian at the centre (the lens bends a face's 40 px by a small
  // fraction of a pixel). Depth's yaw and centre when no turn stands out (a face in shadow
  // against a dark board).
  struct EdgeFit {
    double yaw_rad = 0.0;
    Eigen::Vector2d shift_m = Eigen::Vector2d::Zero();  // of the centre, on the face's plane
    // The best turn's response over the mean over every turn: about 1 for a disc or plain paint,
    // 1.5-3 for a block's top against what surrounds it.
    double contrast = 0.0;
    bool fitted = false;  // false: too little contrast, the depth's yaw and centre kept
  };
  EdgeFit edge_fit(const camera::Frame& frame, const Vec3& centre, double side_m, double depth_yaw,
                   double max_shift_mm) {
    EdgeFit fit;
    fit.yaw_rad = depth_yaw;
    const Transform T = T_world_camera();
    const auto c = world_to_pixel(centre, *k, T);
    const auto cx = world_to_pixel(centre + Vec3(0.001, 0.0, 0.0), *k, T);
    const auto cy = world_to_pixel(centre + Vec3(0.0, 0.001, 0.0), *k, T);
    if (!c || !cx || !cy) return fit;
    Eigen::Matrix2d J;  // pixels per mm on the face's plane
    J.col(0) = *cx - *c;
    J.col(1) = *cy - *c;
    const double half_mm = 0.5 * side_m * 1e3;
    const double reach_px = (half_mm * std::sqrt(2.0) + max_shift_mm + 2.0) * J.norm();
    const int pad = 2;
    const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(c->x() - reach_px)) - pad,
                                  static_cast<int>(std::floor(c->y() - reach_px)) - pad,
                                  static_cast<int>(2.0 * reach_px) + 2 * pad + 2,
                                  static_cast<int>(2.0 * reach_px) + 2 * pad + 2) &
                         cv::Rect(0, 0, k->width_px, k->height_px);
    if (roi.width < 4 || roi.height < 4) return fit;
    cv::Sobel(frame.color_bgr(roi), grad_x, CV_32F, 1, 0, 3);
    cv::Sobel(frame.color_bgr(roi), grad_y, CV_32F, 0, 1, 3);
    // The colour structure tensor (xx, xy, yy summed over the channels): the squared gradient
    // across a normal n is n' T n, three numbers a pixel to interpolate instead of six.
    tensor.create(roi.height, roi.width, CV_32FC3);
    for (int v = 0; v < roi.height; ++v) {
      const cv::Vec3f* gx = grad_x.ptr<cv::Vec3f>(v);
      const cv::Vec3f* gy = grad_y.ptr<cv::Vec3f>(v);
      cv::Vec3f* tv = tensor.ptr<cv::Vec3f>(v);
      for (int u = 0; u < roi.width; ++u) {
        tv[u] = cv::Vec3f(gx[u].dot(gx[u]), gx[u].dot(gy[u]), gy[u].dot(gy[u]));
      }
    }
    const Eigen::Vector2d origin = *c - Eigen::Vector2d(roi.x, roi.y);
    constexpr int kSamples = 12;
    // One edge's response: the square's edge with this outward normal, the square centred at
    // shift (mm), the edge moved out along its normal by out_mm; its image normal from the
    // Jacobian, the colour gradient across it (bilinear in the tensor) summed along it.
    auto edge_response = [&](const Eigen::Vector2d& normal, const Eigen::Vector2d& shift_mm,
                             double out_mm) {
      const Eigen::Vector2d along(-normal.y(), normal.x());
      const Eigen::Vector2d along_px = J * along;
      const Eigen::Vector2d n_px = Eigen::Vector2d(-along_px.y(), along_px.x()).normalized();
      const auto nxx = static_cast<float>(n_px.x() * n_px.x());
      const auto nxy = static_cast<float>(2.0 * n_px.x() * n_px.y());
      const auto nyy = static_cast<float>(n_px.y() * n_px.y());
      const Eigen::Vector2d mid_px = origin + J * (shift_mm + (half_mm + out_mm) * normal);
      double total = 0.0;
      for (int i = 0; i < kSamples; ++i) {
        const double s = half_mm * 0.8 * ((2.0 * i + 1.0) / kSamples - 1.0);
        const Eigen::Vector2d p = mid_px + s * along_px;
        const int u = static_cast<int>(std::floor(p.x()));
        const int v = static_cast<int>(std::floor(p.y()));
        if (u < 0 || v < 0 || u + 1 >= roi.width || v + 1 >= roi.height) continue;
        const auto fu = static_cast<float>(p.x() - u);
        const auto fv = static_cast<float>(p.y() - v);
        const cv::Vec3f* t0 = tensor.ptr<cv::Vec3f>(v);
        const cv::Vec3f* t1 = tensor.ptr<cv::Vec3f>(v + 1);
        const cv::Vec3f tt = (1 - fv) * ((1 - fu) * t0[u] + fu * t0[u + 1]) +
                             fv * ((1 - fu) * t1[u] + fu * t1[u + 1]);
        total += std::sqrt(std::max(0.0f, nxx * tt[0] + nxy * tt[1] + nyy * tt[2]));
      }
      return total;
    };
    // The edges' normals turn by a quarter each.
    auto normals = [](double yaw) {
      const Eigen::Vector2d n(std::cos(yaw), std::sin(yaw));
      return std::array<Eigen::Vector2d, 4>{n, Eigen::Vector2d(-n.y(), n.x()), -n,
                                            Eigen::Vector2d(n.y(), -n.x())};
    };
    auto response = [&](double yaw, const Eigen::Vector2d& shift_mm) {
      double total = 0.0;
      for (const auto& n : normals(yaw)) total += edge_response(n, shift_mm, 0.0);
      return total;
    };
    // Every 5 deg of the quarter turn; then, twice, each edge moved along its normal to its best
    // place (the centre follows the mean of opposite edges) and the turn refined round the best,
    // 1 deg steps then 0.25.
    constexpr int kCoarse = 18;
    const double coarse_step = (M_PI / 2.0) / kCoarse;
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();
    double yaw = depth_yaw;
    double best = response(depth_yaw, shift);
    double sum = 0.0;
    for (int i = 0; i < kCoarse; ++i) {
      const double turn = -M_PI / 4.0 + i * coarse_step;
      const double r = response(turn, shift);
      sum += r;
      if (r > best) {
        best = r;
        yaw = turn;
      }
    }
    fit.contrast = sum > 0.0 ? best * kCoarse / sum : 0.0;
    if (!(best > 0.0) || fit.contrast < kEdgeContrast) return fit;
    fit.fitted = true;
    constexpr double kDeg = M_PI / 180.0;
    for (int pass = 0; pass < 2; ++pass) {
      if (options.edge_centre) {
        const auto n = normals(yaw);
        std::array<double, 4> out{};
        for (int edge = 0; edge < 4; ++edge) {
          double edge_best = -1.0;
          for (double o = -max_shift_mm; o <= max_shift_mm + 1e-9; o += 0.25) {
            const double r = edge_response(n[edge], shift, o);
            if (r > edge_best) {
              edge_best = r;
              out[edge] = o;
            }
          }
        }
        shift += 0.5 * (out[0] - out[2]) * n[0] + 0.5 * (out[1] - out[3]) * n[1];
        if (shift.norm() > max_shift_mm) shift *= max_shift_mm / shift.norm();
        best = response(yaw, shift);
      }
      for (double step : {1.0 * kDeg, 0.25 * kDeg}) {
        const double from = yaw;
        for (int i = -3; i <= 3; ++i) {
          if (i == 0) continue;
          const double r = response(from + i * step, shift);
          if (r > best) {
            best = r;
            yaw = from + i * step;
          }
        }
      }
    }
    yaw = std::remainder(yaw, M_PI / 2.0);
    if (yaw >= M_PI / 4.0) yaw -= M_PI / 2.0;
    fit.yaw_rad = yaw;
    fit.shift_m = shift * 1e-3;
    return fit;
  }

  // The face's colour: the median of each channel over its inside (its edge pixels mix with the
  // sides and the board), so a highlight on part of the face does not wash the paint out.
  LinearColour face_colour(const camera::Frame& frame, const std::vector<cv::Point>& pixels,
                           const cv::Rect& roi) {
    face_mask.create(roi.height, roi.width, CV_8UC1);
    face_mask.setTo(0);
    for (const auto& p : pixels) face_mask.at<std::uint8_t>(p.y - roi.y, p.x - roi.x) = 255;
    cv::erode(face_mask, eroded, kernel);
    for (auto& c : channel_values) c.clear();
    auto add = [&](const cv::Point& p) {
      const cv::Vec3b c = frame.color_bgr.at<cv::Vec3b>(p.y, p.x);
      channel_values[0].push_back(c[2]);
      channel_values[1].push_back(c[1]);
      channel_values[2].push_back(c[0]);
    };
    for (const auto& p : pixels) {
      if (eroded.at<std::uint8_t>(p.y - roi.y, p.x - roi.x) != 0) add(p);
    }
    if (channel_values[0].empty()) {
      for (const auto& p : pixels) add(p);
    }
    LinearColour out{0.0, 0.0, 0.0};
    for (int c = 0; c < 3; ++c) {
      auto& v = channel_values[c];
      if (v.empty()) continue;
      const auto mid = v.begin() + static_cast<long>(v.size() / 2);
      std::nth_element(v.begin(), mid, v.end());
      out[c] = srgb_to_linear(*mid);
    }
    return out;
  }

  // Splits a face that is two blocks touching: erode until it falls apart, then give every pixel
  // back to the nearest part (a geodesic dilation inside the face). False when it does not part.
  bool split(const camera::Frame& frame, const std::vector<cv::Point>& pixels, const cv::Rect& roi,
             int max_erosions, int min_part_pixels) {
    parts.clear();
    cv::Mat work(roi.height + 2, roi.width + 2, CV_8UC1, cv::Scalar(0));
    for (const auto& p : pixels) work.at<std::uint8_t>(p.y - roi.y + 1, p.x - roi.x + 1) = 255;
    const cv::Mat original = work.clone();
    cv::Mat labels;
    int found = 0;
    int erosions = 0;
    for (erosions = 1; erosions <= max_erosions; ++erosions) {
      cv::erode(work, work, kernel);
      cv::Mat stats, centroids;
      const int n = cv::connectedComponentsWithStats(work, labels, stats, centroids, 4, CV_32S);
      if (n <= 1) return false;
      // Cores: pieces at least a third the size of the largest (a neck that survived a step
      // longer than the blocks' corners is a crumb, and must not claim pixels as a part).
      int largest = 0;
      for (int i = 1; i < n; ++i) largest = std::max(largest, stats.at<int>(i, cv::CC_STAT_AREA));
      const int core = std::max(min_part_pixels / 4, largest / 3);
      std::vector<int> renumber(static_cast<std::size_t>(n), 0);
      int cores = 0;
      for (int i = 1; i < n; ++i) {
        if (stats.at<int>(i, cv::CC_STAT_AREA) >= core) renumber[i] = ++cores;
      }
      if (cores >= 2) {
        for (int v = 0; v < labels.rows; ++v) {
          for (int u = 0; u < labels.cols; ++u) {
            int& l = labels.at<int>(v, u);
            l = renumber[l];
          }
        }
        found = cores;
        break;
      }
    }
    if (found < 2) return false;
    const cv::Mat seeds = labels.clone();
    // Grow the parts back inside the original face (8 neighbours, as the erosion took them).
    for (int pass = 0; pass < erosions + 2; ++pass) {
      cv::Mat next = labels.clone();
      for (int v = 1; v < labels.rows - 1; ++v) {
        for (int u = 1; u < labels.cols - 1; ++u) {
          if (labels.at<int>(v, u) != 0 || original.at<std::uint8_t>(v, u) == 0) continue;
          int l = 0;
          for (int dv = -1; dv <= 1; ++dv) {
            for (int du = -1; du <= 1; ++du) l = std::max(l, labels.at<int>(v + dv, u + du));
          }
          if (l > 0) next.at<int>(v, u) = l;
        }
      }
      labels = next;
    }
    // Blocks of different colours: each pixel goes to the part whose core it looks like, which
    // puts the seam where the paint changes rather than halfway along the erosion.
    if (found == 2) {
      std::array<cv::Vec3d, 3> mean{};
      std::array<int, 3> count{};
      for (const auto& p : pixels) {
        const int l = labels.at<int>(p.y - roi.y + 1, p.x - roi.x + 1);
        if (l < 1 || l > 2 || seeds.at<int>(p.y - roi.y + 1, p.x - roi.x + 1) == 0) continue;
        mean[l] += cv::Vec3d(frame.color_bgr.at<cv::Vec3b>(p.y, p.x));
        ++count[l];
      }
      if (count[1] > 0 && count[2] > 0) {
        mean[1] /= count[1];
        mean[2] /= count[2];
        if (cv::norm(mean[1] - mean[2]) > kColourSplitDn) {
          for (const auto& p : pixels) {
            int& l = labels.at<int>(p.y - roi.y + 1, p.x - roi.x + 1);
            if (l < 1 || l > 2) continue;
            const cv::Vec3d c(frame.color_bgr.at<cv::Vec3b>(p.y, p.x));
            l = cv::norm(c - mean[1]) < cv::norm(c - mean[2]) ? 1 : 2;
          }
        }
      }
    }
    std::vector<std::vector<cv::Point>> by_label(static_cast<std::size_t>(found) + 1);
    for (const auto& p : pixels) {
      const int l = labels.at<int>(p.y - roi.y + 1, p.x - roi.x + 1);
      if (l > 0 && l <= found) by_label[l].push_back(p);
    }
    // The colour's reassignment gives a part the other block's edge pixels that look like its
    // paint (shaded, mixed with the board): only the piece joined to its core is the block.
    cv::Mat part_mask(labels.size(), CV_8UC1), part_labels, part_stats, part_centroids;
    for (auto& part : by_label) {
      if (part.empty()) continue;
      part_mask.setTo(0);
      for (const auto& p : part) part_mask.at<std::uint8_t>(p.y - roi.y + 1, p.x - roi.x + 1) = 255;
      const int n = cv::connectedComponentsWithStats(part_mask, part_labels, part_stats,
                                                     part_centroids, 8, CV_32S);
      int keep = 1;
      for (int i = 2; i < n; ++i) {
        if (part_stats.at<int>(i, cv::CC_STAT_AREA) > part_stats.at<int>(keep, cv::CC_STAT_AREA))
          keep = i;
      }
      std::erase_if(part, [&](const cv::Point& p) {
        return part_labels.at<int>(p.y - roi.y + 1, p.x - roi.x + 1) != keep;
      });
      if (static_cast<int>(part.size()) >= min_part_pixels) parts.push_back(std::move(part));
    }
    return parts.size() >= 2;
  }

  // Splits a face of two blocks side by side with no neck between them by their paint: two
  // colour means (started from the pixels at either end of the face's long axis, refined a few
  // times); a split only when the means are far apart and each side is a block's worth of pixels.
  bool split_by_colour(const camera::Frame& frame, const std::vector<cv::Point>& pixels,
                       int min_part_pixels) {
    parts.clear();
    if (pixels.size() < 2) return false;
    double su = 0.0, sv = 0.0;
    for (const auto& p : pixels) {
      su += p.x;
      sv += p.y;
    }
    const double n = static_cast<double>(pixels.size());
    su /= n;
    sv /= n;
    std::complex<double> m2{0.0, 0.0};
    for (const auto& p : pixels) {
      const std::complex<double> c(p.x - su, p.y - sv);
      m2 += c * c;
    }
    const double axis = std::arg(m2) / 2.0;
    const double ax = std::cos(axis), ay = std::sin(axis);
    std::array<cv::Vec3d, 2> mean{};
    std::array<int, 2> count{};
    for (const auto& p : pixels) {
      const double along = (p.x - su) * ax + (p.y - sv) * ay;
      const int side = along < 0.0 ? 0 : 1;
      mean[side] += cv::Vec3d(frame.color_bgr.at<cv::Vec3b>(p.y, p.x));
      ++count[side];
    }
    if (count[0] == 0 || count[1] == 0) return false;
    mean[0] /= count[0];
    mean[1] /= count[1];
    std::vector<int> side_of(pixels.size(), 0);
    for (int iteration = 0; iteration < 5; ++iteration) {
      std::array<cv::Vec3d, 2> sum{};
      count = {0, 0};
      for (std::size_t i = 0; i < pixels.size(); ++i) {
        const cv::Vec3d c(frame.color_bgr.at<cv::Vec3b>(pixels[i].y, pixels[i].x));
        side_of[i] = cv::norm(c - mean[0]) < cv::norm(c - mean[1]) ? 0 : 1;
        sum[side_of[i]] += c;
        ++count[side_of[i]];
      }
      if (count[0] == 0 || count[1] == 0) return false;
      mean[0] = sum[0] / count[0];
      mean[1] = sum[1] / count[1];
    }
    if (cv::norm(mean[0] - mean[1]) <= kColourSplitDn) return false;
    std::array<std::vector<cv::Point>, 2> sides;
    for (std::size_t i = 0; i < pixels.size(); ++i) sides[side_of[i]].push_back(pixels[i]);
    for (auto& side : sides) {
      if (static_cast<int>(side.size()) < min_part_pixels) return false;
    }
    parts = {std::move(sides[0]), std::move(sides[1])};
    return true;
  }

  // Turns one top face into a block or a rejection; may split it (once) into touching blocks.
  void classify_face(const camera::Frame& frame, const std::vector<cv::Point>& pixels,
                     const cv::Rect& roi, double z_m, int min_face_pixels, bool may_split,
                     BlockDetections& out) {
    const FaceShape f = shape_of(pixels, z_m);
    const Vec3 centre(f.x_m, f.y_m, z_m);
    if (options.trace) {
      char line[260];
      std::snprintf(line, sizeof line,
                    "face at (%.0f, %.0f, %.1f) mm: %d px, side %.1f mm, elongation %.2f, "
                    "squareness %.2f, yaw %.1f deg, rectangle %.1f x %.1f mm filled %.2f%s",
                    f.x_m * 1e3, f.y_m * 1e3, z_m * 1e3, f.pixels, f.side_m * 1e3, f.elongation,
                    f.squareness, f.yaw_rad * 180.0 / M_PI, f.long_m * 1e3, f.short_m * 1e3, f.fill,
                    may_split ? "" : " (a split part)");
      out.trace.emplace_back(line);
    }
    const auto& sides = options.block_sides_m;
    const double largest = *std::max_element(sides.begin(), sides.end());
    const bool too_long = f.elongation > options.max_elongation;
    const bool too_big = f.side_m > largest + options.side_tolerance_m;
    // An arch's top measures 70-78 mm long; two large blocks touching, the second turned, 83 mm
    // and more.
    const double arch_long = f.long_m - 2.0 * largest;
    if (too_long && arch_long > -1.5 * options.side_tolerance_m &&
        arch_long < options.side_tolerance_m &&
        std::abs(f.short_m - largest) < options.side_tolerance_m && f.fill > 0.85) {
      // One clean rectangle the size of two blocks side by side: an arch's top (two blocks that
      // touch line up this well only by design, and an arch must never be picked), unless its
      // two halves are of two paints (an arch is one).
      if (may_split && split_by_colour(frame, pixels, min_face_pixels)) {
        const auto pieces = parts;  // split_by_colour() reuses `parts`
        for (const auto& piece : pieces) {
          classify_face(frame, piece, roi, z_m, min_face_pixels, false, out);
        }
        return;
      }
      out.rejected.push_back(
          {centre, "a top face of " + std::to_string(std::lround(f.long_m * 1e3)) + " x " +
                       std::to_string(std::lround(f.short_m * 1e3)) + " mm: an arch?"});
      return;
    }
    // A small block's top partly hidden (by a taller neighbour's side in perspective, near the
    // edges of the view): a rectangle no longer than the small block's side and at least half as
    // wide. Two blocks in a row or an arch are twice as long. Its centre comes from the colour
    // edges of the sides that show, allowed to move as far as half the hidden part.
    const double smallest = *std::min_element(sides.begin(), sides.end());
    const bool partly_hidden = too_long && !too_big &&
                               f.long_m < smallest + options.side_tolerance_m &&
                               f.short_m > 0.5 * smallest;
    double max_shift_mm = kMaxEdgeShiftMm;
    if (partly_hidden) {
      max_shift_mm = std::max(max_shift_mm, 0.5e3 * (f.long_m - f.short_m) + kMaxEdgeShiftMm);
    }
    if ((too_long && !partly_hidden) || too_big) {
      const int max_erosions =
          static_cast<int>(std::ceil(0.5 * largest / std::max(f.pitch_m, 1e-4)));
      if (may_split && (split(frame, pixels, roi, max_erosions, min_face_pixels) ||
                        split_by_colour(frame, pixels, min_face_pixels))) {
        const auto pieces = parts;  // split() reuses `parts`
        for (const auto& piece : pieces) {
          classify_face(frame, piece, roi, z_m, min_face_pixels, false, out);
        }
        return;
      }
      out.rejected.push_back(
          {centre, too_long ? "a long top face (" + std::to_string(f.elongation).substr(0, 4) +
                                  " elongation): an arch or blocks in a row?"
                            : "a top face too large for a block (" +
                                  std::to_string(std::lround(f.side_m * 1000.0)) + " mm)"});
      return;
    }
    // A small face's ragged outline makes its fourth moment noisy (about 1 / sqrt(pixels)): the
    // limit is eased below 400 pixels, a large block's face at 1 m (a cylinder's disc is 38 mm
    // across, never smaller).
    const double squareness_limit =
        options.min_squareness * std::min(1.0, std::sqrt(f.pixels / 400.0));
    // A cylinder's disc is 38 mm across: a small face with a ragged outline (a corner lost to a
    // depth hole) is a block when its colour edges hold a square, checked below.
    const int size_class = nearest_class(f.side_m);
    const bool ragged = f.squareness < squareness_limit;
    if (ragged && sides[size_class] != smallest) {
      out.rejected.push_back({centre, "a round top face: a cylinder?"});
      return;
    }
    const double side_error = std::abs(f.side_m - sides[size_class]);
    if (side_error > options.side_tolerance_m) {
      out.rejected.push_back({centre, "a top face of " +
                                          std::to_string(std::lround(f.side_m * 1000.0)) +
                                          " mm, no block size (partly hidden?)"});
      return;
    }
    if (!on_board(f.x_m, f.y_m, options.board_margin_m)) {
      out.rejected.push_back({centre, "off the board"});
      return;
    }
    auto [level, height_error] = stack_level(z_m, size_class);
    std::string rims_why;
    if (const auto rims = level_from_rims(f.x_m, f.y_m, f.yaw_rad, z_m, size_class,
                                          options.trace ? &rims_why : nullptr)) {
      level = rims->first;
      height_error = rims->second;
    }
    if (options.trace && !rims_why.empty())
      out.trace.push_back("  level " + std::to_string(level) + ":" + rims_why);
    if (height_error > kMaxStackErrorM) {
      out.rejected.push_back({centre, "stands " + std::to_string(std::lround(z_m * 1000.0)) +
                                          " mm high, which no stack of blocks does"});
      return;
    }
    const LinearColour colour = face_colour(frame, pixels, roi);
    LinearColour relative{};
    for (int c = 0; c < 3; ++c) relative[c] = colour[c] / out.board_colour[c];
    const ColourMatch match = classifier.classify(relative);

    DetectedBlock b;
    b.top_centre_world_m = centre;
    b.yaw_rad = f.yaw_rad;
    bool fitted = false;
    if (options.edge_yaw) {
      const EdgeFit fit = edge_fit(frame, centre, sides[size_class], f.yaw_rad, max_shift_mm);
      if (options.trace) {
        char line[160];
        std::snprintf(line, sizeof line,
                      "  colour edges: contrast %.2f, %s yaw %.1f deg, centre moved %.1f mm",
                      fit.contrast, fit.fitted ? "fitted" : "too weak, depth's",
                      fit.yaw_rad * 180.0 / M_PI, fit.shift_m.norm() * 1e3);
        out.trace.emplace_back(line);
      }
      // A disc (a cylinder's top, 38 mm across: it measures as a large block's face) has no
      // turn its edges prefer, and its depth outline is only ragged-square; a block's top in
      // shadow still has square corners in depth. Small faces' outlines are too ragged to tell.
      if (!fit.fitted && sides[size_class] == largest && f.squareness < kRoundSquareness) {
        out.rejected.push_back({centre, "a round top face (no square edges): a cylinder?"});
        return;
      }
      fitted = fit.fitted;
      b.yaw_rad = fit.yaw_rad;
      b.top_centre_world_m.x() += fit.shift_m.x();
      b.top_centre_world_m.y() += fit.shift_m.y();
    }
    if (ragged &&
        !(fitted && inside_square(pixels, b.top_centre_world_m, b.yaw_rad, sides[size_class]))) {
      out.rejected.push_back({centre, "a round top face: a cylinder?"});
      return;
    }
    if (partly_hidden &&
        !(level == 1 && fitted &&
          inside_square(pixels, b.top_centre_world_m, b.yaw_rad, sides[size_class]))) {
      // Only a block on the board (a fragment higher up is as likely a lower block's rim round a
      // smaller one), and only when the square on its colour edges holds the fragment.
      out.rejected.push_back({centre, "a long top face (" +
                                          std::to_string(f.elongation).substr(0, 4) +
                                          " elongation): an arch or blocks in a row?"});
      return;
    }
    b.size_class = size_class;
    b.side_m = sides[size_class];
    b.measured_side_m = f.side_m;
    b.level = level;
    b.colour = match.index;
    b.colour_margin = match.margin;
    b.colour_relative = relative;
    b.centre_px = f.centre_px;
    b.pixels = f.pixels;
    const double size_fit = 1.0 - side_error / options.side_tolerance_m;
    const double height_fit = 1.0 - height_error / kMaxStackErrorM;
    const double square_fit = std::min(1.0, f.squareness / 0.55);
    const double colour_fit = std::min(1.0, match.margin / 0.1);
    b.confidence =
        std::clamp(0.25 + 0.75 * std::cbrt(std::max(0.0, size_fit * height_fit * square_fit)) *
                              (0.5 + 0.5 * colour_fit),
                   0.0, 1.0);
    out.blocks.push_back(b);
  }

  void find_blocks(const camera::Frame& frame, BlockDetections& out) {
    const int n_blobs =
        cv::connectedComponentsWithStats(above, blob_labels, blob_stats, blob_centroids, 8, CV_32S);
    const double smallest =
        *std::min_element(options.block_sides_m.begin(), options.block_sides_m.end());
    const double tolerance = options.face_tolerance_m;
    histogram.resize(kHistogramBins);
    for (int blob = 1; blob < n_blobs; ++blob) {
      const cv::Rect roi(blob_stats.at<int>(blob, cv::CC_STAT_LEFT),
                         blob_stats.at<int>(blob, cv::CC_STAT_TOP),
                         blob_stats.at<int>(blob, cv::CC_STAT_WIDTH),
                         blob_stats.at<int>(blob, cv::CC_STAT_HEIGHT));
      const int area = blob_stats.at<int>(blob, cv::CC_STAT_AREA);
      // The smallest face at the far edge of the view is still well above this.
      if (area < 20) continue;
      std::fill(histogram.begin(), histogram.end(), 0.0f);
      for (int v = roi.y; v < roi.y + roi.height; ++v) {
        const int* l = blob_labels.ptr<int>(v);
        const float* hh = height.ptr<float>(v);
        for (int u = roi.x; u < roi.x + roi.width; ++u) {
          if (l[u] != blob) continue;
          const int bin = static_cast<int>(hh[u] / kHistogramBinM);
          if (bin >= 0 && bin < kHistogramBins) histogram[bin] += 1.0f;
        }
      }
      // Peaks of the histogram summed over a face's tolerance: each is a candidate top face.
      // Sums over 3 bins (6 mm), local maxima over +-2 bins: faces 10 mm apart (a small block
      // beside a large one) are two peaks.
      const int half = 1;
      peaks.clear();
      window.resize(kHistogramBins);
      for (int i = 0; i < kHistogramBins; ++i) {
        float s = 0.0f;
        for (int j = std::max(0, i - half); j <= std::min(kHistogramBins - 1, i + half); ++j)
          s += histogram[j];
        window[i] = s;
      }
      for (int i = 0; i < kHistogramBins; ++i) {
        const double z = (i + 0.5) * kHistogramBinM;
        const double distance = t.z() - z;
        const double side_px = smallest * k->fx_px / std::max(distance, 0.1);
        const float min_pixels = static_cast<float>(kMinFaceShare * side_px * side_px);
        if (window[i] < min_pixels) continue;
        bool peak = true;
        for (int j = std::max(0, i - 2); j <= std::min(kHistogramBins - 1, i + 2); ++j) {
          if (window[j] > window[i] || (window[j] == window[i] && j < i)) {
            peak = false;
            break;
          }
        }
        if (peak) peaks.push_back(z);
      }
      if (options.trace) {
        std::string line = "blob " + std::to_string(blob) + " of " + std::to_string(area) +
                           " px at pixel (" + std::to_string(roi.x) + ", " + std::to_string(roi.y) +
                           "): peaks at";
        for (double z : peaks) line += " " + std::to_string(std::lround(z * 1e3)) + " mm";
        line += "; heights (2 mm bins from 0):";
        int last = 0;
        for (int i = 0; i < kHistogramBins; ++i) {
          if (histogram[i] > 0.0f) last = i;
        }
        for (int i = 0; i <= last; ++i)
          line += " " + std::to_string(static_cast<int>(histogram[i]));
        out.trace.push_back(line);
      }
      for (double z_peak : peaks) {
        // The face's height: the mean of the blob's pixels near the peak.
        double sum = 0.0;
        int count = 0;
        for (int v = roi.y; v < roi.y + roi.height; ++v) {
          const int* l = blob_labels.ptr<int>(v);
          const float* hh = height.ptr<float>(v);
          for (int u = roi.x; u < roi.x + roi.width; ++u) {
            if (l[u] == blob && std::abs(hh[u] - z_peak) < tolerance) {
              sum += hh[u];
              ++count;
            }
          }
        }
        if (count == 0) continue;
        const double z_face = sum / count;
        face_mask.create(roi.height, roi.width, CV_8UC1);
        for (int v = 0; v < roi.height; ++v) {
          const int* l = blob_labels.ptr<int>(v + roi.y);
          const float* hh = height.ptr<float>(v + roi.y);
          auto* m = face_mask.ptr<std::uint8_t>(v);
          for (int u = 0; u < roi.width; ++u) {
            const int uu = u + roi.x;
            const bool near = l[uu] == blob && std::abs(hh[uu] - z_face) < tolerance;
            m[u] = !near ? 0 : steep.at<std::uint8_t>(v + roi.y, uu) == 0 ? 255 : kSteepNear;
          }
        }
        // A steep pixel inside a face is the depth's noise, not a side (a side's pixels lie in a
        // band of its own): with three of its four neighbours on the face it joins it. Left out,
        // a line of them along a distant small block's top cut the face in two at the opening.
        for (int v = 0; v < roi.height; ++v) {
          auto* m = face_mask.ptr<std::uint8_t>(v);
          for (int u = 0; u < roi.width; ++u) {
            if (m[u] != kSteepNear) continue;
            const int on_face = (u > 0 && m[u - 1] == 255) +
                                (u + 1 < roi.width && m[u + 1] == 255) +
                                (v > 0 && face_mask.at<std::uint8_t>(v - 1, u) == 255) +
                                (v + 1 < roi.height && face_mask.at<std::uint8_t>(v + 1, u) == 255);
            m[u] = on_face == 4 ? kSteepJoined : 0;
          }
        }
        for (int v = 0; v < roi.height; ++v) {
          auto* m = face_mask.ptr<std::uint8_t>(v);
          for (int u = 0; u < roi.width; ++u) m[u] = m[u] == 0 ? 0 : 255;
        }
        // Thin rings of flying pixels at the edges of taller things are not faces.
        cv::morphologyEx(face_mask, face_mask, cv::MORPH_OPEN, kernel);
        const cv::Mat faces = face_mask.clone();
        const int n_faces = cv::connectedComponentsWithStats(faces, face_labels, face_stats,
                                                             face_centroids, 8, CV_32S);
        const double distance = t.z() - z_face;
        const double side_px = smallest * k->fx_px / std::max(distance, 0.1);
        const int min_face = static_cast<int>(kMinFaceShare * side_px * side_px);
        for (int face = 1; face < n_faces; ++face) {
          if (face_stats.at<int>(face, cv::CC_STAT_AREA) < min_face) continue;
          face_pixels.clear();
          for (int v = 0; v < roi.height; ++v) {
            const int* l = face_labels.ptr<int>(v);
            for (int u = 0; u < roi.width; ++u) {
              if (l[u] == face) face_pixels.emplace_back(u + roi.x, v + roi.y);
            }
          }
          const std::vector<cv::Point> pixels = face_pixels;
          classify_face(frame, pixels, roi, z_face, min_face, true, out);
        }
      }
    }
  }
};

BlockDetector::BlockDetector(const camera::BoardConfig& board, BlockDetectorOptions options)
    : impl_(std::make_unique<Impl>(board, std::move(options))) {}

BlockDetector::~BlockDetector() = default;

const BlockDetectorOptions& BlockDetector::options() const {
  return impl_->options;
}
const ColourClassifier& BlockDetector::colours() const {
  return impl_->classifier;
}

void BlockDetector::detect(const camera::Frame& frame, const Transform& T_world_camera,
                           const cv::Mat& arm_mask, BlockDetections& out) {
  out.clear();
  out.time = frame.time;
  Impl& m = *impl_;
  const camera::Intrinsics& in = frame.intrinsics;
  if (!frame.matches(in)) {
    out.problem = "the frame's images do not match its intrinsics (" + std::to_string(in.width_px) +
                  "x" + std::to_string(in.height_px) + ")";
    return;
  }
  if (!arm_mask.empty() && (arm_mask.type() != CV_8UC1 || arm_mask.cols != in.width_px ||
                            arm_mask.rows != in.height_px)) {
    out.problem = "the arm mask is not an 8-bit image of the frame's size";
    return;
  }
  m.k = &in;
  m.R = T_world_camera.linear();
  m.t = T_world_camera.translation();
  if (!m.rays_ready || !m.rays_match(in)) m.world_rays_ready = false;
  m.build_rays(in);
  m.build_world_rays();
  if (!m.measure_heights(frame, arm_mask, out)) return;
  m.find_blocks(frame, out);
}

}  // namespace armlab::vision
