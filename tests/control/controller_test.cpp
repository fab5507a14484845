#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "lockstep_arm.hpp"

namespace armlab::control {
namespace {

using test::LockstepArm;
using test::LockstepOptions;
using Kind = ControlCommand::Kind;

// The seed report's Table III.
const std::array<JointArray, 5> kSeedWaypoints{{{-kPi / 4, -0.5, 0, kPi / 2, 0},
                                                {0, 0, 0, 0, 0},
                                                {kPi / 8, -0.5, 0, 0, kPi / 2},
                                                {kPi / 4, 0.5, 0, kPi / 2, 0},
                                                {0, 0, 0, 0, 0}}};

double rx200_finger_max() {
  return test::rx200().gripper.finger_max_m;
}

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
  EXPECT_LT(distance(cell.state().commanded.position_rad, cell.state().measured.position_rad),
            0.01);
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
  // Commanded goals move at most v_max dt a tick (the fastest joint, pi rad/s, plus a little for
  // the 1 % the planners may round), and the servos stay within 0.1 rad of them beyond the lag of a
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
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return std::abs(s.commanded.velocity_rad_s[0]) > 2.0; }, 3.0));
  cell.clear_record();
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kEStop)));
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return s.commanded.velocity_rad_s[0] == 0.0; }, 2.0));
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kEStopRequested);
  // Within the waist's acceleration limit (which caps SafetyConfig::estop_deceleration_rad_s2).
  const double decel = test::rx200().joints[0].limits.acceleration_rad_s2;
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

// Each brake's largest commanded acceleration per joint, against the joint's acceleration limit.
void expect_brake_within_acceleration_limits(const std::vector<JointArray>& peak_by_case) {
  for (std::size_t k = 0; k < peak_by_case.size(); ++k) {
    for (std::size_t j = 0; j < kNumJoints; ++j) {
      EXPECT_LE(peak_by_case[k][j], test::rx200().joints[j].limits.acceleration_rad_s2 * 1.0001)
          << "case " << k << ", " << test::rx200().joints[j].name;
    }
  }
}

// Runs until the goal is at rest in `state`, returning each joint's peak |commanded acceleration|.
JointArray brake_peaks(LockstepArm& cell, SafetyState state) {
  JointArray peak{};
  auto at_rest = [&](const ControllerState& s) {
    for (std::size_t j = 0; j < kNumJoints; ++j)
      peak[j] = std::max(peak[j], std::abs(s.commanded.acceleration_rad_s2[j]));
    return s.safety == state &&
           std::all_of(s.commanded.velocity_rad_s.begin(), s.commanded.velocity_rad_s.end(),
                       [](double v) { return v == 0.0; });
  };
  EXPECT_TRUE(cell.run_until(at_rest, 3.0)) << "the goal came to rest in " << to_string(state);
  return peak;
}

// A fast move, then `brake` at speed; each joint's peak commanded acceleration until the goal is at
// rest in `braked`.
template <class Brake>
JointArray peaks_of_a_brake_at_speed(Brake brake, SafetyState braked) {
  LockstepArm cell;
  cell.run_for(0.1);
  EXPECT_TRUE(cell.submit(cell.jerk_limited_move({1.5, 0.3, -0.8, 1.2, 1.5}, 1)));
  EXPECT_TRUE(cell.run_until(
      [](const ControllerState& s) { return std::abs(s.commanded.velocity_rad_s[0]) > 1.5; }, 3.0));
  brake(cell);
  return brake_peaks(cell, braked);
}

TEST(Controller, EveryBrakeStaysWithinEachJointsAccelerationLimit) {
  std::vector<JointArray> peaks;
  peaks.push_back(peaks_of_a_brake_at_speed(
      [](LockstepArm& cell) { ASSERT_TRUE(cell.submit(cell.simple(Kind::kEStop))); },
      SafetyState::kEStop));
  peaks.push_back(peaks_of_a_brake_at_speed(
      [](LockstepArm& cell) {
        cell.link().host.connect(nullptr);  // the bus unplugged mid-move
        ASSERT_TRUE(cell.run_until(
            [](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 1.0));
        EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kBusFailure);
      },
      SafetyState::kFault));
  peaks.push_back(peaks_of_a_brake_at_speed(
      [](LockstepArm& cell) { ASSERT_TRUE(cell.submit(cell.simple(Kind::kStop))); },
      SafetyState::kHolding));
  expect_brake_within_acceleration_limits(peaks);
  // The brake does use the limit (it is not slower than it need be).
  EXPECT_GT(peaks[0][0], 0.99 * test::rx200().joints[0].limits.acceleration_rad_s2);
}

// A queued e-stop, or a request_estop(), mid-move on an arm whose servos sag under load: after the
// brake the goal holds, and so does the arm.
void expect_estop_holds_a_sagging_arm(bool fast) {
  LockstepOptions options;
  options.sag_rad = 0.02;
  LockstepArm cell(options);
  cell.run_for(0.2);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({0.8, -0.4, 0.5, 0.6, 0}, 1)));
  ASSERT_TRUE(cell.run_until([](const ControllerState& s) { return s.move_elapsed_s > 0.5; }, 3.0));
  if (fast) {
    (void)cell.controller().request_estop();
  } else {
    ASSERT_TRUE(cell.submit(cell.simple(Kind::kEStop)));
  }
  (void)brake_peaks(cell, SafetyState::kEStop);
  const JointArray goal = cell.state().commanded.position_rad;
  // The motor model's position loop trails its goal by about 0.1 s: let it catch up, then the arm
  // stays where it is.
  cell.run_for(0.5);
  const JointArray arm = cell.state().measured.position_rad;
  cell.run_for(4.5);
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  EXPECT_EQ(distance(cell.state().commanded.position_rad, goal), 0.0) << "the braked goal holds";
  EXPECT_LT(distance(cell.state().measured.position_rad, arm), deg_to_rad(0.5))
      << "and the arm with it";
  EXPECT_TRUE(cell.state().torque_enabled);
}

TEST(Controller, AQueuedEStopHoldsTheBrakedGoalOfASaggingArm) {
  expect_estop_holds_a_sagging_arm(false);
}

TEST(Controller, ARequestedEStopHoldsTheBrakedGoalOfASaggingArm) {
  expect_estop_holds_a_sagging_arm(true);
}

TEST(Controller, AnEStopWithTheTorqueOffPolicyCutsTorqueOnceBrakedAndSaysWhy) {
  LockstepOptions options;
  options.configure = [](ControllerConfig& c) { c.safety.estop_policy = TorquePolicy::kTorqueOff; };
  LockstepArm cell(options);
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.0, 0, 0, 0, 0}, 1)));
  cell.run_for(0.4);
  while (cell.controller().events().pop()) {
  }
  (void)cell.controller().request_estop();
  cell.step();
  EXPECT_TRUE(cell.state().torque_enabled) << "braking first";
  (void)brake_peaks(cell, SafetyState::kEStop);
  cell.run_for(0.05);
  EXPECT_FALSE(cell.state().torque_enabled);
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  bool said = false;
  ControlEvent e;
  while (cell.controller().events().pop(e)) {
    said = said || (e.kind == ControlEvent::Kind::kTorque &&
                    e.transition.cause.reason == Reason::kEStopTorqueOff &&
                    e.transition.cause.value == 0.0 && e.io == arm::IoResult::kOk);
  }
  EXPECT_TRUE(said) << "a torque event names the e-stop's torque_off policy";
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_TRUE(cell.state().torque_enabled);
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0, 0, 0, 0, 0}, 2)));
}

// The shoulder held at its lower limit sags past it (inside the monitor's margin): after an e-stop
// and a reset, both with the hold and the torque-off policy, the goal is back inside the limits
// and a move away works.
void expect_reset_recovers_past_a_limit(TorquePolicy policy) {
  LockstepOptions options;
  options.sag_rad = 0.02;
  options.configure = [policy](ControllerConfig& c) { c.safety.estop_policy = policy; };
  LockstepArm cell(options);
  cell.run_for(0.2);
  const double min_rad = test::rx200().joints[1].limits.min_rad;
  ASSERT_TRUE(cell.move(cell.jerk_limited_move({0, min_rad, 0.3, 0, 0}, 1)));
  cell.run_for(0.5);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kEStop)));
  cell.run_for(2.0);
  ASSERT_EQ(cell.state().safety, SafetyState::kEStop);
  const double sagged = cell.state().measured.position_rad[1];
  ASSERT_LT(sagged, min_rad) << "the shoulder lies past its limit";
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.1);
  ASSERT_EQ(cell.state().safety, SafetyState::kIdle) << to_string(cell.state().last_refusal.reason);
  EXPECT_GE(cell.state().commanded.position_rad[1], min_rad) << "the arm lay at " << sagged;
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0, 0, 0, 0, 0}, 2)));
}

TEST(Controller, AResetJustPastALimitHoldingTorqueCanMoveAgain) {
  expect_reset_recovers_past_a_limit(TorquePolicy::kHold);
}

TEST(Controller, AResetJustPastALimitAfterTorqueOffCanMoveAgain) {
  expect_reset_recovers_past_a_limit(TorquePolicy::kTorqueOff);
}

TEST(Controller, ABlockedJointIsAFollowingErrorAndTheArmHoldsWhereItIs) {
  LockstepArm cell;
  cell.run_for(0.1);
  cell.plant(1).set_stops(std::nullopt, 0.3);  // the waist hits something at 0.3 rad
  cell.clear_record();
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.2, 0, 0, 0, 0}, 3)));
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 5.0));
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kFollowingError);
  EXPECT_EQ(cell.state().last_transition.cause.joint, 0);
  cell.run_for(3.0);
  // Braked without a jump, then the goal crept back to where the arm is stopped.
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());
  EXPECT_LT(
      std::abs(cell.state().commanded.position_rad[0] - cell.state().measured.position_rad[0]),
      0.01);
  EXPECT_EQ(cell.state().safety, SafetyState::kFault);
  cell.plant(1).set_stops(std::nullopt, std::nullopt);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_TRUE(cell.move(cell.jerk_limited_move({0.5, 0, 0, 0, 0}, 4)));
}

TEST(Controller, ABlockedJointsGoalSettlesOnceToWhereItStoppedAndDoesNotFollowItFurther) {
  LockstepArm cell;
  cell.run_for(0.1);
  cell.plant(1).set_stops(std::nullopt, 0.3);  // the waist hits something at 0.3 rad
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.2, 0.4, 0, 0, 0}, 3)));
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 5.0));
  ASSERT_EQ(cell.state().last_transition.cause.reason, Reason::kFollowingError);
  ASSERT_EQ(cell.state().last_transition.cause.joint, 0);
  const double stopped_at = cell.state().measured.position_rad[0];
  cell.clear_record();
  cell.run_for(1.0);
  // The waist's goal went back to where the waist stopped, at the settle speed, without a jump;
  // the shoulder (not blocked) braked instead.
  EXPECT_NEAR(cell.state().commanded.position_rad[0], stopped_at, 1e-9);
  EXPECT_LE(cell.max_goal_step_rad(),
            cell.controller().config().settle_velocity_rad_s * cell.dt() * 1.0001);
  EXPECT_EQ(cell.state().commanded.velocity_rad_s[1], 0.0);
  // Whatever held it shoves the waist back: the goal stays where it settled, it does not follow.
  cell.plant(1).set_stops(std::nullopt, 0.1);
  cell.run_for(2.0);
  EXPECT_LT(cell.state().measured.position_rad[0], 0.15);
  EXPECT_NEAR(cell.state().commanded.position_rad[0], stopped_at, 1e-9);
  EXPECT_EQ(cell.state().safety, SafetyState::kFault);
}

TEST(Controller, AServoOverloadMidMoveFaultsAndResetRebootsItBack) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({0, 0.6, 0, 0, 0}, 5)));
  cell.run_for(0.4);
  cell.servos().servo(4)->inject_hardware_error(dynamixel::kHwOverload);
  cell.clear_record();
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 1.0));
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kHardwareError);
  EXPECT_EQ(cell.state().last_transition.cause.joint, 2);  // ID 4 is the elbow
  cell.run_for(1.0);
  EXPECT_LT(cell.max_goal_step_rad(), kPi * cell.dt());
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kReset)));
  cell.run_for(0.05);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kRecovering);
  cell.run_for(2.0);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle)
      << to_string(cell.state().last_transition.cause.reason);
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
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return s.safety == SafetyState::kFault; }, 1.0));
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

TEST(Controller, ALateTickMidMoveDoesNotMakeTheGoalJumpAhead) {
  LockstepArm cell;
  cell.run_for(0.1);
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({1.5, 0, 0, 0, 0}, 3)));
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return std::abs(s.commanded.velocity_rad_s[0]) > 2.0; }, 3.0));
  const double before = cell.state().commanded.position_rad[0];
  const double speed = std::abs(cell.state().commanded.velocity_rad_s[0]);
  // The control thread stalls for 30 ms (six periods) mid-move, then ticks.
  cell.stall_for(0.030);
  cell.step();
  const double step = std::abs(cell.state().commanded.position_rad[0] - before);
  // At most two periods of the move, never the seven the wall clock says.
  EXPECT_LT(step, speed * 1.05 * 2.0 * cell.dt()) << "speed " << speed;
  EXPECT_GT(step, 0.5 * speed * cell.dt());  // the move goes on
  ASSERT_TRUE(
      cell.run_until([](const ControllerState& s) { return s.finished_move_id == 3u; }, 5.0));
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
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
    return s.gripper == arm::GripperStatus::kOpen || s.gripper == arm::GripperStatus::kClosed ||
           s.gripper == arm::GripperStatus::kHolding || s.gripper == arm::GripperStatus::kBlocked;
  };
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperOpen)));
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::kOpen);
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperClose)));
  cell.run_for(0.05);
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::kClosed);

  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperOpen)));
  cell.run_for(0.05);
  ASSERT_TRUE(cell.run_until(settled, 3.0));
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::kOpen);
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
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::kHolding);
  cell.run_for(3.0);  // holding the block at the grasp PWM does not overload the servo
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_EQ(cell.state().gripper, arm::GripperStatus::kHolding);
}

}  // namespace
}  // namespace armlab::control

namespace armlab::control {
namespace {

// Teach mode: from rest only, the joints limp (torque off, the goal following the arm), the
// gripper still driven; moves are refused until enable holds the arm where it is; an e-stop while
// teaching puts the torque back on where the arm is before it holds.
TEST(Controller, TeachLetsTheJointsGoLimpWithTheGripperDrivenAndAnEStopHoldsWhereTheArmIs) {
  LockstepArm cell;
  cell.run_for(0.1);
  // Not while moving.
  ASSERT_TRUE(cell.submit(cell.jerk_limited_move({0.6, 0, 0, 0, 0}, 1)));
  cell.run_for(0.2);
  ControlCommand teach = cell.simple(Kind::kTeach);
  teach.id = 2;
  ASSERT_TRUE(cell.submit(teach));
  cell.step();
  EXPECT_EQ(cell.state().refused_command_id, 2u);
  EXPECT_EQ(cell.state().safety, SafetyState::kMoving);
  ASSERT_TRUE(cell.run_until(
      [](const ControllerState& s) { return s.safety == SafetyState::kIdle; }, 10.0));

  teach.id = 3;
  ASSERT_TRUE(cell.submit(teach));
  cell.run_for(0.05);
  EXPECT_EQ(cell.state().safety, SafetyState::kDisabled);
  EXPECT_TRUE(cell.state().teaching);
  EXPECT_FALSE(cell.state().torque_enabled);
  EXPECT_EQ(cell.state().last_transition.cause.reason, Reason::kTeach);
  // The fingers still answer while teaching.
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kGripperClose)));
  cell.run_for(0.05);
  EXPECT_GT(cell.state().gripper_effort, 0.0);
  // A move is refused: nobody moves an arm a person holds.
  ControlCommand move = cell.jerk_limited_move({0, 0, 0, 0, 0}, 4);
  ASSERT_TRUE(cell.submit(move));
  cell.step();
  EXPECT_EQ(cell.state().refused_command_id, 4u);
  // Enable ends it, holding where the arm is.
  ASSERT_TRUE(cell.submit(cell.simple(Kind::kEnable)));
  cell.run_for(0.05);
  EXPECT_EQ(cell.state().safety, SafetyState::kIdle);
  EXPECT_FALSE(cell.state().teaching);
  EXPECT_TRUE(cell.state().torque_enabled);
  EXPECT_LT(distance(cell.state().commanded.position_rad, cell.state().measured.position_rad),
            0.02);

  teach.id = 5;
  ASSERT_TRUE(cell.submit(teach));
  cell.run_for(0.05);
  ASSERT_TRUE(cell.state().teaching);
  (void)cell.controller().request_estop();
  cell.run_for(0.1);
  EXPECT_EQ(cell.state().safety, SafetyState::kEStop);
  EXPECT_FALSE(cell.state().teaching);
  EXPECT_TRUE(cell.state().torque_enabled) << "an e-stop holds the arm, limp or not";
  EXPECT_LT(distance(cell.state().commanded.position_rad, cell.state().measured.position_rad),
            0.02);
}

}  // namespace
}  // namespace armlab::control
