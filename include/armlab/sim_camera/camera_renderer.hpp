#pragma once
// The simulated RGB-D camera: a small CPU rasterizer of a RenderScene (z-buffer, flat Lambert
// shading under the scene's lights, area-filtered textures for the AprilTags) that gives the colour
// image and the depth aligned to it, with the camera's intrinsics and a RealSense-like sensor model
// (camera.yaml): depth noise growing with the square of the distance, holes at depth edges, colour
// noise, fixed white balance (so a warm dim light tints the scene as it does on the real cell).
//
// Why a rasterizer and not MuJoCo's OSMesa renderer: facts/sim.md measured 23-29 ms a 640x480
// frame with OSMesa; this renderer draws the board, four tags, a dozen blocks and an arm of six
// links with the sensor model in 4.5-6 ms of CPU on one core (3-4 ms without sensor noise;
// bench/sim/render_bench.cpp), and exactly the same pixels for the same inputs.
//
// Deterministic: the image is a function of (scene, camera pose, time, seed) only; the noise is
// drawn from a counter-based hash of the seed, the frame time and the pixel.
// Frames: T_world_camera is the optical frame (x right, y down, z forward) in the world, metres.
// Not thread-safe (one renderer per thread). render() does not allocate once `out` has the right
// size and the scene has been drawn once at its size (scratch buffers keep their capacity).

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
  bool sensor_noise = true;   // false: exact colour and depth (still rounded to 8 bit / 1 mm)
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
  // axis, 0 where nothing was drawn. Ground truth for tests and evaluations.
  const cv::Mat& true_depth_m() const;
  const camera::CameraConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::sim
