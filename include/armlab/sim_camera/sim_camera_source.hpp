#pragma once
// The simulated camera as a frame source for the vision thread: at the camera's frame rate it asks
// a scene provider (the MuJoCo world) for the render scene at that time and renders it from the
// camera pose the scene file set. A step function of the time it is given: frame k is due at
// k / frame_rate, and grab(now) renders the newest due frame once.

#include <cstdint>
#include <mutex>
#include <string>

#include "armlab/camera/frame_source.hpp"
#include "armlab/sim_camera/camera_renderer.hpp"
#include "armlab/world/render_scene.hpp"

namespace armlab::sim {

// What the simulated world offers the camera: its state at `now` as render primitives.
class RenderSceneProvider {
 public:
  virtual ~RenderSceneProvider() = default;
  // Brings `scene` up to date for `now`. The source keeps the same scene object between frames, so
  // the provider decides what to keep (e.g. the board once) and what to refill (the moving geoms).
  virtual void fill_render_scene(TimePoint now, RenderScene& scene) = 0;
};

class SimCameraSource final : public camera::FrameSource {
 public:
  SimCameraSource(const camera::CameraConfig& config, const Transform& T_world_camera,
                  RenderSceneProvider& provider, RenderOptions options = {});

  const camera::Intrinsics& intrinsics() const override { return renderer_.config().intrinsics; }
  [[nodiscard]] camera::GrabResult grab(TimePoint now, camera::Frame& out) override;
  const std::string& last_error() const override { return error_; }

  // Renders `scene` as it was at `now` into `out`, outside the frame schedule (a snapshot asked
  // for), with the frames' own renderer: one renderer per camera. Safe against a concurrent grab().
  void render(const RenderScene& scene, TimePoint now, camera::Frame& out);

  const Transform& T_world_camera() const { return T_world_camera_; }
  const CameraRenderer& renderer() const { return renderer_; }

 private:
  std::mutex
      render_mutex_;  // the renderer's buffers: grab() and render() may come from two threads
  CameraRenderer renderer_;
  Transform T_world_camera_;
  RenderSceneProvider& provider_;
  RenderScene scene_;
  std::int64_t last_frame_ = -1;  // index of the last frame rendered
  std::uint64_t sequence_ = 0;
  std::string error_;
};

}  // namespace armlab::sim
