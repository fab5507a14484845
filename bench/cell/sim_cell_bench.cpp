// The whole simulated cell in lockstep: every control period the controller ticks (sync read,
// safety, trajectory, sync write over the in-memory link), the seven emulated servos step and
// MuJoCo steps the arm and the blocks. "rtf" is simulated seconds per second of CPU time.
//   BM_LockstepCellTwelveBlocks  the arm holding over 12 blocks (to_the_sky scene)
//   BM_LockstepPickNStack        a whole pick 'n stack run (three picks and places, then parking)
//   BM_CellSnapshot              one camera frame of the running cell (copy the world, render)

#include <benchmark/benchmark.h>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/cell/sim_run.hpp"

namespace {

using namespace armlab;
using namespace armlab::cell;

SimCellConfig config(const char* scene) {
  return load_sim_cell_config(ARMLAB_SOURCE_DIR "/config", scene, 1);
}

void BM_LockstepCellTwelveBlocks(benchmark::State& state) {
  auto cell = make_lockstep_cell(config("to_the_sky"));
  for (auto _ : state) cell->advance();
  state.counters["blocks"] = static_cast<double>(cell->config().scene.blocks.size());
  state.counters["rtf"] = benchmark::Counter(static_cast<double>(state.iterations()) * 0.005,
                                             benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LockstepCellTwelveBlocks)->Unit(benchmark::kMicrosecond);

void BM_LockstepPickNStack(benchmark::State& state) {
  double simulated_s = 0.0;
  bool all_ok = true;
  for (auto _ : state) {
    auto cell = make_lockstep_cell(config("pick_n_stack"));
    const SimRunResult r = run_sim(*cell, {});
    simulated_s += r.sim_time_s;
    all_ok = all_ok && r.score.success;
  }
  state.counters["rtf"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["success"] = all_ok ? 1 : 0;
}
BENCHMARK(BM_LockstepPickNStack)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_CellSnapshot(benchmark::State& state) {
  auto cell = make_lockstep_cell(config("pick_n_stack"));
  for (auto _ : state) {
    camera::Snapshot s = cell->snapshot();
    benchmark::DoNotOptimize(s.frame.color_bgr.data);
  }
}
BENCHMARK(BM_CellSnapshot)->Unit(benchmark::kMillisecond);

}  // namespace
