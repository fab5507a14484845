#include "armlab/sim_camera/camera_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "armlab/core/errors.hpp"
#include "sim_camera/meshes.hpp"
#include "sim_camera/rasterizer.hpp"
#include "sim_camera/sensor_model.hpp"

namespace armlab::sim {
namespace {

constexpr double kNearPlaneM = 0.02;
constexpr float kDecalDepthBias = 1.000002f;  // ~2 um nearer at 1 m

struct TriangleShade {
  std::array<std::uint8_t, 3> bgr{};  // the flat colour, encoded
  LinearRgb linear;                   // the shaded colour before the texture
  int texture = kNoTexture;
  // Pixel (x, y, 1) to (column w, row w, w) of the texture: a homography per textured face.
  std::array<double, 9> H{};
};

LinearRgb operator*(const LinearRgb& a, const LinearRgb& b) {
  return {a.r * b.r, a.g * b.g, a.b * b.b};
}
LinearRgb scaled(const LinearRgb& a, double s) {
  return {static_cast<float>(a.r * s), static_cast<float>(a.g * s), static_cast<float>(a.b * s)};
}
void accumulate(LinearRgb& into, const LinearRgb& a) {
  into.r += a.r;
  into.g += a.g;
  into.b += a.b;
}

}  // namespace

struct CameraRenderer::Impl {
  Impl(const camera::CameraConfig& c, RenderOptions o)
      : config(c), options(o), meshes(o.round_segments), srgb(c.colour.black_level) {
    config.validate();
    if (options.tag_supersampling < 1 || options.tag_supersampling > 16) {
      throw ArmlabError("CameraRenderer: tag_supersampling " +
                        std::to_string(options.tag_supersampling) + " must be within 1..16");
    }
    if (options.round_segments < 6) {
      throw ArmlabError("CameraRenderer: round_segments " + std::to_string(options.round_segments) +
                        " must be at least 6");
    }
    const camera::Intrinsics& in = config.intrinsics;
    raster.reset(in, kNearPlaneM);
    true_depth.create(in.height_px, in.width_px, CV_32FC1);
    K_inv << 1.0 / in.fx_px, 0.0, -in.cx_px / in.fx_px, 0.0, 1.0 / in.fy_px, -in.cy_px / in.fy_px,
        0.0, 0.0, 1.0;
    // Colour noise in whole counts: adding a rounded Gaussian to an integer value is the same as
    // rounding the noisy value.
    for (std::size_t k = 0; k < colour_noise_dn.size(); ++k) {
      const double v = std::round(normal(k) * config.colour.noise_rms_dn);
      colour_noise_dn[k] = static_cast<std::int16_t>(std::clamp(v, -255.0, 255.0));
    }
    shades.reserve(4096);
    vertices.reserve(1024);
    lights.reserve(8);
  }

  LinearRgb light_colour(double intensity, double kelvin) const {
    const LinearRgb wb = detail::black_body_rgb(config.colour.white_balance_k);
    const LinearRgb c = detail::black_body_rgb(kelvin);
    const double gain = intensity * config.colour.exposure;
    return {static_cast<float>(c.r / wb.r * gain), static_cast<float>(c.g / wb.g * gain),
            static_cast<float>(c.b / wb.b * gain)};
  }

  // Texture homography of a primitive's textured face (see TriangleShade::H).
  std::array<double, 9> face_homography(const RenderPrimitive& p, const Transform& T_cg,
                                        const RenderTexture& tex, double face_z) const {
    const double hx = p.half_size_m.x(), hy = p.half_size_m.y();
    const Vec3 o = T_cg * Vec3(-hx, hy, face_z);  // texel (0, 0) corner
    const Vec3 ex = T_cg.linear() * Vec3::UnitX();
    const Vec3 ey = -(T_cg.linear() * Vec3::UnitY());
    const Vec3 n = T_cg.linear() * Vec3::UnitZ();
    const double kx = tex.width_texels / (2.0 * hx), ky = tex.height_texels / (2.0 * hy);
    // For a pixel ray r: column = A.r / n.r, row = B.r / n.r (intersecting the face plane).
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
    vertices.resize(mesh.vertices.size());
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      Vec3 local = sc.scale.cwiseProduct(mesh.vertices[i]);
      local.z() += mesh.shift[i] * sc.shift_m;
      vertices[i] = T_cg * local;
    }
    const bool has_texture = p.texture_id >= 0 &&
                             p.texture_id < static_cast<int>(scene.textures.size()) &&
                             (p.shape == RenderShape::kPlane || p.shape == RenderShape::kBox);
    std::array<double, 9> H{};
    if (has_texture)
      H = face_homography(p, T_cg, scene.textures[p.texture_id], sc.textured_face_z_m);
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
      LinearRgb irradiance = ambient;
      for (const auto& [direction, colour] : lights) {
        const double cosine = -n.dot(direction);
        if (cosine > 0.0) accumulate(irradiance, scaled(colour, cosine));
      }
      TriangleShade s;
      s.linear = p.albedo * irradiance;
      s.bgr = {srgb(s.linear.b), srgb(s.linear.g), srgb(s.linear.r)};
      if (has_texture && mesh.textured[t]) {
        s.texture = p.texture_id;
        s.H = H;
      }
      shades.push_back(s);
      raster.draw(a, b, c, static_cast<std::uint32_t>(shades.size() - 1), bias);
    }
  }

  // The pixel's colour on a textured face: the mean over n x n samples (through the face
  // homography) of the encoded colour. Filtering the encoded values, not the linear ones, keeps a
  // half-covered pixel at the mid grey between ink and paper, where a tag detector's threshold puts
  // the edge; filtering linear light would move every tag edge about 0.2 px into the black cells.
  std::array<std::uint8_t, 3> textured_colour(const TriangleShade& s, const RenderTexture& tex,
                                              int x, int y) const {
    const int n = options.tag_supersampling;
    const auto& H = s.H;
    // Texel coordinates at the pixel centre and their derivatives; across one pixel the homography
    // is affine to within a few 1e-6 texel at the distances a camera sees tags.
    const double w = H[6] * x + H[7] * y + H[8];
    const double col0 = (H[0] * x + H[1] * y + H[2]) / w;
    const double row0 = (H[3] * x + H[4] * y + H[5]) / w;
    const double col_x = (H[0] - col0 * H[6]) / w, col_y = (H[1] - col0 * H[7]) / w;
    const double row_x = (H[3] - row0 * H[6]) / w, row_y = (H[4] - row0 * H[7]) / w;
    std::array<std::uint32_t, 3> sum{};
    for (int j = 0; j < n; ++j) {
      const double oy = (j + 0.5) / n - 0.5;
      for (int i = 0; i < n; ++i) {
        const double ox = (i + 0.5) / n - 0.5;
        const double col = col0 + col_x * ox + col_y * oy;
        const double row = row0 + row_x * ox + row_y * oy;
        const int c = std::clamp(static_cast<int>(std::floor(col)), 0, tex.width_texels - 1);
        const int r = std::clamp(static_cast<int>(std::floor(row)), 0, tex.height_texels - 1);
        const float t =
            tex.texels[static_cast<std::size_t>(r) * tex.width_texels + c] * (1.0f / 255.0f);
        sum[0] += srgb(s.linear.b * t);
        sum[1] += srgb(s.linear.g * t);
        sum[2] += srgb(s.linear.r * t);
      }
    }
    const std::uint32_t count = static_cast<std::uint32_t>(n * n);
    return {static_cast<std::uint8_t>((sum[0] + count / 2) / count),
            static_cast<std::uint8_t>((sum[1] + count / 2) / count),
            static_cast<std::uint8_t>((sum[2] + count / 2) / count)};
  }

  void resolve_colour(const RenderScene& scene, std::uint64_t key, camera::Frame& out) {
    const int W = raster.width(), Hh = raster.height();
    const auto& ids = raster.ids();
    const auto& inv = raster.inverse_depth();
    const std::array<std::uint8_t, 3> background = {
        srgb(scene.background.b), srgb(scene.background.g), srgb(scene.background.r)};
    const bool noise = options.sensor_noise && config.colour.noise_rms_dn > 0.0;
    const std::uint64_t colour_key = detail::mix64(key ^ 0xc01005eedull);
    for (int y = 0; y < Hh; ++y) {
      std::uint8_t* row = out.color_bgr.ptr<std::uint8_t>(y);
      float* depth = true_depth.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        const std::uint32_t id = ids[i];
        std::array<std::uint8_t, 3> bgr = background;
        if (id == detail::kNoTriangle) {
          depth[x] = 0.0f;
        } else {
          const TriangleShade& s = shades[id];
          if (s.texture == kNoTexture) {
            bgr = s.bgr;
          } else {
            bgr = textured_colour(s, scene.textures[s.texture], x, y);
          }
          depth[x] = 1.0f / inv[i];
        }
        if (noise) {
          const std::uint64_t bits = detail::mix64(colour_key + i);
          for (int c = 0; c < 3; ++c) {
            const int v = bgr[c] + colour_noise_dn[(bits >> (detail::NormalQuantiles::kBits * c)) &
                                                   detail::NormalQuantiles::kMask];
            bgr[c] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
          }
        }
        row[3 * x + 0] = bgr[0];
        row[3 * x + 1] = bgr[1];
        row[3 * x + 2] = bgr[2];
      }
    }
  }

  void resolve_depth(std::uint64_t key, camera::Frame& out) {
    const camera::DepthModel& m = config.depth;
    const int W = raster.width(), Hh = raster.height();
    const float min_z = static_cast<float>(m.min_range_m),
                max_z = static_cast<float>(m.max_range_m);
    const float step = static_cast<float>(m.edge_step_m);
    const float sigma_1m = options.sensor_noise ? static_cast<float>(m.noise_rms_at_1m_m) : 0.0f;
    const float holes = options.sensor_noise ? static_cast<float>(m.edge_hole_fraction) : 0.0f;
    const std::uint64_t depth_key = detail::mix64(key ^ 0xde9740ull);
    for (int y = 0; y < Hh; ++y) {
      const float* z_row = true_depth.ptr<float>(y);
      std::uint16_t* out_row = out.depth_mm.ptr<std::uint16_t>(y);
      for (int x = 0; x < W; ++x) {
        const float z = z_row[x];
        if (z <= 0.0f || z < min_z || z > max_z) {
          out_row[x] = 0;
          continue;
        }
        const std::uint64_t bits = detail::mix64(depth_key + static_cast<std::uint64_t>(y) * W + x);
        if (holes > 0.0f) {
          // The far side of a depth step (or the rim of what was drawn) loses its return.
          bool edge = false;
          const std::array<std::pair<int, int>, 4> around = {
              {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}}};
          for (const auto& [nx, ny] : around) {
            if (nx < 0 || ny < 0 || nx >= W || ny >= Hh) continue;
            const float zn = true_depth.ptr<float>(ny)[nx];
            if (zn <= 0.0f || zn < z - step) edge = true;
          }
          if (edge && detail::uniform_from_bits(bits << 24) < holes) {  // bits 16..39
            out_row[x] = 0;
            continue;
          }
        }
        const float noisy = z + sigma_1m * z * z * normal(bits >> 40);
        const float counts = noisy * static_cast<float>(1.0 / camera::kDepthUnitM) + 0.5f;
        out_row[x] = static_cast<std::uint16_t>(
            counts < 1.0f ? 1.0f : (counts > 65535.0f ? 65535.0f : counts));
      }
    }
  }

  void render(const RenderScene& scene, const Transform& T_world_camera, TimePoint now,
              camera::Frame& out) {
    out.allocate(config.intrinsics);
    out.time = now;
    raster.clear();
    shades.clear();
    const Transform T_cw = T_world_camera.inverse();
    const LinearRgb ambient =
        light_colour(scene.ambient_intensity, scene.ambient_colour_temperature_k);
    lights.clear();
    for (const RenderLight& l : scene.lights) {
      const double len = l.direction_world.norm();
      if (len == 0.0) continue;
      lights.emplace_back(T_cw.linear() * (l.direction_world / len),
                          light_colour(l.intensity, l.colour_temperature_k));
    }
    for (const RenderPrimitive& p : scene.primitives) draw_primitive(scene, p, T_cw, ambient);

    const std::uint64_t key =
        detail::mix64(options.seed ^ detail::mix64(static_cast<std::uint64_t>(now.count())));
    resolve_colour(scene, key, out);
    resolve_depth(key, out);
  }

  camera::CameraConfig config;
  RenderOptions options;
  detail::Rasterizer raster;
  detail::UnitMeshes meshes;
  detail::SrgbEncoder srgb;
  detail::NormalQuantiles normal;
  std::array<std::int16_t, 1u << detail::NormalQuantiles::kBits> colour_noise_dn{};
  Mat3 K_inv;
  cv::Mat true_depth;
  std::vector<TriangleShade> shades;
  std::vector<Vec3> vertices;
  std::vector<std::pair<Vec3, LinearRgb>> lights;  // direction in the camera frame, colour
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
