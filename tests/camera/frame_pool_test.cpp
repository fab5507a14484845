#include "armlab/camera/frame_pool.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "armlab/core/errors.hpp"

namespace armlab::camera {
namespace {

const Intrinsics kSmall{32, 24, 30.0, 30.0, 16.0, 12.0, {}};

TEST(FramePool, AllocatesEveryFrameUpFront) {
  FramePool pool(3, kSmall);
  for (std::size_t i = 0; i < pool.size(); ++i) EXPECT_TRUE(pool.frame(i).matches(kSmall));
}

TEST(FramePool, HandsOutEachSlotOnceUntilReleased) {
  FramePool pool(3, kSmall);
  auto a = pool.acquire();
  auto b = pool.acquire();
  auto c = pool.acquire();
  ASSERT_TRUE(a && b && c);
  EXPECT_NE(*a, *b);
  EXPECT_NE(*b, *c);
  EXPECT_NE(*a, *c);
  EXPECT_FALSE(pool.acquire().has_value());
  EXPECT_EQ(pool.in_use(), 3u);
  pool.release(*b);
  auto again = pool.acquire();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(*again, *b);
}

TEST(FramePool, RejectsAnEmptyPool) {
  EXPECT_THROW(FramePool(0, kSmall), ArmlabError);
}

TEST(FramePool, TwoThreadsNeverOwnTheSameSlot) {
  FramePool pool(2, kSmall);
  constexpr int kRounds = 20000;
  // Each owner writes its mark into the frame's sequence and checks it is still there before
  // releasing: a slot handed to both threads at once would show the other's mark.
  std::atomic<int> clashes{0};
  auto worker = [&](std::uint64_t mark) {
    for (int i = 0; i < kRounds; ++i) {
      auto slot = pool.acquire();
      if (!slot) continue;
      pool.frame(*slot).sequence = mark;
      std::this_thread::yield();
      if (pool.frame(*slot).sequence != mark) clashes.fetch_add(1);
      pool.release(*slot);
    }
  };
  std::thread t1(worker, 1);
  std::thread t2(worker, 2);
  t1.join();
  t2.join();
  EXPECT_EQ(clashes.load(), 0);
  EXPECT_EQ(pool.in_use(), 0u);
}

}  // namespace
}  // namespace armlab::camera
