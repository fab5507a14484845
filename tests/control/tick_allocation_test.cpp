// The control tick must not allocate: every operator new in this binary is counted, and the count
// must not move across ticks of a moving arm (read, safety, sampling, write, publish, telemetry).

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "lockstep_arm.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace armlab::control {
namespace {

TEST(ControllerTick, TheCounterSeesAnAllocation) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new double(1.0);
  g_counting = false;
  delete p;
  EXPECT_EQ(g_allocations.load(), 1);
}

TEST(ControllerTick, NeverAllocatesWhileMovingFaultingOrHolding) {
  test::LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.0, 0.4, -0.3, 0.6, 1.2}, 1)));
  auto ticks = [&](int n) {
    for (int i = 0; i < n; ++i) {
      g_counting = true;
      cell.controller().tick(cell.clock().now());
      g_counting = false;
      cell.servos().step(cell.dt());
      cell.clock().advance(from_seconds(cell.dt()));
    }
  };
  g_allocations = 0;
  ticks(400);  // moving
  ASSERT_TRUE(cell.submit(cell.simple(ControlCommand::Kind::kEStop)));
  ticks(200);  // braking, then holding in e-stop
  ASSERT_TRUE(cell.submit(cell.simple(ControlCommand::Kind::kReset)));
  ticks(100);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace armlab::control
