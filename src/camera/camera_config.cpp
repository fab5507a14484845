#include "armlab/camera/camera_config.hpp"

#include <cmath>
#include <sstream>

#include "camera/load_config.hpp"

namespace armlab::camera {
namespace {

void check(std::vector<ConfigDiagnostic>& out, bool ok, const std::string& field, double value,
           const std::string& rule) {
  if (ok) return;
  std::ostringstream msg;
  msg << "is " << value << ", must be " << rule;
  out.push_back(ConfigDiagnostic{"camera config", 0, 0, field, msg.str()});
}

}  // namespace

Distortion read_distortion(config::Map m) {
  Distortion d;
  // Radial terms beyond +-1 or tangential beyond +-0.1 are no camera lens (a typo or a unit slip).
  d.k1 = m.number_or("k1", Quantity::kDimensionless, 0.0);
  d.k2 = m.number_or("k2", Quantity::kDimensionless, 0.0);
  d.p1 = m.number_or("p1", Quantity::kDimensionless, 0.0);
  d.p2 = m.number_or("p2", Quantity::kDimensionless, 0.0);
  d.k3 = m.number_or("k3", Quantity::kDimensionless, 0.0);
  m.finish();
  return d;
}

void CameraConfig::validate() const {
  std::vector<ConfigDiagnostic> d;
  const Intrinsics& in = intrinsics;
  check(d, in.width_px > 0, "width", in.width_px, "> 0 px");
  check(d, in.height_px > 0, "height", in.height_px, "> 0 px");
  check(d, in.fx_px > 0.0, "intrinsics.fx", in.fx_px, "> 0 px");
  check(d, in.fy_px > 0.0, "intrinsics.fy", in.fy_px, "> 0 px");
  check(d, in.cx_px >= 0.0 && in.cx_px <= in.width_px, "intrinsics.cx", in.cx_px,
        "inside the image width");
  check(d, in.cy_px >= 0.0 && in.cy_px <= in.height_px, "intrinsics.cy", in.cy_px,
        "inside the image height");
  const Distortion& lens = in.distortion;
  check(d, std::abs(lens.k1) <= 1.0, "distortion.k1", lens.k1, "in [-1, 1]");
  check(d, std::abs(lens.k2) <= 1.0, "distortion.k2", lens.k2, "in [-1, 1]");
  check(d, std::abs(lens.k3) <= 1.0, "distortion.k3", lens.k3, "in [-1, 1]");
  check(d, std::abs(lens.p1) <= 0.1, "distortion.p1", lens.p1, "in [-0.1, 0.1]");
  check(d, std::abs(lens.p2) <= 0.1, "distortion.p2", lens.p2, "in [-0.1, 0.1]");
  check(d, frame_rate_hz > 0.0, "frame_rate", frame_rate_hz, "> 0 Hz");
  check(d, depth.min_range_m >= 0.0, "depth.min_range", depth.min_range_m, ">= 0 m");
  check(d, depth.max_range_m > depth.min_range_m, "depth.max_range", depth.max_range_m,
        "> depth.min_range");
  check(d, depth.max_range_m < 65.0, "depth.max_range", depth.max_range_m,
        "< 65 m (uint16 millimetres)");
  check(d, depth.noise_rms_at_1m_m >= 0.0, "depth.noise_rms_at_1m", depth.noise_rms_at_1m_m,
        ">= 0 m");
  check(d, depth.edge_step_m > 0.0, "depth.edge_step", depth.edge_step_m, "> 0 m");
  check(d, depth.edge_hole_fraction >= 0.0 && depth.edge_hole_fraction <= 1.0,
        "depth.edge_hole_fraction", depth.edge_hole_fraction, "in [0, 1]");
  check(d, colour.noise_rms_dn >= 0.0, "colour.noise_rms", colour.noise_rms_dn, ">= 0");
  check(d, colour.exposure > 0.0, "colour.exposure", colour.exposure, "> 0");
  check(d, colour.white_balance_k >= 1000.0 && colour.white_balance_k <= 20000.0,
        "colour.white_balance", colour.white_balance_k, "in [1000, 20000] K");
  check(d, colour.black_level >= 0.0 && colour.black_level < 0.5, "colour.black_level",
        colour.black_level, "in [0, 0.5)");
  if (!d.empty()) throw ConfigError(std::move(d));
}

CameraConfig read_camera_config(config::Map& root) {
  using config::Map;
  CameraConfig c;
  c.model = root.string_or("model", "");
  c.intrinsics.width_px = static_cast<int>(root.required("width").integer_in(1, 16384));
  c.intrinsics.height_px = static_cast<int>(root.required("height").integer_in(1, 16384));
  {
    Map m = root.required("intrinsics").map();
    c.intrinsics.fx_px = m.required("fx").number_in(Quantity::kDimensionless, 1.0, 1e5);
    c.intrinsics.fy_px = m.required("fy").number_in(Quantity::kDimensionless, 1.0, 1e5);
    c.intrinsics.cx_px = m.required("cx").number_in(Quantity::kDimensionless, 0.0, 16384.0);
    c.intrinsics.cy_px = m.required("cy").number_in(Quantity::kDimensionless, 0.0, 16384.0);
    m.finish();
  }
  if (auto v = root.optional("distortion")) c.intrinsics.distortion = read_distortion(v->map());
  if (auto v = root.optional("frame_rate"))
    c.frame_rate_hz = v->number_in(Quantity::kFrequency, 0.1, 1000.0);
  if (auto v = root.optional("depth")) {
    Map m = v->map();
    DepthModel& d = c.depth;
    d.min_range_m = m.number_or("min_range", Quantity::kLength, d.min_range_m);
    d.max_range_m = m.number_or("max_range", Quantity::kLength, d.max_range_m);
    d.noise_rms_at_1m_m = m.number_or("noise_rms_at_1m", Quantity::kLength, d.noise_rms_at_1m_m);
    d.edge_step_m = m.number_or("edge_step", Quantity::kLength, d.edge_step_m);
    d.edge_hole_fraction =
        m.number_or("edge_hole_fraction", Quantity::kDimensionless, d.edge_hole_fraction);
    m.finish();
  }
  if (auto v = root.optional("colour")) {
    Map m = v->map();
    ColourModel& k = c.colour;
    k.noise_rms_dn = m.number_or("noise_rms", Quantity::kDimensionless, k.noise_rms_dn);
    k.exposure = m.number_or("exposure", Quantity::kDimensionless, k.exposure);
    k.white_balance_k = m.number_or("white_balance", Quantity::kDimensionless, k.white_balance_k);
    k.black_level = m.number_or("black_level", Quantity::kDimensionless, k.black_level);
    m.finish();
  }
  return c;
}

CameraConfig load_camera_config(const std::filesystem::path& path) {
  CameraConfig c = detail::load_config_file(path, read_camera_config);
  c.validate();
  return c;
}

}  // namespace armlab::camera
