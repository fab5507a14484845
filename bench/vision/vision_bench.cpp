// Per-frame cost of the calibration at 640x480 (detection also at 1280x720) on the lab board (4
// tags, 12 blocks, the lab mount, the sensor model on): tag detection (libapriltag at full
// resolution, one thread), the PnP solve for each solver with and without the LM refinement,
// detection + calibration with the depth check, and pixel_to_world. Run with
// --benchmark_repetitions=N for medians.

#include <benchmark/benchmark.h>

#include "../../tests/sim_camera/sim_test_scenes.hpp"
#include "armlab/sim_camera/camera_renderer.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/projection.hpp"
#include "armlab/vision/tag_detector.hpp"

namespace armlab::vision {
namespace {

std::string source(const std::string& relative) {
  return std::string(ARMLAB_SOURCE_DIR) + "/" + relative;
}

// One rendered frame of the lab board and a detector for it, made once for every benchmark.
struct LabFrame {
  camera::CameraConfig camera = camera::load_camera_config(source("config/camera.yaml"));
  camera::BoardConfig board = camera::load_board_config(source("config/board.yaml"));
  camera::Frame frame;
  TagDetector detector{board};
  TagDetections found;

  // The camera.yaml D435 at 640x480, or an L515 at 1280x720 (fx 902, facts/armlab.md).
  explicit LabFrame(bool l515) {
    if (l515) camera.intrinsics = camera::Intrinsics{1280, 720, 902.0, 902.0, 639.5, 359.5, {}};
    const sim::TagFamily family(board.tag_family);
    sim::CameraRenderer renderer(camera);
    renderer.render(sim::testing::board_scene(board, family, 12), sim::testing::lab_camera_pose(),
                    TimePoint{0}, frame);
    detector.detect(frame, found);
  }
};

LabFrame& lab(bool l515 = false) {
  static LabFrame d435(false);
  if (!l515) return d435;
  static LabFrame hd(true);
  return hd;
}

void detect_tags(benchmark::State& state, bool l515) {
  LabFrame& f = lab(l515);
  TagDetections out;
  for (auto _ : state) {
    f.detector.detect(f.frame, out);
    benchmark::DoNotOptimize(out.tags.data());
  }
  state.counters["tags"] = static_cast<double>(out.tags.size());
}

void BM_DetectTags640x480(benchmark::State& state) {
  detect_tags(state, false);
}
void BM_DetectTags1280x720(benchmark::State& state) {
  detect_tags(state, true);
}

// libapriltag's quad_decimate (the argument in tenths): quads on the smaller image, edges refined
// and bits decoded at full resolution.
void BM_DetectTagsDecimated640x480(benchmark::State& state) {
  LabFrame& f = lab();
  TagDetectorOptions options;
  options.quad_decimate = static_cast<double>(state.range(0)) / 10.0;
  TagDetector detector(f.board, options);
  TagDetections out;
  for (auto _ : state) {
    detector.detect(f.frame, out);
    benchmark::DoNotOptimize(out.tags.data());
  }
  state.counters["tags"] = static_cast<double>(out.tags.size());
}

// A detector after the first of its family: the decode table is shared, not built again.
void BM_MakeDetector(benchmark::State& state) {
  LabFrame& f = lab();
  for (auto _ : state) {
    TagDetector detector(f.board);
    benchmark::DoNotOptimize(&detector);
  }
}

void calibrate(benchmark::State& state, PnpSolver solver, bool refine) {
  LabFrame& f = lab();
  CalibrationOptions options;
  options.solver = solver;
  options.refine_lm = refine;
  for (auto _ : state) {
    auto cal = calibrate_extrinsics(f.found, f.board, f.frame.intrinsics, options);
    if (!cal) state.SkipWithError(cal.error().message.c_str());
    benchmark::DoNotOptimize(cal);
  }
}

void BM_CalibrateIppeLm(benchmark::State& state) {
  calibrate(state, PnpSolver::kIppe, true);
}
void BM_CalibrateIppe(benchmark::State& state) {
  calibrate(state, PnpSolver::kIppe, false);
}
void BM_CalibrateSqpnpLm(benchmark::State& state) {
  calibrate(state, PnpSolver::kSqpnp, true);
}
void BM_CalibrateSqpnp(benchmark::State& state) {
  calibrate(state, PnpSolver::kSqpnp, false);
}
void BM_CalibrateIterative(benchmark::State& state) {
  calibrate(state, PnpSolver::kIterative, false);
}

// The tags' pose refined with the board's grid lines and checked against depth (no detection).
void BM_CalibrateWithGridAndDepth640x480(benchmark::State& state) {
  LabFrame& f = lab();
  for (auto _ : state) {
    auto cal = calibrate_extrinsics(f.found, f.board, f.frame);
    if (!cal) state.SkipWithError(cal.error().message.c_str());
    benchmark::DoNotOptimize(cal);
  }
}

void BM_DetectAndCalibrateWithDepth640x480(benchmark::State& state) {
  LabFrame& f = lab();
  TagDetections out;
  for (auto _ : state) {
    f.detector.detect(f.frame, out);
    auto cal = calibrate_extrinsics(out, f.board, f.frame);
    if (!cal) state.SkipWithError(cal.error().message.c_str());
    benchmark::DoNotOptimize(cal);
  }
}

void BM_PixelToWorld(benchmark::State& state) {
  LabFrame& f = lab();
  const Transform T = sim::testing::lab_camera_pose();
  double u = 0.0;
  for (auto _ : state) {
    auto p = pixel_to_world(u, 240.0, 1000.0, f.frame.intrinsics, T);
    benchmark::DoNotOptimize(p);
    u = u < 639.0 ? u + 1.0 : 0.0;
  }
}

BENCHMARK(BM_DetectTags640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectTags1280x720)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectTagsDecimated640x480)
    ->Arg(15)
    ->Arg(20)
    ->Arg(30)
    ->Arg(40)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeDetector)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateIppeLm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateIppe)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateSqpnpLm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateSqpnp)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateIterative)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateWithGridAndDepth640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectAndCalibrateWithDepth640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PixelToWorld);

}  // namespace
}  // namespace armlab::vision
