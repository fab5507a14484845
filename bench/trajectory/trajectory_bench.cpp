// Planning and sampling costs of the trajectory module (targets: plan < 5 us, sample < 100 ns).

#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "armlab/trajectory/cartesian_line.hpp"
#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/trajectory/seed_profile.hpp"
#include "armlab/trajectory/waypoints.hpp"
#include "trajectory/fixtures.hpp"

namespace {

using namespace armlab::trajectory;

using testing::rx200_limits;

// A fixed set of seeded planning problems: half from rest, half mid-motion.
std::vector<JerkLimitedInput> problems(bool moving) {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<JerkLimitedInput> out;
  const JointLimitsArray limits = rx200_limits();
  while (out.size() < 256) {
    JerkLimitedInput in;
    in.limits = limits;
    for (std::size_t i = 0; i < kJoints; ++i) {
      const JointLimits& l = limits[i];
      in.current.position_rad[i] = l.min_rad + 0.2 + unit(rng) * (l.max_rad - l.min_rad - 0.4);
      in.target_position_rad[i] = l.min_rad + 0.2 + unit(rng) * (l.max_rad - l.min_rad - 0.4);
      if (moving) {
        in.current.velocity_rad_s[i] = 0.5 * l.velocity_rad_s * (2 * unit(rng) - 1);
        in.current.acceleration_rad_s2[i] = 0.5 * l.acceleration_rad_s2 * (2 * unit(rng) - 1);
      }
    }
    Trajectory t;
    if (plan_jerk_limited(in, t) == PlanResult::kOk) out.push_back(in);
  }
  return out;
}

void BM_PlanJerkLimited(benchmark::State& state) {
  const auto inputs = problems(state.range(0) != 0);
  static Trajectory traj;
  std::size_t k = 0;
  for (auto _ : state) {
    const PlanResult r = plan_jerk_limited(inputs[k++ % inputs.size()], traj);
    benchmark::DoNotOptimize(r);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlanJerkLimited)->Arg(0)->Arg(1)->ArgName("moving");

void BM_SampleOneTick(benchmark::State& state) {
  static Trajectory traj;
  if (state.range(0) == 0) {
    (void)plan_jerk_limited(problems(true)[0], traj);
  } else {
    WaypointInput in;
    in.limits = rx200_limits();
    in.count = kMaxWaypoints;
    for (int k = 0; k < in.count; ++k)
      in.waypoints_rad[k] = {0.1 * k, -0.05 * k, 0.05 * k, 0.08 * k, -0.1 * k};
    (void)plan_waypoints(in, traj);
  }
  JointState s;
  double t = 0.0;
  for (auto _ : state) {
    traj.sample(t, s);
    benchmark::DoNotOptimize(s);
    t += 0.005;
    if (t > traj.duration_s) t = 0.0;
  }
  state.counters["segments_per_joint"] = traj.joints[0].count;
}
BENCHMARK(BM_SampleOneTick)->Arg(0)->Arg(1)->ArgName("waypoints16");

void BM_PlanSeedProfile(benchmark::State& state) {
  const auto inputs = problems(false);
  static Trajectory traj;
  std::size_t k = 0;
  for (auto _ : state) {
    const JerkLimitedInput& in = inputs[k++ % inputs.size()];
    SeedProfileInput seed;
    seed.start_rad = in.current.position_rad;
    seed.target_rad = in.target_position_rad;
    seed.limits = in.limits;
    const PlanResult r = plan_seed_profile(seed, traj);
    benchmark::DoNotOptimize(r);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlanSeedProfile);

void BM_PlanSeedTableIII(benchmark::State& state) {
  const WaypointInput in = testing::seed_table_iii(
      state.range(0) == 0 ? Profile::kSeed : Profile::kJerkLimited, rx200_limits());
  static Trajectory traj;
  for (auto _ : state) {
    const PlanResult r = plan_waypoints(in, traj);
    benchmark::DoNotOptimize(r);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlanSeedTableIII)->Arg(0)->Arg(1)->ArgName("jerk_limited");

void BM_PlanCartesianApproach(benchmark::State& state) {
  const auto model =
      armlab::kinematics::load_robot_model(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  armlab::kinematics::IkTarget target;
  target.position_m = {0.25, 0.05, 0.12};
  target.psi_rad = armlab::kPi / 2;
  const auto chosen = armlab::kinematics::choose_solution(
      model, target, armlab::kinematics::solve_ik(model, target), {});
  CartesianLineInput in;
  in.start_rad = chosen.value().q_rad;
  in.goal_position_m =
      point_along_tool_axis(model, in.start_rad, static_cast<double>(state.range(0)) * 1e-3);
  static Trajectory traj;
  for (auto _ : state) {
    const PlanResult r = plan_cartesian_line(model, in, traj);
    benchmark::DoNotOptimize(r);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlanCartesianApproach)->Arg(50)->ArgName("mm")->Unit(benchmark::kMicrosecond);

}  // namespace
