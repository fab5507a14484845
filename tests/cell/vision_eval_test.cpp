#include "armlab/cell/vision_eval.hpp"

#include <gtest/gtest.h>

#include "support/property.hpp"

namespace armlab::cell {
namespace {

camera::BlockTruth truth_block(const std::string& name, const std::string& colour, double side,
                               const Vec3& centre, double yaw = 0.0) {
  return {name, colour, side,
          make_transform(Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(), centre)};
}

TEST(VisibleBlocks, TheTopOfEachStackAtItsLevelAndNothingUnderIt) {
  camera::SnapshotTruth truth;
  truth.blocks = {truth_block("a", "red", 0.038, {0.1, 0.2, 0.019}),
                  truth_block("b", "green", 0.038, {0.101, 0.2, 0.057}),
                  truth_block("c", "blue", 0.025, {0.1, 0.199, 0.0885}, 0.7),
                  truth_block("d", "yellow", 0.025, {-0.2, 0.3, 0.0125}, 1.0)};
  // A block on its edge (turned 45 deg about x) is not expected of vision.
  truth.blocks.push_back({"e", "violet", 0.038,
                          make_transform(Eigen::AngleAxisd(0.78, Vec3::UnitX()).toRotationMatrix(),
                                         Vec3(0.3, 0.1, 0.027))});
  int hidden = 0;
  const auto seen = visible_blocks(truth, &hidden);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(hidden, 3);  // a and b under c, e on its edge
  const VisibleBlock& c = seen[0].name == "c" ? seen[0] : seen[1];
  const VisibleBlock& d = seen[0].name == "d" ? seen[0] : seen[1];
  EXPECT_EQ(c.level, 3);
  EXPECT_EQ(d.level, 1);
  EXPECT_NEAR(c.top_centre_m.z(), 0.101, 1e-9);
  EXPECT_NEAR(c.yaw_rad, 0.7, 1e-9);               // 40 deg is inside [-45, 45)
  EXPECT_NEAR(d.yaw_rad, 1.0 - M_PI / 2.0, 1e-9);  // 57 deg is -33 deg mod 90
}

// The camera 1 m above the board looking straight down sees x and y within +-0.5 m and +-0.375 m.
camera::Snapshot overhead_snapshot() {
  camera::Snapshot shot;
  shot.frame.intrinsics = {640, 480, 640.0, 640.0, 320.0, 240.0, {}};
  shot.truth.T_world_camera = make_transform(
      Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix(), Vec3(0.0, 0.0, 1.0));
  return shot;
}

TEST(VisibleBlocks, ABlockCutByTheFramesEdgeIsNeitherMissedNorAFalsePositive) {
  camera::Snapshot shot = overhead_snapshot();
  shot.truth.blocks = {truth_block("inside", "red", 0.038, {0.1, 0.1, 0.019}),
                       // Its centre in the image at x = 0.49 m, one side past the edge.
                       truth_block("cut", "blue", 0.038, {0.49, 0.0, 0.019}),
                       truth_block("outside", "green", 0.025, {0.7, 0.0, 0.0125})};
  const auto seen = visible_blocks(shot);
  ASSERT_EQ(seen.size(), 3u);
  for (const VisibleBlock& b : seen) EXPECT_EQ(b.in_view, b.name == "inside") << b.name;

  // Only the block in view is expected: the cut one, reported, is not a false positive, and the
  // one out of the frame is no miss.
  vision::BlockDetections found;
  vision::DetectedBlock on_inside;
  on_inside.top_centre_world_m = {0.1, 0.1, 0.038};
  on_inside.side_m = 0.038;
  vision::DetectedBlock on_cut = on_inside;
  on_cut.top_centre_world_m = {0.485, 0.0, 0.038};
  found.blocks = {on_cut, on_inside};
  const FrameMatches m = match_blocks(seen, found, vision::default_colour_classes());
  ASSERT_EQ(m.matched.size(), 1u);
  EXPECT_EQ(seen[m.matched[0].truth].name, "inside");
  EXPECT_TRUE(m.missed.empty());
  EXPECT_TRUE(m.false_positives.empty());
  ASSERT_EQ(m.out_of_view.size(), 1u);
  EXPECT_EQ(m.out_of_view[0], 0);

  VisionScore score({"red", "blue", "green"});
  score.add(seen, found, m);
  const auto j = score.json(1);
  EXPECT_EQ(j["blocks"]["truth"], 1);
  EXPECT_EQ(j["blocks"]["detection_rate"], 1.0);
  EXPECT_EQ(j["blocks"]["false_positive_rate"], 0.0);
}

TEST(MatchBlocks, NearestPairsFirstAndEachErrorCounted) {
  const std::vector<VisibleBlock> truth = {{"a", "red", 0.038, {0.1, 0.2, 0.038}, 0.1, 1},
                                           {"b", "blue", 0.025, {0.13, 0.2, 0.025}, 0.0, 1},
                                           {"c", "green", 0.038, {-0.3, 0.1, 0.076}, 0.0, 2}};
  vision::BlockDetections found;
  vision::DetectedBlock near_a;
  near_a.top_centre_world_m = {0.102, 0.2, 0.038};
  near_a.yaw_rad = 0.15;
  near_a.side_m = 0.038;
  near_a.colour = 0;  // red
  near_a.level = 1;
  vision::DetectedBlock near_b = near_a;  // closer to b than to a, wrong colour
  near_b.top_centre_world_m = {0.126, 0.2, 0.025};
  near_b.side_m = 0.025;
  vision::DetectedBlock ghost = near_a;
  ghost.top_centre_world_m = {0.4, 0.4, 0.038};
  found.blocks = {near_b, near_a, ghost};
  const auto colours = vision::default_colour_classes();
  const FrameMatches m = match_blocks(truth, found, colours);
  ASSERT_EQ(m.matched.size(), 2u);
  ASSERT_EQ(m.missed.size(), 1u);
  EXPECT_EQ(truth[m.missed[0]].name, "c");
  ASSERT_EQ(m.false_positives.size(), 1u);
  EXPECT_EQ(m.false_positives[0], 2);
  for (const BlockMatch& x : m.matched) {
    if (truth[x.truth].name == "a") {
      EXPECT_EQ(x.detection, 1);
      EXPECT_NEAR(x.position_error_m, 0.002, 1e-9);
      EXPECT_NEAR(x.yaw_error_rad, 0.05, 1e-9);
      EXPECT_TRUE(x.colour_right && x.size_right && x.level_right);
    } else {
      EXPECT_EQ(x.detection, 0);
      EXPECT_FALSE(x.colour_right);
      EXPECT_TRUE(x.size_right);
    }
  }
}

TEST(RandomVisionScene, SeededAndVariedBlocksClearOfTheArmAndTags) {
  const auto board = camera::load_board_config(armlab::testing::source_path("config/board.yaml"));
  const sim::Scene a = random_vision_scene(42, board);
  const sim::Scene b = random_vision_scene(42, board);
  const sim::Scene c = random_vision_scene(43, board);
  ASSERT_EQ(a.blocks.size(), b.blocks.size());
  for (std::size_t i = 0; i < a.blocks.size(); ++i)
    EXPECT_TRUE(a.blocks[i].T_world_block.isApprox(b.blocks[i].T_world_block));
  EXPECT_FALSE(a.blocks.size() == c.blocks.size() &&
               a.blocks[0].T_world_block.isApprox(c.blocks[0].T_world_block));
  // Over many seeds: stacks, both sizes, distractors, dim and bright light, all clear of the arm.
  int stacked = 0, distractors = 0;
  double dimmest = 1e9, brightest = 0.0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const sim::Scene s = random_vision_scene(seed, board);
    distractors += static_cast<int>(s.distractors.size());
    const double light = s.lighting.brightness;
    dimmest = std::min(dimmest, light);
    brightest = std::max(brightest, light);
    for (const auto& blk : s.blocks) {
      const Vec3 p = blk.T_world_block.translation();
      stacked += p.z() > 0.03 ? 1 : 0;
      EXPECT_GT(std::hypot(p.x(), p.y()), 0.15) << "seed " << seed;
      EXPECT_TRUE(p.x() > board.x_min_m && p.x() < board.x_max_m && p.y() > board.y_min_m &&
                  p.y() < board.y_max_m);
    }
  }
  EXPECT_GT(stacked, 20);
  EXPECT_GT(distractors, 20);
  EXPECT_GT(brightest / dimmest, 3.5);  // issue 11: dim to bright, a factor of 4 (0.35 to 1.4)
  EXPECT_LE(brightest / dimmest, 4.0);
}

}  // namespace
}  // namespace armlab::cell
