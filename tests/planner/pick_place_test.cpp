// The planner's geometry without the cell: turning the fingers square to a block, and moving the
// place of a motion under way. (The motions themselves run against the simulated cell in
// tests/cell/sim_cell_test.cpp.)

#include "armlab/planner/pick_place.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "armlab/arm/arm_config.hpp"
#include "armlab/arm/conversions.hpp"
#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "legs_done.hpp"
#include "support/property.hpp"

namespace armlab::planner {
namespace {

const kinematics::IkSolution* forward_solution(const kinematics::IkSolutions& s) {
  for (const auto& solution : s.solutions) {
    if (solution.forward && solution.reachable) return &solution;
  }
  return nullptr;
}

const kinematics::RobotModel& robot() {
  static const kinematics::RobotModel model =
      kinematics::load_robot_model(testing::source_path("config/rx200.yaml"));
  return model;
}

// Yaw of the tool's y axis (across the fingers) in the world, at joints q.
double finger_yaw(const JointArray& q) {
  const Vec3 across = (robot().T_world_base * kinematics::fk_pox(robot(), q)).linear().col(1);
  return std::atan2(across.y(), across.x());
}

double quarter_turn_error(double a) {
  return std::abs(a - kPi / 2 * std::round(a / (kPi / 2)));
}

// The fingers are symmetric: an axis and its reverse are the same grasp.
double half_turn_error(double a) {
  return std::abs(a - kPi * std::round(a / kPi));
}

Vec3 tool_world(const JointArray& q) {
  return robot().T_world_base * kinematics::fk_pox(robot(), q).translation();
}

// A pick and place started from home: a block 200 mm out, 100 mm right of the arm's plane, to go
// 100 mm left of it.
class PickPlaceUnderWay : public ::testing::Test {
 protected:
  void SetUp() override {
    r.pick.centre_m = Vec3(0.10, 0.20, 0.019);
    r.place_centre_m = Vec3(-0.10, 0.20, 0.019);
    arm.state.commanded.position_rad = robot().home_rad;
    ASSERT_TRUE(motion.start(r, arm.state.commanded.position_rad).ok());
  }
  CommandIds ids;
  PickPlace motion{robot(), ids};
  PickPlaceRequest r;
  LegsDone arm;
};

TEST_F(PickPlaceUnderWay, APlaceMovedBeforeTheArmHeadsForItIsWhereTheArmGoes) {
  // The block below was seen 12 mm further out and 4 mm lower than where it was put.
  const Vec3 moved(-0.10, 0.212, 0.015);
  while (motion.phase() != PickPlace::Phase::kLiftPick) arm.step(motion);
  ASSERT_TRUE(motion.retarget_place(moved, 0.2).ok());
  while (motion.phase() != PickPlace::Phase::kToPlace) arm.step(motion);
  ASSERT_TRUE(arm.last && arm.last->kind == control::ControlCommand::Kind::kMove);
  const PickPlaceConfig config;
  const Vec3 above =
      moved + Vec3(0, 0, config.grasp_above_centre_m + config.release_drop_m + config.hover_m);
  EXPECT_LT((tool_world(arm.last->trajectory.end_state().position_rad) - above).norm(), 1e-6);
  // Once it is on its way there, the place stays.
  const Status late = motion.retarget_place(r.place_centre_m, 0.0);
  EXPECT_FALSE(late.ok());
  while (motion.phase() != PickPlace::Phase::kRelease) arm.step(motion);
  const Vec3 at = moved + Vec3(0, 0, config.grasp_above_centre_m + config.release_drop_m);
  EXPECT_LT((tool_world(arm.state.commanded.position_rad) - at).norm(), 1e-4);
}

// The arm rests a degree or so below its goal at the shoulder and the elbow (gravity against a
// P-controlled servo). The first descent of each kind ends that far off; the next, led by it, ends
// where it was asked.
TEST_F(PickPlaceUnderWay, EachDescentIsLedByTheSagTheLastOfItsKindMeasured) {
  arm.sag_rad = {0.0, 0.022, 0.028, -0.01, 0.0};
  const PickPlaceConfig config;
  const Vec3 grasp_offset(0, 0, config.grasp_above_centre_m);
  const Vec3 release_offset(0, 0, config.grasp_above_centre_m + config.release_drop_m);
  const auto measured_tool = [&] {
    JointArray q{};
    for (std::size_t j = 0; j < kinematics::kNumJoints; ++j)
      q[j] = arm.state.measured.position_rad[j];
    return tool_world(q);
  };
  // How far from the grasp point and from the release point the arm rests, for `request`.
  struct Misses {
    double grasp_m, release_m;
  };
  const auto run = [&](PickPlace& m, const PickPlaceRequest& request) {
    EXPECT_TRUE(m.start(request, arm.state.commanded.position_rad).ok());
    Misses out{};
    while (m.phase() != PickPlace::Phase::kGrasp && !m.finished()) arm.step(m);
    out.grasp_m = (measured_tool() - (request.pick.centre_m + grasp_offset)).norm();
    while (m.phase() != PickPlace::Phase::kRelease && !m.finished()) arm.step(m);
    out.release_m = (measured_tool() - (request.place_centre_m + release_offset)).norm();
    while (!m.finished()) arm.step(m);
    EXPECT_TRUE(m.succeeded()) << m.error();
    return out;
  };
  PickPlaceRequest back;  // from where the first ended to another place
  back.pick.centre_m = r.place_centre_m;
  back.place_centre_m = Vec3(0.05, 0.25, 0.019);

  PickPlaceConfig lead_config;
  lead_config.lead_sag = true;
  lead_config.correct_sag_above_m = 0.0;
  PickPlace led{robot(), ids, lead_config};
  const Misses first = run(led, r);
  EXPECT_GT(first.grasp_m, 0.005) << "the first of each kind: not led";
  EXPECT_GT(first.release_m, 0.005);
  const Misses second = run(led, back);
  EXPECT_LT(second.grasp_m, 0.001);
  EXPECT_LT(second.release_m, 0.001);

  // Told not to lead, the second ends as far off as the first.
  PickPlaceConfig unled_config;
  unled_config.lead_sag = false;
  unled_config.correct_sag_above_m = 0.0;
  PickPlace unled{robot(), ids, unled_config};
  run(unled, r);
  const Misses again = run(unled, back);
  EXPECT_GT(again.grasp_m, 0.005);
  EXPECT_GT(again.release_m, 0.005);
}

TEST_F(PickPlaceUnderWay, AGraspOnAStackThatRestsBelowItsGoalIsCorrectedBeforeTheFingersClose) {
  arm.sag_rad = {0.0, 0.022, 0.028, -0.01, 0.0};
  const PickPlaceConfig config;
  ASSERT_GT(config.correct_sag_above_m, 0.0);
  const auto measured_tool = [&] { return tool_world(arm.state.measured.position_rad); };
  PickPlace m{robot(), ids, config};
  // Off the top of a stack of two, onto a block.
  r.pick.centre_m.z() = 0.057;
  r.place_centre_m.z() = 0.057;
  ASSERT_TRUE(m.start(r, arm.state.commanded.position_rad).ok());
  while (m.phase() != PickPlace::Phase::kGrasp && !m.finished()) arm.step(m);
  const Vec3 grasp = r.pick.centre_m + Vec3(0, 0, config.grasp_above_centre_m);
  EXPECT_LT((measured_tool() - grasp).norm(), 0.001);
  // Not at the place: the block in the fingers rests on the one below by then.
  while (m.phase() != PickPlace::Phase::kRelease && !m.finished()) arm.step(m);
  const Vec3 release =
      r.place_centre_m + Vec3(0, 0, config.grasp_above_centre_m + config.release_drop_m);
  EXPECT_GT((measured_tool() - release).norm(), 0.005);
  while (!m.finished()) arm.step(m);
  EXPECT_TRUE(m.succeeded()) << m.error();

  // Over the board a low tool is left as it is; so is one pushed up (resting on something).
  PickPlaceRequest back;
  back.pick.centre_m = r.place_centre_m;
  back.place_centre_m = Vec3(0.05, 0.25, 0.019);
  ASSERT_TRUE(m.start(back, arm.state.commanded.position_rad).ok());
  arm.sag_rad = {0.0, -0.022, -0.028, 0.01, 0.0};
  while (m.phase() != PickPlace::Phase::kGrasp && !m.finished()) arm.step(m);
  EXPECT_GT(
      (measured_tool() - (back.pick.centre_m + Vec3(0, 0, config.grasp_above_centre_m))).norm(),
      0.005);
  arm.sag_rad = {0.0, 0.022, 0.028, -0.01, 0.0};
  while (m.phase() != PickPlace::Phase::kRelease && !m.finished()) arm.step(m);
  EXPECT_GT((measured_tool() - (back.place_centre_m +
                                Vec3(0, 0, config.grasp_above_centre_m + config.release_drop_m)))
                .norm(),
            0.005);
  while (!m.finished()) arm.step(m);
  EXPECT_TRUE(m.succeeded()) << m.error();
}

// The stop that ended the motion before this one (a block skipped) left the arm holding: that hold
// is ready for this motion's moves. A stop after this motion began ends it.
TEST_F(PickPlaceUnderWay, AHoldFromBeforeTheMotionBeganIsNoStopOfIts) {
  control::ControllerState state;
  state.commanded.position_rad = robot().home_rad;
  state.safety = control::SafetyState::kHolding;
  state.last_transition.time = TimePoint{from_seconds(1.0)};
  state.last_transition.from = control::SafetyState::kMoving;
  state.last_transition.to = control::SafetyState::kHolding;
  ASSERT_TRUE(motion.step(TimePoint{from_seconds(2.0)}, state));  // its first leg
  (void)motion.step(TimePoint{from_seconds(2.1)}, state);
  EXPECT_NE(motion.phase(), PickPlace::Phase::kFailed) << motion.error();

  state.last_transition.time = TimePoint{from_seconds(2.2)};
  (void)motion.step(TimePoint{from_seconds(2.3)}, state);
  EXPECT_EQ(motion.phase(), PickPlace::Phase::kFailed);
  EXPECT_NE(motion.error().find("the arm was stopped"), std::string::npos) << motion.error();
}

TEST_F(PickPlaceUnderWay, AnUnreachablePlaceAfterThePickIsRefusedAndTheOldOneKept) {
  while (motion.phase() != PickPlace::Phase::kLiftPick) arm.step(motion);
  const Status far = motion.retarget_place(Vec3(0.0, 0.9, 0.019), 0.0);
  ASSERT_FALSE(far.ok());
  EXPECT_NE(far.error().message.find("cannot reach above the place"), std::string::npos)
      << far.error().message;
  while (motion.phase() != PickPlace::Phase::kRelease) arm.step(motion);
  const PickPlaceConfig config;
  const Vec3 at =
      r.place_centre_m + Vec3(0, 0, config.grasp_above_centre_m + config.release_drop_m);
  EXPECT_LT((tool_world(arm.state.commanded.position_rad) - at).norm(), 1e-4);
}

TEST_F(PickPlaceUnderWay, BackingOffAfterAGraspOnNothingLiftsStraightUpThenClearsTheView) {
  arm.close_on_nothing = true;
  while (!motion.finished()) arm.step(motion);
  ASSERT_EQ(motion.failed_in(), PickPlace::Phase::kGrasp) << motion.error();
  const JointArray at_grasp = arm.state.commanded.position_rad;
  ASSERT_TRUE(motion.back_off(at_grasp, robot().look_rad).ok());
  EXPECT_EQ(motion.failed_in(), PickPlace::Phase::kIdle);
  std::vector<control::ControlCommand::Kind> legs;
  std::vector<Vec3> ends;
  std::uint32_t last_id = 0;
  while (!motion.finished()) {
    arm.step(motion);
    if (arm.last && arm.last->id != last_id) {
      last_id = arm.last->id;
      legs.push_back(arm.last->kind);
      if (arm.last->kind == control::ControlCommand::Kind::kMove)
        ends.push_back(tool_world(arm.last->trajectory.end_state().position_rad));
    }
  }
  ASSERT_TRUE(motion.succeeded()) << motion.error();
  using Kind = control::ControlCommand::Kind;
  EXPECT_EQ(legs, (std::vector<Kind>{Kind::kGripperOpen, Kind::kMove, Kind::kMove}));
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_LT((ends[0] - (tool_world(at_grasp) + Vec3(0, 0, PickPlaceConfig{}.hover_m))).norm(),
            1e-4);
  for (std::size_t j = 0; j < kinematics::kNumJoints; ++j)
    EXPECT_NEAR(arm.state.commanded.position_rad[j], robot().look_rad[j], 1e-9) << "joint " << j;
}

// The controller tick by tick (5 ms): the goal follows the move it was handed from the move's
// start time, and the arm measures the goal, plus `ringing` on the wrist after a move ends while
// `ringing_for_s` lasts. The fingers stall on a block or reach the open end at once.
struct TickByTick {
  control::ControllerState state;
  TimePoint now{0};
  trajectory::Trajectory active;
  TimePoint active_start{0};
  std::uint32_t active_id = 0;
  TimePoint ended{0};
  double ringing_rad_s = 0.0;
  double ringing_for_s = 0.0;
  // The fingers open at this speed (m/s each) instead of at once; 0: at once.
  double opening_m_s = 0.0;
  double finger_m = 0.0;
  std::vector<control::ControlCommand> sent;
  std::vector<TimePoint> sent_at;

  void step(PickPlace& motion) {
    using Kind = control::ControlCommand::Kind;
    now += std::chrono::milliseconds(5);
    state.time = now;
    if (active_id != 0) {
      active.sample(to_seconds(now - active_start), state.commanded);
      if (to_seconds(now - active_start) >= active.duration_s) {
        state.finished_move_id = active_id;
        state.safety = control::SafetyState::kIdle;
        active_id = 0;
        ended = now;
      }
    }
    const arm::GripperGeometry fingers = arm::gripper_geometry(robot().gripper);
    if (opening_m_s > 0.0 && state.gripper == arm::GripperStatus::kMoving) {
      finger_m = std::min(finger_m + opening_m_s * 0.005, fingers.finger_max_m);
      if (finger_m >= fingers.finger_max_m) state.gripper = arm::GripperStatus::kOpen;
    }
    state.measured.gripper_position_rad = arm::servo_rad_from_finger(fingers, finger_m);
    state.measured.position_rad = state.commanded.position_rad;
    state.measured.velocity_rad_s = state.commanded.velocity_rad_s;
    if (active_id == 0 && ended != TimePoint{0} && to_seconds(now - ended) < ringing_for_s)
      state.measured.velocity_rad_s[3] = ringing_rad_s;
    if (auto c = motion.step(now, state)) {
      sent.push_back(*c);
      sent_at.push_back(now);
      if (c->kind == Kind::kMove) {
        active = c->trajectory;
        active_start = c->start_at.count() == 0 ? now : c->start_at;
        active_id = c->id;
        state.active_move_id = c->id;
        state.safety = control::SafetyState::kMoving;
      }
      if (c->kind == Kind::kGripperClose) {
        state.gripper = arm::GripperStatus::kHolding;
        finger_m = 0.019 + robot().gripper.pad_m;  // on a large block
      }
      if (c->kind == Kind::kGripperOpen)
        state.gripper = opening_m_s > 0.0 ? arm::GripperStatus::kMoving : arm::GripperStatus::kOpen;
    }
  }
};

TEST_F(PickPlaceUnderWay, TheLiftBlendsIntoTheMoveToThePlaceWithoutStoppingAtTheTop) {
  TickByTick ticks;
  ticks.state.commanded.position_rad = robot().home_rad;
  ticks.state.safety = control::SafetyState::kIdle;
  PickPlace m{robot(), ids};
  ASSERT_TRUE(m.start(r, robot().home_rad).ok());
  while (m.phase() != PickPlace::Phase::kToPlace && !m.finished()) ticks.step(m);
  ASSERT_EQ(m.phase(), PickPlace::Phase::kToPlace) << m.error();
  // The lift and the move to the place, the two last commands.
  ASSERT_GE(ticks.sent.size(), 2u);
  const control::ControlCommand& lift = ticks.sent[ticks.sent.size() - 2];
  const control::ControlCommand& to_place = ticks.sent.back();
  ASSERT_EQ(to_place.kind, control::ControlCommand::Kind::kMove);
  const PickPlaceConfig config;
  const double risen = tool_world(ticks.state.commanded.position_rad).z() -
                       tool_world(lift.trajectory.start_state().position_rad).z();
  // Handed over once the tool has risen all but the blend, before the lift has ended...
  EXPECT_GE(risen, config.hover_m - config.lift_blend_m - 1e-9);
  EXPECT_LT(risen, config.hover_m - config.lift_blend_m + 0.003);
  double upward = 0.0;
  for (const double v : ticks.state.commanded.velocity_rad_s)
    upward = std::max(upward, std::abs(v));
  EXPECT_GT(upward, 0.05) << "the arm is still moving when the next move takes over";
  // ...by a move that starts from the goal of that tick, velocity and all (no jump).
  EXPECT_EQ(to_place.start_at, ticks.state.time);
  const trajectory::JointState start = to_place.trajectory.start_state();
  for (std::size_t j = 0; j < kinematics::kNumJoints; ++j) {
    EXPECT_NEAR(start.position_rad[j], ticks.state.commanded.position_rad[j], 1e-12) << j;
    EXPECT_NEAR(start.velocity_rad_s[j], ticks.state.commanded.velocity_rad_s[j], 1e-12) << j;
  }
  // And the motion still ends where it should: the block let go at the place.
  while (!m.finished()) ticks.step(m);
  EXPECT_TRUE(m.succeeded()) << m.error();
}

TEST_F(PickPlaceUnderWay, TheFingersCloseOnlyOnceTheArmHasComeToRestOrTheSettleTimeIsUp) {
  const PickPlaceConfig config;
  for (const double ringing_s : {0.1, 10.0}) {
    TickByTick ticks;
    ticks.state.commanded.position_rad = robot().home_rad;
    ticks.state.safety = control::SafetyState::kIdle;
    ticks.ringing_rad_s = 2 * config.settle_speed_rad_s;
    ticks.ringing_for_s = ringing_s;
    PickPlace m{robot(), ids};
    ASSERT_TRUE(m.start(r, robot().home_rad).ok());
    while (m.phase() != PickPlace::Phase::kGrasp && !m.finished()) ticks.step(m);
    while (ticks.sent.back().kind != control::ControlCommand::Kind::kGripperClose) ticks.step(m);
    const double waited = to_seconds(ticks.sent_at.back() - ticks.ended);
    if (ringing_s < config.settle_s) {
      // Still for settle_min_s after the ringing stopped, then at once.
      EXPECT_GE(waited, ringing_s + config.settle_min_s - 1e-9);
      EXPECT_LE(waited, ringing_s + config.settle_min_s + 0.011);
    } else {
      EXPECT_GE(waited, config.settle_s - 1e-9);
      EXPECT_LE(waited, config.settle_s + 0.006);
    }
  }
}

TEST_F(PickPlaceUnderWay, LettingGoEndsOnceThePadsAreClearOfTheBlockNotWhenTheFingersAreOpen) {
  TickByTick ticks;
  ticks.state.commanded.position_rad = robot().home_rad;
  ticks.state.safety = control::SafetyState::kIdle;
  ticks.state.gripper = arm::GripperStatus::kOpen;
  ticks.finger_m = robot().gripper.finger_max_m;
  ticks.opening_m_s = 0.02;
  PickPlace m{robot(), ids};
  ASSERT_TRUE(m.start(r, robot().home_rad).ok());
  while (m.phase() != PickPlace::Phase::kRelease && !m.finished()) ticks.step(m);
  ASSERT_EQ(m.phase(), PickPlace::Phase::kRelease) << m.error();
  while (m.phase() == PickPlace::Phase::kRelease) ticks.step(m);
  ASSERT_EQ(m.phase(), PickPlace::Phase::kLiftPlace) << m.error();
  // The lift away went out with the fingers still opening, just past the clearance.
  EXPECT_EQ(ticks.state.gripper, arm::GripperStatus::kMoving);
  const double clear = ticks.finger_m - robot().gripper.pad_m - r.pick.side_m / 2;
  const PickPlaceConfig config;
  EXPECT_GE(clear, config.release_clearance_m - 1e-6);  // (the linkage inverted to a nanometre)
  EXPECT_LT(clear, config.release_clearance_m + 0.0002);
  EXPECT_EQ(ticks.sent.back().kind, control::ControlCommand::Kind::kMove);
  while (!m.finished()) ticks.step(m);
  EXPECT_TRUE(m.succeeded()) << m.error();
}

TEST(WristRotateForYaw, TurnsTheFingersSquareToTheBlockWithTheSmallestTurn) {
  std::mt19937_64 rng(testing::property_seed());
  std::uniform_real_distribution<double> x(0.12, 0.32), y(-0.2, 0.2), z(0.02, 0.15), yaw(-kPi, kPi);
  const auto n = testing::property_count(2000);
  for (std::uint64_t i = 0; i < n; ++i) {
    Vec3 tool(x(rng), y(rng), z(rng));
    while (!forward_solution(kinematics::solve_ik(robot(), {tool, kPi / 2, 0.0})))
      tool = Vec3(x(rng), y(rng), z(rng));
    const double block_yaw = yaw(rng);
    const double r = wrist_rotate_for_yaw(robot(), tool, block_yaw);
    EXPECT_LE(std::abs(r), kPi / 4 + 1e-12);
    const auto solutions = kinematics::solve_ik(robot(), {tool, kPi / 2, r});
    const auto* forward = forward_solution(solutions);
    ASSERT_NE(forward, nullptr) << tool.transpose();
    EXPECT_LT(quarter_turn_error(finger_yaw(forward->q_rad) - block_yaw), 1e-9)
        << "tool " << tool.transpose() << " block yaw " << block_yaw << " wrist " << r;
  }
}

TEST(UsualGraspAxis, IsTheFaceAxisTheFingersCloseAlongAtTheUsualWristTurn) {
  std::mt19937_64 rng(testing::property_seed());
  std::uniform_real_distribution<double> x(0.12, 0.32), y(-0.2, 0.2), z(0.02, 0.15), yaw(-kPi, kPi);
  const auto n = testing::property_count(1000);
  std::uint64_t not_the_yaw = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    Vec3 tool(x(rng), y(rng), z(rng));
    while (!forward_solution(kinematics::solve_ik(robot(), {tool, kPi / 2, 0.0})))
      tool = Vec3(x(rng), y(rng), z(rng));
    const double block_yaw = yaw(rng);
    const double axis = usual_grasp_axis_rad(robot(), tool, block_yaw);
    EXPECT_LT(quarter_turn_error(axis - block_yaw), 1e-9) << "one of the block's face axes";
    const double r = wrist_rotate_for_yaw(robot(), tool, block_yaw);
    const auto solutions = kinematics::solve_ik(robot(), {tool, kPi / 2, r});
    const auto* forward = forward_solution(solutions);
    ASSERT_NE(forward, nullptr);
    EXPECT_LT(half_turn_error(finger_yaw(forward->q_rad) - axis), 1e-9)
        << "tool " << tool.transpose() << " block yaw " << block_yaw << " wrist " << r;
    if (half_turn_error(axis - block_yaw) > 0.1) ++not_the_yaw;
  }
  // Half the yaws are nearer the other face axis: the usual axis is often not the yaw itself.
  EXPECT_GT(not_the_yaw, n / 4);
}

TEST(PickPlaceOtherFaces, TheGraspClosesAlongTheOtherFaceAxis) {
  std::mt19937_64 rng(testing::property_seed());
  std::uniform_real_distribution<double> x(-0.15, 0.15), y(0.12, 0.3), yaw(-kPi, kPi);
  const auto n = testing::property_count(100);
  for (std::uint64_t i = 0; i < n; ++i) {
    PickPlaceRequest r;
    r.pick.centre_m = Vec3(x(rng), y(rng), 0.019);
    r.pick.yaw_rad = yaw(rng);
    r.place_centre_m = Vec3(0.0, 0.2, 0.019);
    const Vec3 tool_base = robot().T_world_base.inverse() *
                           (r.pick.centre_m + Vec3(0, 0, PickPlaceConfig{}.grasp_above_centre_m));
    const double usual = usual_grasp_axis_rad(robot(), tool_base, r.pick.yaw_rad);
    for (const bool other : {false, true}) {
      r.pick_other_faces = other;
      CommandIds ids;
      PickPlace motion{robot(), ids};
      LegsDone arm;
      arm.state.commanded.position_rad = robot().home_rad;
      ASSERT_TRUE(motion.start(r, arm.state.commanded.position_rad).ok())
          << r.pick.centre_m.transpose();
      while (motion.phase() != PickPlace::Phase::kGrasp) arm.step(motion);
      const double fingers = finger_yaw(arm.state.commanded.position_rad);
      EXPECT_LT(half_turn_error(fingers - usual - (other ? kPi / 2 : 0.0)), 1e-6)
          << "block at " << r.pick.centre_m.transpose() << " yaw " << r.pick.yaw_rad
          << (other ? ", other faces" : ", usual faces");
    }
  }
}

TEST(PickPlaceOtherFaces, AtThePlaceTheFingersLetGoAlongTheOtherFaceAxis) {
  std::mt19937_64 rng(testing::property_seed());
  std::uniform_real_distribution<double> x(-0.2, 0.2), y(-0.12, 0.3), yaw(-kPi, kPi);
  const auto n = testing::property_count(100);
  for (std::uint64_t i = 0; i < n; ++i) {
    PickPlaceRequest r;
    r.pick.centre_m = Vec3(0.0, 0.2, 0.019);
    r.place_centre_m = Vec3(x(rng), y(rng), 0.019);
    if (r.place_centre_m.head<2>().norm() < 0.15) continue;  // over the arm's base
    r.place_yaw_rad = yaw(rng);
    const Vec3 tool_base =
        robot().T_world_base.inverse() *
        (r.place_centre_m +
         Vec3(0, 0, PickPlaceConfig{}.grasp_above_centre_m + PickPlaceConfig{}.release_drop_m));
    const double usual = usual_grasp_axis_rad(robot(), tool_base, r.place_yaw_rad);
    for (const bool other : {false, true}) {
      r.place_other_faces = other;
      CommandIds ids;
      PickPlace motion{robot(), ids};
      LegsDone arm;
      arm.state.commanded.position_rad = robot().home_rad;
      ASSERT_TRUE(motion.start(r, arm.state.commanded.position_rad).ok())
          << r.place_centre_m.transpose();
      while (motion.phase() != PickPlace::Phase::kRelease) arm.step(motion);
      const double fingers = finger_yaw(arm.state.commanded.position_rad);
      EXPECT_LT(half_turn_error(fingers - usual - (other ? kPi / 2 : 0.0)), 1e-6)
          << "place at " << r.place_centre_m.transpose() << " yaw " << r.place_yaw_rad
          << (other ? ", other faces" : ", usual faces");
    }
  }
}

TEST(WristRotateForYaw, ABlockSquareToTheArmNeedsNoTurn) {
  // Straight ahead of the arm, a block with its faces along the arm's plane.
  const Vec3 ahead(0.25, 0.0, 0.05);  // base frame
  const auto solutions = kinematics::solve_ik(robot(), {ahead, kPi / 2, 0.0});
  ASSERT_NE(forward_solution(solutions), nullptr);
  const double yaw = finger_yaw(forward_solution(solutions)->q_rad);
  EXPECT_NEAR(wrist_rotate_for_yaw(robot(), ahead, yaw), 0.0, 1e-9);
  EXPECT_NEAR(wrist_rotate_for_yaw(robot(), ahead, yaw + kPi / 2), 0.0, 1e-9)
      << "a quarter turn is the same cube";
  EXPECT_NEAR(std::abs(wrist_rotate_for_yaw(robot(), ahead, yaw + 0.3)), 0.3, 1e-9);
}

}  // namespace
}  // namespace armlab::planner
