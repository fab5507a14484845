#pragma once
// cell::LockstepArm (the real control stack on the emulated servos, lockstep) with the
// planners' moves and per-tick measurements the controller tests assert on.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "armlab/cell/lockstep_arm.hpp"
#include "armlab/trajectory/jerk_limited.hpp"
#include "armlab/trajectory/seed_profile.hpp"
#include "support/property.hpp"

namespace armlab::control::test {

inline const kinematics::RobotModel& rx200() {
  static const auto m =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  return m;
}

inline trajectory::JointLimitsArray trajectory_limits() {
  return trajectory::limits_of(rx200());
}

// A servo under a steady load (an arm's weight): its own motor model, settling `sag_rad` short of
// every goal, as a position loop without integral action does.
class SaggingPlant final : public sim::ServoPlant {
 public:
  SaggingPlant(sim::Model model, double sag_rad)
      : motor_(sim::MotorPlantConfig::for_model(model)), sag_rad_(sag_rad) {}
  void step(const sim::PlantCommand& command, double dt_s) override {
    sim::PlantCommand loaded = command;
    loaded.position_rad -= sag_rad_;
    motor_.step(loaded, dt_s);
  }
  sim::PlantState state() const override { return motor_.state(); }

 private:
  sim::MotorPlant motor_;
  double sag_rad_;
};

struct LockstepOptions {
  sim::FaultConfig faults;
  double sag_rad =
      0.0;  // every joint servo sags this far below its goal (0: the plain motor model)
  std::function<void(ControllerConfig&)> configure;
};

// The lockstep stack with what the tests measure on every tick.
class LockstepArm {
 public:
  explicit LockstepArm(const sim::FaultConfig& faults = {}) : stack_(rx200(), faults) {}
  explicit LockstepArm(const LockstepOptions& o)
      : stack_(rx200(), o.faults, 0.005, sagging_plants(o.sag_rad), o.configure) {}

  void step() {
    stack_.step();
    record();
  }
  void run_for(double seconds) {
    const auto n = static_cast<int>(std::lround(seconds / dt()));
    for (int i = 0; i < n; ++i) step();
  }
  // Runs until `done` holds or `timeout_s` passes; false on timeout.
  template <class Pred>
  bool run_until(Pred done, double timeout_s) {
    const auto n = static_cast<int>(std::lround(timeout_s / dt()));
    for (int i = 0; i < n; ++i) {
      step();
      if (done(controller().state())) return true;
    }
    return false;
  }

  // A move from the current goal to `target` with the jerk-limited planner.
  ControlCommand jerk_limited_move(const JointArray& target, std::uint32_t id) {
    ControlCommand c = command(ControlCommand::Kind::kMove, id);
    trajectory::JerkLimitedInput in;
    in.current = controller().state().commanded;
    in.target_position_rad = target;
    in.limits = trajectory_limits();
    EXPECT_EQ(trajectory::plan_jerk_limited(in, c.trajectory), trajectory::PlanResult::kOk);
    return c;
  }
  // The same with the seed's profile at 1 rad/s.
  ControlCommand seed_move(const JointArray& target, std::uint32_t id) {
    ControlCommand c = command(ControlCommand::Kind::kMove, id);
    trajectory::SeedProfileInput in;
    in.start_rad = controller().state().commanded.position_rad;
    in.target_rad = target;
    in.max_velocity_rad_s = 1.0;
    in.limits = trajectory_limits();
    EXPECT_EQ(trajectory::plan_seed_profile(in, c.trajectory), trajectory::PlanResult::kOk);
    return c;
  }
  ControlCommand simple(ControlCommand::Kind kind) { return command(kind, 0); }
  ControlCommand command(ControlCommand::Kind kind, std::uint32_t id) {
    ControlCommand c;
    c.kind = kind;
    c.id = id;
    c.issued_at = clock().now();
    return c;
  }
  bool submit(const ControlCommand& c) { return controller().submit(c); }
  // Submits a move and runs until it finished; false if it never did.
  bool move(const ControlCommand& c, double timeout_s = 20.0) {
    EXPECT_TRUE(submit(c));
    const bool done = run_until(
        [&](const ControllerState& s) {
          return s.finished_move_id == c.id || s.safety == SafetyState::kFault ||
                 s.safety == SafetyState::kEStop;
        },
        timeout_s);
    const ControllerState& s = state();
    if (done && s.finished_move_id == c.id) return true;
    ADD_FAILURE() << "move " << c.id << " did not finish: " << to_string(s.safety) << ", "
                  << to_string(s.last_transition.cause.reason) << " (joint "
                  << s.last_transition.cause.joint << ", value " << s.last_transition.cause.value
                  << ", limit " << s.last_transition.cause.limit << "), last refusal "
                  << to_string(s.last_refusal.reason);
    return false;
  }

  const ControllerState& state() { return controller().state(); }
  Controller& controller() { return stack_.controller(); }
  sim::ServoBus& servos() { return stack_.servos(); }
  sim::MotorPlant& plant(std::uint8_t id) { return stack_.plant(id); }
  dynamixel::MemoryLink& link() { return stack_.link(); }
  arm::Arm& arm() { return stack_.arm(); }
  VirtualClock& clock() { return stack_.clock(); }
  double dt() const { return stack_.dt(); }
  // The clock alone, without a tick: a control thread that stalls.
  void stall_for(double seconds) { stack_.clock().advance(from_seconds(seconds)); }

  // Largest change of a commanded position between two ticks, and of commanded velocity (rad/s^2
  // equivalent), over everything recorded since the last clear_record().
  double max_goal_step_rad() const { return max_goal_step_; }
  double max_goal_velocity_change_rad_s() const { return max_velocity_step_; }
  // Largest distance of a servo from its goal beyond the speed-dependent lag the safety monitor
  // allows (SafetyConfig::following_lag_s times the goal's speed).
  double max_following_excess_rad() const { return max_following_; }
  static double rx200_lag_s() { return SafetyConfig{}.following_lag_s; }
  void clear_record() {
    max_goal_step_ = max_velocity_step_ = max_following_ = 0.0;
    have_previous_ = false;
  }

 private:
  void record() {
    const ControllerState& s = controller().state();
    if (have_previous_) {
      for (std::size_t i = 0; i < kNumJoints; ++i) {
        max_goal_step_ = std::max(
            max_goal_step_, std::abs(s.commanded.position_rad[i] - previous_.position_rad[i]));
        max_velocity_step_ = std::max(max_velocity_step_, std::abs(s.commanded.velocity_rad_s[i] -
                                                                   previous_.velocity_rad_s[i]));
        if (!s.measured.stale[i]) {
          // Against the goal of the previous tick, less the lag a position loop has at that speed.
          const double lag = rx200_lag_s() * std::abs(previous_.velocity_rad_s[i]);
          max_following_ =
              std::max(max_following_,
                       std::abs(previous_.position_rad[i] - s.measured.position_rad[i]) - lag);
        }
      }
    }
    previous_ = s.commanded;
    have_previous_ = true;
  }

  static sim::PlantFactory sagging_plants(double sag_rad) {
    if (sag_rad == 0.0) return {};
    return [sag_rad](const sim::ServoConfig& c) -> std::unique_ptr<sim::ServoPlant> {
      if (c.id == rx200().gripper.servo.id)
        return std::make_unique<sim::MotorPlant>(sim::MotorPlantConfig::for_model(c.model));
      return std::make_unique<SaggingPlant>(c.model, sag_rad);
    };
  }

  cell::LockstepArm stack_;
  JointState previous_;
  bool have_previous_ = false;
  double max_goal_step_ = 0.0, max_velocity_step_ = 0.0, max_following_ = 0.0;
};

}  // namespace armlab::control::test
