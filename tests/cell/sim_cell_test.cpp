// The simulated cell end to end: the real control stack (controller, arm layer, Protocol 2.0 bus,
// emulated X430 servos) driving the MuJoCo arm and blocks, with the planner's pick-and-place on
// top, in lockstep on a virtual clock and in realtime with the servos behind a pty.

#include "armlab/cell/sim_cell.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "armlab/cell/sim_run.hpp"
#include "armlab/planner/pick_place.hpp"
#include "armlab/planner/stack_plan.hpp"
#include "armlab/planner/task_file.hpp"
#include "armlab/trajectory/jerk_limited.hpp"
#include "realtime_cell.hpp"
#include "support/property.hpp"

namespace armlab::cell {
namespace {

using planner::PickPlace;

// Where a block is, from the truth: these tests drive one pick and place by hand.
planner::BlockPose truth_pose(const sim::BlockState& block) {
  return planner::block_pose(block.T_world_block, sim::block_side_m(block.size));
}

SimCellConfig cell_config(const std::string& scene,
                          std::optional<std::uint64_t> seed = std::nullopt) {
  return load_sim_cell_config(testing::source_path("config"), scene, seed);
}

// The pick 'n stack scene's camera and light, with the blocks given here.
SimCellConfig with_blocks(std::vector<sim::BlockState> blocks) {
  SimCellConfig c = cell_config("pick_n_stack");
  c.scene.blocks = std::move(blocks);
  return c;
}

sim::BlockState large(sim::BlockColour colour, double x, double y, double yaw_rad) {
  return {colour, sim::BlockSize::kLarge,
          Transform(Eigen::Translation3d(x, y, sim::kLargeBlockSide_m / 2) *
                    Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()))};
}

// Steps the cell until the controller is idle (it comes up once it has read the arm).
void until_idle(SimCell& cell) {
  for (int i = 0; i < 400 && cell.controller().state().safety != control::SafetyState::kIdle; ++i)
    cell.advance();
  ASSERT_EQ(cell.controller().state().safety, control::SafetyState::kIdle);
}

// Runs one pick-and-place on the cell to the end (or `limit_s`), submitting what it asks for.
void run(SimCell& cell, PickPlace& motion, double limit_s = 60.0) {
  const TimePoint limit = cell.now() + from_seconds(limit_s);
  while (!motion.finished() && cell.now() < limit) {
    if (auto c = motion.step(cell.now(), cell.controller().state())) {
      ASSERT_TRUE(cell.controller().submit(*c));
    }
    cell.advance();
  }
  // A little longer, for the block to come to rest after it is let go.
  for (int i = 0; i < 100; ++i) cell.advance();
}

// Picks the cell's first block where it is and puts it down at `place` (centre, yaw 0).
std::unique_ptr<PickPlace> move_first_block(SimCell& cell, planner::CommandIds& ids,
                                            const Vec3& place) {
  auto motion = std::make_unique<PickPlace>(cell.config().robot, ids);
  planner::PickPlaceRequest request;
  request.pick = truth_pose(cell.blocks()[0]);
  request.place_centre_m = place;
  const Status started = motion->start(request, cell.controller().state().commanded.position_rad);
  EXPECT_TRUE(started.ok()) << motion->error();
  if (started.ok()) run(cell, *motion);
  return motion;
}

// Where a placed block's centre lands: the servos' position loops sag a few mm under the arm's
// weight, as the real arm's do, and nothing corrects it without vision.
constexpr double kPlaceTolerance_m = 0.006;

double quarter_turn_error(double a, double b) {
  const double d = a - b;
  return std::abs(d - kPi / 2 * std::round(d / (kPi / 2)));
}

TEST(SimCell, ALockstepPickPutsTheBlockWhereItWasAskedSquareToTheBoard) {
  auto cell = make_lockstep_cell(
      with_blocks({large(sim::BlockColour::kGreen, 0.10, 0.20, deg_to_rad(30))}));
  until_idle(*cell);
  planner::CommandIds ids;
  PickPlace motion(cell->config().robot, ids);
  planner::PickPlaceRequest request;
  request.pick = truth_pose(cell->blocks()[0]);
  request.place_centre_m = Vec3(-0.12, 0.22, sim::kLargeBlockSide_m / 2);
  request.place_yaw_rad = 0.0;
  ASSERT_TRUE(motion.start(request, cell->controller().state().commanded.position_rad).ok())
      << motion.error();
  run(*cell, motion);
  ASSERT_TRUE(motion.succeeded()) << motion.error();

  const planner::BlockPose placed = truth_pose(cell->blocks()[0]);
  EXPECT_LT((placed.centre_m - request.place_centre_m).head<2>().norm(), kPlaceTolerance_m)
      << placed.centre_m.transpose();
  EXPECT_NEAR(placed.centre_m.z(), sim::kLargeBlockSide_m / 2, 0.001) << "resting on the board";
  EXPECT_LT(quarter_turn_error(placed.yaw_rad, 0.0), deg_to_rad(3)) << rad_to_deg(placed.yaw_rad);
  const auto& state = cell->controller().state();
  EXPECT_EQ(state.safety, control::SafetyState::kIdle);
  EXPECT_EQ(state.bus.timeouts, 0u);
  EXPECT_GT(cell->arm().T_world_tool.translation().z(), 0.08) << "the arm lifted away";
}

TEST(SimCell, AGraspOnNothingFailsSayingSoAndLeavesTheArmHoldingStill) {
  auto cell = make_lockstep_cell(with_blocks({large(sim::BlockColour::kRed, 0.10, 0.20, 0.0)}));
  until_idle(*cell);
  planner::CommandIds ids;
  PickPlace motion(cell->config().robot, ids);
  planner::PickPlaceRequest request;
  request.pick.centre_m = Vec3(-0.10, 0.20, sim::kLargeBlockSide_m / 2);  // nothing there
  request.place_centre_m = Vec3(0.0, 0.25, sim::kLargeBlockSide_m / 2);
  ASSERT_TRUE(motion.start(request, cell->controller().state().commanded.position_rad).ok());
  run(*cell, motion);
  ASSERT_EQ(motion.phase(), PickPlace::Phase::kFailed);
  EXPECT_NE(motion.error().find("closed on nothing"), std::string::npos) << motion.error();
  const auto& state = cell->controller().state();
  EXPECT_EQ(state.safety, control::SafetyState::kIdle)
      << "no fault: the arm holds where it stopped";
  EXPECT_TRUE(state.torque_enabled);
  EXPECT_LT(
      (cell->blocks()[0].T_world_block.translation() - Vec3(0.10, 0.20, sim::kLargeBlockSide_m / 2))
          .norm(),
      1e-3)
      << "the other block was not touched";
}

TEST(SimCell, APlaceOutOfReachIsRefusedBeforeAnythingMoves) {
  auto cell = make_lockstep_cell(with_blocks({large(sim::BlockColour::kBlue, 0.10, 0.20, 0.0)}));
  until_idle(*cell);
  planner::CommandIds ids;
  PickPlace motion(cell->config().robot, ids);
  planner::PickPlaceRequest request;
  request.pick = truth_pose(cell->blocks()[0]);
  request.place_centre_m = Vec3(0.0, 0.80, sim::kLargeBlockSide_m / 2);
  const Status started = motion.start(request, cell->controller().state().commanded.position_rad);
  ASSERT_FALSE(started.ok());
  EXPECT_NE(started.error().message.find("cannot reach above the place"), std::string::npos)
      << started.error().message;
  EXPECT_NE(started.error().message.find("800"), std::string::npos)
      << "names where, in mm: " << started.error().message;
  EXPECT_FALSE(motion.step(cell->now(), cell->controller().state()).has_value());
  EXPECT_EQ(ids.next, 1u) << "no command was made";
}

TEST(SimCell, TwoLockstepRunsOfTheSameSceneAndSeedEndWithIdenticalBlockPoses) {
  std::vector<SimRunResult> runs;
  for (int i = 0; i < 2; ++i) {
    auto cell = make_lockstep_cell(cell_config("pick_n_stack", 3));
    runs.push_back(run_sim(*cell, {}));
  }
  ASSERT_TRUE(runs[0].task_ok) << runs[0].task_status;
  ASSERT_EQ(runs[0].blocks.size(), runs[1].blocks.size());
  for (std::size_t i = 0; i < runs[0].blocks.size(); ++i) {
    EXPECT_TRUE(runs[0].blocks[i].T_world_block.matrix() ==
                runs[1].blocks[i].T_world_block.matrix())
        << "block " << i;
  }
  EXPECT_EQ(runs[0].sim_time_s, runs[1].sim_time_s);
  // And the run did move blocks: a stack stands.
  EXPECT_TRUE(runs[0].score.success);
}

TEST(SimCell, AReplayPassesItsRecordedWaypointsAndWorksTheGripperWhereTheySay) {
  // Three waypoints, the fingers closing at the second: two legs, the arm at rest between them.
  const auto file = std::filesystem::temp_directory_path() /
                    ("armlab_replay_cell_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(file) << "waypoints:\n"
                         "  - {joints: [30 deg, -20 deg, 20 deg, 40 deg, 0]}\n"
                         "  - {joints: [10 deg, 0, 0, 60 deg, 10 deg], gripper: close}\n"
                         "  - {joints: [-20 deg, -30 deg, 30 deg, 45 deg, 0]}\n";
  SimCellConfig config = cell_config("pick_n_stack", 5);
  planner::TaskContext context;
  context.robot = &config.robot;
  config::Diagnostics diag;
  const planner::TaskFile task = planner::parse_task(
      "name: replay\nsteps:\n  - replay: {file: " + file.string() + ", speed: 0.5}\n",
      "replay.yaml", context, diag);
  ASSERT_TRUE(diag.empty()) << diag.items()[0].str();
  auto cell = make_lockstep_cell(std::move(config));
  SimRunOptions o;
  o.task = &task;
  const SimRunResult r = run_sim(*cell, o);
  std::filesystem::remove(file);
  ASSERT_TRUE(r.task_ok) << r.task_status;
  std::vector<std::string> said;
  for (const auto& step : r.steps) said.push_back(step.what);
  EXPECT_NE(std::find(said.begin(), said.end(), "waypoints 1-2 of 3"), said.end());
  EXPECT_NE(std::find(said.begin(), said.end(), "waypoints 3-3 of 3"), said.end());
  const control::ControllerState& s = cell->controller().state();
  const kinematics::JointArray last{deg_to_rad(-20), deg_to_rad(-30), deg_to_rad(30),
                                    deg_to_rad(45), 0.0};
  for (std::size_t j = 0; j < last.size(); ++j) {
    EXPECT_NEAR(s.commanded.position_rad[j], last[j], 1e-6) << "joint " << j;
    // (The servos' position loops sag a few degrees under the arm's weight.)
    EXPECT_NEAR(s.measured.position_rad[j], last[j], deg_to_rad(4.0)) << "joint " << j;
  }
  // The fingers closed at the second waypoint (on nothing: they close all the way).
  EXPECT_GT(s.gripper_effort, 0.0);
}

TEST(SimCell, AnotherSeedPlacesOtherBlocksAndStillStacksThem) {
  const std::uint64_t seed = testing::property_seed(7);
  for (std::uint64_t k = 0; k < testing::property_count(3); ++k) {
    auto cell = make_lockstep_cell(cell_config("pick_n_stack", seed + k));
    const SimRunResult r = run_sim(*cell, {});
    EXPECT_TRUE(r.task_ok) << "seed " << seed + k << ": " << r.task_status;
    EXPECT_TRUE(r.score.success) << "seed " << seed + k << "\n" << sim::format_table(r.score);
  }
}

TEST(SimCell, ASnapshotOfARunningCellShowsThatMoment) {
  auto cell = make_lockstep_cell(with_blocks({large(sim::BlockColour::kYellow, 0.05, 0.22, 0.0)}));
  until_idle(*cell);
  const camera::Snapshot before = cell->snapshot();
  EXPECT_EQ(before.frame.time, cell->now());
  ASSERT_EQ(before.truth.blocks.size(), 1u);
  EXPECT_TRUE(before.truth.blocks[0].T_world_block.matrix() ==
              cell->blocks()[0].T_world_block.matrix());

  planner::CommandIds ids;
  const Vec3 place(-0.10, 0.18, sim::kLargeBlockSide_m / 2);
  const auto motion = move_first_block(*cell, ids, place);
  ASSERT_TRUE(motion->succeeded()) << motion->error();
  const camera::Snapshot after = cell->snapshot();
  EXPECT_GT(after.frame.time, before.frame.time);
  EXPECT_LT((after.truth.blocks[0].T_world_block.translation() - place).head<2>().norm(),
            kPlaceTolerance_m);
  // The camera saw the block go: the images differ where it was and where it is.
  cv::Mat diff;
  cv::absdiff(before.frame.color_bgr, after.frame.color_bgr, diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1) > 60), 500);
}

// The camera as vision reads it: a frame each 1/30 s of the cell's clock, showing the world then.
void expect_frames_at_the_camera_rate(SimCell& cell) {
  camera::Frame first, next;
  ASSERT_EQ(cell.camera().grab(cell.now(), first), camera::GrabResult::kFrame)
      << cell.camera().last_error();
  EXPECT_EQ(cell.camera().grab(first.time, next), camera::GrabResult::kNotReady)
      << "one frame per frame time";
  const Duration frame_period = from_seconds(1.0 / cell.config().camera.frame_rate_hz);
  while (cell.now() < first.time + frame_period) cell.advance();
  ASSERT_EQ(cell.camera().grab(cell.now(), next), camera::GrabResult::kFrame);
  EXPECT_GT(next.time, first.time);
  EXPECT_EQ(next.color_bgr.cols, cell.config().camera.intrinsics.width_px);
  EXPECT_GT(cv::countNonZero(next.depth_mm), next.depth_mm.total() / 2) << "the board is in view";
}

TEST(SimCell, TheLockstepCameraGivesAFrameEachFramePeriodOfTheVirtualClock) {
  auto cell = make_lockstep_cell(with_blocks({large(sim::BlockColour::kGreen, 0.0, 0.25, 0.0)}));
  expect_frames_at_the_camera_rate(*cell);
}

TEST(RealtimeSimCell, PicksABlockWithTheServosBehindAPty) {
  auto cell = paced_realtime_cell(
      with_blocks({large(sim::BlockColour::kOrange, 0.08, 0.22, deg_to_rad(-20))}));
  EXPECT_NE(cell->describe().find("/dev/pts/"), std::string::npos) << cell->describe();
  until_idle(*cell);
  planner::CommandIds ids;
  const Vec3 place(-0.08, 0.24, sim::kLargeBlockSide_m / 2);
  const auto motion = move_first_block(*cell, ids, place);
  ASSERT_TRUE(motion->succeeded()) << motion->error();
  const Vec3 placed = cell->blocks()[0].T_world_block.translation();
  EXPECT_LT((placed - place).head<2>().norm(), kPlaceTolerance_m) << placed.transpose();
  EXPECT_NEAR(placed.z(), sim::kLargeBlockSide_m / 2, 0.001);
  expect_frames_at_the_camera_rate(*cell);
  const std::string report = cell->stop();
  EXPECT_NE(report.find("Hz achieved"), std::string::npos) << report;
}

// Every safety transition of the realtime cell reaches its log, from the event ring, with the
// states and the reason.
TEST(RealtimeSimCell, LogsEachSafetyTransitionWithItsReason) {
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  SimCellOptions options;
  options.stack.logger = std::make_shared<spdlog::logger>("cell", sink);
  auto cell = paced_realtime_cell(with_blocks({}), options);
  until_idle(*cell);
  (void)cell->controller().request_estop();
  for (int i = 0; i < 20; ++i) cell->advance();
  control::ControlCommand reset;
  reset.kind = control::ControlCommand::Kind::kReset;
  reset.issued_at = cell->now();
  ASSERT_TRUE(cell->controller().submit(reset));
  auto logged = [&](const std::string& text) {
    for (const std::string& line : sink->last_formatted()) {
      if (line.find(text) != std::string::npos) return true;
    }
    return false;
  };
  // The writer drains every 20 ms: give it a few.
  for (int i = 0; i < 100 && !logged("e-stop -> idle: reset"); ++i) cell->advance();
  std::string all;
  for (const std::string& line : sink->last_formatted()) all += line;
  EXPECT_TRUE(logged("disabled -> idle: control loop started")) << all;
  EXPECT_TRUE(logged("idle -> e-stop: e-stop")) << all;
  EXPECT_TRUE(logged("e-stop -> idle: reset")) << all;
  EXPECT_EQ(cell->controller().state().events_dropped, 0u);
}

// The arm starts over the pty on a bus that loses and garbles replies (start-up asks again).
TEST(RealtimeSimCell, StartsOnANoisyBusWhateverTheSeed) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SimCellOptions options;
    options.faults.seed = seed;
    options.faults.drop_reply_fraction = 0.01;
    options.faults.corrupt_byte_fraction = 0.001;
    std::unique_ptr<SimCell> cell;
    try {
      cell = paced_realtime_cell(with_blocks({}), options);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "fault seed " << seed << ": " << e.what();
      continue;
    }
    until_idle(*cell);
  }
}

// ---- e-stop: the arm holds (MuJoCo has gravity: a goal that follows the arm lets it fall)
// ---------

// A jerk-limited move from the current goal to `target`, submitted; false when it was not queued.
bool submit_move(SimCell& cell, const arm::JointArray& target, std::uint32_t id) {
  control::ControlCommand c;
  c.kind = control::ControlCommand::Kind::kMove;
  c.id = id;
  c.issued_at = cell.now();
  if (trajectory::plan_jerk_limited_move(cell.config().robot, cell.controller().state().commanded,
                                         target, c.trajectory) != trajectory::PlanResult::kOk) {
    return false;
  }
  return cell.controller().submit(c);
}

enum class EStopWhen { kAtRest, kMidMove };
enum class EStopPath { kQueued, kFast };

struct EStopHold {
  double brake_s = 0.0;                // e-stop to the end of the brake (the goal at rest)
  arm::JointArray max_moved_rad{};     // per joint, in the 5 s after the brake ended
  arm::JointArray at_brake_end_rad{};  // measured, when the brake ended
  control::ControllerState last;       // at the end of the 5 s
};

// Takes the arm home from its sleep pose (stopping halfway for kMidMove), e-stops it, and watches
// the measured joints for 5 s from the end of the brake.
EStopHold estop_and_watch(SimCell& cell, EStopWhen when, EStopPath path) {
  EStopHold r;
  until_idle(cell);
  const std::uint32_t id = 41;
  EXPECT_TRUE(submit_move(cell, cell.config().robot.home_rad, id));
  if (when == EStopWhen::kAtRest) {
    const TimePoint limit = cell.now() + from_seconds(10.0);
    while (cell.controller().state().finished_move_id != id && cell.now() < limit) cell.advance();
    EXPECT_EQ(cell.controller().state().finished_move_id, id) << "the move home finished";
    const TimePoint settle = cell.now() + from_seconds(1.0);
    while (cell.now() < settle) cell.advance();
  } else {
    const TimePoint limit = cell.now() + from_seconds(10.0);
    auto halfway = [&] {
      const auto& s = cell.controller().state();
      return s.active_move_id == id && s.move_elapsed_s > 0.5 * s.move_duration_s;
    };
    while (!halfway() && cell.now() < limit) cell.advance();
    EXPECT_TRUE(halfway()) << "the move home got halfway";
  }
  const TimePoint estop_at = cell.now();
  if (path == EStopPath::kFast) {
    (void)cell.controller().request_estop();
  } else {
    control::ControlCommand c;
    c.kind = control::ControlCommand::Kind::kEStop;
    c.issued_at = cell.now();
    EXPECT_TRUE(cell.controller().submit(c));
  }
  auto braked = [&] {
    const auto& s = cell.controller().state();
    if (s.safety != control::SafetyState::kEStop) return false;
    for (double v : s.commanded.velocity_rad_s) {
      if (v != 0.0) return false;
    }
    return true;
  };
  const TimePoint brake_limit = cell.now() + from_seconds(3.0);
  while (!braked() && cell.now() < brake_limit) cell.advance();
  EXPECT_TRUE(braked()) << "the brake ended within 3 s";
  r.brake_s = to_seconds(cell.now() - estop_at);
  r.at_brake_end_rad = cell.controller().state().measured.position_rad;
  const TimePoint watch_until = cell.now() + from_seconds(5.0);
  while (cell.now() < watch_until) {
    cell.advance();
    const auto& s = cell.controller().state();
    for (std::size_t j = 0; j < arm::kNumJoints; ++j) {
      r.max_moved_rad[j] = std::max(r.max_moved_rad[j],
                                    std::abs(s.measured.position_rad[j] - r.at_brake_end_rad[j]));
    }
  }
  r.last = cell.controller().state();
  return r;
}

void expect_held(const EStopHold& r, const SimCell& cell) {
  const auto names = cell.config().robot.joint_names();
  for (std::size_t j = 0; j < arm::kNumJoints; ++j) {
    EXPECT_LT(rad_to_deg(r.max_moved_rad[j]), 0.5)
        << names[j] << " moved " << rad_to_deg(r.max_moved_rad[j]) << " deg after the brake (from "
        << rad_to_deg(r.at_brake_end_rad[j]) << " deg)";
  }
  EXPECT_EQ(r.last.safety, control::SafetyState::kEStop);
  EXPECT_TRUE(r.last.torque_enabled) << "estop_policy hold keeps torque on";
  EXPECT_TRUE(cell.config().robot.within_limits(r.last.commanded.position_rad))
      << "the held goal is inside the limits";
}

// After the e-stop, a reset and a move back to the sleep pose work (the goal is where it can move
// from).
void expect_reset_and_move(SimCell& cell) {
  control::ControlCommand reset;
  reset.kind = control::ControlCommand::Kind::kReset;
  reset.issued_at = cell.now();
  ASSERT_TRUE(cell.controller().submit(reset));
  for (int i = 0; i < 20; ++i) cell.advance();
  ASSERT_EQ(cell.controller().state().safety, control::SafetyState::kIdle)
      << control::to_string(cell.controller().state().last_refusal.reason);
  const std::uint32_t id = 42;
  ASSERT_TRUE(submit_move(cell, cell.config().robot.sleep_rad, id));
  const TimePoint limit = cell.now() + from_seconds(10.0);
  while (cell.controller().state().finished_move_id != id && cell.now() < limit) cell.advance();
  const auto& s = cell.controller().state();
  EXPECT_EQ(s.finished_move_id, id) << "the move after the reset: " << control::to_string(s.safety)
                                    << ", " << control::to_string(s.last_transition.cause.reason);
}

std::string estop_case_name(const std::tuple<bool, EStopWhen, EStopPath>& p) {
  return std::string(std::get<0>(p) ? "Realtime" : "Lockstep") +
         (std::get<1>(p) == EStopWhen::kAtRest ? "AtRest" : "MidMove") +
         (std::get<2>(p) == EStopPath::kFast ? "Fast" : "Queued");
}

class EStopHolds : public ::testing::TestWithParam<std::tuple<bool, EStopWhen, EStopPath>> {};

TEST_P(EStopHolds, NoJointMovesHalfADegreeInTheFiveSecondsAfterTheBrake) {
  const auto [realtime, when, path] = GetParam();
  SimCellConfig config = with_blocks({});
  auto cell =
      realtime ? paced_realtime_cell(std::move(config)) : make_lockstep_cell(std::move(config));
  const EStopHold r = estop_and_watch(*cell, when, path);
  expect_held(r, *cell);
  RecordProperty("brake_s", std::to_string(r.brake_s));
  RecordProperty("max_moved_deg", std::to_string(rad_to_deg(*std::max_element(
                                      r.max_moved_rad.begin(), r.max_moved_rad.end()))));
  expect_reset_and_move(*cell);
}

INSTANTIATE_TEST_SUITE_P(
    BothCells, EStopHolds,
    ::testing::Values(std::tuple{false, EStopWhen::kAtRest, EStopPath::kQueued},
                      std::tuple{false, EStopWhen::kMidMove, EStopPath::kFast},
                      std::tuple{false, EStopWhen::kMidMove, EStopPath::kQueued},
                      std::tuple{true, EStopWhen::kAtRest, EStopPath::kFast},
                      std::tuple{true, EStopWhen::kMidMove, EStopPath::kQueued}),
    [](const auto& info) { return estop_case_name(info.param); });

// ---- a throw inside the loop or the run: the arm brakes to rest (issue 10)
// -------------------------------------------------------------------------

double fastest_commanded_rad_s(const control::ControllerState& s) {
  double v = 0.0;
  for (const double x : s.commanded.velocity_rad_s) v = std::max(v, std::abs(x));
  return v;
}

void expect_braked_to_rest_holding(SimCell& cell) {
  const auto& s = cell.controller().state();
  EXPECT_EQ(s.safety, control::SafetyState::kEStop) << control::to_string(s.safety);
  EXPECT_EQ(fastest_commanded_rad_s(s), 0.0) << "the goal is at rest";
  EXPECT_TRUE(s.torque_enabled) << "estop_policy hold keeps torque on";
  const auto names = cell.config().robot.joint_names();
  for (std::size_t j = 0; j < arm::kNumJoints; ++j) {
    EXPECT_LT(std::abs(s.measured.velocity_rad_s[j]), 0.1) << names[j] << " still moving";
  }
}

// Both are asked every control period (progress lines come only between moves, at rest).
enum class ThrowingCallback { kSnapshotRequested, kStopRequested };

class SimRunThrow : public ::testing::TestWithParam<ThrowingCallback> {};

TEST_P(SimRunThrow, ACallbackThrowingMidMoveBrakesTheLockstepArmToRestWithinItsLimitsThenRethrows) {
  auto cell = make_lockstep_cell(cell_config("pick_n_stack", 2));
  // Every tick's goal, drained before the ring fills.
  std::vector<control::TelemetryRecord> records;
  const auto drain = [&] {
    control::TelemetryRecord r;
    while (cell->controller().telemetry().pop(r)) records.push_back(r);
  };
  std::size_t thrown_at = 0;
  SimRunOptions o;
  // Throws from the chosen callback the first time it is called while the arm moves.
  const auto maybe_throw = [&] {
    drain();
    const auto& s = cell->controller().state();
    if (s.safety == control::SafetyState::kMoving && fastest_commanded_rad_s(s) > 0.5) {
      thrown_at = records.size();
      throw std::runtime_error("the caller's callback failed");
    }
  };
  if (GetParam() == ThrowingCallback::kSnapshotRequested) {
    o.snapshot_requested = [&] {
      maybe_throw();
      return false;
    };
  } else {
    o.stop_requested = [&] {
      maybe_throw();
      return false;
    };
  }
  try {
    (void)run_sim(*cell, o);
    ADD_FAILURE() << "run_sim did not rethrow";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "the caller's callback failed");
  }
  drain();
  expect_braked_to_rest_holding(*cell);
  ASSERT_GT(thrown_at, 0u);
  ASSERT_GT(records.size(), thrown_at + 1) << "the brake ticked";
  RecordProperty("brake_to_rest_s",
                 std::to_string(static_cast<double>(records.size() - thrown_at) / 200.0));
  // From the throw to rest: no joint's goal asks for more than its acceleration limit, and the
  // velocity changes smoothly (no jump to zero).
  const auto& limits = cell->controller().config().limits;
  const double dt = 1.0 / 200.0;
  for (std::size_t i = thrown_at; i < records.size(); ++i) {
    for (std::size_t j = 0; j < arm::kNumJoints; ++j) {
      const double a = limits[j].acceleration_rad_s2;
      EXPECT_LE(std::abs(records[i].commanded_acceleration_rad_s2[j]), a * (1 + 1e-9))
          << "tick " << i;
      const double dv =
          records[i].commanded_velocity_rad_s[j] - records[i - 1].commanded_velocity_rad_s[j];
      EXPECT_LE(std::abs(dv), a * dt * (1 + 1e-6)) << "joint " << j << " tick " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BothCallbacks, SimRunThrow,
                         ::testing::Values(ThrowingCallback::kSnapshotRequested,
                                           ThrowingCallback::kStopRequested),
                         [](const auto& info) {
                           return info.param == ThrowingCallback::kSnapshotRequested
                                      ? "SnapshotRequested"
                                      : "StopRequested";
                         });

TEST(RealtimeSimCell, AThrowInsideTheControlThreadMidMoveBrakesTheArmToRestAndIsRethrownNotFatal) {
  std::atomic<bool> throw_now{false};
  SimCellOptions options;
  options.stack.control_tick_hook = [&] {
    if (throw_now.exchange(false)) throw std::runtime_error("tick hook failed");
  };
  auto cell = paced_realtime_cell(with_blocks({}), options);
  until_idle(*cell);
  const std::uint32_t id = 43;
  ASSERT_TRUE(submit_move(*cell, cell->config().robot.home_rad, id));
  const TimePoint limit = cell->now() + from_seconds(10.0);
  auto halfway = [&] {
    const auto& s = cell->controller().state();
    return s.active_move_id == id && s.move_elapsed_s > 0.5 * s.move_duration_s;
  };
  while (!halfway() && cell->now() < limit) cell->advance();
  ASSERT_TRUE(halfway()) << "the move home got halfway";
  ASSERT_GT(fastest_commanded_rad_s(cell->controller().state()), 0.1) << "the arm moves";
  throw_now = true;
  std::string error;
  const TimePoint give_up = cell->now() + from_seconds(5.0);
  while (error.empty() && cell->now() < give_up) {
    try {
      cell->advance();
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
  }
  EXPECT_EQ(error, "tick hook failed") << "advance() rethrows the loop's exception";
  expect_braked_to_rest_holding(*cell);
  EXPECT_THROW(cell->advance(), std::runtime_error) << "and on every later call";
  const std::string report = cell->stop();
  EXPECT_NE(report.find("control loop stopped by an exception (tick hook failed)"),
            std::string::npos)
      << report;
}

}  // namespace
}  // namespace armlab::cell
