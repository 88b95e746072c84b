// Splits the rows of a grid into contiguous bands and runs them on a few threads (the map update and the
// traversability passes). Each band writes only its own rows, so the result is the same for any
// number of threads. Internal to the core.
#pragma once

#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace terrain_local_planner
{
/// The threads forRowBands uses for `rows` rows (threads clipped to [1, rows]), the bands it cuts them
/// into, and band b's first row (band b spans [bandBegin(b), bandBegin(b + 1))): what a caller needs to
/// prepare per-band work before the call.
inline int bandThreads(int rows, int threads)
{
  return std::max(1, std::min(threads, rows));
}
inline int bandCount(int rows, int threads, int chunks_per_thread)
{
  return std::max(1, std::min(rows, bandThreads(rows, threads) * std::max(1, chunks_per_thread)));
}
inline int bandBegin(int rows, int bands, int b)
{
  return static_cast<int>(static_cast<long long>(rows) * b / bands);
}

/// Runs fn(row_begin, row_end, thread) over [0, rows) cut into threads * chunks_per_thread contiguous
/// bands: thread t (0 .. threads - 1) takes bands t, t + threads, ... in order (interleaved, so a
/// thread whose rows hold more of the cloud does not finish last by far). Threads 0 .. threads - 2 are
/// started for this call, the last is the caller. Returns when all have finished and rethrows the first
/// exception one of them threw; returns the number of threads used (threads clipped to [1, rows]). A
/// thread costs tens of microseconds to start, so this pays for whole-grid passes of milliseconds, not for
/// small loops.
template <typename Fn>
int forRowBands(int rows, int threads, int chunks_per_thread, Fn&& fn)
{
  threads = bandThreads(rows, threads);
  const int bands = bandCount(rows, threads, chunks_per_thread);
  const auto work = [&](int t) {
    for (int b = t; b < bands; b += threads)
      fn(bandBegin(rows, bands, b), bandBegin(rows, bands, b + 1), t);
  };
  if (threads == 1)
  {
    work(0);
    return 1;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  std::vector<std::thread> helpers;
  helpers.reserve(static_cast<std::size_t>(threads - 1));
  for (int t = 0; t + 1 < threads; ++t)
    helpers.emplace_back([&, t] {
      try
      {
        work(t);
      }
      catch (...)
      {
        errors[static_cast<std::size_t>(t)] = std::current_exception();
      }
    });
  try
  {
    work(threads - 1);
  }
  catch (...)
  {
    errors.back() = std::current_exception();
  }
  for (std::thread& t : helpers)
    t.join();
  for (const std::exception_ptr& e : errors)
    if (e)
      std::rethrow_exception(e);
  return threads;
}

}  // namespace terrain_local_planner
