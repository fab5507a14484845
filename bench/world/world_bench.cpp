// Physics real-time factor in lockstep: the arm and 12 blocks, servo commands every 5 ms (the
// control rate), the world stepped by the same 5 ms. The "rtf" counter is simulated seconds per
// second of the process's CPU time (target: at least 20); "rtf_wall" divides by wall-clock time
// instead, which on a shared machine also counts the time other processes had the cores.

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>

#include "armlab/kinematics/robot_model.hpp"
#include "armlab/world/scene.hpp"
#include "armlab/world/world.hpp"

namespace {

using namespace armlab;
using namespace armlab::sim;

constexpr Duration kControlPeriod{5'000'000};

Scene twelve_block_scene() {
  config::Diagnostics diag;
  Scene scene = load_scene(ARMLAB_SOURCE_DIR "/config/sim/to_the_sky.yaml", std::nullopt, diag);
  diag.throw_if_any();
  return scene;
}

// The arm sweeps its joints slowly around a pose above the board while the blocks sit and settle.
void BM_LockstepArmAndTwelveBlocks(benchmark::State& state) {
  const auto robot = kinematics::load_robot_model(ARMLAB_SOURCE_DIR "/config/rx200.yaml");
  const Scene scene = twelve_block_scene();
  const kinematics::JointArray centre{0.0, -0.3, 0.6, 1.0, 0.0};
  WorldOptions options;
  options.initial_joints_rad = centre;
  World world(robot, scene, options);
  double t = 0.0;
  std::int64_t steps = 0;
  const auto wall_start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    for (std::size_t j = 0; j < kinematics::kNumJoints; ++j) {
      const auto& joint = robot.joints[j];
      const double q = centre[j] + 0.4 * std::sin(0.5 * t + static_cast<double>(j));
      const double servo = joint.direction * (q - joint.zero_offset_rad);
      world.servo_plant(joint.servo.id)
          .step({joint.servo.reverse ? -servo : servo, 0.0, 1.0, true}, 0.005);
      if (joint.shadow) {
        world.servo_plant(joint.shadow->id)
            .step({joint.shadow->reverse ? -servo : servo, 0.0, 1.0, true}, 0.005);
      }
    }
    world.servo_plant(robot.gripper.servo.id).step({0.5 * std::sin(t), 0.0, 0.28, true}, 0.005);
    world.step(kControlPeriod);
    t += to_seconds(kControlPeriod);
    ++steps;
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  benchmark::DoNotOptimize(world.block(0));
  const double simulated_s = static_cast<double>(steps) * to_seconds(kControlPeriod);
  state.counters["rtf"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["rtf_wall"] = simulated_s / wall_s;
}
BENCHMARK(BM_LockstepArmAndTwelveBlocks)->Unit(benchmark::kMicrosecond);

void BM_TwelveBlocksOnly(benchmark::State& state) {
  World world(twelve_block_scene().blocks);
  std::int64_t steps = 0;
  for (auto _ : state) {
    world.step(kControlPeriod);
    ++steps;
  }
  state.counters["rtf"] = benchmark::Counter(
      static_cast<double>(steps) * to_seconds(kControlPeriod), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TwelveBlocksOnly)->Unit(benchmark::kMicrosecond);

}  // namespace
