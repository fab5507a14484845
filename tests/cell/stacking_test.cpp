// Stacking from the camera alone: run_stacking on a cell that offers no ground truth at all (as the
// hardware body), wrapped round a lockstep simulated cell whose truth only this test reads, after
// the run, to score it.

#include "armlab/cell/stacking.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "armlab/cell/sim_cell.hpp"
#include "armlab/world/scoring.hpp"
#include "support/property.hpp"

namespace armlab::cell {
namespace {

// Everything a Cell offers, from `body`, but no truth(): what the hardware body gives a task.
class BlindCell final : public Cell {
 public:
  explicit BlindCell(Cell& body) : body_(body) {}
  TimePoint now() const override { return body_.now(); }
  void advance() override { body_.advance(); }
  control::Controller& controller() override { return body_.controller(); }
  camera::FrameSource& camera() override { return body_.camera(); }
  const kinematics::RobotModel& robot() const override { return body_.robot(); }
  std::string stop() override { return body_.stop(); }
  std::string describe() const override { return "blind: " + body_.describe(); }

 private:
  Cell& body_;
};

struct Outcome {
  StackingResult stacking;
  sim::ScoreReport score;
  std::size_t looks = 0;   // frames the vision looked at during the stacking
  double moved_rad = 0.0;  // largest joint change of the commanded arm over the stacking
};

Outcome stack_blind(
    std::uint64_t seed, const std::function<bool()>& keep_going = [] { return true; }) {
  auto sim_cell = make_lockstep_cell(
      load_sim_cell_config(testing::source_path("config"), "pick_n_stack", seed));
  BlindCell cell(*sim_cell);
  EXPECT_EQ(cell.truth(), nullptr);
  for (int i = 0; i < 400 && cell.controller().state().safety != control::SafetyState::kIdle; ++i)
    cell.advance();
  const auto& config = sim_cell->config();
  CellVision vision(config.robot, config.board);
  const auto advance = [&cell] { cell.advance(); };
  const auto calibrated = vision.calibrate(cell, advance);
  EXPECT_TRUE(calibrated.ok()) << (calibrated ? "" : calibrated.error().message);

  const sim::ScoringRules rules = sim::scoring_rules_for(config.board);
  StackingRequest request;
  request.tags_m = rules.tag_positions_m;
  request.height = rules.stack_height;
  CellDriver driver;
  driver.advance = advance;
  driver.keep_going = keep_going;
  driver.say = [](const std::string&) {};
  driver.deadline = cell.now() + from_seconds(120.0);
  planner::CommandIds ids;
  Outcome out;
  const std::size_t looks_before = vision.looks();
  const kinematics::JointArray start = cell.controller().state().commanded.position_rad;
  out.stacking = run_stacking(cell, vision, ids, request, driver);
  out.looks = vision.looks() - looks_before;
  for (std::size_t j = 0; j < start.size(); ++j) {
    out.moved_rad = std::max(
        out.moved_rad, std::abs(cell.controller().state().commanded.position_rad[j] - start[j]));
  }
  for (int i = 0; i < 200; ++i) cell.advance();  // the blocks settle
  // Only now, and only here, the truth: to score what the camera-driven run did.
  out.score = sim::score_event(sim::Event::kPickNStack, sim_cell->blocks(), rules);
  return out;
}

TEST(Stacking, BuildsTheStackFromTheCameraAloneOnACellThatHasNoTruth) {
  const Outcome out = stack_blind(3);
  ASSERT_TRUE(out.stacking.ok) << out.stacking.status;
  EXPECT_EQ(out.stacking.stacks_planned, 1u);
  EXPECT_EQ(out.stacking.blocks_placed, 3u);
  EXPECT_EQ(out.stacking.stacks_seen_standing, 1u);
  EXPECT_TRUE(out.stacking.parked);
  // Each block after the first went on one the camera had seen since it was put.
  EXPECT_EQ(out.stacking.placed_unseen, 0u);
  EXPECT_TRUE(out.score.success) << sim::format_table(out.score);
}

TEST(Stacking, AScenesTwoStacksAreBothBuiltAndSeenStanding) {
  // Seed 101 lays out six large blocks: two stacks, the second on the far tag.
  const Outcome out = stack_blind(101);
  ASSERT_TRUE(out.stacking.ok) << out.stacking.status;
  EXPECT_EQ(out.stacking.stacks_planned, 2u);
  EXPECT_EQ(out.stacking.stacks_seen_standing, 2u);
  EXPECT_TRUE(out.score.success) << sim::format_table(out.score);
}

TEST(Stacking, AStopAskedBeforeTheFirstLookEndsItWithoutALookOrAMove) {
  const Outcome out = stack_blind(3, [] { return false; });
  EXPECT_FALSE(out.stacking.ok);
  EXPECT_EQ(out.stacking.status, "interrupted: while looking, before the first pick");
  EXPECT_EQ(out.looks, 0u);
  EXPECT_EQ(out.moved_rad, 0.0);
  EXPECT_EQ(out.stacking.blocks_placed, 0u);
}

}  // namespace
}  // namespace armlab::cell
