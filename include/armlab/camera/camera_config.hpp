#pragma once
// config/camera.yaml: the camera's resolution, pinhole intrinsics and frame rate, and the noise
// model the simulated camera reproduces (RealSense D435 style). Read through the config layer;
// every problem is a file:line:column diagnostic, unknown keys get the nearest known one.
// Set-up only (allocates); throws ConfigError.

#include <filesystem>
#include <string>

#include "armlab/camera/frame.hpp"
#include "armlab/core/config.hpp"

namespace armlab::camera {

// How the simulated depth departs from the truth. Noise is Gaussian with an RMS that grows with the
// square of the distance (stereo depth error), values are rounded to the depth unit, and pixels
// next to a depth step are lost (the stereo matcher's holes at object edges).
struct DepthModel {
  double min_range_m = 0.2;  // nearer returns read 0
  double max_range_m = 3.0;  // farther returns read 0
  double noise_rms_at_1m_m = 0.0015;
  double edge_step_m = 0.012;       // a neighbour this much farther or nearer marks an edge
  double edge_hole_fraction = 0.6;  // share of edge pixels that read 0
};

// The simulated colour sensor.
struct ColourModel {
  double noise_rms_dn = 1.5;        // per-channel noise in 8-bit counts
  double exposure = 1.0;            // gain from irradiance to the sensor's full scale
  double white_balance_k = 5500.0;  // a light of this colour temperature renders neutral grey
  // Linear signal (fraction of full scale) that reads black: the image pipeline's black clamp and
  // contrast toe. It crushes weak channels, which is why in shade orange turns red.
  double black_level = 0.03;
};

struct CameraConfig {
  std::string model;  // e.g. "RealSense D435"
  Intrinsics intrinsics;
  double frame_rate_hz = 30.0;
  DepthModel depth;
  ColourModel colour;

  // Throws ConfigError naming the field and value when something is out of range.
  void validate() const;
};

CameraConfig read_camera_config(config::Map& root);
// A `distortion: {k1, k2, p1, p2, k3}` map (missing terms are 0); ranges are checked by validate().
Distortion read_distortion(config::Map map);
CameraConfig load_camera_config(const std::filesystem::path& path);

}  // namespace armlab::camera
