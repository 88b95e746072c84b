// How a pass over the points of one cloud is cut into chunks for ParallelChunks (internal): fixed
// contiguous ranges that depend on the number of points only, never on the number of threads, so that
// each chunk's output (and the labels) are the same for any number of threads.
#pragma once

#include <algorithm>
#include <cstddef>

namespace lidar_local_corrector
{

constexpr std::size_t kChunkPoints = 16384;  // points per chunk of a parallel pass (at least)
constexpr int kMaxChunks = 8;                // chunks of a parallel pass over the points (at most)

// Chunks of a pass over n points: chunk c is [chunkBegin(n, chunks, c), chunkBegin(n, chunks, c + 1)).
inline int pointChunks(std::size_t n)
{
  return static_cast<int>(std::clamp<std::size_t>(n / kChunkPoints, 1, kMaxChunks));
}
inline std::size_t chunkBegin(std::size_t n, int chunks, int c)
{
  return n * static_cast<std::size_t>(c) / chunks;
}

}  // namespace lidar_local_corrector
