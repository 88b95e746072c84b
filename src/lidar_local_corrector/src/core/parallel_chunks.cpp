#include "lidar_local_corrector/parallel_chunks.h"

#include <algorithm>

namespace lidar_local_corrector
{

ParallelChunks::ParallelChunks(int threads)
{
  const int helpers = std::clamp(threads, 1, 64) - 1;
  helpers_.reserve(static_cast<std::size_t>(helpers));
  for (int slot = 1; slot <= helpers; ++slot)
    helpers_.emplace_back([this, slot] { helperLoop(slot); });
}

ParallelChunks::~ParallelChunks()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : helpers_)
    t.join();
}

int ParallelChunks::claim(std::uint32_t generation, int chunks)
{
  std::uint64_t word = claim_word_.load(std::memory_order_relaxed);
  for (;;)
  {
    if (static_cast<std::uint32_t>(word >> 32) != generation)
      return -1;
    const auto next = static_cast<std::uint32_t>(word);
    if (next >= static_cast<std::uint32_t>(chunks))
      return -1;
    if (claim_word_.compare_exchange_weak(word, word + 1, std::memory_order_acq_rel, std::memory_order_relaxed))
      return static_cast<int>(next);
  }
}

void ParallelChunks::runJob(int chunks, Call call, void* ctx)
{
  std::uint32_t generation;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    call_ = call;
    ctx_ = ctx;
    chunks_ = chunks;
    error_ = nullptr;
    finished_.store(0, std::memory_order_relaxed);
    generation = ++generation_;
    claim_word_.store(static_cast<std::uint64_t>(generation) << 32, std::memory_order_release);
  }
  wake_.notify_all();
  for (int chunk; (chunk = claim(generation, chunks)) >= 0;)
    execute(call, ctx, chunks, chunk, 0);
  if (finished_.load(std::memory_order_acquire) < chunks)
  {  // helpers still run chunks they claimed
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return finished_.load(std::memory_order_acquire) == chunks; });
  }
  if (error_)
  {
    std::exception_ptr error = error_;
    error_ = nullptr;
    std::rethrow_exception(error);
  }
}

// A claimed chunk keeps its job alive until it finishes, so call and ctx are valid here.
void ParallelChunks::execute(Call call, void* ctx, int chunks, int chunk, int slot)
{
  try
  {
    call(ctx, chunk, slot);
  }
  catch (...)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_)
      error_ = std::current_exception();
  }
  if (finished_.fetch_add(1, std::memory_order_acq_rel) + 1 == chunks)
  {
    std::lock_guard<std::mutex> lock(mutex_);  // the caller tests finished_ under the mutex: no lost wake-up
    done_.notify_one();
  }
}

void ParallelChunks::helperLoop(int slot)
{
  std::uint32_t seen = 0;
  for (;;)
  {
    Call call;
    void* ctx;
    int chunks;
    {  // the job of generation `seen`; claim() hands out its chunks only while it runs
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_)
        return;
      seen = generation_;
      call = call_;
      ctx = ctx_;
      chunks = chunks_;
    }
    for (int chunk; (chunk = claim(seen, chunks)) >= 0;)
      execute(call, ctx, chunks, chunk, slot);
  }
}

}  // namespace lidar_local_corrector
