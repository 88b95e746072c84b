// Runs the chunks of one loop on the calling thread and a few helper threads (the segmenter's passes
// over a cloud). ROS-free, no dependency beyond the standard library.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace lidar_local_corrector
{

// fn(chunk, slot) runs once for every chunk in [0, chunks); slot (0 = the calling thread, 1 .. threads-1
// the helpers) says which thread runs it, for per-thread scratch. Chunks are claimed one at a time, the
// caller claiming too: a helper that is slow to wake (a busy machine) leaves its chunks to the caller,
// so run() never waits for a thread that has not started, and one thread is no slower than a plain
// loop. Which thread runs a chunk varies; callers that write per chunk (not per slot) get the same
// result with any number of threads. An exception thrown by fn is rethrown by run(): at once with one
// thread, else once every other chunk has finished (the first one, when several throw). One run() at a
// time per object.
class ParallelChunks
{
public:
  explicit ParallelChunks(int threads = 1);  // threads < 1 counts as 1 (no helper thread)
  ~ParallelChunks();
  ParallelChunks(const ParallelChunks&) = delete;
  ParallelChunks& operator=(const ParallelChunks&) = delete;

  int threads() const { return static_cast<int>(helpers_.size()) + 1; }

  template <typename Fn>
  void run(int chunks, Fn&& fn)
  {
    if (chunks <= 0)
      return;
    if (helpers_.empty() || chunks == 1)
    {
      for (int c = 0; c < chunks; ++c)
        fn(c, 0);
      return;
    }
    // A function pointer and a context instead of std::function: nothing is allocated per call.
    runJob(
        chunks, [](void* ctx, int chunk, int slot) { (*static_cast<Fn*>(ctx))(chunk, slot); }, &fn);
  }

private:
  using Call = void (*)(void* ctx, int chunk, int slot);
  void runJob(int chunks, Call call, void* ctx);
  void helperLoop(int slot);
  // Claims the next chunk of job `generation`; -1 when that job has none left (or is over).
  int claim(std::uint32_t generation, int chunks);
  void execute(Call call, void* ctx, int chunks, int chunk, int slot);

  // Job state: the claim word holds the job's generation (high 32 bits) and its next chunk (low 32), so a
  // helper that wakes after its job ended can never claim a chunk of the next one.
  std::atomic<std::uint64_t> claim_word_{ 0 };
  std::atomic<int> finished_{ 0 };  // chunks of the current job that have finished
  Call call_ = nullptr;
  void* ctx_ = nullptr;
  int chunks_ = 0;
  std::exception_ptr error_;

  std::mutex mutex_;
  std::condition_variable wake_;  // helpers: a new job, or stop
  std::condition_variable done_;  // caller: the last claimed chunk finished
  std::uint32_t generation_ = 0;  // under mutex_
  bool stop_ = false;             // under mutex_
  std::vector<std::thread> helpers_;
};

}  // namespace lidar_local_corrector
