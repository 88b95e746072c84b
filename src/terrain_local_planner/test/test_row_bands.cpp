// forRowBands: what the thread-count tests of the map and the traversability take for granted. Every row
// is visited once, by as many threads as asked (each a distinct std::thread), and errors reach the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "../src/core/row_bands.h"

using terrain_local_planner::forRowBands;

TEST(RowBands, EveryRowOnceOnDistinctThreadsInterleaved)
{
  const int rows = 301;
  std::vector<std::atomic<int>> visits(rows);
  std::mutex mutex;
  std::set<std::thread::id> ids;
  std::set<int> slots;
  const int used = forRowBands(rows, 3, 4, [&](int begin, int end, int thread) {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
      slots.insert(thread);
    }
    for (int r = begin; r < end; ++r)
      ++visits[static_cast<std::size_t>(r)];
  });
  EXPECT_EQ(used, 3);
  EXPECT_EQ(ids.size(), 3u) << "three threads, the caller one of them";
  EXPECT_EQ(slots, (std::set<int>{ 0, 1, 2 }));
  for (int r = 0; r < rows; ++r)
    ASSERT_EQ(visits[static_cast<std::size_t>(r)].load(), 1) << "row " << r;
}

TEST(RowBands, FewerRowsThanThreadsAndNoRows)
{
  std::atomic<int> calls{ 0 };
  EXPECT_EQ(forRowBands(2, 8, 4, [&](int begin, int end, int) { calls += end - begin; }), 2);
  EXPECT_EQ(calls.load(), 2);
  int empty_calls = 0;
  EXPECT_EQ(forRowBands(0, 4, 1, [&](int begin, int end, int) { empty_calls += 1 + end - begin; }), 1);
  EXPECT_EQ(empty_calls, 1) << "one call with an empty range";
}

TEST(RowBands, AnExceptionOnAHelperReachesTheCaller)
{
  EXPECT_THROW(forRowBands(100, 2, 1,
                           [](int begin, int, int) {
                             if (begin == 0)
                               throw std::runtime_error("band 0");
                           }),
               std::runtime_error);
}
