// ControlLoop's thread when something inside it throws: the exception stays in the thread (no
// std::terminate), the controller is e-stopped and ticked on through the brake, and the owner
// gets the exception. Timing is not asserted here (bench/ has the loop's figures).

#include "armlab/control/control_loop.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <thread>

namespace armlab::control {
namespace {

// An arm at rest at zero that counts the loop's reads and, once told to, fails every read.
class CountingArm final : public arm::ArmIo {
 public:
  arm::IoResult read_state(TimePoint now, arm::ArmState& out) override {
    reads.fetch_add(1, std::memory_order_relaxed);
    if (broken.load(std::memory_order_relaxed)) throw std::runtime_error("the bus is gone");
    out = arm::ArmState{};
    out.time = now;
    return arm::IoResult::kOk;
  }
  arm::IoResult write_command(const arm::ArmCommand&) override { return arm::IoResult::kOk; }
  arm::IoResult set_torque(bool) override { return arm::IoResult::kOk; }
  arm::IoResult set_joints_limp() override { return arm::IoResult::kOk; }
  arm::IoResult reboot_alerted() override { return arm::IoResult::kOk; }

  std::atomic<std::uint64_t> reads{0};
  std::atomic<bool> broken{false};
};

// Waits (at most 5 s) for the loop to stop on its exception.
bool wait_failed(const ControlLoop& loop) {
  for (int i = 0; i < 500 && !loop.failed(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return loop.failed();
}

// An arm, its controller and the loop around them, started and a few ticks in.
struct RunningLoop {
  explicit RunningLoop(std::function<void()> after_tick = {})
      : controller(std::make_unique<Controller>(ControllerConfig{}, arm)),
        loop(*controller, ControlLoopOptions{200.0, false, 80, std::move(after_tick)}) {
    (void)loop.start();
    while (arm.reads.load() < 5) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  CountingArm arm;
  std::unique_ptr<Controller> controller;
  ControlLoop loop;
};

TEST(ControlLoop, AHookThatThrowsStopsTheLoopOnlyAfterItHasEStoppedAndTickedThroughTheBrake) {
  std::atomic<bool> throw_now{false};
  std::atomic<std::uint64_t> reads_at_throw{0};
  std::atomic<std::uint64_t>* reads = nullptr;
  RunningLoop r([&] {
    if (throw_now.exchange(false)) {
      reads_at_throw = reads->load();
      throw std::runtime_error("hook failed");
    }
  });
  reads = &r.arm.reads;
  auto& [arm, controller, loop] = r;
  EXPECT_FALSE(loop.failed());
  throw_now = true;
  ASSERT_TRUE(wait_failed(loop)) << "the loop stopped on the hook's exception";
  // Zero limits in the default config: no joint needs a brake, so the loop ticks its 0.25 s margin.
  EXPECT_GE(arm.reads.load() - reads_at_throw.load(), 50u) << "the loop ticked on after the throw";
  EXPECT_EQ(loop.failure(), "hook failed");
  EXPECT_THROW(loop.rethrow_if_failed(), std::runtime_error);
  loop.stop();
  const ControllerState& s = controller->state();
  EXPECT_EQ(s.safety, SafetyState::kEStop) << to_string(s.safety);
  EXPECT_EQ(s.estops_taken, 1u);
}

TEST(ControlLoop, AnArmLayerThatThrowsOnEveryReadStopsTheLoopWithTheErrorInsteadOfTerminating) {
  RunningLoop r;
  auto& [arm, controller, loop] = r;
  arm.broken = true;
  ASSERT_TRUE(wait_failed(loop));
  EXPECT_EQ(loop.failure(), "the bus is gone");
  try {
    loop.rethrow_if_failed();
    ADD_FAILURE() << "rethrow_if_failed() did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "the bus is gone");
  }
  loop.stop();
  EXPECT_FALSE(loop.running());
}

TEST(ControlLoop, ALoopThatDidNotFailRethrowsNothing) {
  RunningLoop r;
  auto& [arm, controller, loop] = r;
  loop.stop();
  EXPECT_FALSE(loop.failed());
  EXPECT_NO_THROW(loop.rethrow_if_failed());
  EXPECT_EQ(loop.failure(), "");
}

}  // namespace
}  // namespace armlab::control
