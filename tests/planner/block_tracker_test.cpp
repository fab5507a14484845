// Following blocks across the arm's own moves, from world-model snapshots.

#include "armlab/planner/block_tracker.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace armlab::planner {
namespace {

constexpr double kLarge_m = 0.038;
constexpr double kSmall_m = 0.025;

vision::WorldBlock seen(int id, const Vec3& top, double side_m, double seconds) {
  vision::WorldBlock b;
  b.id = id;
  b.top_centre_world_m = top;
  b.side_m = side_m;
  b.size_class = side_m > 0.03 ? 1 : 0;
  b.sightings = 5;
  b.last_seen = TimePoint{from_seconds(seconds)};
  return b;
}

TimePoint at(double seconds) {
  return TimePoint{from_seconds(seconds)};
}

TEST(BlockTracker, FollowsANudgedBlockAndGivesItsCentreBelowTheTopFace) {
  BlockTracker tracker;
  const std::size_t i = tracker.follow(seen(7, {0.10, 0.20, kLarge_m}, kLarge_m, 1.0));
  ASSERT_TRUE(tracker.locate(i));
  EXPECT_NEAR(tracker.locate(i)->centre_m.z(), kLarge_m / 2, 1e-12);
  // Brushed by the fingers, 25 mm: the world model started a new track there.
  const std::vector<vision::WorldBlock> now{seen(9, {0.075, 0.203, kLarge_m}, kLarge_m, 2.0)};
  tracker.update(now);
  ASSERT_TRUE(tracker.locate(i));
  EXPECT_NEAR(tracker.locate(i)->centre_m.x(), 0.075, 1e-12);
}

TEST(BlockTracker, TheSameWorldTrackWhoseColourVoteChangedIsStillTheBlock) {
  BlockTracker tracker;
  vision::WorldBlock block = seen(7, {0.123, 0.078, kLarge_m}, kLarge_m, 1.0);
  block.colour = 0;  // red: three looks of six, the arm's shade on it
  const std::size_t i = tracker.follow(block);
  block.colour = 1;  // orange, once more looks have voted
  block.last_seen = at(3.0);
  tracker.update(std::vector<vision::WorldBlock>{block});
  ASSERT_TRUE(tracker.locate(i));
  // Another track of the new colour there now is taken as this block too: the colour followed is
  // the one the world settled on.
  vision::WorldBlock again = seen(8, {0.124, 0.078, kLarge_m}, kLarge_m, 4.0);
  again.colour = 1;
  tracker.update(std::vector<vision::WorldBlock>{again});
  ASSERT_TRUE(tracker.locate(i));
  EXPECT_NEAR(tracker.locate(i)->centre_m.x(), 0.124, 1e-12);
}

TEST(BlockTracker, ABlockOfAnotherColourNearbyIsNotTheOneFollowed) {
  BlockTracker tracker;
  vision::WorldBlock red = seen(7, {0.10, 0.20, kLarge_m}, kLarge_m, 1.0);
  red.colour = 0;
  const std::size_t i = tracker.follow(red);
  vision::WorldBlock blue = seen(8, {0.11, 0.20, kLarge_m}, kLarge_m, 2.0);
  blue.colour = 4;
  tracker.update(std::vector<vision::WorldBlock>{blue});
  EXPECT_FALSE(tracker.locate(i));
  // An unknown colour (a frame too dark to tell) does not rule it out.
  blue.colour = -1;
  tracker.update(std::vector<vision::WorldBlock>{blue});
  EXPECT_TRUE(tracker.locate(i));
}

TEST(BlockTracker, ABlockTheWorldNoLongerHasIsGoneAndNotAnotherSizeOrHeight) {
  BlockTracker tracker;
  const std::size_t i = tracker.follow(seen(7, {0.10, 0.20, kLarge_m}, kLarge_m, 1.0));
  // Near it only a small block, and a large one a block higher (on a stack): neither is it.
  const std::vector<vision::WorldBlock> now{seen(8, {0.105, 0.20, kSmall_m}, kSmall_m, 2.0),
                                            seen(9, {0.10, 0.205, 2 * kLarge_m}, kLarge_m, 2.0)};
  tracker.update(now);
  EXPECT_FALSE(tracker.locate(i));
  EXPECT_FALSE(tracker.confirmed(i));
}

TEST(BlockTracker, APutBlockIsConfirmedOnlyBySightingsAfterTheRelease) {
  BlockTracker tracker;
  const std::size_t i = tracker.follow(seen(7, {0.10, 0.20, kLarge_m}, kLarge_m, 1.0));
  tracker.carrying(i);
  // While carried, its old place empty says nothing.
  tracker.update(std::vector<vision::WorldBlock>{});
  ASSERT_TRUE(tracker.locate(i));
  BlockPose put;
  put.centre_m = Vec3(-0.25, -0.025, kLarge_m / 2);
  put.side_m = kLarge_m;
  tracker.released(i, put, at(5.0));
  EXPECT_FALSE(tracker.confirmed(i));
  // A track there last seen before the release (the arm's shadow, a stale frame) is no proof,
  // and without any sighting the block is where it was put.
  tracker.update(
      std::vector<vision::WorldBlock>{seen(11, {-0.25, -0.025, kLarge_m}, kLarge_m, 4.9)});
  EXPECT_FALSE(tracker.confirmed(i));
  ASSERT_TRUE(tracker.locate(i));
  EXPECT_NEAR(tracker.locate(i)->centre_m.x(), -0.25, 1e-12);
  // Seen there after the release, 3 mm off: confirmed, where it is.
  tracker.update(
      std::vector<vision::WorldBlock>{seen(12, {-0.247, -0.025, kLarge_m - 0.001}, kLarge_m, 5.2)});
  EXPECT_TRUE(tracker.confirmed(i));
  EXPECT_NEAR(tracker.locate(i)->centre_m.x(), -0.247, 1e-12);
  // Then it falls off: gone.
  tracker.update(
      std::vector<vision::WorldBlock>{seen(13, {-0.20, -0.025, kLarge_m}, kLarge_m, 6.0)});
  EXPECT_FALSE(tracker.locate(i));
}

TEST(BlockTracker, AFallenBlockIsFoundAnywhereButNotInAnotherFollowedBlocksPlace) {
  BlockTracker tracker;
  vision::WorldBlock red = seen(1, {0.10, 0.20, kLarge_m}, kLarge_m, 1.0);
  red.colour = 0;
  vision::WorldBlock other_red = seen(2, {0.05, 0.15, kLarge_m}, kLarge_m, 1.0);
  other_red.colour = 0;
  const std::size_t i = tracker.follow(red);
  const std::size_t j = tracker.follow(other_red);
  tracker.carrying(i);
  tracker.fell(i, at(2.0));
  EXPECT_FALSE(tracker.confirmed(i));
  // Frames from before the fall say nothing of where it lies.
  red.id = 5;
  red.top_centre_world_m = Vec3(-0.15, 0.10, kLarge_m);
  red.last_seen = at(1.5);
  other_red.last_seen = at(2.5);
  tracker.update(std::vector<vision::WorldBlock>{red, other_red});
  EXPECT_FALSE(tracker.confirmed(i));
  // After it: 250 mm from where it was, and on another block (its top 76 mm up); the other red
  // block, nearer, is the other followed one's.
  red.last_seen = at(2.5);
  red.top_centre_world_m = Vec3(-0.15, 0.10, 2 * kLarge_m);
  tracker.update(std::vector<vision::WorldBlock>{other_red, red});
  ASSERT_TRUE(tracker.confirmed(i));
  EXPECT_NEAR(tracker.locate(i)->centre_m.x(), -0.15, 1e-12);
  EXPECT_NEAR(tracker.locate(j)->centre_m.x(), 0.05, 1e-12);
  // Found, it is followed near there again: a block 100 mm off is not it.
  red.top_centre_world_m = Vec3(-0.05, 0.10, 2 * kLarge_m);
  red.id = 6;
  red.last_seen = at(3.0);
  tracker.update(std::vector<vision::WorldBlock>{other_red, red});
  EXPECT_FALSE(tracker.locate(i));
}

TEST(BlockTracker, TwoFollowedBlocksNearEachOtherKeepTheirOwnSightings) {
  BlockTracker tracker;
  const std::size_t a = tracker.follow(seen(1, {0.100, 0.20, kLarge_m}, kLarge_m, 1.0));
  const std::size_t b = tracker.follow(seen(2, {0.140, 0.20, kLarge_m}, kLarge_m, 1.0));
  tracker.update(std::vector<vision::WorldBlock>{seen(1, {0.102, 0.20, kLarge_m}, kLarge_m, 2.0),
                                                 seen(2, {0.138, 0.20, kLarge_m}, kLarge_m, 2.0)});
  EXPECT_NEAR(tracker.locate(a)->centre_m.x(), 0.102, 1e-12);
  EXPECT_NEAR(tracker.locate(b)->centre_m.x(), 0.138, 1e-12);
}

TEST(BlockTracker, OnlyBlocksSeenOftenAreTrustedEvenWhileTheArmHidesThem) {
  vision::WorldBlock b = seen(1, {0.1, 0.2, kLarge_m}, kLarge_m, 1.0);
  EXPECT_TRUE(trusted(b, 3));
  b.sightings = 2;
  EXPECT_FALSE(trusted(b, 3));
  b.sightings = 3;
  b.hidden = true;
  EXPECT_TRUE(trusted(b, 3));
}

TEST(BlockTracker, FollowNewTakesTrustedBlocksNoFollowedOneIsOrStandsWhereEvenWhileHidden) {
  BlockTracker tracker;
  const std::size_t kept = tracker.follow(seen(1, {0.10, 0.20, kLarge_m}, kLarge_m, 1.0));
  std::vector<vision::WorldBlock> now{
      seen(1, {0.10, 0.20, kLarge_m}, kLarge_m, 2.0),    // the followed one
      seen(2, {0.30, 0.10, kSmall_m}, kSmall_m, 2.0),    // uncovered by an unstack
      seen(3, {0.101, 0.201, kLarge_m}, kLarge_m, 2.0),  // a second track of the first
      seen(4, {-0.20, 0.10, kLarge_m}, kLarge_m, 2.0),   // seen in too few frames
      seen(5, {-0.30, 0.15, kLarge_m}, kLarge_m, 2.0),   // hidden by the arm now, seen before
      seen(6, {-0.10, 0.30, kLarge_m}, kLarge_m, 2.0)};  // seen then its place empty once
  now[3].sightings = 2;
  now[4].hidden = true;
  now[5].misses = 1;
  tracker.update(now);
  tracker.follow_new(now, 3);
  ASSERT_EQ(tracker.size(), 3u);
  EXPECT_NEAR(tracker.locate(kept)->centre_m.x(), 0.10, 1e-12);
  ASSERT_TRUE(tracker.locate(1));
  EXPECT_NEAR(tracker.locate(1)->centre_m.x(), 0.30, 1e-12);
  EXPECT_NEAR(tracker.locate(1)->side_m, kSmall_m, 1e-12);
  ASSERT_TRUE(tracker.locate(2));
  EXPECT_NEAR(tracker.locate(2)->centre_m.x(), -0.30, 1e-12);
  // The same snapshot again adds nothing: those are followed now.
  tracker.update(now);
  tracker.follow_new(now, 3);
  EXPECT_EQ(tracker.size(), 3u);
}

TEST(BlockTracker, FollowNewLeavesTheTrackABlockTakenAwayLeftUntilAFrameSeesSomethingThere) {
  BlockTracker tracker;
  // The top of a stack, taken to (0.25, 0.04) while the arm there hides the stack's spot: the
  // world model keeps its old track (unseen, not missed) for a while.
  const std::size_t top = tracker.follow(seen(1, {0.178, 0.055, 3 * kLarge_m}, kLarge_m, 1.0));
  tracker.carrying(top);
  BlockPose put;
  put.centre_m = Vec3(0.25, 0.04, kLarge_m / 2);
  put.side_m = kLarge_m;
  tracker.released(top, put, at(5.0));
  vision::WorldBlock old_track = seen(1, {0.178, 0.055, 3 * kLarge_m}, kLarge_m, 3.0);
  old_track.hidden = true;
  std::vector<vision::WorldBlock> now{old_track, seen(2, {0.25, 0.04, kLarge_m}, kLarge_m, 5.5)};
  tracker.update(now);
  tracker.follow_new(now, 3);
  ASSERT_EQ(tracker.size(), 1u);
  EXPECT_TRUE(tracker.confirmed(top));
  EXPECT_NEAR(tracker.locate(top)->centre_m.x(), 0.25, 1e-12);
  // A frame after the release sees a block there (another put on the stack): it is followed.
  now[0].last_seen = at(6.0);
  now[0].hidden = false;
  tracker.update(now);
  tracker.follow_new(now, 3);
  ASSERT_EQ(tracker.size(), 2u);
  EXPECT_NEAR(tracker.locate(1)->centre_m.x(), 0.178, 1e-12);
}

}  // namespace
}  // namespace armlab::planner
