// The camera thread feeding a vision-side consumer through the pool and the drop-oldest mailbox:
// from a recording (every frame posted, then the end) and from the realtime simulated cell (frames
// at the camera's frame times, newest first).

#include "armlab/cell/camera_thread.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "armlab/camera/replay_source.hpp"
#include "armlab/cell/sim_cell.hpp"
#include "armlab/core/errors.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "realtime_cell.hpp"
#include "support/property.hpp"
#include "support/sanitized.hpp"

namespace armlab::cell {
namespace {

namespace fs = std::filesystem;

SimCellConfig cell_config() {
  return load_sim_cell_config(testing::source_path("config"), "pick_n_stack");
}

// Takes frames until `enough` says stop (or 20 s pass); returns the sequence numbers and times
// seen.
struct Seen {
  std::vector<std::uint64_t> sequences;
  std::vector<TimePoint> times;
};
template <class Enough>
Seen consume(camera::FramePool& pool, camera::FrameMailbox& mailbox, Enough enough) {
  Seen seen;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!enough(seen) && std::chrono::steady_clock::now() < give_up) {
    if (const auto slot = mailbox.take()) {
      seen.sequences.push_back(pool.frame(*slot).sequence);
      seen.times.push_back(pool.frame(*slot).time);
      pool.release(*slot);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return seen;
}

TEST(CameraThread, PostsEveryFrameOfARecordingThenStops) {
  const SimCellConfig c = cell_config();
  const camera::Snapshot snapshot = sim::take_scene_snapshot(c.robot, c.scene, c.camera, c.board);
  const fs::path dir =
      fs::temp_directory_path() / ("armlab_camera_thread_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (int i = 0; i < 4; ++i)
    ASSERT_TRUE(camera::write_snapshot(dir / ("f" + std::to_string(i)), snapshot).ok());

  MonotonicClock clock;
  // 10 Hz; 2 Hz under a sanitizer, whose PNG decode of a frame can take longer than 100 ms (the
  // thread hands over the newest due frame, so a slower grab would skip one).
  const double rate_hz = testing::unless_sanitized(10.0, 2.0);
  camera::ReplaySource replay(dir, {rate_hz, false, clock.now()});
  camera::FramePool pool(3, replay.intrinsics());
  camera::FrameMailbox mailbox(pool);
  CameraThread thread(replay, pool, mailbox, clock, 100.0);
  thread.start();
  const Seen seen = consume(pool, mailbox, [&](const Seen& s) { return s.sequences.size() == 4; });
  // The thread notices the end at its next look after the last frame.
  for (int i = 0; i < 2000 && !thread.stats().ended; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  thread.stop();
  fs::remove_all(dir);
  // At that rate and a consumer that takes within a millisecond, nothing is dropped.
  ASSERT_EQ(seen.sequences.size(), 4u);
  for (std::size_t i = 1; i < seen.sequences.size(); ++i)
    EXPECT_EQ(seen.sequences[i], seen.sequences[i - 1] + 1);
  const CameraThreadStats stats = thread.stats();
  EXPECT_EQ(stats.frames, 4u);
  EXPECT_TRUE(stats.ended);
  EXPECT_EQ(stats.errors, 0u);
  EXPECT_EQ(pool.in_use(), 0u);
}

TEST(CameraThread, RefusesAPoolTooSmallToHandOverTheNewestFrame) {
  MonotonicClock clock;
  const SimCellConfig c = cell_config();
  camera::FramePool pool(2, c.camera.intrinsics);
  camera::FrameMailbox mailbox(pool);
  auto cell = make_lockstep_cell(c);
  EXPECT_THROW(CameraThread(cell->camera(), pool, mailbox, clock, 100.0), ArmlabError);
}

TEST(CameraThread, FeedsVisionFromTheRealtimeCellNewestFirst) {
  auto cell = paced_realtime_cell(cell_config());
  MonotonicClock clock;
  camera::FramePool pool(3, cell->camera().intrinsics());
  camera::FrameMailbox mailbox(pool);
  CameraThread thread(cell->camera(), pool, mailbox, clock, 200.0);
  thread.start();
  const Seen seen = consume(pool, mailbox, [](const Seen& s) { return s.sequences.size() == 6; });
  thread.stop();
  ASSERT_EQ(seen.sequences.size(), 6u);
  for (std::size_t i = 1; i < seen.times.size(); ++i) {
    EXPECT_GT(seen.sequences[i], seen.sequences[i - 1]) << "newest first, never an older frame";
    EXPECT_GT(seen.times[i], seen.times[i - 1]);
  }
  EXPECT_EQ(thread.stats().errors, 0u) << thread.first_error();
  EXPECT_GE(thread.stats().frames, 6u);
}

}  // namespace
}  // namespace armlab::cell
