// Which block a stack takes next, from the blocks around each (the stacking itself runs against
// the simulated cell in tests/cell/cell_stacking_test.cpp).

#include "armlab/planner/stack_task.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "support/property.hpp"

namespace armlab::planner {
namespace {

constexpr double kLarge_m = 0.038;

const kinematics::RobotModel& robot() {
  static const kinematics::RobotModel model =
      kinematics::load_robot_model(testing::source_path("config/rx200.yaml"));
  return model;
}

vision::WorldBlock seen(int id, double x, double y) {
  vision::WorldBlock b;
  b.id = id;
  b.top_centre_world_m = Vec3(x, y, kLarge_m);
  b.side_m = kLarge_m;
  b.size_class = 1;
  b.sightings = 5;
  b.last_seen = TimePoint{from_seconds(1.0)};
  return b;
}

// Block 0 at (0.10, 0.20) with neighbours 60 mm out along x and along y: a finger lands on one
// whichever pair of faces the fingers close on. Block 3, far from all, is the other to stack.
struct Hemmed {
  Hemmed() {
    for (const auto& b :
         {seen(1, 0.10, 0.20), seen(2, 0.16, 0.20), seen(3, 0.10, 0.26), seen(4, -0.12, 0.22)})
      tracker.follow(b);
    request.blocks = {0, 3};
    request.base_m = Vec3(-0.05, 0.15, 0.0);
    state.safety = control::SafetyState::kIdle;
    state.commanded.position_rad = robot().home_rad;
  }
  std::size_t first_taken(bool any_order) {
    request.any_order = any_order;
    CommandIds ids;
    StackTask task(robot(), ids, tracker, request);
    EXPECT_TRUE(task.step(TimePoint{from_seconds(2.0)}, state)) << task.status();
    EXPECT_FALSE(task.finished()) << task.status();
    return task.current_block();
  }
  BlockTracker tracker;
  StackRequest request;
  control::ControllerState state;
};

TEST(StackTaskOrder, AHemmedInBlockWaitsUntilItsNeighbourHasGoneWhenTheOrderIsFree) {
  Hemmed cell;
  EXPECT_EQ(cell.first_taken(true), 3u);
  // A colour order asked: the planned block goes first, hemmed in or not.
  EXPECT_EQ(cell.first_taken(false), 0u);
}

TEST(StackTaskOrder, ABlockWithRoomOnOnePairOfFacesKeepsItsTurn) {
  Hemmed cell;
  cell.tracker = BlockTracker();
  // Only the neighbour along x: the fingers close along y instead.
  for (const auto& b : {seen(1, 0.10, 0.20), seen(2, 0.16, 0.20), seen(4, -0.12, 0.22)})
    cell.tracker.follow(b);
  cell.request.blocks = {0, 2};
  EXPECT_EQ(cell.first_taken(true), 0u);
}

}  // namespace
}  // namespace armlab::planner
