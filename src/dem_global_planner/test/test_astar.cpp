// Tests of the A* core (AStar::plan, both searches) against the independent Dijkstra of grid_oracle.h.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem_global_planner/astar.h"
#include "grid_oracle.h"

using dem_global_planner::AStar;
using dem_global_planner::AStarParams;
using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
using dem_global_planner::CostGrid;
using dem_global_planner::nearestTraversable;

using grid_oracle::dijkstra;
using grid_oracle::expectValidPath;
using grid_oracle::kInf;
using grid_oracle::kNaN;
using grid_oracle::oracleStep;
using grid_oracle::randomGrid;
using grid_oracle::randomTraversable;

TEST(AStar, MatchesDijkstraOnRandomGrids)
{
  // Every grid is planned unidirectionally (threads = 1) and by the parallel bidirectional search
  // (threads = 2); both must give Dijkstra's optimum and a valid path, or both report no path.
  std::mt19937 rng(12345);
  const double blocked_fractions[] = { 0.0, 0.15, 0.35 };
  const double resolutions[] = { 0.5, 1.0, 30.0 };
  const double weights[] = { 0.0, 1.0, 7.5 };
  const float scales[] = { 1.0f, 50.0f };
  AStar astar;
  int found = 0, unreachable = 0;
  for (int trial = 0; trial < 300; ++trial)
  {
    std::uniform_int_distribution<int> size(1, 45);
    const int rows = size(rng), cols = size(rng);
    const double blocked = blocked_fractions[trial % 3];
    const double res = resolutions[(trial / 3) % 3];
    const double k = weights[(trial / 9) % 3];
    const std::vector<float> cost = randomGrid(rng, rows, cols, blocked, scales[(trial / 27) % 2]);
    const Cell s = randomTraversable(rng, cost, rows, cols), t = randomTraversable(rng, cost, rows, cols);
    if (s.row < 0 || t.row < 0)
      continue;
    const double expected = dijkstra(cost, rows, cols, s, t, res, k);
    std::isinf(expected) ? ++unreachable : ++found;
    for (const int threads : { 1, 2 })
    {
      AStarParams p;
      p.resolution_m = res;
      p.cost_weight = k;
      p.threads = threads;
      astar.setParams(p);
      const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, s, t);
      SCOPED_TRACE("trial " + std::to_string(trial) + ": " + std::to_string(rows) + "x" + std::to_string(cols) +
                   ", threads " + std::to_string(threads));
      if (std::isinf(expected))
      {
        EXPECT_FALSE(r.found);
        EXPECT_TRUE(r.path.empty());
        EXPECT_TRUE(std::isinf(r.total_cost));
        EXPECT_FALSE(r.reason.empty());
        continue;
      }
      EXPECT_NEAR(r.total_cost, expected, 1e-9 * std::max(1.0, expected));
      expectValidPath(r, cost, rows, cols, res, k);
    }
  }
  EXPECT_GT(found, 200);  // the sample covers both outcomes
  EXPECT_GT(unreachable, 5);
}

TEST(AStar, BidirectionalMatchesDijkstraOnManySmallGrids)
{
  // Many more grids for the two-thread search alone: its stopping rule and final scan are where a
  // concurrency or potential error would show, most often on tiny grids where the sides meet at once.
  std::mt19937 rng(777);
  AStarParams p;
  p.threads = 2;
  AStar astar(p);
  int checked = 0;
  for (int trial = 0; trial < 1500; ++trial)
  {
    std::uniform_int_distribution<int> size(1, 30);
    const int rows = size(rng), cols = size(rng);
    const std::vector<float> cost = randomGrid(rng, rows, cols, 0.1 * (trial % 4), trial % 2 ? 1.0f : 20.0f);
    const Cell s = randomTraversable(rng, cost, rows, cols), t = randomTraversable(rng, cost, rows, cols);
    if (s.row < 0 || t.row < 0)
      continue;
    p.cost_weight = (trial % 3) * 2.5;
    astar.setParams(p);
    const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, s, t);
    const double expected = dijkstra(cost, rows, cols, s, t, 1.0, p.cost_weight);
    SCOPED_TRACE("trial " + std::to_string(trial));
    ++checked;
    if (std::isinf(expected))
    {
      EXPECT_FALSE(r.found);
      EXPECT_FALSE(r.reason.empty());
      continue;
    }
    EXPECT_NEAR(r.total_cost, expected, 1e-9 * std::max(1.0, expected));
    expectValidPath(r, cost, rows, cols, 1.0, p.cost_weight);
  }
  EXPECT_GT(checked, 1000);
}

TEST(AStar, ThreadsAutoFollowsTheGridSize)
{
  // threads = 0 runs one direction below bidirectional_min_cells (the expansion count of the wall case
  // is the unidirectional one, every cell west of the wall, and the reason says so) and both at or above
  // it (the reason names the bidirectional search; how many cells the backward side expanded before the
  // forward side exhausted its component depends on thread timing, so only bounds are checked).
  const int rows = 12, cols = 15;
  std::vector<float> cost(rows * cols, 0.3f);
  for (int r = 0; r < rows; ++r)
    cost[r * cols + 7] = kNaN;
  AStarParams p;
  p.threads = 0;
  p.bidirectional_min_cells = rows * cols + 1;
  AStar astar(p);
  const AStarResult one = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 1 }, Cell{ 5, 13 });
  EXPECT_FALSE(one.found);
  EXPECT_EQ(one.expansions, static_cast<std::size_t>(rows * 7));
  EXPECT_EQ(one.reason.find("bidirectional"), std::string::npos) << one.reason;
  p.bidirectional_min_cells = rows * cols;
  astar.setParams(p);
  const AStarResult two = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 1 }, Cell{ 5, 13 });
  EXPECT_FALSE(two.found);
  EXPECT_NE(two.reason.find("unreachable"), std::string::npos) << two.reason;
  EXPECT_NE(two.reason.find("bidirectional"), std::string::npos) << two.reason;
  EXPECT_GE(two.expansions, static_cast<std::size_t>(rows * 7));
  EXPECT_LE(two.expansions, static_cast<std::size_t>(rows * 14));
  p.threads = 3;
  EXPECT_THROW(astar.setParams(p), std::invalid_argument);
}

TEST(AStar, LongNonSquareGridMatchesDijkstra)
{
  std::mt19937 rng(7);
  const int rows = 37, cols = 611;
  const std::vector<float> cost = randomGrid(rng, rows, cols, 0.2, 1.0f);
  const Cell s = randomTraversable(rng, cost, rows, cols);
  Cell t{ rows / 2, cols - 1 };
  while (!std::isfinite(cost[t.row * cols + t.col]))
    --t.col;
  const double expected = dijkstra(cost, rows, cols, s, t, 2.0, 3.0);
  ASSERT_FALSE(std::isinf(expected));
  for (const int threads : { 1, 2 })
  {
    SCOPED_TRACE("threads " + std::to_string(threads));
    AStar astar(AStarParams{ 2.0, 3.0, false, 0, threads });
    const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, s, t);
    EXPECT_NEAR(r.total_cost, expected, 1e-9 * expected);
    expectValidPath(r, cost, rows, cols, 2.0, 3.0);
  }
}

TEST(AStar, ZeroCostGridGivesOctileDistance)
{
  const int rows = 20, cols = 50;
  const std::vector<float> cost(rows * cols, 0.0f);
  AStar astar(AStarParams{ 1.5, 4.0, false, 0 });
  const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 2, 3 }, Cell{ 17, 45 });
  // 15 diagonal steps and 27 straight ones.
  EXPECT_NEAR(r.total_cost, 1.5 * (15 * std::sqrt(2.0) + 27), 1e-9);
  EXPECT_EQ(r.path.size(), 43u);
}

TEST(AStar, WallMakesGoalUnreachable)
{
  const int rows = 12, cols = 15;
  std::vector<float> cost(rows * cols, 0.3f);
  for (int r = 0; r < rows; ++r)
    cost[r * cols + 7] = kNaN;
  AStar astar;
  const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 1 }, Cell{ 5, 13 });
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.path.empty());
  EXPECT_TRUE(std::isinf(r.total_cost));
  EXPECT_NE(r.reason.find("unreachable"), std::string::npos) << r.reason;
  EXPECT_EQ(r.expansions, static_cast<std::size_t>(rows * 7));  // every cell west of the wall
  // A gap in the wall opens it, and the path passes through the gap.
  cost[11 * cols + 7] = 0.3f;
  const AStarResult open = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 1 }, Cell{ 5, 13 });
  ASSERT_TRUE(open.found);
  bool through_gap = false;
  for (const Cell& c : open.path)
    through_gap = through_gap || (c == Cell{ 11, 7 });
  EXPECT_TRUE(through_gap);
}

TEST(AStar, StartEqualsGoal)
{
  const std::vector<float> cost(9, 0.5f);
  AStar astar;
  const AStarResult r = astar.plan(CostGrid{ cost.data(), 3, 3 }, Cell{ 1, 2 }, Cell{ 1, 2 });
  ASSERT_TRUE(r.found);
  ASSERT_EQ(r.path.size(), 1u);
  EXPECT_EQ(r.path[0], (Cell{ 1, 2 }));
  EXPECT_EQ(r.total_cost, 0.0);
}

TEST(AStar, BidirectionalEdgeCases)
{
  AStarParams p;
  p.threads = 2;
  AStar astar(p);
  // Start equals goal, on a one-cell grid and on a larger one.
  const std::vector<float> one(1, 0.0f);
  const AStarResult a = astar.plan(CostGrid{ one.data(), 1, 1 }, Cell{ 0, 0 }, Cell{ 0, 0 });
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.path.size(), 1u);
  EXPECT_EQ(a.total_cost, 0.0);
  const std::vector<float> nine(9, 0.5f);
  const AStarResult b = astar.plan(CostGrid{ nine.data(), 3, 3 }, Cell{ 1, 2 }, Cell{ 1, 2 });
  ASSERT_TRUE(b.found);
  ASSERT_EQ(b.path.size(), 1u);
  EXPECT_EQ(b.total_cost, 0.0);
  // Neighbouring start and goal: a two-cell path.
  const AStarResult c = astar.plan(CostGrid{ nine.data(), 3, 3 }, Cell{ 0, 0 }, Cell{ 1, 1 });
  ASSERT_TRUE(c.found);
  EXPECT_EQ(c.path.size(), 2u);
  EXPECT_NEAR(c.total_cost, std::sqrt(2.0) * 1.5, 1e-12);
  // A wall: no path, with a reason; a gap: the path goes through it.
  const int rows = 12, cols = 15;
  std::vector<float> cost(rows * cols, 0.3f);
  for (int r = 0; r < rows; ++r)
    cost[r * cols + 7] = kNaN;
  const AStarResult walled = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 1 }, Cell{ 5, 13 });
  EXPECT_FALSE(walled.found);
  EXPECT_TRUE(walled.path.empty());
  EXPECT_TRUE(std::isinf(walled.total_cost));
  EXPECT_NE(walled.reason.find("unreachable"), std::string::npos) << walled.reason;
  cost[11 * cols + 7] = 0.3f;
  const AStarResult open = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 1 }, Cell{ 5, 13 });
  ASSERT_TRUE(open.found);
  EXPECT_NEAR(open.total_cost, dijkstra(cost, rows, cols, Cell{ 5, 1 }, Cell{ 5, 13 }, 1.0, 1.0), 1e-9);
  expectValidPath(open, cost, rows, cols, 1.0, 1.0);
  // Errors are the same as with one thread.
  EXPECT_THROW(astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 7 }, Cell{ 0, 0 }), std::invalid_argument);
  EXPECT_THROW(astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 0, 0 }, Cell{ rows, 0 }), std::invalid_argument);
  std::vector<float> negative(16, 0.1f);
  negative[9] = -0.5f;
  EXPECT_THROW(astar.plan(CostGrid{ negative.data(), 4, 4 }, Cell{ 0, 0 }, Cell{ 3, 3 }), std::invalid_argument);
}

TEST(AStar, OneCellGrid)
{
  const std::vector<float> cost(1, 0.0f);
  AStar astar;
  const AStarResult r = astar.plan(CostGrid{ cost.data(), 1, 1 }, Cell{ 0, 0 }, Cell{ 0, 0 });
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.path.size(), 1u);
  EXPECT_EQ(r.total_cost, 0.0);
}

TEST(AStar, OutOfBoundsStartIsAnError)
{
  const std::vector<float> cost(20, 0.1f);
  AStar astar;
  try
  {
    astar.plan(CostGrid{ cost.data(), 4, 5 }, Cell{ 4, 0 }, Cell{ 0, 0 });
    FAIL() << "expected std::invalid_argument";
  }
  catch (const std::invalid_argument& e)
  {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("start cell (row 4, col 0) is outside the grid of 4 rows x 5 cols"), std::string::npos) << msg;
  }
  EXPECT_THROW(astar.plan(CostGrid{ cost.data(), 4, 5 }, Cell{ 0, 0 }, Cell{ 0, -1 }), std::invalid_argument);
}

TEST(AStar, ImpassableEndpointsAreErrorsWithoutSnapping)
{
  std::vector<float> cost(25, 0.1f);
  cost[2 * 5 + 2] = kNaN;
  AStar astar;
  try
  {
    astar.plan(CostGrid{ cost.data(), 5, 5 }, Cell{ 2, 2 }, Cell{ 0, 0 });
    FAIL() << "expected std::invalid_argument";
  }
  catch (const std::invalid_argument& e)
  {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("start cell (row 2, col 2) is not traversable (cost = nan)"), std::string::npos) << msg;
    EXPECT_NE(msg.find("snapping"), std::string::npos) << msg;
  }
  EXPECT_THROW(astar.plan(CostGrid{ cost.data(), 5, 5 }, Cell{ 0, 0 }, Cell{ 2, 2 }), std::invalid_argument);
}

TEST(AStar, SnappingMovesEndpointsToTheNearestTraversableCell)
{
  // A 7x7 impassable block around (7, 7) with a traversable pocket whose nearest cell is (6, 8).
  const int rows = 15, cols = 15;
  std::vector<float> cost(rows * cols, 0.2f);
  for (int r = 4; r <= 10; ++r)
    for (int c = 4; c <= 10; ++c)
      cost[r * cols + c] = kNaN;
  cost[6 * cols + 8] = 0.2f;  // (6, 8): dr = -1, dc = 1 from (7, 7) -> distance sqrt(2)
  cost[7 * cols + 9] = 0.2f;  // (7, 9): distance 2
  cost[5 * cols + 8] = 0.2f;  // a corridor from (6, 8) out of the block
  cost[4 * cols + 8] = 0.2f;
  AStarParams p;
  p.snap_to_traversable = true;
  p.snap_radius_cells = 5;
  AStar astar(p);
  const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 7, 7 }, Cell{ 0, 0 });
  EXPECT_EQ(r.start, (Cell{ 6, 8 }));
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.path.front(), (Cell{ 6, 8 }));
  EXPECT_EQ(r.goal, (Cell{ 0, 0 }));

  // The snapped cell agrees with a brute-force nearest search.
  const auto snapped = nearestTraversable(CostGrid{ cost.data(), rows, cols }, Cell{ 5, 5 }, 10);
  ASSERT_TRUE(snapped.has_value());
  double best = kInf;
  for (int rr = 0; rr < rows; ++rr)
    for (int cc = 0; cc < cols; ++cc)
      if (std::isfinite(cost[rr * cols + cc]))
        best = std::min(best, std::hypot(rr - 5.0, cc - 5.0));
  EXPECT_DOUBLE_EQ(std::hypot(snapped->row - 5.0, snapped->col - 5.0), best);

  // Nothing within the radius: a clear error.
  p.snap_radius_cells = 0;
  astar.setParams(p);
  try
  {
    astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 7, 7 }, Cell{ 0, 0 });
    FAIL() << "expected std::invalid_argument";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("snap_radius_cells = 0"), std::string::npos) << e.what();
  }
}

TEST(AStar, ReusedAcrossGridsOfDifferentSizes)
{
  std::mt19937 rng(99);
  AStar astar(AStarParams{ 1.0, 2.0, false, 0 });
  const int sizes[][2] = { { 30, 50 }, { 120, 90 }, { 5, 5 }, { 64, 200 }, { 30, 50 } };
  for (int repeat = 0; repeat < 3; ++repeat)
    for (const auto& sz : sizes)
    {
      const int rows = sz[0], cols = sz[1];
      const std::vector<float> cost = randomGrid(rng, rows, cols, 0.1, 1.0f);
      const Cell s = randomTraversable(rng, cost, rows, cols), t = randomTraversable(rng, cost, rows, cols);
      const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, s, t);
      const double expected = dijkstra(cost, rows, cols, s, t, 1.0, 2.0);
      if (std::isinf(expected))
      {
        EXPECT_FALSE(r.found);
        continue;
      }
      EXPECT_NEAR(r.total_cost, expected, 1e-9 * expected);
      expectValidPath(r, cost, rows, cols, 1.0, 2.0);
    }
}

TEST(AStar, RejectsNegativeCostsAndBadParameters)
{
  std::vector<float> cost(16, 0.1f);
  cost[9] = -0.5f;
  AStar astar;
  try
  {
    astar.plan(CostGrid{ cost.data(), 4, 4 }, Cell{ 0, 0 }, Cell{ 3, 3 });
    FAIL() << "expected std::invalid_argument";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("negative cost -0.5 at (row 2, col 1)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(AStar(AStarParams{ 0.0, 1.0, false, 0 }), std::invalid_argument);
  EXPECT_THROW(AStar(AStarParams{ 1.0, -1.0, false, 0 }), std::invalid_argument);
  EXPECT_THROW(AStar(AStarParams{ 1.0, 1.0, true, -3 }), std::invalid_argument);
  EXPECT_THROW(astar.plan(CostGrid{ nullptr, 0, 0 }, Cell{ 0, 0 }, Cell{ 0, 0 }), std::invalid_argument);
}

TEST(AStar, InfiniteCellsAreImpassable)
{
  const float inf = std::numeric_limits<float>::infinity();
  // A 3-row corridor whose middle row is blocked by +inf and -inf: the path must use the outer rows.
  const int rows = 3, cols = 6;
  std::vector<float> cost(rows * cols, 0.0f);
  cost[1 * cols + 2] = inf;
  cost[1 * cols + 3] = -inf;
  AStar astar;
  const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, Cell{ 1, 0 }, Cell{ 1, 5 });
  ASSERT_TRUE(r.found);
  for (const Cell& c : r.path)
    EXPECT_TRUE(std::isfinite(cost[c.row * cols + c.col]));
  EXPECT_NEAR(r.total_cost, dijkstra(cost, rows, cols, Cell{ 1, 0 }, Cell{ 1, 5 }, 1.0, 1.0), 1e-12);
}

TEST(AStar, LargeGridsMatchDijkstra)
{
  // Big enough that the open list spreads over many queue slices, with cheap and very expensive cells.
  std::mt19937 rng(2024);
  const struct
  {
    int rows, cols;
    double res, k;
    float scale;
    double blocked;
  } cases[] = { { 250, 300, 1.0, 1.0, 1.0f, 0.0 },
                { 300, 180, 0.25, 20.0, 1.0f, 0.1 },
                { 200, 200, 5.0, 0.5, 200.0f, 0.3 } };
  AStar astar;
  for (const auto& c : cases)
  {
    const std::vector<float> cost = randomGrid(rng, c.rows, c.cols, c.blocked, c.scale);
    const Cell s = randomTraversable(rng, cost, c.rows, c.cols), t = randomTraversable(rng, cost, c.rows, c.cols);
    const double expected = dijkstra(cost, c.rows, c.cols, s, t, c.res, c.k);
    for (const int threads : { 1, 2 })
    {
      SCOPED_TRACE("threads " + std::to_string(threads));
      astar.setParams(AStarParams{ c.res, c.k, false, 0, threads });
      const AStarResult r = astar.plan(CostGrid{ cost.data(), c.rows, c.cols }, s, t);
      if (std::isinf(expected))
      {
        EXPECT_FALSE(r.found);
        continue;
      }
      EXPECT_NEAR(r.total_cost, expected, 1e-9 * expected);
      expectValidPath(r, cost, c.rows, c.cols, c.res, c.k);
    }
  }
}

TEST(AStar, ExactWhenOneHugeCostWidensTheQueueWindow)
{
  // One cell of cost 1e6 makes the queue's key window (and so its slices) very wide: almost every open
  // cell then shares one slice and the exact order comes from the slice's heap alone.
  std::mt19937 rng(5);
  const int rows = 120, cols = 140;
  std::vector<float> cost = randomGrid(rng, rows, cols, 0.05, 1.0f);
  cost[60 * cols + 70] = 1e6f;
  AStar astar(AStarParams{ 1.0, 1.0, false, 0 });
  for (int trial = 0; trial < 5; ++trial)
  {
    const Cell s = randomTraversable(rng, cost, rows, cols), t = randomTraversable(rng, cost, rows, cols);
    const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, s, t);
    const double expected = dijkstra(cost, rows, cols, s, t, 1.0, 1.0);
    if (std::isinf(expected))
      continue;
    EXPECT_NEAR(r.total_cost, expected, 1e-9 * expected);
    expectValidPath(r, cost, rows, cols, 1.0, 1.0);
  }
}

TEST(AStar, PathAlongTheGridBorderMatchesDijkstra)
{
  // Only the outermost ring of cells is traversable: the path runs next to the search's padding on
  // every step, in both directions around the ring.
  const int rows = 17, cols = 29;
  std::mt19937 rng(31);
  std::vector<float> cost = randomGrid(rng, rows, cols, 0.0, 3.0f);
  for (int r = 1; r < rows - 1; ++r)
    for (int c = 1; c < cols - 1; ++c)
      cost[r * cols + c] = kNaN;
  const Cell ends[][2] = { { { 0, 0 }, { rows - 1, cols - 1 } },
                           { { rows - 1, 3 }, { 0, cols - 2 } },
                           { { 5, cols - 1 }, { 9, 0 } } };
  for (int run = 0; run < 6; ++run)
  {
    const auto& e = ends[run % 3];
    AStar astar(AStarParams{ 1.0, 2.0, false, 0, run < 3 ? 1 : 2 });
    const AStarResult r = astar.plan(CostGrid{ cost.data(), rows, cols }, e[0], e[1]);
    const double expected = dijkstra(cost, rows, cols, e[0], e[1], 1.0, 2.0);
    ASSERT_FALSE(std::isinf(expected));
    EXPECT_NEAR(r.total_cost, expected, 1e-9 * expected);
    expectValidPath(r, cost, rows, cols, 1.0, 2.0);
    for (const Cell& c : r.path)
      EXPECT_TRUE(c.row == 0 || c.row == rows - 1 || c.col == 0 || c.col == cols - 1);
  }
}

TEST(AStar, ReuseForgetsTheWallsOfThePreviousGrid)
{
  // The search state is rebuilt from each call's grid: a wall that made one call fail must not leak
  // into the next call on an open grid of the same or another shape.
  const int rows = 12, cols = 15;
  std::vector<float> walled(rows * cols, 0.5f), open(rows * cols, 0.5f);
  for (int r = 0; r < rows; ++r)
    walled[r * cols + 7] = kNaN;
  AStar astar;
  EXPECT_FALSE(astar.plan(CostGrid{ walled.data(), rows, cols }, Cell{ 0, 0 }, Cell{ rows - 1, cols - 1 }).found);
  const AStarResult r = astar.plan(CostGrid{ open.data(), rows, cols }, Cell{ 0, 0 }, Cell{ rows - 1, cols - 1 });
  EXPECT_NEAR(r.total_cost, dijkstra(open, rows, cols, Cell{ 0, 0 }, Cell{ rows - 1, cols - 1 }, 1.0, 1.0), 1e-9);
  expectValidPath(r, open, rows, cols, 1.0, 1.0);
  // The same cells read as a grid of another width: the old padding column must not block it either.
  const AStarResult t = astar.plan(CostGrid{ open.data(), cols, rows }, Cell{ 0, 0 }, Cell{ cols - 1, rows - 1 });
  EXPECT_NEAR(t.total_cost, dijkstra(open, cols, rows, Cell{ 0, 0 }, Cell{ cols - 1, rows - 1 }, 1.0, 1.0), 1e-9);
  expectValidPath(t, open, cols, rows, 1.0, 1.0);
}
