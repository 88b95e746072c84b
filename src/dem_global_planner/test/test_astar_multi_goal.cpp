// Tests of AStar::planToAny (several goals, each with an exit cost) against a Dijkstra written here.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <queue>
#include <random>
#include <stdexcept>
#include <vector>

#include "dem_global_planner/astar.h"

using dem_global_planner::AStar;
using dem_global_planner::AStarParams;
using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
using dem_global_planner::CostGrid;
using dem_global_planner::ExitGoal;

namespace
{
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// Costs from `s` to every cell of the 8-connected grid, step length * (1 + k (C_a + C_b) / 2).
std::vector<double> dijkstraAll(const std::vector<float>& cost, int rows, int cols, Cell s, double res, double k)
{
  std::vector<double> dist(cost.size(), kInf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[s.row * cols + s.col] = 0.0;
  open.push({ 0.0, s.row * cols + s.col });
  while (!open.empty())
  {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[i])
      continue;
    const int r = i / cols, c = i % cols;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc)
      {
        const int nr = r + dr, nc = c + dc;
        if ((dr == 0 && dc == 0) || nr < 0 || nr >= rows || nc < 0 || nc >= cols)
          continue;
        const int j = nr * cols + nc;
        if (!std::isfinite(cost[j]))
          continue;
        const double len = (dr != 0 && dc != 0) ? res * std::sqrt(2.0) : res;
        const double nd = d + len * (1.0 + k * (cost[i] + cost[j]) / 2.0);
        if (nd < dist[j])
        {
          dist[j] = nd;
          open.push({ nd, j });
        }
      }
  }
  return dist;
}

// Sum of the step costs along a returned path (checks it is connected and avoids impassable cells).
double pathCost(const std::vector<float>& cost, int cols, const std::vector<Cell>& path, double res, double k)
{
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
  {
    const Cell a = path[i], b = path[i + 1];
    EXPECT_LE(std::abs(a.row - b.row), 1);
    EXPECT_LE(std::abs(a.col - b.col), 1);
    EXPECT_TRUE(std::isfinite(cost[b.row * cols + b.col]));
    const double len = (a.row != b.row && a.col != b.col) ? res * std::sqrt(2.0) : res;
    total += len * (1.0 + k * (cost[a.row * cols + a.col] + cost[b.row * cols + b.col]) / 2.0);
  }
  return total;
}
}  // namespace

TEST(AStarMultiGoal, MatchesDijkstraOverRandomGridsAndGoals)
{
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int rows = 40, cols = 50;
  const double res = 0.1, k = 2.0;
  AStarParams params;
  params.resolution_m = res;
  params.cost_weight = k;
  AStar astar(params);
  for (int trial = 0; trial < 30; ++trial)
  {
    std::vector<float> cost(rows * cols);
    for (float& c : cost)
      c = u(rng) < 0.25f ? kNaN : 3.0f * u(rng);
    const Cell start{ 20, 2 };
    cost[start.row * cols + start.col] = 0.0f;
    std::vector<ExitGoal> goals;
    for (int i = 0; i < 8; ++i)
      goals.push_back(ExitGoal{
          Cell{ static_cast<int>(u(rng) * rows) % rows, cols - 1 - static_cast<int>(u(rng) * 10) }, 5.0 * u(rng) });
    const std::vector<double> dist = dijkstraAll(cost, rows, cols, start, res, k);
    double expected = kInf;
    for (const ExitGoal& g : goals)
      expected = std::min(expected, dist[g.cell.row * cols + g.cell.col] + g.exit_cost);

    const AStarResult r = astar.planToAny(CostGrid{ cost.data(), rows, cols }, start, goals);
    ASSERT_EQ(r.found, std::isfinite(expected)) << "trial " << trial << ": " << r.reason;
    if (!r.found)
      continue;
    EXPECT_NEAR(r.total_cost, expected, 1e-6) << "trial " << trial;  // float costs, summed in another order
    ASSERT_FALSE(r.path.empty());
    EXPECT_EQ(r.path.front(), start);
    EXPECT_EQ(r.path.back(), r.goal);
    double exit = kInf;  // the chosen goal's exit cost (smallest if listed twice)
    for (const ExitGoal& g : goals)
      if (g.cell == r.goal)
        exit = std::min(exit, g.exit_cost);
    ASSERT_TRUE(std::isfinite(exit)) << "the chosen goal is not one of the goals";
    EXPECT_NEAR(pathCost(cost, cols, r.path, res, k) + exit, r.total_cost, 1e-6);
  }
}

TEST(AStarMultiGoal, ExitCostPicksTheFartherGoal)
{
  // Open grid: goal A is 1 m away with exit cost 10, goal B 3 m away with exit cost 0: B wins.
  const int rows = 5, cols = 40;
  std::vector<float> cost(rows * cols, 0.0f);
  AStarParams params;
  params.resolution_m = 0.1;
  AStar astar(params);
  const std::vector<ExitGoal> goals{ { Cell{ 2, 10 }, 10.0 }, { Cell{ 2, 30 }, 0.0 } };
  const AStarResult r = astar.planToAny(CostGrid{ cost.data(), rows, cols }, Cell{ 2, 0 }, goals);
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_EQ(r.goal, (Cell{ 2, 30 }));
  EXPECT_NEAR(r.total_cost, 3.0, 1e-9);
}

TEST(AStarMultiGoal, ImpassableOrUnreachableGoalsAreReported)
{
  const int rows = 5, cols = 10;
  std::vector<float> cost(rows * cols, 0.0f);
  for (int r = 0; r < rows; ++r)
    cost[r * cols + 5] = kNaN;  // a wall across the grid
  cost[2 * cols + 8] = kNaN;
  AStar astar;
  const CostGrid grid{ cost.data(), rows, cols };
  const AStarResult impassable = astar.planToAny(grid, Cell{ 2, 0 }, { { Cell{ 2, 8 }, 0.0 } });
  EXPECT_FALSE(impassable.found);
  EXPECT_NE(impassable.reason.find("traversable"), std::string::npos) << impassable.reason;
  const AStarResult unreachable = astar.planToAny(grid, Cell{ 2, 0 }, { { Cell{ 1, 8 }, 0.0 } });
  EXPECT_FALSE(unreachable.found);
  EXPECT_NE(unreachable.reason.find("reachable"), std::string::npos) << unreachable.reason;
  EXPECT_THROW(astar.planToAny(grid, Cell{ 2, 0 }, { { Cell{ 9, 8 }, 0.0 } }), std::invalid_argument);
  EXPECT_THROW(astar.planToAny(grid, Cell{ 2, 0 }, { { Cell{ 1, 1 }, -1.0 } }), std::invalid_argument);
}
