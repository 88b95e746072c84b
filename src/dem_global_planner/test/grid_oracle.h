// The test oracle of the A* tests: the step cost written out again, an independent Dijkstra, a path
// checker and random grids (header-only, shared by the test files; it trusts none of the code under test).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <utility>
#include <vector>

#include "dem_global_planner/astar.h"

namespace grid_oracle
{
using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
inline const float kNaN = std::numeric_limits<float>::quiet_NaN();
inline const double kInf = std::numeric_limits<double>::infinity();

// The step cost of docs/algorithms.md, written out again so the test does not trust the code under test.
inline double oracleStep(const std::vector<float>& cost, int cols, Cell a, Cell b, double res, double k)
{
  const bool diagonal = a.row != b.row && a.col != b.col;
  const double length = diagonal ? res * std::sqrt(2.0) : res;
  const double ca = cost[a.row * cols + a.col], cb = cost[b.row * cols + b.col];
  return length * (1.0 + k * (ca + cb) / 2.0);
}

// Plain Dijkstra over the 8-connected grid: the cost of the cheapest path, +inf when unreachable.
inline double dijkstra(const std::vector<float>& cost, int rows, int cols, Cell s, Cell t, double res, double k)
{
  std::vector<double> dist(cost.size(), kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  dist[s.row * cols + s.col] = 0.0;
  pq.push({ 0.0, s.row * cols + s.col });
  while (!pq.empty())
  {
    const auto [d, i] = pq.top();
    pq.pop();
    if (d > dist[i])
      continue;
    const Cell a{ i / cols, i % cols };
    if (a == t)
      return d;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc)
      {
        const Cell b{ a.row + dr, a.col + dc };
        if ((dr == 0 && dc == 0) || b.row < 0 || b.row >= rows || b.col < 0 || b.col >= cols)
          continue;
        const int j = b.row * cols + b.col;
        if (!std::isfinite(cost[j]))
          continue;
        const double nd = d + oracleStep(cost, cols, a, b, res, k);
        if (nd < dist[j])
        {
          dist[j] = nd;
          pq.push({ nd, j });
        }
      }
  }
  return kInf;
}

// Checks that the path runs from start to goal through traversable, 8-adjacent cells and that its step
// costs add up to the reported total.
inline void expectValidPath(const AStarResult& r, const std::vector<float>& cost, int rows, int cols, double res,
                            double k)
{
  ASSERT_TRUE(r.found);
  ASSERT_FALSE(r.path.empty());
  EXPECT_EQ(r.path.front(), r.start);
  EXPECT_EQ(r.path.back(), r.goal);
  double sum = 0.0;
  for (std::size_t i = 0; i < r.path.size(); ++i)
  {
    const Cell c = r.path[i];
    ASSERT_TRUE(c.row >= 0 && c.row < rows && c.col >= 0 && c.col < cols);
    ASSERT_TRUE(std::isfinite(cost[c.row * cols + c.col])) << "path enters an impassable cell";
    if (i == 0)
      continue;
    const Cell p = r.path[i - 1];
    const int dr = std::abs(c.row - p.row), dc = std::abs(c.col - p.col);
    ASSERT_TRUE(dr <= 1 && dc <= 1 && (dr + dc) > 0) << "consecutive cells are not 8-adjacent";
    sum += oracleStep(cost, cols, p, c, res, k);
  }
  EXPECT_NEAR(sum, r.total_cost, 1e-9 * std::max(1.0, r.total_cost));
}

inline std::vector<float> randomGrid(std::mt19937& rng, int rows, int cols, double blocked, float scale)
{
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> cost(static_cast<std::size_t>(rows) * cols);
  for (float& c : cost)
    c = u(rng) < blocked ? kNaN : scale * u(rng);
  return cost;
}

inline Cell randomTraversable(std::mt19937& rng, const std::vector<float>& cost, int rows, int cols)
{
  std::uniform_int_distribution<int> ur(0, rows - 1), uc(0, cols - 1);
  for (int tries = 0; tries < 10000; ++tries)
  {
    const Cell c{ ur(rng), uc(rng) };
    if (std::isfinite(cost[c.row * cols + c.col]))
      return c;
  }
  return Cell{ -1, -1 };
}
}  // namespace grid_oracle
