#pragma once
// Which seen block is which across the arm's own moves. The world model (vision) keeps one track
// per block while the block stays put; when the arm carries a block away its track ends and a new
// one starts where it was put. A task follows the blocks it works on here: each has where it was
// last seen (or put), and every world snapshot is searched near there for it: same size and
// colour (when both are known), close in x, y and height, the nearest such. So a nudged block is
// taken where it is now, a fallen one is reported gone, and a block the arm just let go of counts
// as confirmed only once a frame taken after the release has seen it where it was put.
//
// World frame, metres. Planner-side; allocates (follow()).

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "armlab/core/clock.hpp"
#include "armlab/planner/pick_place.hpp"
#include "armlab/vision/world_model.hpp"

namespace armlab::planner {

struct BlockTrackerOptions {
  // A seen block this near (horizontally) may be the one followed: a block the fingers brushed
  // while picking its neighbour moves 20-30 mm.
  double search_radius_m = 0.04;
  double height_tolerance_m = 0.012;  // and its top this near where the followed one's should be
};

// The blocks a world snapshot holds that a task may act on: seen in enough frames to be trusted
// (also while the arm hides them now: the world model keeps them where they were seen).
bool trusted(const vision::WorldBlock& block, int sightings);

// A block's pose for a pick, from the world model's view of it (top face centre, yaw, size).
BlockPose pose_of(const vision::WorldBlock& block);

class BlockTracker {
 public:
  explicit BlockTracker(const BlockTrackerOptions& options = {});

  // Follows `seen` from now on; returns its index (0, 1, ... in the order followed).
  std::size_t follow(const vision::WorldBlock& seen);
  std::size_t size() const { return followed_.size(); }
  // Follows each block of `blocks` trusted after `sightings`, in view in the newest frame, that is
  // neither the world track a followed block was last matched to nor where a followed block is:
  // one the camera only now sees well (uncovered by an unstack, hidden by the arm before). Not a
  // track a block the arm took away had, unseen since it was let go: that is the block's ghost
  // where it was, kept while the arm at the place hides that spot from the camera.
  // Call after update() with the same snapshot.
  void follow_new(std::span<const vision::WorldBlock> blocks, int sightings);

  // A new world snapshot: the world model's blocks after its newest frame.
  void update(std::span<const vision::WorldBlock> blocks);

  // Where block `index` is now: where it was last seen, or where it was put when no frame has
  // looked since; nothing when the snapshot no longer has it (it moved off, fell, or was taken).
  std::optional<BlockPose> locate(std::size_t index) const;
  // The colour class block `index` was last seen with (-1: not known).
  int colour(std::size_t index) const;
  // What that colour was read from: the top face over the board, averaged (zero: not known).
  vision::LinearColour colour_relative(std::size_t index) const;
  // Where every other followed block is now (not carried, not gone): what a grasp must clear.
  std::vector<BlockPose> others(std::size_t index) const;
  // Where block `index` was last seen or put, found or not (for messages).
  std::optional<BlockPose> last_known(std::size_t index) const;
  // The arm holds block `index` from now on (its old place says nothing about it any more).
  void carrying(std::size_t index);
  // The arm let go of block `index` at `where` at `time`.
  void released(std::size_t index, const BlockPose& where, TimePoint time);
  // Block `index` fell (slipped from the fingers in transit, or was knocked over) at `time`, where
  // is not known: from now on it is searched for over the whole board, not near where it was, and
  // found in a frame taken after `time`: a block of its size and colour no other followed block
  // is, the nearest to where it was last seen.
  void fell(std::size_t index, TimePoint time);
  // A frame taken after the release has seen block `index` (near where it was put).
  bool confirmed(std::size_t index) const;

 private:
  struct Followed {
    BlockPose pose;
    int colour = -1;
    vision::LinearColour colour_relative{0.0, 0.0, 0.0};
    int world_id = 0;  // the world model's track it was last matched to
    bool carried = false;
    bool lost = false;
    bool confirmed = true;
    bool fallen = false;  // fell(): searched for anywhere until found
    TimePoint released_at{0};
  };
  // Whether world block `b` is the one `f` follows, and how far from where `f` was (horizontally).
  std::optional<double> match(const Followed& f, const vision::WorldBlock& b) const;
  // Block `index` is no longer in the fingers from `time` on, and not yet seen again; nullptr for
  // an index not followed.
  Followed* let_go(std::size_t index, TimePoint time, bool fallen);
  // Whether another followed block than `f` was last matched to world track `id`.
  bool taken_by_another(const Followed& f, int id) const;

  // A world track a followed block had when the arm took it away (or it fell), and when that was.
  struct Vacated {
    int world_id;
    TimePoint at;
  };
  // Whether world block `b` is a track some block left, not seen since.
  bool ghost(const vision::WorldBlock& b) const;

  BlockTrackerOptions options_;
  std::vector<Followed> followed_;
  std::vector<Vacated> vacated_;
};

}  // namespace armlab::planner
