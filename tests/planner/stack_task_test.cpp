// Which block a stack takes next, from the blocks around each (the stacking itself runs against
// the simulated cell in tests/cell/cell_stacking_test.cpp).

#include "armlab/planner/stack_task.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armlab/kinematics/forward.hpp"
#include "legs_done.hpp"
#include "support/property.hpp"

namespace armlab::planner {
namespace {

constexpr double kLarge_m = 0.038;

const kinematics::RobotModel& robot() {
  static const kinematics::RobotModel model =
      kinematics::load_robot_model(testing::source_path("config/rx200.yaml"));
  return model;
}

vision::WorldBlock seen(int id, double x, double y, double seconds = 1.0) {
  vision::WorldBlock b;
  b.id = id;
  b.top_centre_world_m = Vec3(x, y, kLarge_m);
  b.side_m = kLarge_m;
  b.size_class = 1;
  b.sightings = 5;
  b.last_seen = TimePoint{from_seconds(seconds)};
  return b;
}

Vec3 tool_world(const JointArray& q) {
  return robot().T_world_base * kinematics::fk_pox(robot(), q).translation();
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
    order = task.order();
    return task.current_block();
  }
  BlockTracker tracker;
  StackRequest request;
  control::ControllerState state;
  std::vector<std::size_t> order;  // the task's, after the first step
};

TEST(StackTaskOrder, AHemmedInBlockWaitsUntilItsNeighbourHasGoneWhenTheOrderIsFree) {
  Hemmed cell;
  EXPECT_EQ(cell.first_taken(true), 3u);
  EXPECT_EQ(cell.order, (std::vector<std::size_t>{3, 0}))
      << "the stack's top is the block taken last";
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

// One block to stack, from (0.10, 0.20); the arm's grasps close on nothing while told to.
struct OneBlock {
  OneBlock() {
    tracker.follow(seen(1, 0.10, 0.20));
    request.blocks = {0};
    request.base_m = Vec3(-0.05, 0.15, 0.0);
    arm.state.commanded.position_rad = robot().home_rad;
    arm.now = TimePoint{from_seconds(2.0)};
    task.emplace(robot(), ids, tracker, request);
  }
  // Steps until the task waits to see the block again (or finishes).
  void until_looking() {
    arm.step(*task);
    for (int i = 0; i < 200 && !task->finished() &&
                    task->status().find("looking for it again") == std::string::npos;
         ++i)
      arm.step(*task);
  }
  BlockTracker tracker;
  StackRequest request;
  CommandIds ids;
  LegsDone arm;
  std::optional<StackTask> task;
};

TEST(StackTaskRetry, AGraspOnNothingIsTriedAgainWhereTheNextFrameSeesTheBlock) {
  OneBlock cell;
  cell.arm.close_on_nothing = true;
  cell.until_looking();
  ASSERT_FALSE(cell.task->finished()) << cell.task->status();
  ASSERT_EQ(cell.task->retries().size(), 1u);
  EXPECT_NE(
      cell.task->retries()[0].find("block 1 of 1: while grasping: the fingers closed on nothing"),
      std::string::npos)
      << cell.task->retries()[0];
  // Out of the camera's way, at the look pose.
  for (std::size_t j = 0; j < kinematics::kNumJoints; ++j)
    EXPECT_NEAR(cell.arm.state.commanded.position_rad[j], robot().look_rad[j], 1e-9);
  // A frame from before the failure says nothing; one from after finds it 15 mm further on.
  cell.arm.step(*cell.task);
  EXPECT_NE(cell.task->status().find("looking for it again"), std::string::npos);
  const double after = to_seconds(cell.arm.now) + 0.1;
  cell.tracker.update(std::vector<vision::WorldBlock>{seen(2, 0.115, 0.20, after)});
  cell.arm.close_on_nothing = false;
  Vec3 grasped = Vec3::Zero();
  for (int i = 0; i < 200 && !cell.task->finished(); ++i) {
    cell.arm.step(*cell.task);
    if (cell.arm.state.gripper == arm::GripperStatus::kHolding && grasped.isZero())
      grasped = tool_world(cell.arm.state.commanded.position_rad);
  }
  ASSERT_TRUE(cell.task->succeeded()) << cell.task->status();
  EXPECT_NEAR(grasped.x(), 0.115, 1e-3);
  EXPECT_NEAR(grasped.y(), 0.20, 1e-3);
  EXPECT_EQ(cell.task->retries().size(), 1u);
}

TEST(StackTaskRetry, AfterTheLastTryTheTaskFailsSayingWhy) {
  OneBlock cell;
  cell.arm.close_on_nothing = true;
  for (int looks = 0; looks < 10 && !cell.task->finished(); ++looks) {
    cell.until_looking();
    if (cell.task->finished()) break;
    const double after = to_seconds(cell.arm.now) + 0.1;
    cell.tracker.update(std::vector<vision::WorldBlock>{seen(2, 0.10, 0.20, after)});
  }
  ASSERT_TRUE(cell.task->finished());
  EXPECT_FALSE(cell.task->succeeded());
  EXPECT_EQ(cell.task->retries().size(), static_cast<std::size_t>(kMaxGraspRetries));
  EXPECT_NE(cell.task->status().find("the fingers closed on nothing"), std::string::npos)
      << cell.task->status();
}

TEST(StackTaskRetry, ABlockNotSeenAgainEndsTheTaskAfterTheWait) {
  OneBlock cell;
  cell.arm.close_on_nothing = true;
  cell.until_looking();
  ASSERT_FALSE(cell.task->finished());
  for (int i = 0; i < 20 && !cell.task->finished(); ++i) cell.arm.step(*cell.task);  // 6 s
  ASSERT_TRUE(cell.task->finished());
  EXPECT_NE(cell.task->status().find("is not seen again (block 1 of 1: while grasping"),
            std::string::npos)
      << cell.task->status();
}

// Steps the task until it grasps, and returns where the tool was then (world).
Vec3 grasp_point(OneBlock& cell) {
  for (int i = 0; i < 200 && !cell.task->finished(); ++i) {
    cell.arm.step(*cell.task);
    if (cell.arm.state.gripper == arm::GripperStatus::kHolding)
      return tool_world(cell.arm.state.commanded.position_rad);
  }
  return Vec3::Zero();
}

TEST(StackTaskRetry, ABlockThatSlipsOnTheWayIsFoundWhereItFellAndPickedThere) {
  OneBlock cell;
  for (int i = 0;
       i < 200 && cell.task->status().find("moving above the place") == std::string::npos; ++i)
    cell.arm.step(*cell.task);
  ASSERT_FALSE(cell.task->finished()) << cell.task->status();
  cell.arm.state.gripper = arm::GripperStatus::kClosed;  // out of the fingers, mid-swing
  cell.until_looking();
  ASSERT_FALSE(cell.task->finished()) << cell.task->status();
  ASSERT_EQ(cell.task->retries().size(), 1u);
  EXPECT_NE(cell.task->retries()[0].find("slipped"), std::string::npos) << cell.task->retries()[0];
  // It fell 120 mm from where it was picked, far past where a nudged block is looked for.
  const double after = to_seconds(cell.arm.now) + 0.1;
  cell.tracker.update(std::vector<vision::WorldBlock>{seen(2, 0.02, 0.12, after)});
  const Vec3 grasped = grasp_point(cell);
  EXPECT_NEAR(grasped.x(), 0.02, 1e-3);
  EXPECT_NEAR(grasped.y(), 0.12, 1e-3);
  for (int i = 0; i < 200 && !cell.task->finished(); ++i) cell.arm.step(*cell.task);
  EXPECT_TRUE(cell.task->succeeded()) << cell.task->status();
}

TEST(StackTaskRetry, ABlockKnockedOverBeforeItsTurnIsLookedForAndPickedWhereItLies) {
  OneBlock cell;
  // A frame sees the board without it where it was, and it lies 90 mm away in the next.
  cell.tracker.update(std::vector<vision::WorldBlock>{});
  cell.until_looking();
  ASSERT_FALSE(cell.task->finished()) << cell.task->status();
  ASSERT_EQ(cell.task->retries().size(), 1u);
  EXPECT_NE(cell.task->retries()[0].find("not where it was last seen"), std::string::npos)
      << cell.task->retries()[0];
  const double after = to_seconds(cell.arm.now) + 0.1;
  cell.tracker.update(std::vector<vision::WorldBlock>{seen(2, 0.19, 0.20, after)});
  const Vec3 grasped = grasp_point(cell);
  EXPECT_NEAR(grasped.x(), 0.19, 1e-3);
  for (int i = 0; i < 200 && !cell.task->finished(); ++i) cell.arm.step(*cell.task);
  EXPECT_TRUE(cell.task->succeeded()) << cell.task->status();
}

// Stacks the tracker's blocks 0 then 1 onto (0.0, 0.16); once the first is placed, the camera
// sees what `after_first` gives for the time then. Where the tool let go of the second, if the
// stack was built (its status otherwise).
struct TwoStacked {
  std::optional<Vec3> released;
  std::string status;
};
TwoStacked stack_two(BlockTracker& tracker,
                     const std::function<std::vector<vision::WorldBlock>(double)>& after_first) {
  StackRequest request;
  request.blocks = {0, 1};
  request.base_m = Vec3(0.0, 0.16, 0.0);
  CommandIds ids;
  LegsDone arm;
  arm.state.commanded.position_rad = robot().home_rad;
  arm.now = TimePoint{from_seconds(2.0)};
  StackTask task(robot(), ids, tracker, request);
  for (int i = 0; i < 200 && task.placed() == 0 && !task.finished(); ++i) arm.step(task);
  if (task.placed() != 1) return {std::nullopt, "first not placed: " + task.status()};
  tracker.update(after_first(to_seconds(arm.now) + 0.1));
  TwoStacked out;
  for (int i = 0; i < 200 && !task.finished(); ++i) {
    arm.step(task);
    if (!out.released && task.motion().phase() == PickPlace::Phase::kRelease)
      out.released = tool_world(arm.state.commanded.position_rad);
  }
  if (!task.succeeded()) out.released.reset();
  out.status = task.status();
  return out;
}

TEST(StackTaskPlace, ABlockThatLandedOffItsAimMovesTheNextPlaceTheOtherWay) {
  // The first comes to rest 4 mm further in y than it was aimed (the arm's sag there), as the
  // camera sees after the release.
  BlockTracker tracker;
  tracker.follow(seen(1, 0.10, 0.20));
  tracker.follow(seen(2, -0.12, 0.22));
  const TwoStacked r = stack_two(tracker, [](double t) {
    return std::vector<vision::WorldBlock>{seen(3, 0.0, 0.164, t), seen(2, -0.12, 0.22)};
  });
  ASSERT_TRUE(r.released) << r.status;
  // Aimed 4 mm short of the block below as seen: over the spot the stack was meant for.
  EXPECT_NEAR(r.released->x(), 0.0, 1e-3);
  EXPECT_NEAR(r.released->y(), 0.160, 1e-3);
  EXPECT_NEAR(r.released->z(), 1.5 * kLarge_m + 0.008, 1e-3);  // on the block below
}

TEST(StackTaskPlace, ASmallBlockGoesOnALargeOneAtTheLargeOnesTop) {
  // A large block then a small one: the stack's top before the small one is the large one's side,
  // 38 mm, not one small side.
  constexpr double kSmall_m = 0.025;
  BlockTracker tracker;
  tracker.follow(seen(1, 0.10, 0.20));
  vision::WorldBlock small = seen(2, -0.12, 0.22);
  small.top_centre_world_m.z() = kSmall_m;
  small.side_m = kSmall_m;
  small.size_class = 0;
  tracker.follow(small);
  const TwoStacked r = stack_two(tracker, [&](double t) {
    small.last_seen = TimePoint{from_seconds(t)};
    return std::vector<vision::WorldBlock>{seen(3, 0.0, 0.16, t), small};
  });
  ASSERT_TRUE(r.released) << r.status;
  EXPECT_NEAR(r.released->z(), kLarge_m + 0.5 * kSmall_m + 0.008, 1e-3);
}

}  // namespace
}  // namespace armlab::planner
