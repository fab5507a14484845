#include <gtest/gtest.h>

#include "lockstep_arm.hpp"

namespace armlab::control {
namespace {

using test::LockstepArm;
using Kind = ControlCommand::Kind;

// The seed report's Table III.
const std::array<JointArray, 5> kSeedWaypoints{{{-kPi / 4, -0.5, 0, kPi / 2, 0},
                                                {0, 0, 0, 0, 0},
                                                {kPi / 8, -0.5, 0, 0, kPi / 2},
                                                {kPi / 4, 0.5, 0, kPi / 2, 0},
                                                {0, 0, 0, 0, 0}}};

double rx200_finger_max() { return test::rx200().gripper.finger_max_m; }

double distance(const JointArray& a, const JointArray& b) {
  double d = 0;
  for (std::size_t i = 0; i < kNumJoints; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(Controller, StartsIdleHoldingWhereTheArmIs) {
  LockstepArm cell;
  cell.run_for(0.2);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kStarted);
  EXPECT_LT(distance(cell.state().commanded.position_rad, cell.state().measured.position_rad), 0.01);
}

class SeedWaypoints : public ::testing::TestWithParam<bool> {};

TEST_P(SeedWaypoints, RunWithinLimitsAndTheArmFollows) {
  const bool jerk_limited = GetParam();
  LockstepArm cell;
  cell.run_for(0.1);
  cell.clear_record();
  std::uint32_t id = 1;
  for (const auto& wp : kSeedWaypoints) {
    const ControlCommand c = jerk_limited ? cell.jerk_limited_move(wp, id) : cell.seed_move(wp, id);
    ASSERT_TRUE(cell.move(c)) << "waypoint " << id << " never finished";
    cell.run_for(0.6);  // settle
    EXPECT_LT(distance(cell.state().measured.position_rad, wp), 0.02) << "waypoint " << id;
    EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
    ++id;
  }
  // Commanded goals move at most v_max dt a tick (the fastest joint, pi rad/s, plus a little for the
  // 1 % the planners may round), and the servos stay within 0.1 rad of them beyond the lag of a
  // position loop at that speed (0.1 s of the goal's velocity).
  EXPECT_LT(cell.max_goal_step_rad(), 3.2 * cell.dt());
  EXPECT_LT(cell.max_following_excess_rad(), 0.1);
  RecordProperty("max_following_excess_rad", std::to_string(cell.max_following_excess_rad()));
  EXPECT_EQ(cell.state().bus.timeouts, 0u);
}

INSTANTIATE_TEST_SUITE_P(Profiles, SeedWaypoints, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "JerkLimited" : "Seed"; });

TEST(Controller, EStopDuringAFastMoveBrakesWithinTheDecelerationThenNeedsReset) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.5, 0, 0, 0, 0}, 7)));
  // Into the move, at speed.
  ASSERT_TRUE(cell.run_until([](const ControllerState& s) { return std::abs(s.commanded.velocity_rad_s[0]) > 2.0; }, 3.0));
  cell.clear_record();
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kEStop)));
  ASSERT_TRUE(cell.run_until([](const ControllerState& s) { return s.commanded.velocity_rad_s[0] == 0.0; }, 2.0));
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kEStopRequested);
  const double decel = cell.controller().config().safety.estop_deceleration_rad_s2;
  EXPECT_LE(cell.max_goal_velocity_change_rad_s(), decel * cell.dt() * 1.0001);
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());  // no jump in position
  // Moves are refused until reset.
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({0, 0, 0, 0, 0}, 8)));
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  EXPECT_EQ(cell.state().last_refusal.reason, Reason::kCommandRefused);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0, 0, 0, 0, 0}, 9)));
}

TEST(Controller, ABlockedJointIsAFollowingErrorAndTheArmHoldsWhereItIs) {
  LockstepArm cell;
  cell.run_for(0.1);
  cell.plant(1).set_stops(std::nullopt, 0.3);  // the waist hits something at 0.3 rad
  cell.clear_record();
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.2, 0, 0, 0, 0}, 3)));
  ASSERT_TRUE(cell.run_until([](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 5.0));
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kFollowingError);
  EXPECT_EQ(cell.state().last_transition.cause.joint, 0);
  cell.run_for(3.0);
  // Braked without a jump, then the goal crept back to where the arm is stopped.
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());
  EXPECT_LT(std::abs(cell.state().commanded.position_rad[0] - cell.state().measured.position_rad[0]), 0.01);
  EXPECT_EQ(cell.state().safety, SafetyState::kFault);
  cell.plant(1).set_stops(std::nullopt, std::nullopt);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0.5, 0, 0, 0, 0}, 4)));
}

TEST(Controller, AServoOverloadMidMoveFaultsAndResetRebootsItBack) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({0, 0.6, 0, 0, 0}, 5)));
  cell.run_for(0.4);
  cell.servos().servo(4)->inject_hardware_error(dynamixel::kHwOverload);
  cell.clear_record();
  ASSERT_TRUE(cell.run_until([](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 1.0));
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kHardwareError);
  EXPECT_EQ(cell.state().last_transition.cause.joint, 2);  // ID 4 is the elbow
  cell.run_for(1.0);
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.05);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kRecovering);
  cell.run_for(2.0);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle) << to_string(cell.state().last_transition.cause.reason);
  EXPECT_FALSE(cell.servos().servo(4)->alert());
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0, 0, 0, 0, 0}, 6)));
}

TEST(Controller, APulledBusFaultsAfterTheConfiguredFailuresAndResetAfterReplugging) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({0.8, 0, 0, 0, 0}, 1)));
  cell.run_for(0.3);
  cell.link().host.connect(nullptr);  // the cable is out
  cell.clear_record();
  ASSERT_TRUE(cell.run_until([](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 1.0));
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kBusFailure);
  EXPECT_GT(cell.state().bus.disconnected + cell.state().bus.timeouts, 0u);
  cell.run_for(0.5);
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());
  cell.link().host.connect(&cell.link().device);
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0, 0, 0, 0, 0}, 2)));
}

TEST(Controller, StaleAndMismatchedMovesAreRefusedWithTheReason) {
  LockstepArm cell;
  cell.run_for(0.1);
  ControlCommand stale = cell.jerk_limited_move({0.3, 0, 0, 0, 0}, 11);
  cell.run_for(0.5);  // older than command_stale_s by the time it arrives
  ASSERT_TRUE(cell.submit(stale));
  cell.run_for(0.05);
  EXPECT_EQ(cell.state().last_refusal.reason, Reason::kCommandStale);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);

  ControlCommand elsewhere = cell.jerk_limited_move({0.3, 0, 0, 0, 0}, 12);
  JointState from_elsewhere;
  from_elsewhere.position_rad = {0.5, 0, 0, 0, 0};  // not where the arm is
  trajectory::JerkLimitedInput in;
  in.current = from_elsewhere;
  in.target_position_rad = {0.3, 0, 0, 0, 0};
  in.limits = test::trajectory_limits();
  ASSERT_EQ(trajectory::plan_jerk_limited(in, elsewhere.trajectory), trajectory::PlanResult::kOk);
  ASSERT_TRUE(cell.submit(elsewhere));
  cell.run_for(0.05);
  EXPECT_EQ(cell.state().last_refusal.reason, Reason::kCommandMismatch);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
}

TEST(Controller, ANewMoveMidMotionTakesOverWithoutAJump) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.5, 0.3, 0, 0, 0}, 1)));
  cell.run_for(0.5);
  cell.clear_record();
  // Re-plan from the goal state now: the takeover must be continuous.
  ASSERT_TRUE(cell.move(cell.jerk_limited_move({-0.5, 0, 0.2, 0, 0}, 2)));
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());
  EXPECT_LT(cell.max_goal_velocity_change_rad_s(), 5.0 * cell.dt() * 1.05);  // acceleration limit
  EXPECT_EQ(cell.state().superseded_move_id, 1u) << "the replaced move is reported as superseded";
  EXPECT_EQ(cell.state().finished_move_id, 2u);
}

TEST(Controller, ARequestedEStopIsTakenOnTheNextTickEvenWithTheCommandQueueFull) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.0, 0, 0, 0, 0}, 1)));
  cell.step();
  ASSERT_EQ(cell.state().safety, SafetyState::kMoving);
  // Fill the queue: the e-stop must not wait behind it.
  std::size_t queued = 0;
  while (cell.submit(cell.simple(Kind::kGripperOpen))) ++queued;
  EXPECT_GT(queued, 0u);
  const std::uint64_t ticket = cell.controller().request_estop();
  EXPECT_EQ(ticket, 1u);
  cell.step();
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kEStopRequested);
  EXPECT_EQ(cell.state().estops_taken, ticket);
  // A second request while in e-stop is counted, and changes nothing else.
  EXPECT_EQ(cell.controller().request_estop(), 2u);
  cell.step();
  EXPECT_EQ(cell.state().estops_taken, 2u);
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
}

TEST(Controller, GripperClosingOnNothingEndsClosedAndOnABlockReportsHolding) {
  LockstepArm cell;
  cell.run_for(0.1);
  auto settled = [](const ControllerState& s) {
    return s.gripper == arm::GripperStatus::open || s.gripper == arm::GripperStatus::closed ||
           s.gripper == arm::GripperStatus::holding || s.gripper == arm::GripperStatus::blocked;
  };
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperOpen)));
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::open);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperClose)));
  cell.run_for(0.05);
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::closed);

  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperOpen)));
  cell.run_for(0.05);
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::open);
  // A 38 mm block between the fingers: the gripper servo stops where the fingers touch it.
  const double touch = cell.arm().gripper_rad_for_finger(0.019);
  const double open = cell.arm().gripper_rad_for_finger(rx200_finger_max());
  if (touch > open) {
    cell.plant(7).set_stops(std::nullopt, touch);
  } else {
    cell.plant(7).set_stops(touch, std::nullopt);
  }
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperClose)));
  cell.run_for(0.05);
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::holding);
  cell.run_for(3.0);  // holding the block at the grasp PWM does not overload the servo
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::holding);
}

}  // namespace
}  // namespace armlab::control
