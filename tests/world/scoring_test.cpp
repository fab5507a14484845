// Scorers on hand-placed ground truth: each event with a solved and an unsolved board.

#include "armlab/world/scoring.hpp"

#include <gtest/gtest.h>

#include "support/property.hpp"

namespace armlab::sim {
namespace {

constexpr double kSide_m = kLargeBlockSide_m;

BlockState at(BlockColour c, BlockSize size, double x, double y, double level_z, double yaw = 0.0) {
  return {c, size,
          make_transform(rotation_rpy(0, 0, yaw), Vec3(x, y, level_z + block_side_m(size) / 2))};
}
BlockState large(BlockColour c, double x, double y, int level = 0) {
  return at(c, BlockSize::kLarge, x, y, level * kSide_m);
}

TEST(Scoring, PickNSortCountsBlocksFullyInsideTheirZone) {
  const std::vector<BlockState> blocks = {
      at(BlockColour::kRed, BlockSize::kLarge, 0.2, -0.1, 0),    // right zone: good
      at(BlockColour::kBlue, BlockSize::kSmall, -0.2, -0.1, 0),  // left zone: good
      at(BlockColour::kGreen, BlockSize::kSmall, 0.2, -0.1, 0),  // small in the large zone
      at(BlockColour::kRed, BlockSize::kLarge, 0.01, -0.1, 0),   // straddles the zone edge
  };
  const auto r = score_event(Event::kPickNSort, blocks);
  EXPECT_EQ(r.points, 2);
  EXPECT_EQ(r.max_points, 4);
  EXPECT_FALSE(r.success);
  ASSERT_EQ(r.lines.size(), 4u);
  EXPECT_TRUE(r.lines[0].ok);
  EXPECT_FALSE(r.lines[3].ok);
  const auto solved = score_event(Event::kPickNSort, {blocks[0], blocks[1]});
  EXPECT_TRUE(solved.success);
}

TEST(Scoring, PickNStackNeedsThreeStandingOnATag) {
  std::vector<BlockState> blocks = {large(BlockColour::kRed, -0.25, -0.025, 0),
                                    large(BlockColour::kGreen, -0.245, -0.02, 1),
                                    large(BlockColour::kBlue, -0.25, -0.028, 2),  // on tag 1
                                    large(BlockColour::kRed, 0.25, 0.275, 0),
                                    large(BlockColour::kGreen, 0.25, 0.275, 1),  // 2 on tag 3
                                    large(BlockColour::kBlue, 0.1, 0.1, 0)};
  auto r = score_event(Event::kPickNStack, blocks);
  EXPECT_EQ(r.points, 1);
  EXPECT_EQ(r.max_points, 2);
  EXPECT_FALSE(r.success);
  blocks[5] = large(BlockColour::kBlue, 0.25, 0.275, 2);
  r = score_event(Event::kPickNStack, blocks);
  EXPECT_EQ(r.points, 2);
  EXPECT_TRUE(r.success);
  // A top block knocked onto its side (tilted 45 degrees) no longer counts.
  blocks[5].T_world_block =
      make_transform(rotation_rpy(0.8, 0, 0), Vec3(0.25, 0.275, 2 * kSide_m + 0.027));
  r = score_event(Event::kPickNStack, blocks);
  EXPECT_EQ(r.points, 1);
}

TEST(Scoring, ABlockRolledOntoAnotherFaceCountsOnlyOverTheTagUnderIt) {
  // The bottom block of a stack on tag 1 has rolled a quarter turn about its x axis on its way
  // (its local y now points up): its footprint is still the square under it, so the stack is on
  // tag 1 and not on tag 4, 300 mm along y (the old test in block axes counted both).
  std::vector<BlockState> blocks = {large(BlockColour::kRed, -0.24, -0.025, 0),
                                    large(BlockColour::kGreen, -0.24, -0.025, 1),
                                    large(BlockColour::kBlue, -0.24, -0.025, 2)};
  blocks[0].T_world_block =
      make_transform(rotation_rpy(kPi / 2, 0, 0), blocks[0].T_world_block.translation());
  const auto r = score_event(Event::kPickNStack, blocks);
  EXPECT_EQ(r.max_points, 1);
  EXPECT_EQ(r.points, 1);
  ASSERT_EQ(r.lines.size(), 4u);
  EXPECT_TRUE(r.lines[0].ok);
  EXPECT_FALSE(r.lines[3].ok) << r.lines[3].result;
  // And its footprint is inside a sort zone only when the square under it is.
  std::vector<BlockState> sorted = {at(BlockColour::kRed, BlockSize::kLarge, 0.1, -0.1, 0)};
  sorted[0].T_world_block = make_transform(rotation_rpy(kPi / 2, 0, 0.3), Vec3(0.1, -0.1, 0.019));
  EXPECT_EQ(score_event(Event::kPickNSort, sorted).points, 1);
  sorted[0].T_world_block.translation().y() = -0.005;  // its edge over the zone's (y = 0)
  EXPECT_EQ(score_event(Event::kPickNSort, sorted).points, 0);
}

TEST(Scoring, StacksNeedTheRightLevelAndCentreOverTheBlockBelow) {
  const std::vector<BlockState> blocks = {
      large(BlockColour::kRed, 0, 0.2, 0),
      large(BlockColour::kGreen, 0.025, 0.2, 1),  // 25 mm off: not on it
      large(BlockColour::kBlue, 0.2, 0.2, 0),
      at(BlockColour::kRed, BlockSize::kLarge, 0.2, 0.2,
         kSide_m + 0.02)};  // floating 20 mm up: held, not stacked
  const auto stacks = find_stacks(blocks);
  ASSERT_EQ(stacks.size(), 2u);
  EXPECT_EQ(stacks[0].blocks.size(), 1u);
  EXPECT_EQ(stacks[1].blocks.size(), 1u);
  EXPECT_NEAR(stacks[0].top_m, kSide_m, 1e-12);
}

TEST(Scoring, LineEmUpChecksOrderStraightnessAndLengthPerSize) {
  std::vector<BlockState> blocks;
  for (int i = 0; i < 6; ++i) {
    blocks.push_back(at(static_cast<BlockColour>(i), BlockSize::kLarge, -0.1 + 0.045 * i,
                        0.3 + 0.002 * i, 0, 0.3));
    blocks.push_back(
        at(static_cast<BlockColour>(5 - i), BlockSize::kSmall, -0.1 + 0.03 * i, 0.15, 0));
  }
  auto r = score_event(Event::kLineEmUp, blocks);
  EXPECT_EQ(r.points,
            2);  // the small line runs violet to red: reversed order is still rainbow order
  EXPECT_TRUE(r.success);
  std::swap(blocks[0].colour, blocks[2].colour);  // red and orange swapped in the large line
  r = score_event(Event::kLineEmUp, blocks);
  EXPECT_EQ(r.points, 1);
  std::swap(blocks[0].colour, blocks[2].colour);
  blocks[4].T_world_block.translation().y() += 0.045;  // a large block 45 mm off the line
  r = score_event(Event::kLineEmUp, blocks);
  EXPECT_EQ(r.points, 1);
  blocks[4].T_world_block.translation().y() -= 0.045;
  blocks[11].T_world_block.translation().x() = 0.4;  // the small line now 500 mm long
  r = score_event(Event::kLineEmUp, blocks);
  EXPECT_EQ(r.points, 1);
  EXPECT_FALSE(r.lines[1].ok);
}

TEST(Scoring, StackEmHighScoresTenNForTheNthBlockInRainbowOrder) {
  std::vector<BlockState> blocks = {large(BlockColour::kRed, 0, 0.25, 0),
                                    large(BlockColour::kGreen, 0, 0.25, 1),
                                    large(BlockColour::kBlue, 0, 0.25, 2)};
  auto r = score_event(Event::kStackEmHigh, blocks);
  EXPECT_EQ(r.points, 10 + 20 + 30);
  EXPECT_EQ(r.max_points, 60);
  EXPECT_TRUE(r.success);
  std::swap(blocks[1].colour, blocks[2].colour);  // red, blue, green: only red counts
  r = score_event(Event::kStackEmHigh, blocks);
  EXPECT_EQ(r.points, 10);
  EXPECT_FALSE(r.success);
  // Small blocks are their own stack; a small yellow alone on the board is the whole small stack.
  blocks.push_back(at(BlockColour::kYellow, BlockSize::kSmall, 0.2, 0.2, 0));
  r = score_event(Event::kStackEmHigh, blocks);
  EXPECT_EQ(r.points, 20);
  EXPECT_EQ(r.max_points, 70);
}

TEST(Scoring, ToTheSkyReportsTheTallestStandingStackOfLargeBlocks) {
  std::vector<BlockState> blocks;
  blocks.reserve(8);
  for (int i = 0; i < 7; ++i) blocks.push_back(large(BlockColour::kRed, 0.1, 0.3, i));
  blocks.push_back(large(BlockColour::kBlue, -0.2, 0.3, 0));
  blocks.push_back(large(BlockColour::kBlue, -0.2, 0.3, 1));
  const auto r = score_event(Event::kToTheSky, blocks);
  EXPECT_EQ(r.points, 7);
  EXPECT_EQ(r.max_points, 9);
  EXPECT_NE(r.lines[0].result.find("266.0 mm"), std::string::npos) << r.lines[0].result;
}

TEST(Scoring, TableAndJsonCarryTheSameResult) {
  const std::vector<BlockState> blocks = {large(BlockColour::kRed, 0, 0.25, 0),
                                          large(BlockColour::kOrange, 0, 0.25, 1)};
  const auto r = score_event(Event::kStackEmHigh, blocks);
  const auto j = to_json(r);
  EXPECT_EQ(j["event"], "stack_em_high");
  EXPECT_EQ(j["points"], 30.0);
  EXPECT_EQ(j["success"], true);
  ASSERT_EQ(j["blocks"].size(), 2u);
  EXPECT_EQ(j["blocks"][1]["colour"], "orange");
  EXPECT_NEAR(j["blocks"][1]["position_m"][2].get<double>(), 1.5 * kSide_m, 1e-12);
  const std::string table = format_table(r);
  EXPECT_NE(table.find("large stack"), std::string::npos) << table;
  EXPECT_NE(table.find("total 30 of 30: success"), std::string::npos) << table;
  EXPECT_EQ(event_from_name("to_the_sky"), Event::kToTheSky);
  EXPECT_FALSE(event_from_name("to_the_moon").has_value());
}

TEST(Scoring, TheLabBoardGivesTheDefaultRules) {
  const auto board = camera::load_board_config(testing::source_path("config/board.yaml"));
  const ScoringRules rules = scoring_rules_for(board);
  const ScoringRules defaults;
  ASSERT_EQ(rules.tag_positions_m.size(), defaults.tag_positions_m.size());
  for (std::size_t i = 0; i < rules.tag_positions_m.size(); ++i) {
    EXPECT_LT((rules.tag_positions_m[i] - defaults.tag_positions_m[i]).norm(), 1e-12)
        << "tag " << i;
  }
  EXPECT_DOUBLE_EQ(rules.small_zone.min_x_m, -0.5);
  EXPECT_DOUBLE_EQ(rules.large_zone.max_x_m, 0.5);
  EXPECT_DOUBLE_EQ(rules.large_zone.min_y_m, -0.175);
  // A board with one tag raised 150 mm: stacks go only on the tags on the board.
  camera::BoardConfig raised = board;
  raised.tags[2].T_world_tag.translation().z() = 0.15;
  EXPECT_EQ(scoring_rules_for(raised).tag_positions_m.size(), 3u);
}

}  // namespace
}  // namespace armlab::sim
