#include "armlab/vision/world_model.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "support/property.hpp"

namespace armlab::vision {
namespace {

const camera::Intrinsics kCamera{640, 480, 608.0, 608.0, 320.0, 240.0, {}};
const Transform kLookingDown =
    make_transform(Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix(), Vec3(0.0, 0.15, 1.0));

DetectedBlock block(double x, double y, double z, int colour, int size_class = 1) {
  DetectedBlock b;
  b.top_centre_world_m = Vec3(x, y, z);
  b.size_class = size_class;
  b.side_m = size_class == 1 ? 0.038 : 0.025;
  b.colour = colour;
  b.confidence = 0.9;
  return b;
}

BlockDetections frame(std::vector<DetectedBlock> blocks, double t_s) {
  BlockDetections d;
  d.blocks = std::move(blocks);
  d.time = from_seconds(t_s);
  return d;
}

TEST(WorldModel, KeepsEachBlocksIdAndAveragesItsPositionOverFrames) {
  std::mt19937_64 rng(armlab::testing::property_seed());
  std::normal_distribution<double> noise(0.0, 0.001);
  WorldModel model;
  for (int i = 0; i < 20; ++i) {
    model.update(frame({block(0.1 + noise(rng), 0.2 + noise(rng), 0.038, 2),
                        block(-0.2 + noise(rng), 0.3 + noise(rng), 0.076, 4)},
                       i / 30.0),
                 cv::Mat(), kCamera, kLookingDown);
  }
  ASSERT_EQ(model.blocks().size(), 2u);
  const auto first = model.nearest(Vec3(0.1, 0.2, 0), {});
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->id, 1);
  EXPECT_EQ(first->sightings, 20);
  // The mean of 8 sightings: about 1 / sqrt(8) of one sighting's noise.
  EXPECT_LT(std::hypot(first->top_centre_world_m.x() - 0.1, first->top_centre_world_m.y() - 0.2),
            0.0015);
  EXPECT_NEAR(first->confidence, 0.9, 1e-9);
  EXPECT_EQ(model.find(2)->colour, 4);
  EXPECT_EQ(model.find(2)->level, 1);  // as the detections said
}

TEST(WorldModel, ConfidenceGrowsWithSightingsAndColourIsAVote) {
  WorldModel model;
  model.update(frame({block(0.1, 0.2, 0.038, 0)}, 0.0), cv::Mat(), kCamera, kLookingDown);
  const double once = model.blocks().at(0).confidence;
  model.update(frame({block(0.1, 0.2, 0.038, 1)}, 0.1), cv::Mat(), kCamera, kLookingDown);
  model.update(frame({block(0.1, 0.2, 0.038, 1)}, 0.2), cv::Mat(), kCamera, kLookingDown);
  EXPECT_LT(once, model.blocks().at(0).confidence);
  EXPECT_EQ(model.blocks().at(0).colour, 1);  // two votes to one
  EXPECT_EQ(model.blocks().at(0).last_seen, from_seconds(0.2));
}

TEST(WorldModel, AColoursEvidenceIsTheMeanOfWhatEverySightingRead) {
  WorldModel model;
  const double reds[] = {3.0, 4.0, 5.0};
  for (int i = 0; i < 3; ++i) {
    DetectedBlock b = block(0.1, 0.2, 0.038, 0);
    b.colour_relative = {reds[i], 0.1 * (i + 1), 0.02};
    model.update(frame({b}, 0.1 * i), cv::Mat(), kCamera, kLookingDown);
  }
  const LinearColour mean = model.blocks().at(0).colour_relative;
  EXPECT_NEAR(mean[0], 4.0, 1e-12);
  EXPECT_NEAR(mean[1], 0.2, 1e-12);
  EXPECT_NEAR(mean[2], 0.02, 1e-12);
}

TEST(WorldModel, ABlockUnderTheArmIsKeptAndOneSeenGoneIsForgotten) {
  WorldModel model;
  model.update(frame({block(0.1, 0.2, 0.038, 0), block(-0.2, 0.3, 0.038, 3)}, 0.0), cv::Mat(),
               kCamera, kLookingDown);
  // The arm covers the first block's place for 10 frames; the second block has gone.
  cv::Mat arm(480, 640, CV_8UC1, cv::Scalar(0));
  const auto px = kCamera.project(kLookingDown.inverse() * Vec3(0.1, 0.2, 0.038));
  ASSERT_TRUE(px.has_value());
  cv::circle(arm, cv::Point(static_cast<int>(px->x()), static_cast<int>(px->y())), 30,
             cv::Scalar(255), cv::FILLED);
  for (int i = 1; i <= 10; ++i) {
    model.update(frame({}, i * 0.1), arm, kCamera, kLookingDown);
    if (i == 1) {
      ASSERT_EQ(model.blocks().size(), 2u);
      EXPECT_TRUE(model.find(1)->hidden);
      EXPECT_FALSE(model.find(2)->hidden);
      EXPECT_EQ(model.find(2)->misses, 1);
    }
  }
  ASSERT_EQ(model.blocks().size(), 1u);
  EXPECT_EQ(model.blocks()[0].id, 1);
  EXPECT_TRUE(model.blocks()[0].hidden);
  // The arm moves away and the place is empty: forgotten after misses_to_forget frames.
  for (int i = 0; i < WorldModelOptions{}.misses_to_forget; ++i)
    model.update(frame({}, 2.0 + i * 0.1), cv::Mat(), kCamera, kLookingDown);
  EXPECT_TRUE(model.blocks().empty());
}

TEST(WorldModel, ABlockWhoseFaceTheArmCoversInPartIsHiddenNotMissed) {
  WorldModel model;
  model.update(frame({block(0.1, 0.2, 0.038, 0)}, 0.0), cv::Mat(), kCamera, kLookingDown);
  // The gripper's mask reaches over one edge of the face; its centre is clear. The detector sees
  // a sliver there and refuses it: no detection, but the block has not gone.
  cv::Mat arm(480, 640, CV_8UC1, cv::Scalar(0));
  const auto edge = kCamera.project(kLookingDown.inverse() * Vec3(0.1 + 0.015, 0.2, 0.038));
  const auto centre = kCamera.project(kLookingDown.inverse() * Vec3(0.1, 0.2, 0.038));
  ASSERT_TRUE(edge && centre);
  const int u = static_cast<int>(edge->x());
  cv::rectangle(arm, cv::Point(u, 0), cv::Point(639, 479), cv::Scalar(255), cv::FILLED);
  ASSERT_EQ(arm.at<std::uint8_t>(static_cast<int>(centre->y()), static_cast<int>(centre->x())), 0);
  for (int i = 1; i <= 5; ++i) model.update(frame({}, i * 0.1), arm, kCamera, kLookingDown);
  ASSERT_EQ(model.blocks().size(), 1u);
  EXPECT_TRUE(model.blocks()[0].hidden);
  EXPECT_EQ(model.blocks()[0].misses, 0);
}

TEST(WorldModel, ABlockThatMovedIsANewBlockAndIdsAreNeverReused) {
  WorldModel model;
  model.update(frame({block(0.1, 0.2, 0.038, 0)}, 0.0), cv::Mat(), kCamera, kLookingDown);
  // Picked and placed 10 cm away: the old place empties, a block appears at the new one.
  for (int i = 1; i <= 3; ++i)
    model.update(frame({block(0.2, 0.2, 0.038, 0)}, i * 0.1), cv::Mat(), kCamera, kLookingDown);
  ASSERT_EQ(model.blocks().size(), 1u);
  EXPECT_EQ(model.blocks()[0].id, 2);
  // A small block at the same place is not the large one.
  model.update(frame({block(0.2, 0.2, 0.038, 0), block(0.2, 0.2, 0.025, 0, 0)}, 1.0), cv::Mat(),
               kCamera, kLookingDown);
  EXPECT_EQ(model.blocks().size(), 2u);
  EXPECT_NE(model.find(3), nullptr);
  const auto small =
      model.nearest(Vec3(0.2, 0.2, 0), [](const WorldBlock& b) { return b.size_class == 0; });
  ASSERT_TRUE(small.has_value());
  EXPECT_EQ(small->id, 3);
}

}  // namespace
}  // namespace armlab::vision
