// Per-frame cost of block detection at 640x480 (issue 11: under 5 ms on one core): a random
// vision scene (cell/vision_eval.hpp: blocks, stacks, touching pairs, distractors, the sleeping
// arm) rendered once with the sensor model on, then detected again and again with the arm mask of
// the frame; and the arm mask alone. Run with --benchmark_repetitions=N for medians.

#include <benchmark/benchmark.h>

#include "armlab/cell/vision_eval.hpp"
#include "armlab/kinematics/robot_model.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/arm_mask.hpp"
#include "armlab/vision/block_detector.hpp"

namespace armlab::vision {
namespace {

std::string source(const std::string& relative) {
  return std::string(ARMLAB_SOURCE_DIR) + "/" + relative;
}

struct SceneFrame {
  kinematics::RobotModel robot = kinematics::load_robot_model(source("config/rx200.yaml"));
  camera::CameraConfig camera = camera::load_camera_config(source("config/camera.yaml"));
  camera::BoardConfig board = camera::load_board_config(source("config/board.yaml"));
  camera::Snapshot shot;
  kinematics::JointArray q{};
  cv::Mat mask;
  ArmMask arm{robot};

  SceneFrame() {
    shot = sim::take_scene_snapshot(robot, cell::random_vision_scene(3, board), camera, board);
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = shot.arm_joints_rad.at(i);
    arm.draw(q, shot.frame.intrinsics, shot.truth.T_world_camera, mask);
  }
};

SceneFrame& scene() {
  static SceneFrame f;
  return f;
}

void BM_DetectBlocks640x480(benchmark::State& state) {
  SceneFrame& f = scene();
  BlockDetector detector(f.board);
  BlockDetections out;
  for (auto _ : state) {
    detector.detect(f.shot.frame, f.shot.truth.T_world_camera, f.mask, out);
    benchmark::DoNotOptimize(out.blocks.data());
  }
  state.counters["blocks"] = static_cast<double>(out.blocks.size());
  state.counters["rejected"] = static_cast<double>(out.rejected.size());
}
BENCHMARK(BM_DetectBlocks640x480)->Unit(benchmark::kMillisecond);

void BM_ArmMask640x480(benchmark::State& state) {
  SceneFrame& f = scene();
  cv::Mat mask;
  for (auto _ : state) {
    f.arm.draw(f.q, f.shot.frame.intrinsics, f.shot.truth.T_world_camera, mask);
    benchmark::DoNotOptimize(mask.data);
  }
}
BENCHMARK(BM_ArmMask640x480)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace armlab::vision
