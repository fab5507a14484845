// The camera-to-vision hand-off: newest frame wins, older untaken ones go back to the pool, and
// under two racing threads no slot is ever lost, duplicated or handed out twice.

#include "armlab/camera/frame_mailbox.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "support/property.hpp"

namespace armlab::camera {
namespace {

Intrinsics tiny() {
  Intrinsics i;
  i.width_px = 8;
  i.height_px = 6;
  return i;
}

TEST(FrameMailbox, TheNewestFrameWinsAndTheOlderGoesBackToThePool) {
  FramePool pool(3, tiny());
  FrameMailbox mailbox(pool);
  EXPECT_FALSE(mailbox.take().has_value());
  const auto a = pool.acquire();
  const auto b = pool.acquire();
  ASSERT_TRUE(a && b);
  EXPECT_FALSE(mailbox.post(*a));
  EXPECT_TRUE(mailbox.post(*b)) << "a was not taken: dropped";
  EXPECT_EQ(pool.in_use(), 1u) << "a is free again, b waits in the mailbox";
  const auto taken = mailbox.take();
  ASSERT_TRUE(taken.has_value());
  EXPECT_EQ(*taken, *b);
  EXPECT_FALSE(mailbox.take().has_value()) << "taken once only";
  pool.release(*taken);
  EXPECT_EQ(pool.in_use(), 0u);
  EXPECT_EQ(mailbox.posted(), 2u);
  EXPECT_EQ(mailbox.dropped(), 1u);
}

TEST(FrameMailbox, DestroyingItGivesAnUntakenFrameBack) {
  FramePool pool(2, tiny());
  {
    FrameMailbox mailbox(pool);
    mailbox.post(*pool.acquire());
    EXPECT_EQ(pool.in_use(), 1u);
  }
  EXPECT_EQ(pool.in_use(), 0u);
}

// A camera thread posting numbered frames as fast as it can and a vision thread taking them:
// vision sees each frame at most once, in increasing order, and every slot comes back.
TEST(FrameMailbox, RacingThreadsNeverLoseOrDuplicateASlot) {
  FramePool pool(3, tiny());
  FrameMailbox mailbox(pool);
  const auto frames = testing::property_count(200000);
  std::uint64_t no_slot = 0;
  std::thread camera([&] {
    std::uint64_t n = 0;
    while (n < frames) {
      const auto slot = pool.acquire();
      if (!slot) {
        ++no_slot;  // one slot with vision, one in the mailbox, one... never all three
        std::this_thread::yield();
        continue;
      }
      pool.frame(*slot).sequence = ++n;
      mailbox.post(*slot);
    }
  });
  std::vector<std::uint64_t> seen;
  std::uint64_t last = 0;
  while (last < frames) {
    const auto slot = mailbox.take();
    if (!slot) continue;
    const std::uint64_t n = pool.frame(*slot).sequence;
    EXPECT_GT(n, last);
    last = n;
    seen.push_back(n);
    pool.release(*slot);
  }
  camera.join();
  EXPECT_EQ(last, frames) << "the last frame posted is taken";
  EXPECT_EQ(mailbox.posted(), frames);
  EXPECT_EQ(mailbox.posted() - mailbox.dropped(), seen.size())
      << "each frame is taken or dropped, never both";
  EXPECT_EQ(pool.in_use(), 0u);
  EXPECT_EQ(no_slot, 0u) << "three slots are enough: camera, mailbox, vision";
}

}  // namespace
}  // namespace armlab::camera
