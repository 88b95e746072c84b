// ParallelChunks: every chunk runs exactly once, on a valid slot, with any number of threads; errors
// reach the caller; a helper that is slow never loses or repeats a chunk.
#include "lidar_local_corrector/parallel_chunks.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace lidar_local_corrector;

TEST(ParallelChunks, EveryChunkRunsOnceOnAValidSlot)
{
  for (int threads : { 1, 2, 3, 4 })
  {
    ParallelChunks pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int repeat = 0; repeat < 300; ++repeat)
    {  // many short jobs: a stale helper must not claim
      const int chunks = repeat % 13;
      std::vector<std::atomic<int>> runs(static_cast<std::size_t>(chunks));
      std::atomic<int> bad_slot{ 0 };
      pool.run(chunks, [&](int chunk, int slot) {
        ++runs[static_cast<std::size_t>(chunk)];
        if (slot < 0 || slot >= threads)
          ++bad_slot;
      });
      for (int c = 0; c < chunks; ++c)
        ASSERT_EQ(runs[static_cast<std::size_t>(c)].load(), 1) << "chunk " << c;
      ASSERT_EQ(bad_slot.load(), 0);
    }
  }
}

TEST(ParallelChunks, HelpersShareTheWork)
{
  ParallelChunks pool(2);
  std::atomic<int> by_helper{ 0 };
  for (int repeat = 0; repeat < 50 && by_helper.load() == 0; ++repeat)
  {
    pool.run(8, [&](int, int slot) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // long enough for the helper to wake
      if (slot == 1)
        ++by_helper;
    });
  }
  EXPECT_GT(by_helper.load(), 0) << "the helper thread never ran a chunk";
}

TEST(ParallelChunks, ASlowChunkHoldsOnlyItself)
{
  ParallelChunks pool(2);
  std::vector<int> out(64, 0);
  pool.run(64, [&](int chunk, int) {
    if (chunk == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    out[static_cast<std::size_t>(chunk)] = chunk + 1;
  });
  for (int c = 0; c < 64; ++c)
    EXPECT_EQ(out[static_cast<std::size_t>(c)], c + 1);
}

TEST(ParallelChunks, AnExceptionReachesTheCaller)
{
  for (int threads : { 1, 2 })
  {
    ParallelChunks pool(threads);
    std::atomic<int> ran{ 0 };
    EXPECT_THROW(pool.run(6,
                          [&](int chunk, int) {
                            ++ran;
                            if (chunk == 3)
                              throw std::runtime_error("chunk 3");
                          }),
                 std::runtime_error);
    if (threads > 1)
      EXPECT_EQ(ran.load(), 6) << "the other chunks still ran";
    std::atomic<int> after{ 0 };
    pool.run(4, [&](int, int) { ++after; });  // the pool is usable afterwards
    EXPECT_EQ(after.load(), 4);
  }
}
