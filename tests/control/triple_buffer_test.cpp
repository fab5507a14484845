#include "armlab/control/triple_buffer.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace armlab::control {
namespace {

TEST(TripleBuffer, ReaderSeesTheNewestPublishedValue) {
  TripleBuffer<int> b(0);
  EXPECT_EQ(b.read(), 0);
  EXPECT_FALSE(b.fresh());
  b.publish(1);
  b.publish(2);
  EXPECT_TRUE(b.fresh());
  EXPECT_EQ(b.read(), 2);
  EXPECT_FALSE(b.fresh());
  EXPECT_EQ(b.read(), 2);  // nothing new: the same value again
  b.publish(3);
  EXPECT_EQ(b.read(), 3);
}

// A writer publishes pairs whose halves must match; a torn read would show a mismatch, and the
// reader must never see values go backwards.
TEST(TripleBuffer, ConcurrentReadsAreNeverTornNorOlderThanTheLast) {
  struct Pair {
    long a = 0;
    long b = 0;
  };
  TripleBuffer<Pair> buffer;
  std::atomic<bool> done{false};
  constexpr long kCount = 200000;
  std::thread writer([&] {
    for (long i = 1; i <= kCount; ++i) {
      Pair& slot = buffer.write_slot();
      slot.a = i;
      slot.b = -i;
      buffer.publish();
    }
    done = true;
  });
  long last = 0;
  long reads = 0;
  while (!done.load() || buffer.fresh()) {
    const Pair p = buffer.read();
    ASSERT_EQ(p.a, -p.b);
    ASSERT_GE(p.a, last);
    last = p.a;
    ++reads;
  }
  writer.join();
  EXPECT_EQ(buffer.read().a, kCount);
  EXPECT_GT(reads, 0);
}

}  // namespace
}  // namespace armlab::control
