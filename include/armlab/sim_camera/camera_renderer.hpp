#pragma once
// The simulated RGB-D camera: a small CPU rasterizer of a RenderScene (z-buffer, Lambert shading
// under the scene's lamps with a shadow map each, a Blinn-Phong highlight on shiny faces, the
// board's grid lines at their exact pixel coverage, area-filtered textures for the AprilTags) into
// a pinhole scratch image, then a slight defocus (Gaussian blur) and the lens (Brown-Conrady from
// camera.yaml, by remapping), giving the colour image and the depth aligned to it, with a
// RealSense-like sensor model: depth noise growing with the square of the distance, the D435's
// disparity steps (depth resolution coarsening with distance), holes and flying pixels at depth
// edges, the scene's depth plane error (RenderDepthError), colour noise, fixed white balance (so a
// warm dim light tints the scene as it does on the real cell). docs/sim/camera.md has the model.
//
// Why a rasterizer and not MuJoCo's OSMesa renderer: facts/sim.md measured 23-29 ms a 640x480
// frame with OSMesa (without shadows or a lens); this renderer draws the board, four tags, a dozen
// blocks and an arm of six links with shadows, lens and sensor model on one core in the time
// bench/sim_camera/render_bench.cpp reports (docs/sim/camera.md has the figures), and exactly the
// same pixels for the same inputs.
//
// Deterministic: the image is a function of (scene, camera pose, time, seed) only; the noise is
// drawn from a counter-based hash of the seed, the frame time and the pixel.
// Frames: T_world_camera is the optical frame (x right, y down, z forward) in the world, metres.
// Not thread-safe (one renderer per thread). render() makes no image-sized allocation once `out`
// has the right size and a scene has been drawn once (scratch buffers keep their capacity; the
// shadow maps are reserved on the first frame; OpenCV's blur keeps a few rows of its own).

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "armlab/camera/camera_config.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim {

struct RenderOptions {
  std::uint64_t seed = 1;
  int tag_supersampling = 4;  // n x n samples a pixel on textured faces (area filtering)
  int round_segments = 24;    // facets around a cylinder, sphere or capsule
  // false: exact colour and depth (still rounded to 8 bit / 1 mm): no noise, no disparity steps,
  // no holes or flying pixels, no depth plane error. The optics (shadows, defocus, lens) stay.
  bool sensor_noise = true;
  double defocus_sigma_px = 0.6;  // the slight blur of a lens focused near the board; 0 = sharp
};

class CameraRenderer {
 public:
  // Throws ConfigError if `config` does not validate, ArmlabError for bad options.
  CameraRenderer(const camera::CameraConfig& config, RenderOptions options = {});
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  // Draws `scene` seen from T_world_camera at time `now` into `out` (sized to the intrinsics if it
  // is not already); sets out.time = now and out.intrinsics. out.sequence is left to the caller.
  void render(const RenderScene& scene, const Transform& T_world_camera, TimePoint now,
              camera::Frame& out);

  // The depth of the last render before the sensor model: CV_32FC1, metres along the optical
  // axis, 0 where nothing was drawn, pixel for pixel with the output (through the lens). Ground
  // truth for tests and evaluations.
  const cv::Mat& true_depth_m() const;
  const camera::CameraConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::sim
