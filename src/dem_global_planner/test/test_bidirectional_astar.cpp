// Tests of the two-thread bidirectional search on its own (src/core/bidirectional_astar.h), against the
// independent Dijkstra of grid_oracle.h; AStar::plan with threads = 2 is tested in test_astar.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "bidirectional_astar.h"
#include "grid_oracle.h"

using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
using dem_global_planner::CostGrid;
using dem_global_planner::detail::BidirectionalAStar;
using dem_global_planner::detail::BucketQueue;
using dem_global_planner::detail::copyGrid;
using dem_global_planner::detail::Node;

namespace
{
// One bidirectional plan with a forward loader that only copies the grid and sets the endpoints.
AStarResult planBoth(BidirectionalAStar& search, std::vector<Node>& forward, BucketQueue& open,
                     const std::vector<float>& cost, int rows, int cols, Cell s, Cell t, double res, double k)
{
  const CostGrid grid{ cost.data(), rows, cols };
  AStarResult result;
  search.plan(
      grid, res, k, forward, open,
      [&] {
        const float max_cost = copyGrid(grid, forward).second;
        result.start = s;
        result.goal = t;
        return max_cost;
      },
      result);
  return result;
}
}  // namespace

TEST(BidirectionalAStar, MatchesDijkstraAndReusesItsBuffers)
{
  std::mt19937 rng(2024);
  BidirectionalAStar search;  // one object and one forward buffer over grids of every size
  std::vector<Node> forward;
  BucketQueue open;
  int found = 0, unreachable = 0;
  for (int trial = 0; trial < 600; ++trial)
  {
    std::uniform_int_distribution<int> size(1, 60);
    const int rows = size(rng), cols = size(rng);
    const double res = trial % 2 ? 1.0 : 2.5, k = (trial % 4) * 3.0;
    const std::vector<float> cost = grid_oracle::randomGrid(rng, rows, cols, 0.08 * (trial % 5), 1.0f);
    const Cell s = grid_oracle::randomTraversable(rng, cost, rows, cols);
    const Cell t = grid_oracle::randomTraversable(rng, cost, rows, cols);
    if (s.row < 0 || t.row < 0)
      continue;
    SCOPED_TRACE("trial " + std::to_string(trial));
    const AStarResult r = planBoth(search, forward, open, cost, rows, cols, s, t, res, k);
    const double expected = grid_oracle::dijkstra(cost, rows, cols, s, t, res, k);
    if (std::isinf(expected))
    {
      ++unreachable;
      EXPECT_FALSE(r.found);
      EXPECT_TRUE(r.path.empty());
      EXPECT_NE(r.reason.find("bidirectional search exhausted"), std::string::npos) << r.reason;
      continue;
    }
    ++found;
    EXPECT_NEAR(r.total_cost, expected, 1e-9 * std::max(1.0, expected));
    grid_oracle::expectValidPath(r, cost, rows, cols, res, k);
  }
  EXPECT_GT(found, 300);
  EXPECT_GT(unreachable, 20);
}

TEST(BidirectionalAStar, StartEqualsGoalAndNeighbours)
{
  const std::vector<float> cost(4 * 4, 0.5f);
  BidirectionalAStar search;
  std::vector<Node> forward;
  BucketQueue open;
  const AStarResult same = planBoth(search, forward, open, cost, 4, 4, Cell{ 1, 1 }, Cell{ 1, 1 }, 1.0, 1.0);
  ASSERT_TRUE(same.found);
  EXPECT_EQ(same.total_cost, 0.0);
  ASSERT_EQ(same.path.size(), 1u);
  const AStarResult next = planBoth(search, forward, open, cost, 4, 4, Cell{ 1, 1 }, Cell{ 2, 2 }, 1.0, 1.0);
  ASSERT_TRUE(next.found);
  EXPECT_DOUBLE_EQ(next.total_cost, std::sqrt(2.0) * 1.5);  // one diagonal step, (1 + 1 * (0.5 + 0.5) / 2)
  EXPECT_EQ(next.path.size(), 2u);
}

TEST(BidirectionalAStar, AnErrorOfTheForwardLoaderReachesTheCallerAndTheSearchStaysUsable)
{
  const std::vector<float> cost(10 * 10, 0.0f);
  const CostGrid grid{ cost.data(), 10, 10 };
  BidirectionalAStar search;
  std::vector<Node> forward;
  BucketQueue open;
  AStarResult result;
  EXPECT_THROW(search.plan(
                   grid, 1.0, 1.0, forward, open, []() -> float { throw std::invalid_argument("bad"); }, result),
               std::invalid_argument);  // the backward loader thread is joined, not left running
  const AStarResult r = planBoth(search, forward, open, cost, 10, 10, Cell{ 0, 0 }, Cell{ 9, 9 }, 1.0, 1.0);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.total_cost, 9 * std::sqrt(2.0), 1e-12);
}
