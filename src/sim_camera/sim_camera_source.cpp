#include "armlab/sim_camera/sim_camera_source.hpp"

#include <cmath>

namespace armlab::sim {

SimCameraSource::SimCameraSource(const camera::CameraConfig& config,
                                 const Transform& T_world_camera, RenderSceneProvider& provider,
                                 RenderOptions options)
    : renderer_(config, options), T_world_camera_(T_world_camera), provider_(provider) {}

camera::GrabResult SimCameraSource::grab(TimePoint now, camera::Frame& out) {
  const double rate = renderer_.config().frame_rate_hz;
  // Frame k is due at k / rate; a frame due within a microsecond of `now` counts as due.
  const auto due = static_cast<std::int64_t>(std::floor((to_seconds(now) + 1e-6) * rate));
  if (due < 0 || due <= last_frame_) return camera::GrabResult::kNotReady;
  last_frame_ = due;
  const TimePoint frame_time = from_seconds(static_cast<double>(due) / rate);
  provider_.fill_render_scene(frame_time, scene_);
  const std::lock_guard lock(render_mutex_);
  renderer_.render(scene_, T_world_camera_, frame_time, out);
  out.sequence = sequence_++;
  return camera::GrabResult::kFrame;
}

void SimCameraSource::render(const RenderScene& scene, TimePoint now, camera::Frame& out) {
  const std::lock_guard lock(render_mutex_);
  renderer_.render(scene, T_world_camera_, now, out);
}

}  // namespace armlab::sim
