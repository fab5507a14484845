// Planning and sampling never touch the heap: global operator new is replaced in this test binary
// to count allocations while a scope is armed.

#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "armlab/kinematics/inverse.hpp"
#include "armlab/trajectory/cartesian_line.hpp"
#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/trajectory/seed_profile.hpp"
#include "armlab/trajectory/waypoints.hpp"
#include "support/property.hpp"
#include "trajectory/fixtures.hpp"

namespace {
thread_local bool g_counting = false;
thread_local long g_allocations = 0;
}  // namespace

// The replacement pairs malloc with free itself; GCC cannot see that and warns under sanitizers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#pragma GCC diagnostic pop

namespace armlab::trajectory {
namespace {

struct CountAllocations {
  CountAllocations() {
    g_allocations = 0;
    g_counting = true;
  }
  ~CountAllocations() { g_counting = false; }
  long count() const { return g_allocations; }
};

TEST(NoAllocation, TheCounterSeesAnAllocation) {
  CountAllocations counter;
  auto* p = new int(3);
  EXPECT_EQ(counter.count(), 1);
  delete p;
}

TEST(NoAllocation, PlanningAndSamplingDoNotAllocate) {
  static Trajectory traj;
  JerkLimitedInput in;
  in.limits = testing::rx200_limits();
  in.current.velocity_rad_s = {1.0, -0.5, 0.3, 0.0, 2.0};
  in.target_position_rad = {1.0, 0.5, -0.5, 1.0, -1.0};
  SeedProfileInput seed;
  seed.limits = in.limits;
  seed.target_rad = in.target_position_rad;
  static WaypointInput wp = testing::seed_table_iii(Profile::kJerkLimited, in.limits);
  JointState s;
  CountAllocations counter;
  EXPECT_EQ(plan_jerk_limited(in, traj), PlanResult::kOk);
  for (double t = 0.0; t < traj.duration_s; t += 0.005) traj.sample(t, s);
  EXPECT_EQ(plan_seed_profile(seed, traj), PlanResult::kOk);
  EXPECT_EQ(plan_waypoints(wp, traj), PlanResult::kOk);
  wp.profile = Profile::kSeed;
  EXPECT_EQ(plan_waypoints(wp, traj), PlanResult::kOk);
  in.target_position_rad[1] = 9.0;  // an error path too
  EXPECT_EQ(plan_jerk_limited(in, traj), PlanResult::kErrorInvalidInput);
  EXPECT_EQ(counter.count(), 0);
}

TEST(NoAllocation, PlanningACartesianLineDoesNotAllocate) {
  const kinematics::RobotModel model =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  kinematics::IkTarget target;
  target.position_m = {0.25, 0.05, 0.12};
  target.psi_rad = kPi / 2;
  const auto chosen =
      kinematics::choose_solution(model, target, kinematics::solve_ik(model, target), {});
  ASSERT_TRUE(chosen.ok());
  CartesianLineInput in;
  in.start_rad = chosen.value().q_rad;
  in.goal_position_m = point_along_tool_axis(model, in.start_rad, 0.05);
  static Trajectory traj;
  CountAllocations counter;
  EXPECT_EQ(plan_cartesian_line(model, in, traj), PlanResult::kOk);
  in.goal_position_m = {0.75, 0.0, 0.12};
  EXPECT_EQ(plan_cartesian_line(model, in, traj), PlanResult::kErrorUnreachable);
  EXPECT_EQ(counter.count(), 0);
}

}  // namespace
}  // namespace armlab::trajectory
