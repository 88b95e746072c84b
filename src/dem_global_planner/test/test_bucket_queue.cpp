// Tests of the A* open list (src/core/bucket_queue.h) against std::priority_queue.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <queue>
#include <random>
#include <utility>
#include <vector>

#include "bucket_queue.h"

using dem_global_planner::detail::BucketQueue;
using dem_global_planner::detail::QueueEntry;

namespace
{
using Reference =
    std::priority_queue<std::pair<double, std::int32_t>, std::vector<std::pair<double, std::int32_t>>, std::greater<>>;

// Runs a Dijkstra-like sequence: each pop pushes up to 3 keys within `window` above the popped key, as a
// search with a consistent heuristic does; every pop must give the reference heap's smallest key.
void expectSameOrderAsAHeap(std::uint32_t seed, double window, double first, int pops)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(0.0, window);
  std::uniform_int_distribution<int> fanout(0, 3);
  BucketQueue queue;
  Reference reference;
  queue.reset(window, first);
  queue.push(first, 0);
  reference.push({ first, 0 });
  std::int32_t next_index = 1;
  for (int i = 0; i < pops && !reference.empty(); ++i)
  {
    ASSERT_FALSE(queue.empty());
    ASSERT_EQ(queue.size(), reference.size());
    const QueueEntry top = queue.pop();
    ASSERT_EQ(top.f, reference.top().first) << "pop " << i;
    reference.pop();
    for (int k = fanout(rng); k > 0; --k)
    {
      const double f = top.f + step(rng);
      queue.push(f, next_index);
      reference.push({ f, next_index++ });
    }
  }
}
}  // namespace

TEST(BucketQueue, PopsInTheOrderOfABinaryHeap)
{
  expectSameOrderAsAHeap(1, 2.83, 0.0, 200000);  // 1 m cells, k = 1, costs in [0, 1]
  expectSameOrderAsAHeap(2, 1e-3, 5.0, 50000);   // a narrow window: many entries per slice
  expectSameOrderAsAHeap(3, 4e4, 1e3, 50000);    // a wide window: one entry per slice
}

TEST(BucketQueue, KeysRunPastTheRingManyTimes)
{
  // 400 000 pops with steps of up to a whole window wrap the 2^16-bucket ring many times over.
  expectSameOrderAsAHeap(4, 1.0, 0.0, 400000);
}

TEST(BucketQueue, EqualKeysAndAFullSliceComeOutTogether)
{
  BucketQueue queue;
  queue.reset(1.0, 0.0);
  for (std::int32_t i = 0; i < 100; ++i)
    queue.push(0.5, i);  // all in one slice: loaded into the heap at once
  queue.push(0.25, 100);
  EXPECT_EQ(queue.size(), 101u);
  EXPECT_EQ(queue.pop().index, 100);
  std::vector<std::int32_t> seen;
  while (!queue.empty())
  {
    const QueueEntry e = queue.pop();
    EXPECT_EQ(e.f, 0.5);
    seen.push_back(e.index);
  }
  std::sort(seen.begin(), seen.end());
  ASSERT_EQ(seen.size(), 100u);
  for (std::int32_t i = 0; i < 100; ++i)
    EXPECT_EQ(seen[i], i);
}

TEST(BucketQueue, AKeyJustBelowTheLastPopIsClampedToIt)
{
  // Rounding in g + h can give a key one ulp below the key just popped; it must come out next, not lost.
  BucketQueue queue;
  queue.reset(1.0, 10.0);
  queue.push(10.0, 1);
  queue.push(10.5, 2);
  EXPECT_EQ(queue.pop().index, 1);
  queue.push(10.0 - 1e-15, 3);
  const QueueEntry e = queue.pop();
  EXPECT_EQ(e.index, 3);
  EXPECT_EQ(e.f, 10.0);
  EXPECT_EQ(queue.pop().index, 2);
  EXPECT_TRUE(queue.empty());
}

TEST(BucketQueue, ResetForgetsEverythingQueued)
{
  BucketQueue queue;
  queue.reset(1.0, 0.0);
  for (std::int32_t i = 0; i < 1000; ++i)
    queue.push(0.001 * i, i);
  queue.pop();
  queue.reset(3.0, 100.0);  // another window and start, entries left in the ring
  EXPECT_TRUE(queue.empty());
  EXPECT_EQ(queue.size(), 0u);
  queue.push(101.0, 7);
  queue.push(100.5, 8);
  EXPECT_EQ(queue.pop().index, 8);
  EXPECT_EQ(queue.pop().index, 7);
  EXPECT_TRUE(queue.empty());
}
