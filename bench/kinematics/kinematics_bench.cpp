#include <benchmark/benchmark.h>

#include <random>

#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "armlab/kinematics/jacobian.hpp"

namespace {

using namespace armlab;
using namespace armlab::kinematics;

const RobotModel& model() {
  static const RobotModel m =
      load_robot_model(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return m;
}

// A fixed set of configurations so every run measures the same work.
std::vector<JointArray> joint_samples() {
  std::mt19937_64 rng(42);
  std::vector<JointArray> out(1024);
  for (auto& q : out) {
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      std::uniform_real_distribution<double> d(model().joints[i].limits.min_rad,
                                               model().joints[i].limits.max_rad);
      q[i] = d(rng);
    }
  }
  return out;
}

std::vector<IkTarget> ik_targets() {
  std::vector<IkTarget> out;
  for (const auto& q : joint_samples())
    out.push_back({fk_pox(model(), q).translation(), kPi / 2, q[4]});
  return out;
}

void BM_FkPox(benchmark::State& state) {
  const auto qs = joint_samples();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(fk_pox(model(), qs[i++ & 1023]));
}
BENCHMARK(BM_FkPox);

void BM_FkDh(benchmark::State& state) {
  const auto qs = joint_samples();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(fk_dh(model(), qs[i++ & 1023]));
}
BENCHMARK(BM_FkDh);

void BM_SpaceJacobian(benchmark::State& state) {
  const auto qs = joint_samples();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(space_jacobian(model(), qs[i++ & 1023]));
}
BENCHMARK(BM_SpaceJacobian);

void BM_IkAllSolutions(benchmark::State& state) {
  const auto ts = ik_targets();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(solve_ik(model(), ts[i++ & 1023]));
}
BENCHMARK(BM_IkAllSolutions);

void BM_SolveReachableDirect(benchmark::State& state) {
  // A target reachable with a vertical grasp: one IK call plus the choice.
  for (auto _ : state) {
    auto r = solve_reachable(model(), Vec3(0.25, 0.05, 0.02), kPi / 2, 0.0, model().home_rad);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SolveReachableDirect);

void BM_SolveReachableTilted(benchmark::State& state) {
  // At the edge of the board: the search tilts the approach until it reaches.
  for (auto _ : state) {
    auto r = solve_reachable(model(), Vec3(0.42, 0.0, 0.02), kPi / 2, 0.0, model().home_rad);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SolveReachableTilted);

}  // namespace
