// chamferDistance against two oracles: the octile distance to the nearest source by brute force (what the
// two-pass scan computes exactly on an open grid), and the cell-by-cell scan of Borgefors' paper, bit for bit
// (the row-wise form must not change a single plan).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "../src/core/chamfer_distance.h"

using terrain_local_planner::chamferDistance;

namespace
{
constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<float> randomSources(int n, int count, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> cell(0, n * n - 1);
  std::vector<float> d(static_cast<std::size_t>(n) * n, kInf);
  for (int k = 0; k < count; ++k)
    d[static_cast<std::size_t>(cell(rng))] = 0.0f;
  return d;
}

// Octile distance (steps of 1 and sqrt 2) from every cell to its nearest source, by trying them all.
std::vector<double> bruteForce(const std::vector<float>& sources, int n)
{
  std::vector<double> out(sources.size(), std::numeric_limits<double>::infinity());
  for (int s = 0; s < n * n; ++s)
    if (sources[static_cast<std::size_t>(s)] == 0.0f)
      for (int i = 0; i < n * n; ++i)
      {
        const int dr = std::abs(i / n - s / n), dc = std::abs(i % n - s % n);
        const double octile = std::max(dr, dc) + (std::sqrt(2.0) - 1.0) * std::min(dr, dc);
        out[static_cast<std::size_t>(i)] = std::min(out[static_cast<std::size_t>(i)], octile);
      }
  return out;
}

// The scan as Borgefors writes it: each cell from its four already-visited neighbours, one cell at a time.
void cellByCell(std::vector<float>& d, int n)
{
  constexpr float kDiag = 1.41421356f;
  const auto at = [&](int r, int c) -> float& { return d[static_cast<std::size_t>(r) * n + c]; };
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
    {
      float& v = at(r, c);
      if (c > 0)
        v = std::min(v, at(r, c - 1) + 1.0f);
      if (r > 0)
      {
        v = std::min(v, at(r - 1, c) + 1.0f);
        if (c > 0)
          v = std::min(v, at(r - 1, c - 1) + kDiag);
        if (c + 1 < n)
          v = std::min(v, at(r - 1, c + 1) + kDiag);
      }
    }
  for (int r = n - 1; r >= 0; --r)
    for (int c = n - 1; c >= 0; --c)
    {
      float& v = at(r, c);
      if (c + 1 < n)
        v = std::min(v, at(r, c + 1) + 1.0f);
      if (r + 1 < n)
      {
        v = std::min(v, at(r + 1, c) + 1.0f);
        if (c + 1 < n)
          v = std::min(v, at(r + 1, c + 1) + kDiag);
        if (c > 0)
          v = std::min(v, at(r + 1, c - 1) + kDiag);
      }
    }
}
}  // namespace

TEST(ChamferDistance, IsTheOctileDistanceToTheNearestSource)
{
  for (const int n : { 1, 2, 3, 17, 64 })
    for (const int sources : { 1, 3, 40 })
    {
      std::vector<float> d = randomSources(n, sources, static_cast<unsigned>(n * 100 + sources));
      const std::vector<double> expected = bruteForce(d, n);
      chamferDistance(d, n);
      for (std::size_t i = 0; i < d.size(); ++i)
        ASSERT_NEAR(d[i], expected[i], 1e-4 * (1.0 + expected[i])) << "n " << n << " cell " << i;
    }
}

TEST(ChamferDistance, EqualsTheCellByCellScanBitForBit)
{
  for (const int n : { 1, 2, 5, 300 })
  {
    std::vector<float> row_wise = randomSources(n, std::max(1, n / 4), static_cast<unsigned>(n));
    std::vector<float> reference = row_wise;
    chamferDistance(row_wise, n);
    cellByCell(reference, n);
    ASSERT_EQ(row_wise, reference) << "n " << n;
  }
}

TEST(ChamferDistance, NoSourceLeavesEveryCellFarAndAWrongSizeIsRefused)
{
  std::vector<float> d(25, kInf);
  chamferDistance(d, 5);
  EXPECT_TRUE(std::all_of(d.begin(), d.end(), [](float v) { return std::isinf(v); }));
  std::vector<float> wrong(24, kInf);
  EXPECT_THROW(chamferDistance(wrong, 5), std::invalid_argument);
}
