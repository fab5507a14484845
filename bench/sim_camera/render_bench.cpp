// Render time of one 640x480 colour + aligned depth frame of the lab board: the board with its
// grid, its four AprilTags, 12 shiny blocks and an arm made of 6 capsules and cylinders, lit by
// one lamp with shadows, through camera.yaml's lens (distortion and defocus), with the sensor
// model on. Target (issues 5 and 11): under 10 ms a frame on one core. Run with
// --benchmark_repetitions=N for the median.

#include <benchmark/benchmark.h>

#include "../../tests/sim_camera/sim_test_scenes.hpp"
#include "armlab/sim_camera/camera_renderer.hpp"

namespace armlab::sim {
namespace {

std::string source(const std::string& relative) {
  return std::string(ARMLAB_SOURCE_DIR) + "/" + relative;
}

// Six links standing roughly where an RX200 at its sleep pose is: base, shoulder to wrist.
void add_arm(RenderScene& scene) {
  const struct {
    RenderShape shape;
    Vec3 half;
    Vec3 centre;
    double pitch;
  } links[] = {{RenderShape::kCylinder, {0.05, 0.03, 0}, {0, 0, 0.03}, 0.0},
               {RenderShape::kBox, {0.03, 0.03, 0.04}, {0, 0, 0.1}, 0.0},
               {RenderShape::kCapsule, {0.02, 0.1, 0}, {0, 0.03, 0.2}, 0.3},
               {RenderShape::kCapsule, {0.018, 0.1, 0}, {0, 0.12, 0.25}, 1.4},
               {RenderShape::kCylinder, {0.02, 0.03, 0}, {0, 0.22, 0.22}, 2.0},
               {RenderShape::kSphere, {0.025, 0, 0}, {0, 0.25, 0.2}, 0.0}};
  for (const auto& l : links) {
    RenderPrimitive p;
    p.shape = l.shape;
    p.half_size_m = l.half;
    p.T_world_geom = make_transform(rotation_rpy(l.pitch, 0.0, 0.0), l.centre);
    p.albedo = {0.05f, 0.05f, 0.05f};
    scene.primitives.push_back(p);
  }
}

void render_board(benchmark::State& state, bool noise, int width, int height, double fx) {
  camera::CameraConfig config = camera::load_camera_config(source("config/camera.yaml"));
  const camera::Distortion lens = config.intrinsics.distortion;
  config.intrinsics = camera::Intrinsics{width, height, fx, fx, width / 2.0, height / 2.0, lens};
  const camera::BoardConfig board = camera::load_board_config(source("config/board.yaml"));
  TagFamily family(board.tag_family);
  RenderScene scene = testing::board_scene(board, family, 12);
  add_arm(scene);
  for (RenderPrimitive& p : scene.primitives) {
    if (p.shape != RenderShape::kPlane && p.grid.pitch_m == 0.0) p.specular = kPaintSpecular;
  }
  scene.depth_error = RenderDepthError{0.01, 0.01, -0.01};
  RenderOptions options;
  options.sensor_noise = noise;
  CameraRenderer renderer(config, options);
  camera::Frame frame;
  const Transform pose = testing::lab_camera_pose();
  std::int64_t t = 0;
  for (auto _ : state) {
    renderer.render(scene, pose, TimePoint{t}, frame);
    t += 33'333'333;
    benchmark::DoNotOptimize(frame.color_bgr.data);
    benchmark::DoNotOptimize(frame.depth_mm.data);
  }
  state.counters["primitives"] = static_cast<double>(scene.primitives.size());
  state.SetLabel(std::to_string(width) + "x" + std::to_string(height));
}

void BM_RenderBoard640x480(benchmark::State& state) {
  render_board(state, true, 640, 480, 608.0704);
}
void BM_RenderBoard640x480NoSensorNoise(benchmark::State& state) {
  render_board(state, false, 640, 480, 608.0704);
}
void BM_RenderBoard1280x720(benchmark::State& state) {
  render_board(state, true, 1280, 720, 902.0);
}

BENCHMARK(BM_RenderBoard640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderBoard640x480NoSensorNoise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderBoard1280x720)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace armlab::sim
