#include "armlab/sim_camera/camera_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "armlab/core/errors.hpp"
#include "sim_camera/lens.hpp"
#include "sim_camera/meshes.hpp"
#include "sim_camera/rasterizer.hpp"
#include "sim_camera/sensor_model.hpp"
#include "sim_camera/shadow_map.hpp"

namespace armlab::sim {
namespace {

constexpr double kNearPlaneM = 0.02;
constexpr float kDecalDepthBias = 1.000002f;  // ~2 um nearer at 1 m
// A receiver is in shadow where a caster is this much nearer the lamp than it, plus a share of
// the texel for faces the light grazes (their depth changes fast across one texel).
constexpr double kShadowBiasM = 0.002;
constexpr double kShadowSlopeTexels = 1.5;
constexpr double kShadowBiasMaxM = 0.02;
// Four scratch pixels whose inverse depths differ by less than this share lie on one surface:
// their depth is interpolated; otherwise the nearest one is taken (no mixed truth at edges).
constexpr float kSameSurface = 0.005f;

// Map a pixel (x, y, 1) to (a w, b w, w) with a homography: a, b = the face's coordinates.
using Homography = std::array<double, 9>;
using HomographyF = std::array<float, 9>;

struct TriangleShade {
  LinearRgb base;                                     // albedo x ambient
  std::array<LinearRgb, kMaxRenderLights> diffuse{};  // albedo x light x cosine
  std::array<float, kMaxRenderLights> shadow_bias_m{};
  std::array<bool, kMaxRenderLights> lit{};          // faces the light
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // camera frame
  float specular = 0.0f;
  int shininess = 32;
  int texture = kNoTexture;
  Homography H{};  // pixel to texel (column, row)
  bool grid = false;
  bool grid_cached = false;     // its coverage is in Impl::grid_cache
  HomographyF G{};              // pixel to grid coordinates (pitches from a crossing)
  float grid_half_line = 0.0f;  // half the line width, in pitches
  LinearRgb grid_line_ratio;    // line albedo over the face's albedo
};

LinearRgb operator*(const LinearRgb& a, const LinearRgb& b) {
  return {a.r * b.r, a.g * b.g, a.b * b.b};
}
LinearRgb scaled(const LinearRgb& a, double s) {
  return {static_cast<float>(a.r * s), static_cast<float>(a.g * s), static_cast<float>(a.b * s)};
}
void add_scaled(LinearRgb& into, const LinearRgb& a, float s) {
  into.r += a.r * s;
  into.g += a.g * s;
  into.b += a.b * s;
}
float ratio(float a, float b) {
  return b > 0.0f ? a / b : 0.0f;
}

// a minus the nearest integer, for |a| < 2^12 (a grid's coordinates in pitches); no libm call.
float from_nearest_line(float a) {
  constexpr float kShift = 4096.5f;
  const float shifted = a + kShift;
  return shifted - static_cast<float>(static_cast<std::int32_t>(shifted)) - 0.5f;
}

float power(float x, int n) {
  float r = 1.0f;
  while (n > 0) {
    if (n & 1) r *= x;
    x *= x;
    n >>= 1;
  }
  return r;
}

// Share of a footprint [m - half_footprint, m + half_footprint] (in pitches, m measured from the
// nearest line's centre) covered by the line of half width `half_line`.
float line_coverage(float m, float half_footprint, float half_line) {
  const float lo = std::max(m - half_footprint, -half_line);
  const float hi = std::min(m + half_footprint, half_line);
  return hi > lo ? (hi - lo) / (2.0f * half_footprint) : 0.0f;
}

}  // namespace

struct CameraRenderer::Impl {
  Impl(const camera::CameraConfig& c, RenderOptions o)
      : config(c),
        options(o),
        lens((c.validate(), c.intrinsics)),
        meshes(o.round_segments),
        srgb(c.colour.black_level) {
    if (options.tag_supersampling < 1 || options.tag_supersampling > 16) {
      throw ArmlabError("CameraRenderer: tag_supersampling " +
                        std::to_string(options.tag_supersampling) + " must be within 1..16");
    }
    if (options.round_segments < 6) {
      throw ArmlabError("CameraRenderer: round_segments " + std::to_string(options.round_segments) +
                        " must be at least 6");
    }
    if (!(options.defocus_sigma_px >= 0.0 && options.defocus_sigma_px <= 3.0)) {
      throw ArmlabError("CameraRenderer: defocus_sigma_px " +
                        std::to_string(options.defocus_sigma_px) + " must be within 0..3 px");
    }
    const camera::Intrinsics& in = config.intrinsics;
    const camera::Intrinsics& sc = lens.scratch();
    raster.reset(sc, kNearPlaneM);
    scratch_bgr.create(sc.height_px, sc.width_px, CV_8UC3);
    blurred_bgr.create(sc.height_px, sc.width_px, CV_8UC3);
    true_depth.create(in.height_px, in.width_px, CV_32FC1);
    true_inverse_depth.create(in.height_px, in.width_px, CV_32FC1);
    K_inv << 1.0 / sc.fx_px, 0.0, -sc.cx_px / sc.fx_px, 0.0, 1.0 / sc.fy_px, -sc.cy_px / sc.fy_px,
        0.0, 0.0, 1.0;
    // Colour noise in whole counts: adding a rounded Gaussian to an integer value is the same as
    // rounding the noisy value.
    for (std::size_t k = 0; k < colour_noise_dn.size(); ++k) {
      const double v = std::round(normal(k) * config.colour.noise_rms_dn);
      colour_noise_dn[k] = static_cast<std::int16_t>(std::clamp(v, -255.0, 255.0));
    }
    linear_bgr_row.resize(3 * static_cast<std::size_t>(sc.width_px));
    textured_x.reserve(static_cast<std::size_t>(sc.width_px));
    colour_noise_row.resize(3 * static_cast<std::size_t>(in.width_px));
    depth_gauss_row.resize(static_cast<std::size_t>(in.width_px));
    depth_sensed_row.resize(static_cast<std::size_t>(in.width_px));
    depth_step_row.resize(static_cast<std::size_t>(in.width_px));
    shades.reserve(4096);
    vertices.reserve(1024);
  }

  LinearRgb light_colour(double intensity, double kelvin) const {
    const LinearRgb wb = detail::black_body_rgb(config.colour.white_balance_k);
    const LinearRgb c = detail::black_body_rgb(kelvin);
    const double gain = intensity * config.colour.exposure;
    return {static_cast<float>(c.r / wb.r * gain), static_cast<float>(c.g / wb.g * gain),
            static_cast<float>(c.b / wb.b * gain)};
  }

  // The homography from scratch pixels to coordinates on a face: a = kx ex.(p - o), b = ky
  // ey.(p - o) for the point p where the pixel's ray meets the face's plane (normal n).
  Homography face_homography(const Vec3& o, const Vec3& ex, const Vec3& ey, const Vec3& n,
                             double kx, double ky) const {
    // For a ray r: a = A.r / n.r, b = B.r / n.r.
    const Vec3 A = kx * (n.dot(o) * ex - ex.dot(o) * n);
    const Vec3 B = ky * (n.dot(o) * ey - ey.dot(o) * n);
    const Vec3 hA = K_inv.transpose() * A, hB = K_inv.transpose() * B, hC = K_inv.transpose() * n;
    return {hA.x(), hA.y(), hA.z(), hB.x(), hB.y(), hB.z(), hC.x(), hC.y(), hC.z()};
  }

  void draw_primitive(const RenderScene& scene, const RenderPrimitive& p, const Transform& T_cw,
                      const LinearRgb& ambient) {
    const detail::UnitMesh& mesh = meshes.mesh(p.shape);
    const detail::ShapeScale sc = detail::unit_scale(p);
    const Transform T_cg = T_cw * p.T_world_geom;
    detail::place_vertices(mesh, p, T_cg, vertices);
    const bool flat_face = p.shape == RenderShape::kPlane || p.shape == RenderShape::kBox;
    const bool has_texture =
        flat_face && p.texture_id >= 0 && p.texture_id < static_cast<int>(scene.textures.size());
    const bool has_grid = flat_face && p.grid.pitch_m > 0.0;
    const Vec3 ex = T_cg.linear() * Vec3::UnitX();
    const Vec3 ey = T_cg.linear() * Vec3::UnitY();
    const Vec3 ez = T_cg.linear() * Vec3::UnitZ();
    Homography H{}, G{};
    if (has_texture) {
      // Texel (0, 0) at the face's (-x, +y) corner, rows going down -y.
      const RenderTexture& tex = scene.textures[p.texture_id];
      const double hx = p.half_size_m.x(), hy = p.half_size_m.y();
      H = face_homography(T_cg * Vec3(-hx, hy, sc.textured_face_z_m), ex, -ey, ez,
                          tex.width_texels / (2.0 * hx), tex.height_texels / (2.0 * hy));
    }
    if (has_grid) {
      const Vec3 crossing = T_cg * Vec3(p.grid.origin_x_m, p.grid.origin_y_m, sc.textured_face_z_m);
      G = face_homography(crossing, ex, ey, ez, 1.0 / p.grid.pitch_m, 1.0 / p.grid.pitch_m);
    }
    const float bias = p.decal ? kDecalDepthBias : 1.0f;

    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Vec3& a = vertices[mesh.triangles[t][0]];
      const Vec3& b = vertices[mesh.triangles[t][1]];
      const Vec3& c = vertices[mesh.triangles[t][2]];
      Vec3 n = (b - a).cross(c - a);
      if (n.dot(a) >= 0.0) continue;  // faces away from the camera
      const double norm = n.norm();
      if (norm == 0.0) continue;
      n /= norm;
      TriangleShade s;
      s.base = p.albedo * ambient;
      for (std::size_t l = 0; l < light_count; ++l) {
        const double cosine = -n.dot(light_direction[l]);
        if (cosine <= 0.0) continue;
        s.lit[l] = true;
        s.diffuse[l] = scaled(p.albedo * light_rgb[l], cosine);
        const double tangent = std::sqrt(std::max(0.0, 1.0 - cosine * cosine)) / cosine;
        s.shadow_bias_m[l] = static_cast<float>(
            std::min(kShadowBiasMaxM,
                     kShadowBiasM + kShadowSlopeTexels * shadow_maps[l].texel_m() * tangent));
      }
      s.normal = n.cast<float>();
      s.specular = p.specular;
      s.shininess = p.shininess;
      const bool on_face = mesh.textured[t];
      if (has_texture && on_face) {
        s.texture = p.texture_id;
        s.H = H;
      }
      if (has_grid && on_face) {
        s.grid = true;
        for (std::size_t k = 0; k < G.size(); ++k) s.G[k] = static_cast<float>(G[k]);
        s.grid_half_line = static_cast<float>(0.5 * p.grid.line_width_m / p.grid.pitch_m);
        s.grid_cached = use_grid_cache(s.G, s.grid_half_line);
        s.grid_line_ratio = {ratio(p.grid.line_albedo.r, p.albedo.r),
                             ratio(p.grid.line_albedo.g, p.albedo.g),
                             ratio(p.grid.line_albedo.b, p.albedo.b)};
      }
      shades.push_back(s);
      raster.draw(a, b, c, static_cast<std::uint32_t>(shades.size() - 1), bias);
    }
  }

  // The pixel's colour on a textured face: the mean over n x n samples (through the face
  // homography) of the encoded colour. Filtering the encoded values, not the linear ones, keeps a
  // half-covered pixel at the mid grey between ink and paper, where a tag detector's threshold puts
  // the edge; filtering linear light would move every tag edge about 0.2 px into the black cells.
  std::array<std::uint8_t, 3> textured_colour(const LinearRgb& linear, const Homography& H,
                                              const RenderTexture& tex, int x, int y) const {
    const int n = options.tag_supersampling;
    // Texel coordinates at the pixel centre and their derivatives; across one pixel the homography
    // is affine to within a few 1e-6 texel at the distances a camera sees tags.
    const double w = H[6] * x + H[7] * y + H[8];
    const double col0 = (H[0] * x + H[1] * y + H[2]) / w;
    const double row0 = (H[3] * x + H[4] * y + H[5]) / w;
    const double col_x = (H[0] - col0 * H[6]) / w, col_y = (H[1] - col0 * H[7]) / w;
    const double row_x = (H[3] - row0 * H[6]) / w, row_y = (H[4] - row0 * H[7]) / w;
    const auto texel_at = [&](double ox, double oy) {
      const double col = col0 + col_x * ox + col_y * oy;
      const double row = row0 + row_x * ox + row_y * oy;
      // Truncation is the floor here: what it rounds up (-1 < v < 0) clamps to 0 either way.
      const int c = std::clamp(static_cast<int>(col), 0, tex.width_texels - 1);
      const int r = std::clamp(static_cast<int>(row), 0, tex.height_texels - 1);
      return static_cast<std::size_t>(r) * tex.width_texels + c;
    };
    // A pixel whose four corners fall in one texel lies wholly inside it (a texel is convex).
    const std::size_t corner = texel_at(-0.5, -0.5);
    if (corner == texel_at(0.5, -0.5) && corner == texel_at(-0.5, 0.5) &&
        corner == texel_at(0.5, 0.5)) {
      const float t = tex.texels[corner] * (1.0f / 255.0f);
      return {srgb(linear.b * t), srgb(linear.g * t), srgb(linear.r * t)};
    }
    std::array<std::uint32_t, 3> sum{};
    std::uint8_t last_texel = 0;
    std::array<std::uint8_t, 3> last{srgb(0.0f), srgb(0.0f), srgb(0.0f)};
    for (int j = 0; j < n; ++j) {
      const double oy = (j + 0.5) / n - 0.5;
      for (int i = 0; i < n; ++i) {
        const std::uint8_t texel = tex.texels[texel_at((i + 0.5) / n - 0.5, oy)];
        if (texel != last_texel) {  // neighbouring samples mostly share a texel: encode once
          const float t = texel * (1.0f / 255.0f);
          last = {srgb(linear.b * t), srgb(linear.g * t), srgb(linear.r * t)};
          last_texel = texel;
        }
        sum[0] += last[0];
        sum[1] += last[1];
        sum[2] += last[2];
      }
    }
    const std::uint32_t count = static_cast<std::uint32_t>(n * n);
    return {static_cast<std::uint8_t>((sum[0] + count / 2) / count),
            static_cast<std::uint8_t>((sum[1] + count / 2) / count),
            static_cast<std::uint8_t>((sum[2] + count / 2) / count)};
  }

  // The grid lines' coverage of the pixel's footprint (a box filter: each family's coverage along
  // its axis, combined as independent).
  static float grid_cover(const HomographyF& G, float half_line, int x, int y) {
    // In float: grid coordinates are tens of pitches, so 1e-6 of relative error is a micrometre.
    const float fx = static_cast<float>(x), fy = static_cast<float>(y);
    const float inv_w = 1.0f / (G[6] * fx + G[7] * fy + G[8]);
    const float a = (G[0] * fx + G[1] * fy + G[2]) * inv_w;
    const float b = (G[3] * fx + G[4] * fy + G[5]) * inv_w;
    const float half_a =
        0.5f * (std::abs((G[0] - a * G[6]) * inv_w) + std::abs((G[1] - a * G[7]) * inv_w)) + 1e-9f;
    const float half_b =
        0.5f * (std::abs((G[3] - b * G[6]) * inv_w) + std::abs((G[4] - b * G[7]) * inv_w)) + 1e-9f;
    const float ca = line_coverage(from_nearest_line(a), half_a, half_line);
    const float cb = line_coverage(from_nearest_line(b), half_b, half_line);
    return 1.0f - (1.0f - ca) * (1.0f - cb);
  }

  // The board and the camera stay put from frame to frame, so one grid's coverage of every
  // scratch pixel is kept and refilled only when its face moves in the image (at most once a
  // frame; a second grid is computed pixel by pixel). True if `G` is the one kept.
  bool use_grid_cache(const HomographyF& G, float half_line) {
    if (grid_cache_valid && G == grid_cache_homography && half_line == grid_cache_half_line)
      return true;
    if (grid_cache_filled_this_frame) return false;
    const int W = raster.width(), Hh = raster.height();
    grid_cache.resize(static_cast<std::size_t>(W) * Hh);  // allocates on the first frame only
    for (int y = 0; y < Hh; ++y) {
      for (int x = 0; x < W; ++x)
        grid_cache[static_cast<std::size_t>(y) * W + x] = grid_cover(G, half_line, x, y);
    }
    grid_cache_homography = G;
    grid_cache_half_line = half_line;
    grid_cache_valid = true;
    grid_cache_filled_this_frame = true;
    return true;
  }

  // Darkens `c` towards the line colour by the lines' coverage of scratch pixel (x, y).
  void apply_grid(const TriangleShade& s, int x, int y, LinearRgb& c) const {
    const float cover = s.grid_cached ? grid_cache[static_cast<std::size_t>(y) * raster.width() + x]
                                      : grid_cover(s.G, s.grid_half_line, x, y);
    if (cover <= 0.0f) return;
    c.r *= 1.0f - cover * (1.0f - s.grid_line_ratio.r);
    c.g *= 1.0f - cover * (1.0f - s.grid_line_ratio.g);
    c.b *= 1.0f - cover * (1.0f - s.grid_line_ratio.b);
  }

  // The scratch (pinhole) image's colour: ambient, each lamp where it is not shadowed, the lamps'
  // highlights, the grid lines and the tags' print, encoded to sRGB.
  void shade_scratch(const RenderScene& scene) {
    const int W = raster.width(), Hh = raster.height();
    const auto& ids = raster.ids();
    const auto& inv = raster.inverse_depth();
    std::array<Eigen::Vector3f, kMaxRenderLights> to_light;
    for (std::size_t l = 0; l < light_count; ++l) to_light[l] = -light_direction[l].cast<float>();
    const float fx_inv = static_cast<float>(K_inv(0, 0)), fy_inv = static_cast<float>(K_inv(1, 1));
    const float cx_n = static_cast<float>(K_inv(0, 2)), cy_n = static_cast<float>(K_inv(1, 2));
    // Row by row: the linear colour of every pixel (blue, green, red), then one tight loop encodes
    // the row, then the textured pixels are filtered over their texels.
    float* linear = linear_bgr_row.data();
    for (int y = 0; y < Hh; ++y) {
      std::uint8_t* row = scratch_bgr.ptr<std::uint8_t>(y);
      textured_x.clear();
      for (int x = 0; x < W; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        const std::uint32_t id = ids[i];
        LinearRgb c = scene.background;
        if (id != detail::kNoTriangle) {
          const TriangleShade& s = shades[id];
          c = s.base;
          for (std::size_t l = 0; l < light_count; ++l) {
            if (!s.lit[l]) continue;
            const float visible = shadow_maps[l].visibility(x, y, inv[i], s.shadow_bias_m[l]);
            if (visible <= 0.0f) continue;
            add_scaled(c, s.diffuse[l], visible);
            if (s.specular > 0.0f) {
              const Eigen::Vector3f view =
                  -Eigen::Vector3f(x * fx_inv + cx_n, y * fy_inv + cy_n, 1.0f).normalized();
              const float n_h = s.normal.dot((view + to_light[l]).normalized());
              if (n_h > 0.0f)
                add_scaled(c, light_rgb[l], visible * s.specular * power(n_h, s.shininess));
            }
          }
          if (s.grid) apply_grid(s, x, y, c);
          if (s.texture != kNoTexture) textured_x.push_back(x);  // reserved: no allocation
        }
        linear[3 * x + 0] = c.b;
        linear[3 * x + 1] = c.g;
        linear[3 * x + 2] = c.r;
      }
      for (int k = 0; k < 3 * W; ++k) row[k] = srgb(linear[k]);
      for (const int x : textured_x) {
        const TriangleShade& s = shades[ids[static_cast<std::size_t>(y) * W + x]];
        const LinearRgb c{linear[3 * x + 2], linear[3 * x + 1], linear[3 * x + 0]};
        const std::array<std::uint8_t, 3> bgr =
            textured_colour(c, s.H, scene.textures[s.texture], x, y);
        row[3 * x + 0] = bgr[0];
        row[3 * x + 1] = bgr[1];
        row[3 * x + 2] = bgr[2];
      }
    }
  }

  // Defocus, then the lens: each output pixel samples the scratch image where its ray falls; then
  // the sensor's noise.
  void resolve_colour(const RenderScene& scene, std::uint64_t key, camera::Frame& out) {
    const cv::Mat* source = &scratch_bgr;
    if (options.defocus_sigma_px > 0.0) {
      const int k = 2 * static_cast<int>(std::ceil(2.0 * options.defocus_sigma_px)) + 1;
      cv::GaussianBlur(scratch_bgr, blurred_bgr, cv::Size(k, k), options.defocus_sigma_px,
                       options.defocus_sigma_px, cv::BORDER_REPLICATE);
      source = &blurred_bgr;
    }
    const cv::Scalar background(srgb(scene.background.b), srgb(scene.background.g),
                                srgb(scene.background.r));
    cv::remap(*source, out.color_bgr, lens.map_xy(), lens.map_fraction(), cv::INTER_LINEAR,
              cv::BORDER_CONSTANT, background);
    if (!options.sensor_noise || config.colour.noise_rms_dn <= 0.0) return;
    const int W = out.color_bgr.cols, Hh = out.color_bgr.rows;
    const std::uint64_t colour_key = detail::mix64(key ^ 0xc01005eedull);
    std::int16_t* noise = colour_noise_row.data();
    for (int y = 0; y < Hh; ++y) {
      // The hash and its table lookups first, then a plain saturating add over the row (which the
      // compiler vectorises).
      const std::uint64_t row_key = colour_key + static_cast<std::uint64_t>(y) * W;
      for (int x = 0; x < W; ++x) {
        const std::uint64_t bits = detail::mix64(row_key + static_cast<std::uint64_t>(x));
        for (int c = 0; c < 3; ++c) {
          noise[3 * x + c] = colour_noise_dn[(bits >> (detail::NormalQuantiles::kBits * c)) &
                                             detail::NormalQuantiles::kMask];
        }
      }
      std::uint8_t* row = out.color_bgr.ptr<std::uint8_t>(y);
      for (int k = 0; k < 3 * W; ++k) {
        const int v = row[k] + noise[k];
        row[k] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
      }
    }
  }

  // The true depth of each output pixel through the lens: inverse depth interpolated between the
  // four scratch pixels around its ray where they lie on one surface (exact for a plane), the
  // nearest of them across an edge.
  void resolve_true_depth() {
    const auto& inv = raster.inverse_depth();
    const std::size_t Ws = static_cast<std::size_t>(raster.width());
    const auto& index = lens.index();
    const auto& fx = lens.fraction_x();
    const auto& fy = lens.fraction_y();
    float* depth = true_depth.ptr<float>(0);  // continuous
    float* inverse = true_inverse_depth.ptr<float>(0);
    for (std::size_t i = 0; i < index.size(); ++i) {
      const std::size_t k = static_cast<std::size_t>(index[i]);
      const float w00 = inv[k], w10 = inv[k + 1], w01 = inv[k + Ws], w11 = inv[k + Ws + 1];
      const float lo = std::min({w00, w10, w01, w11}), hi = std::max({w00, w10, w01, w11});
      const float ax = fx[i], ay = fy[i];
      float w;
      if (lo > 0.0f && hi - lo < kSameSurface * lo) {
        w = (w00 * (1.0f - ax) + w10 * ax) * (1.0f - ay) + (w01 * (1.0f - ax) + w11 * ax) * ay;
      } else {
        w = ay < 0.5f ? (ax < 0.5f ? w00 : w10) : (ax < 0.5f ? w01 : w11);
      }
      inverse[i] = w;
    }
    // Apart from the gathers above, so the divisions go four at a time.
    for (std::size_t i = 0; i < index.size(); ++i) {
      const float w = inverse[i];
      const float z = 1.0f / (w > 0.0f ? w : 1.0f);  // no division by 0 to branch around
      depth[i] = w > 0.0f ? z : 0.0f;
    }
  }

  // The D435's depth from the true depth, in passes over each row: the per-pixel hash's Gaussian
  // (a table), then the sensor's error plane, noise and disparity steps and the test for a depth
  // step beside the pixel as plain float loops (vectorised), then the rare pixels beside a step
  // (holes and flying pixels) and the disparity table.
  void resolve_depth(const RenderScene& scene, std::uint64_t key, camera::Frame& out) {
    const camera::DepthModel& m = config.depth;
    const camera::Intrinsics& in = config.intrinsics;
    const int W = in.width_px, Hh = in.height_px;
    const float min_z = static_cast<float>(m.min_range_m),
                max_z = static_cast<float>(m.max_range_m);
    const float step = static_cast<float>(m.edge_step_m);
    const bool sensor = options.sensor_noise;
    const float sigma_1m = sensor ? static_cast<float>(m.noise_rms_at_1m_m) : 0.0f;
    const float holes = sensor ? static_cast<float>(m.edge_hole_fraction) : 0.0f;
    const float flying = sensor ? detail::kFlyingPixelFraction : 0.0f;
    const bool edges = holes > 0.0f || flying > 0.0f;
    const RenderDepthError& e = scene.depth_error;
    const float offset = sensor ? static_cast<float>(e.offset_m) : 0.0f;
    const float tilt_x = sensor ? static_cast<float>(std::tan(e.tilt_x_rad) / in.fx_px) : 0.0f;
    const float tilt_y = sensor ? static_cast<float>(std::tan(e.tilt_y_rad) / in.fy_px) : 0.0f;
    const float cx = static_cast<float>(in.cx_px), cy = static_cast<float>(in.cy_px);
    const std::uint64_t depth_key = detail::mix64(key ^ 0xde9740ull);
    float* gauss = depth_gauss_row.data();
    float* sensed = depth_sensed_row.data();
    std::uint8_t* near_step = depth_step_row.data();
    // The inverse of the sensed depth for true depth z_true (inverse w) read as z: the error
    // plane, then the noise; 1 / z from w: 1 / (z_true (1 + d)) with d = (z - z_true) w a few per
    // cent at most, to third order (1e-6 of the depth).
    const auto sensed_inverse = [&](float z, float z_true, float w, float x, float tilt_row,
                                    float n) {
      z += offset + z * (tilt_x * (x - cx) + tilt_row);
      z += sigma_1m * z * z * n;
      const float d = (z - z_true) * w;
      return w * (1.0f - d * (1.0f - d * (1.0f - d)));
    };
    // Whether a neighbour's depth may make this pixel a hole or a flying pixel (a superset of
    // both tests below; off the image a neighbour counts as the pixel itself).
    const auto beside_step = [step](float z, float zl, float zr, float zu, float zd) {
      const float nearer = z - step;
      bool any = false;
      for (const float zn : {zl, zr, zu, zd})
        any |= (zn <= 0.0f) | (zn < nearer) | (std::abs(zn - z) > step);
      return static_cast<std::uint8_t>(any);
    };
    for (int y = 0; y < Hh; ++y) {
      const float* z_row = true_depth.ptr<float>(y);
      const float* w_row = true_inverse_depth.ptr<float>(y);
      const float* above = y > 0 ? true_depth.ptr<float>(y - 1) : nullptr;
      const float* below = y + 1 < Hh ? true_depth.ptr<float>(y + 1) : nullptr;
      std::uint16_t* out_row = out.depth_mm.ptr<std::uint16_t>(y);
      const std::uint64_t row_key = depth_key + static_cast<std::uint64_t>(y) * W;
      if (sensor) {
        for (int x = 0; x < W; ++x)
          gauss[x] = normal(detail::mix64(row_key + static_cast<std::uint64_t>(x)) >> 40);
        const float tilt_row = tilt_y * (static_cast<float>(y) - cy);
        for (int x = 0; x < W; ++x) {
          sensed[x] = sensed_inverse(z_row[x], z_row[x], w_row[x], static_cast<float>(x), tilt_row,
                                     gauss[x]);
        }
      }
      if (edges && W < 2) {
        near_step[0] = 1;  // the full test below handles a one-pixel row
      } else if (edges) {
        const float* up = above != nullptr ? above : z_row;
        const float* down = below != nullptr ? below : z_row;
        near_step[0] = beside_step(z_row[0], z_row[0], z_row[1], up[0], down[0]);
        for (int x = 1; x + 1 < W; ++x)
          near_step[x] = beside_step(z_row[x], z_row[x - 1], z_row[x + 1], up[x], down[x]);
        near_step[W - 1] =
            beside_step(z_row[W - 1], z_row[W - 2], z_row[W - 1], up[W - 1], down[W - 1]);
      }
      for (int x = 0; x < W; ++x) {
        float z = z_row[x];
        if (z <= 0.0f || z < min_z || z > max_z) {
          out_row[x] = 0;
          continue;
        }
        if (edges && near_step[x] != 0) {
          // The far side of a depth step (or the rim of what was drawn) loses its return; a pixel
          // on either side of a step may read a depth in between.
          const std::uint64_t bits = detail::mix64(row_key + static_cast<std::uint64_t>(x));
          const float zl = x > 0 ? z_row[x - 1] : z, zr = x + 1 < W ? z_row[x + 1] : z;
          const float zu = above != nullptr ? above[x] : z, zd = below != nullptr ? below[x] : z;
          const float nearer = z - step;
          const bool far_side = (zl <= 0.0f) | (zr <= 0.0f) | (zu <= 0.0f) | (zd <= 0.0f) |
                                (zl < nearer) | (zr < nearer) | (zu < nearer) | (zd < nearer);
          // The neighbour across the largest step (beyond `step`), 0 for none.
          float across = 0.0f, largest = step;
          for (const float zn : {zl, zr, zu, zd}) {
            const float d = zn > 0.0f ? std::abs(zn - z) : 0.0f;
            across = d > largest ? zn : across;
            largest = d > largest ? d : largest;
          }
          if (far_side && detail::uniform_from_bits(bits << 24) < holes) {  // bits 16..39
            out_row[x] = 0;
            continue;
          }
          if (across > 0.0f) {
            const std::uint64_t more = detail::mix64(bits);
            if (detail::uniform_from_bits(more) < flying) {
              const float t = 0.15f + 0.7f * detail::uniform_from_bits(more << 24);
              z += t * (across - z);
              sensed[x] = sensed_inverse(z, z_row[x], w_row[x], static_cast<float>(x),
                                         tilt_y * (static_cast<float>(y) - cy), gauss[x]);
            }
          }
        }
        if (sensor) z = quantise.from_inverse(sensed[x]);
        const float counts = z * static_cast<float>(1.0 / camera::kDepthUnitM) + 0.5f;
        out_row[x] = static_cast<std::uint16_t>(std::min(std::max(1.0f, counts), 65535.0f));
      }
    }
  }

  void render(const RenderScene& scene, const Transform& T_world_camera, TimePoint now,
              camera::Frame& out) {
    out.allocate(config.intrinsics);
    out.time = now;
    raster.clear();
    shades.clear();
    grid_cache_filled_this_frame = false;
    const Transform T_cw = T_world_camera.inverse();
    const LinearRgb ambient =
        light_colour(scene.ambient_intensity, scene.ambient_colour_temperature_k);
    light_count = 0;
    for (const RenderLight& l : scene.lights) {
      const double len = l.direction_world.norm();
      if (len == 0.0 || light_count == kMaxRenderLights) continue;
      if (shadow_maps.size() <= light_count) shadow_maps.emplace_back();  // first frame only
      detail::ShadowMap& map = shadow_maps[light_count];
      map.build(scene, l.direction_world / len, meshes);
      map.set_view(T_world_camera, K_inv);
      light_direction[light_count] = T_cw.linear() * (l.direction_world / len);
      light_rgb[light_count] = light_colour(l.intensity, l.colour_temperature_k);
      ++light_count;
    }
    for (const RenderPrimitive& p : scene.primitives) draw_primitive(scene, p, T_cw, ambient);

    const std::uint64_t key =
        detail::mix64(options.seed ^ detail::mix64(static_cast<std::uint64_t>(now.count())));
    shade_scratch(scene);
    resolve_colour(scene, key, out);
    resolve_true_depth();
    resolve_depth(scene, key, out);
  }

  camera::CameraConfig config;
  RenderOptions options;
  detail::LensMaps lens;
  detail::Rasterizer raster;
  detail::UnitMeshes meshes;
  detail::SrgbEncoder srgb;
  detail::NormalQuantiles normal;
  detail::StereoQuantiser quantise;
  std::array<std::int16_t, 1u << detail::NormalQuantiles::kBits> colour_noise_dn{};
  Mat3 K_inv;  // of the scratch (pinhole) image
  cv::Mat scratch_bgr;
  cv::Mat blurred_bgr;
  cv::Mat true_depth;
  cv::Mat true_inverse_depth;
  std::vector<TriangleShade> shades;
  std::vector<Vec3> vertices;
  std::size_t light_count = 0;
  std::array<Vec3, kMaxRenderLights> light_direction{};  // camera frame, the way the light goes
  std::array<LinearRgb, kMaxRenderLights> light_rgb{};
  std::vector<detail::ShadowMap> shadow_maps;
  std::vector<float> grid_cache;      // per scratch pixel
  std::vector<float> linear_bgr_row;  // one scratch row, 3 a pixel
  std::vector<int> textured_x;        // the row's pixels on a textured face
  // One output row each, for the sensor passes.
  std::vector<std::int16_t> colour_noise_row;  // 3 a pixel
  std::vector<float> depth_gauss_row;
  std::vector<float> depth_sensed_row;
  std::vector<std::uint8_t> depth_step_row;
  HomographyF grid_cache_homography{};
  float grid_cache_half_line = -1.0f;
  bool grid_cache_valid = false;
  bool grid_cache_filled_this_frame = false;
};

CameraRenderer::CameraRenderer(const camera::CameraConfig& config, RenderOptions options)
    : impl_(std::make_unique<Impl>(config, options)) {}
CameraRenderer::~CameraRenderer() = default;

void CameraRenderer::render(const RenderScene& scene, const Transform& T_world_camera,
                            TimePoint now, camera::Frame& out) {
  impl_->render(scene, T_world_camera, now, out);
}

const cv::Mat& CameraRenderer::true_depth_m() const {
  return impl_->true_depth;
}
const camera::CameraConfig& CameraRenderer::config() const {
  return impl_->config;
}

}  // namespace armlab::sim
