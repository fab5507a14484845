#include <benchmark/benchmark.h>

#include "armlab/cell/lockstep_arm.hpp"
#include "armlab/trajectory/jerk_limited.hpp"

namespace {

using namespace armlab;

const kinematics::RobotModel& model() {
  static const auto m =
      kinematics::load_robot_model(std::string(ARMLAB_SOURCE_DIR) + "/config/rx200.yaml");
  return m;
}

// One Controller::tick while moving: sync read of the seven servos through the in-memory link and
// the emulator's replies, safety checks, sampling the trajectory, sync write of the goals. The
// servos are stepped outside the timed region.
void BM_ControllerTickMoving(benchmark::State& state) {
  cell::LockstepArm cell(model());
  for (int i = 0; i < 20; ++i) cell.step();
  auto plan_back_and_forth = [&](std::uint32_t id) {
    control::ControlCommand c;
    c.kind = control::ControlCommand::Kind::kMove;
    c.id = id;
    c.issued_at = cell.clock().now();
    trajectory::JerkLimitedInput in;
    in.current = cell.controller().state().commanded;
    in.target_position_rad =
        (id % 2) ? kinematics::JointArray{0.8, 0.3, -0.3, 0.5, 1.0} : kinematics::JointArray{};
    in.limits = trajectory::limits_of(model());
    if (trajectory::plan_jerk_limited(in, c.trajectory) != trajectory::PlanResult::kOk)
      state.SkipWithError("plan");
    cell.controller().submit(c);
  };
  std::uint32_t id = 1;
  plan_back_and_forth(id);
  for (auto _ : state) {
    cell.controller().tick(cell.clock().now());
    state.PauseTiming();
    cell.servos().step(cell.dt());
    cell.clock().advance(from_seconds(cell.dt()));
    if (cell.controller().state().safety == control::SafetyState::kIdle) plan_back_and_forth(++id);
    state.ResumeTiming();
  }
  state.counters["bytes_per_tick"] =
      benchmark::Counter(static_cast<double>(cell.link().host.traffic().bytes_sent +
                                             cell.link().device.traffic().bytes_sent) /
                         static_cast<double>(cell.controller().state().ticks));
}
BENCHMARK(BM_ControllerTickMoving)->Unit(benchmark::kMicrosecond);

// A whole lockstep cycle (tick plus the emulator stepping seven servos 5 ms): the speed of
// lockstep runs, not of the realtime loop.
void BM_LockstepCycle(benchmark::State& state) {
  cell::LockstepArm cell(model());
  for (auto _ : state) cell.step();
}
BENCHMARK(BM_LockstepCycle)->Unit(benchmark::kMicrosecond);

}  // namespace
