// Tests of the any-angle post-pass (path_straightening.h) against independent oracles: a brute-force
// dense sampling of each segment (1000 points per cell) for the cells it crosses and its integrated cost,
// a closed-square intersection test for the cells it touches, and grid_oracle.h's Dijkstra for the
// 8-connected optimum the straightened path must not exceed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "dem_global_planner/astar.h"
#include "dem_global_planner/path_straightening.h"
#include "grid_oracle.h"

using dem_global_planner::AStar;
using dem_global_planner::AStarParams;
using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
using dem_global_planner::CostGrid;
using dem_global_planner::PathStraighteningParams;
using dem_global_planner::segmentCost;
using dem_global_planner::StraightenedPath;
using dem_global_planner::straightenPath;
using dem_global_planner::traverseSegment;
using grid_oracle::dijkstra;
using grid_oracle::kNaN;
using grid_oracle::randomTraversable;

namespace
{
struct Grid
{
  std::vector<float> cost;
  int rows = 0, cols = 0;
  CostGrid view() const { return CostGrid{ cost.data(), rows, cols }; }
  bool open(int r, int c) const
  {
    return r >= 0 && r < rows && c >= 0 && c < cols && std::isfinite(cost[static_cast<std::size_t>(r) * cols + c]);
  }
  float at(int r, int c) const { return cost[static_cast<std::size_t>(r) * cols + c]; }
};

// What the oracle says of the segment between the centres of a and b (x = col + 0.5, y = row + 0.5).
struct OracleSegment
{
  bool crosses_blocked = false;  // a sample point lies in a blocked (or outside) cell
  bool touches_blocked = false;  // the segment meets the closed square of a blocked (or outside) cell
  double cost = 0.0;             // midpoint rule over the samples: sum of dl * (1 + k * C)
};

// Closed square [c, c+1] x [r, r+1] against the segment, by clipping the segment's parameter range to it.
bool segmentMeetsSquare(double x0, double y0, double x1, double y1, int r, int c)
{
  double t_lo = 0.0, t_hi = 1.0;
  const auto clip = [&](double p0, double d, double lo, double hi) {
    if (d == 0.0)
      return p0 >= lo && p0 <= hi;
    double ta = (lo - p0) / d, tb = (hi - p0) / d;
    if (ta > tb)
      std::swap(ta, tb);
    t_lo = std::max(t_lo, ta);
    t_hi = std::min(t_hi, tb);
    return t_lo <= t_hi;
  };
  return clip(x0, x1 - x0, c, c + 1.0) && clip(y0, y1 - y0, r, r + 1.0) && t_lo <= t_hi;
}

OracleSegment oracleSegment(const Grid& g, Cell a, Cell b, double res, double k)
{
  OracleSegment o;
  const double x0 = a.col + 0.5, y0 = a.row + 0.5, x1 = b.col + 0.5, y1 = b.row + 0.5;
  const double length_m = res * std::hypot(x1 - x0, y1 - y0);
  // 1000 samples per cell the segment spans (it crosses at most |dr| + |dc| + 1 cells).
  const int n = 1000 * (std::abs(b.row - a.row) + std::abs(b.col - a.col) + 1);
  for (int i = 0; i < n; ++i)
  {
    const double t = (i + 0.5) / n;
    const int r = static_cast<int>(std::floor(y0 + t * (y1 - y0))),
              c = static_cast<int>(std::floor(x0 + t * (x1 - x0)));
    if (!g.open(r, c))
      o.crosses_blocked = true;
    else
      o.cost += length_m / n * (1.0 + k * g.at(r, c));
  }
  // Every blocked cell of the bounding box, grown by one (the grid's outside counts as blocked).
  for (int r = std::min(a.row, b.row) - 1; r <= std::max(a.row, b.row) + 1; ++r)
    for (int c = std::min(a.col, b.col) - 1; c <= std::max(a.col, b.col) + 1; ++c)
      if (!g.open(r, c) && segmentMeetsSquare(x0, y0, x1, y1, r, c))
        o.touches_blocked = true;
  return o;
}

Grid randomGrid(std::mt19937& rng, int rows, int cols, double blocked, float scale, bool smooth)
{
  Grid g;
  g.rows = rows;
  g.cols = cols;
  g.cost = grid_oracle::randomGrid(rng, rows, cols, 0.0, scale);
  if (smooth)  // a few box blurs: cost fields with hills and valleys, as a DEM's
    for (int pass = 0; pass < 3; ++pass)
    {
      std::vector<float> out(g.cost.size());
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c)
        {
          float s = 0.0f;
          int m = 0;
          for (int dr = -2; dr <= 2; ++dr)
            for (int dc = -2; dc <= 2; ++dc)
              if (r + dr >= 0 && r + dr < rows && c + dc >= 0 && c + dc < cols)
              {
                s += g.at(r + dr, c + dc);
                ++m;
              }
          out[static_cast<std::size_t>(r) * cols + c] = s / m;
        }
      g.cost = out;
    }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (float& c : g.cost)
    if (u(rng) < blocked)
      c = kNaN;
  return g;
}

bool isStepOf(const std::vector<Cell>& path, Cell a, Cell b)
{
  for (std::size_t i = 1; i < path.size(); ++i)
    if (path[i - 1] == a && path[i] == b)
      return true;
  return false;
}

// Checks a straightened path against the oracles; returns the oracle's total cost.
double expectValidStraightening(const Grid& g, const AStarResult& r, const StraightenedPath& s, double res, double k)
{
  EXPECT_FALSE(s.vertices.empty());
  EXPECT_EQ(s.vertices.front(), r.path.front());
  EXPECT_EQ(s.vertices.back(), r.path.back());
  // The vertices are cells of the A* path, in its order.
  std::size_t at = 0;
  for (const Cell& v : s.vertices)
  {
    while (at < r.path.size() && r.path[at] != v)
      ++at;
    EXPECT_LT(at, r.path.size()) << "vertex (" << v.row << ", " << v.col << ") is not on the path, in order";
  }
  double total = 0.0, length = 0.0;
  for (std::size_t i = 1; i < s.vertices.size(); ++i)
  {
    const Cell a = s.vertices[i - 1], b = s.vertices[i];
    const OracleSegment o = oracleSegment(g, a, b, res, k);
    EXPECT_FALSE(o.crosses_blocked) << "segment crosses a blocked cell";
    if (!isStepOf(r.path, a, b))  // a kept A* step may cut a corner; a straightened segment never does
    {
      EXPECT_FALSE(o.touches_blocked) << "segment (" << a.row << ", " << a.col << ") -> (" << b.row << ", " << b.col
                                      << ") touches a blocked cell";
    }
    total += o.cost;
    length += res * std::hypot(b.row - a.row, b.col - a.col);
  }
  EXPECT_NEAR(total, s.total_cost, 1e-3 * std::max(1.0, s.total_cost));
  EXPECT_NEAR(length, s.length_m, 1e-9 * std::max(1.0, length));
  const Cell st = r.path.front(), go = r.path.back();
  EXPECT_GE(s.length_m, res * std::hypot(go.row - st.row, go.col - st.col) - 1e-9) << "shorter than a straight line";
  EXPECT_LE(s.length_m, s.grid_length_m + 1e-9);
  return total;
}
}  // namespace

TEST(PathStraightening, TraversalLengthsAddUpAndMatchTheStepCostOfNeighbours)
{
  // A straight or diagonal A* step lies half in each of its two cells: the segment cost is the A* step cost.
  Grid g;
  g.rows = g.cols = 3;
  g.cost = { 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f };
  const double res = 2.5, k = 3.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
    {
      const Cell a{ 1, 1 }, b{ r, c };
      if (a == b)
        continue;
      const double expected = grid_oracle::oracleStep(g.cost, 3, a, b, res, k);
      const auto s = segmentCost(g.view(), a, b, res, k);
      EXPECT_TRUE(s.passable);
      EXPECT_NEAR(s.cost, expected, 1e-12);
    }
  // Lengths add up to the segment's, in order from a to b, over |dr| + |dc| + 1 crossed cells (no corner).
  const auto cells = traverseSegment(Cell{ 0, 0 }, Cell{ 2, 7 }, 0.5);
  double sum = 0.0;
  for (const auto& c : cells)
    sum += c.length_m;
  EXPECT_NEAR(sum, 0.5 * std::hypot(2.0, 7.0), 1e-12);
  EXPECT_EQ(cells.size(), 10u);
  EXPECT_EQ(cells.front().cell, (Cell{ 0, 0 }));
  EXPECT_EQ(cells.back().cell, (Cell{ 2, 7 }));
}

TEST(PathStraightening, SegmentCostAgreesWithDenseSampling)
{
  std::mt19937 rng(2026);
  int passable = 0, blocked = 0;
  for (int trial = 0; trial < 300; ++trial)
  {
    const Grid g = randomGrid(rng, 30, 30, trial % 3 == 0 ? 0.0 : 0.08, 5.0f, trial % 2 == 0);
    std::uniform_int_distribution<int> u(0, 29);
    const Cell a{ u(rng), u(rng) }, b{ u(rng), u(rng) };
    if (!g.open(a.row, a.col) || !g.open(b.row, b.col) || a == b)
      continue;
    const double res = trial % 4 == 0 ? 30.0 : 1.0, k = (trial % 5) * 0.7;
    const auto s = segmentCost(g.view(), a, b, res, k);
    const OracleSegment o = oracleSegment(g, a, b, res, k);
    EXPECT_EQ(s.passable, !o.crosses_blocked && !o.touches_blocked)
        << "segment (" << a.row << ", " << a.col << ") -> (" << b.row << ", " << b.col << ")";
    if (s.passable)
    {
      EXPECT_NEAR(s.cost, o.cost, 1e-3 * o.cost);
      ++passable;
    }
    else
      ++blocked;
  }
  EXPECT_GT(passable, 50);
  EXPECT_GT(blocked, 20);
}

TEST(PathStraightening, NeverCostsMoreThanTheEightConnectedOptimum)
{
  std::mt19937 rng(77);
  int straightened = 0;
  for (int trial = 0; trial < 60; ++trial)
  {
    const int rows = 20 + trial % 4 * 10, cols = 50 - trial % 3 * 10;
    const double blocked = std::vector<double>{ 0.0, 0.05, 0.15, 0.3 }[trial % 4];
    const Grid g = randomGrid(rng, rows, cols, blocked, trial % 2 ? 1.0f : 20.0f, trial % 3 != 0);
    const double res = std::vector<double>{ 1.0, 0.5, 30.0 }[trial % 3],
                 k = std::vector<double>{ 0.0, 1.0, 4.0 }[trial / 3 % 3];
    const Cell s = randomTraversable(rng, g.cost, rows, cols), t = randomTraversable(rng, g.cost, rows, cols);
    AStarParams ap;
    ap.resolution_m = res;
    ap.cost_weight = k;
    AStar astar(ap);
    const AStarResult r = astar.plan(g.view(), s, t);
    const double optimum = dijkstra(g.cost, rows, cols, s, t, res, k);
    ASSERT_EQ(r.found, std::isfinite(optimum));
    if (!r.found)
      continue;
    PathStraighteningParams p;
    p.resolution_m = res;
    p.cost_weight = k;
    const StraightenedPath sp = straightenPath(g.view(), r.path, p);
    EXPECT_NEAR(sp.grid_cost, r.total_cost, 1e-9 * std::max(1.0, r.total_cost));
    EXPECT_LE(sp.total_cost, optimum * (1.0 + 1e-9)) << "trial " << trial;
    const double oracle_total = expectValidStraightening(g, r, sp, res, k);
    EXPECT_LE(oracle_total, optimum * (1.0 + 1e-3));
    straightened += sp.vertices.size() < r.path.size() ? 1 : 0;
  }
  EXPECT_GT(straightened, 30);  // the pass does something on most of them
}

TEST(PathStraightening, ACheapRoadIsNotCutAcrossExpensiveGround)
{
  // An L-shaped road of cost 0 through ground of cost 10 (k = 1): the A* follows the road; the shortcut
  // across the corner is open (traversable) but costs far more, so the route keeps the road's corner.
  Grid g;
  g.rows = g.cols = 30;
  g.cost.assign(900, 10.0f);
  for (int i = 0; i < 30; ++i)
  {
    g.cost[2 * 30 + i] = 0.0f;   // row 2
    g.cost[i * 30 + 27] = 0.0f;  // col 27
  }
  AStar astar;
  const AStarResult r = astar.plan(g.view(), Cell{ 2, 0 }, Cell{ 29, 27 });
  ASSERT_TRUE(r.found);
  const StraightenedPath sp = straightenPath(g.view(), r.path);
  // (the A* cuts the road's corner cell by one diagonal step between two road cells)
  const std::vector<Cell> expected{ { 2, 0 }, { 2, 26 }, { 3, 27 }, { 29, 27 } };
  EXPECT_EQ(sp.vertices, expected);
  EXPECT_NEAR(sp.total_cost, r.total_cost, 1e-9);
  EXPECT_TRUE(segmentCost(g.view(), Cell{ 2, 0 }, Cell{ 29, 27 }, 1.0, 1.0).passable);
}

TEST(PathStraightening, OpenUniformGroundIsOneSegment)
{
  Grid g;
  g.rows = 40;
  g.cols = 60;
  g.cost.assign(40 * 60, 0.25f);
  AStar astar;
  const AStarResult r = astar.plan(g.view(), Cell{ 3, 2 }, Cell{ 37, 58 });
  ASSERT_TRUE(r.found);
  const StraightenedPath sp = straightenPath(g.view(), r.path);
  ASSERT_EQ(sp.vertices.size(), 2u);
  const double length = std::hypot(34.0, 56.0);
  EXPECT_NEAR(sp.length_m, length, 1e-9);
  EXPECT_NEAR(sp.total_cost, length * 1.25, 1e-9);
  EXPECT_LT(sp.total_cost, r.total_cost);
}

TEST(PathStraightening, ADiagonalWallIsCrossedOnlyWhereTheAStarCrossedIt)
{
  // A wall of blocked cells along the anti-diagonal r + c = 9: the 8-connected A* crosses it between two
  // diagonally adjacent blocked cells (a corner it may cut). A naive line of sight from (0, 0) to (9, 9),
  // sampling the cells along the line, sees only the cells (i, i) and would merge the path into one
  // segment through that corner; the pass keeps the crossing step as it is and straightens around it.
  Grid g;
  g.rows = g.cols = 10;
  g.cost.assign(100, 0.0f);
  for (int r = 0; r < 10; ++r)
    g.cost[r * 10 + (9 - r)] = kNaN;
  AStar astar;
  const AStarResult r = astar.plan(g.view(), Cell{ 0, 0 }, Cell{ 9, 9 });
  ASSERT_TRUE(r.found);
  ASSERT_EQ(r.path.size(), 10u);  // the pure diagonal
  const StraightenedPath sp = straightenPath(g.view(), r.path);
  const std::vector<Cell> expected{ { 0, 0 }, { 4, 4 }, { 5, 5 }, { 9, 9 } };
  EXPECT_EQ(sp.vertices, expected);
  EXPECT_NEAR(sp.total_cost, r.total_cost, 1e-9);
  expectValidStraightening(g, r, sp, 1.0, 1.0);
  // The oracle agrees that the one-segment shortcut touches the wall though no sample lies in it.
  const OracleSegment naive = oracleSegment(g, Cell{ 0, 0 }, Cell{ 9, 9 }, 1.0, 1.0);
  EXPECT_FALSE(naive.crosses_blocked);
  EXPECT_TRUE(naive.touches_blocked);
  EXPECT_FALSE(segmentCost(g.view(), Cell{ 0, 0 }, Cell{ 9, 9 }, 1.0, 1.0).passable);
}

TEST(PathStraightening, ACorridorBendIsNotCutAtTheInnerCorner)
{
  // An L-shaped corridor 3 cells wide round a blocked block: the segment from the start leg to the end leg
  // that only grazes the block's corner is refused, so the path bends at the corner, not through it.
  Grid g;
  g.rows = g.cols = 12;
  g.cost.assign(144, kNaN);
  for (int r = 0; r < 12; ++r)
    for (int c = 0; c < 12; ++c)
      if ((r < 3) || (c >= 9))  // top leg: rows 0-2; right leg: cols 9-11
        g.cost[r * 12 + c] = 0.0f;
  // Touching only: from (0, 7) (x 7.5, y 0.5) to (2, 9) (x 9.5, y 2.5) is open; grazing the block's corner
  // (x 9, y 3) from (1, 7) to (4, 10) (slope 1: passes the corner point exactly) is not.
  EXPECT_TRUE(segmentCost(g.view(), Cell{ 0, 7 }, Cell{ 2, 9 }, 1.0, 1.0).passable);
  const OracleSegment graze = oracleSegment(g, Cell{ 1, 7 }, Cell{ 4, 10 }, 1.0, 1.0);
  EXPECT_TRUE(graze.touches_blocked);
  EXPECT_FALSE(graze.crosses_blocked);
  EXPECT_FALSE(segmentCost(g.view(), Cell{ 1, 7 }, Cell{ 4, 10 }, 1.0, 1.0).passable);

  AStar astar;
  const AStarResult r = astar.plan(g.view(), Cell{ 1, 0 }, Cell{ 11, 10 });
  ASSERT_TRUE(r.found);
  const StraightenedPath sp = straightenPath(g.view(), r.path);
  EXPECT_LT(sp.vertices.size(), r.path.size());
  EXPECT_LE(sp.total_cost, r.total_cost * (1.0 + 1e-9));
  expectValidStraightening(g, r, sp, 1.0, 1.0);
}

TEST(PathStraightening, StartEqualsGoalAndTwoCellPaths)
{
  Grid g;
  g.rows = g.cols = 4;
  g.cost.assign(16, 0.5f);
  AStar astar;
  const AStarResult one = astar.plan(g.view(), Cell{ 2, 2 }, Cell{ 2, 2 });
  ASSERT_TRUE(one.found);
  const StraightenedPath s1 = straightenPath(g.view(), one.path);
  EXPECT_EQ(s1.vertices, (std::vector<Cell>{ Cell{ 2, 2 } }));
  EXPECT_EQ(s1.total_cost, 0.0);
  EXPECT_EQ(s1.length_m, 0.0);

  const AStarResult two = astar.plan(g.view(), Cell{ 1, 1 }, Cell{ 2, 2 });
  ASSERT_EQ(two.path.size(), 2u);
  const StraightenedPath s2 = straightenPath(g.view(), two.path);
  EXPECT_EQ(s2.vertices, two.path);
  EXPECT_NEAR(s2.total_cost, two.total_cost, 1e-12);
  EXPECT_NEAR(s2.length_m, std::sqrt(2.0), 1e-12);

  EXPECT_TRUE(straightenPath(g.view(), {}).vertices.empty());
}

TEST(PathStraightening, BadInputIsRefusedWithTheReason)
{
  Grid g;
  g.rows = g.cols = 4;
  g.cost.assign(16, 0.0f);
  g.cost[5] = kNaN;  // (1, 1)
  const auto message = [&](const std::vector<Cell>& path, const PathStraighteningParams& p) {
    try
    {
      straightenPath(g.view(), path, p);
    }
    catch (const std::invalid_argument& e)
    {
      return std::string(e.what());
    }
    return std::string();
  };
  const PathStraighteningParams ok;
  EXPECT_NE(message({ { 0, 0 }, { 0, 2 } }, ok).find("not 8-neighbours"), std::string::npos);
  EXPECT_NE(message({ { 0, 0 }, { 1, 1 } }, ok).find("not traversable"), std::string::npos);
  EXPECT_NE(message({ { 0, 0 }, { -1, 0 } }, ok).find("outside the grid"), std::string::npos);
  PathStraighteningParams bad;
  bad.resolution_m = 0.0;
  EXPECT_NE(message({ { 0, 0 } }, bad).find("resolution_m"), std::string::npos);
  bad = ok;
  bad.cost_weight = -1.0;
  EXPECT_NE(message({ { 0, 0 } }, bad).find("cost_weight"), std::string::npos);
  bad = ok;
  bad.patience_cells = -1;
  EXPECT_NE(message({ { 0, 0 } }, bad).find("patience_cells"), std::string::npos);
  bad = ok;
  bad.max_segment_cells = -2;
  EXPECT_NE(message({ { 0, 0 } }, bad).find("max_segment_cells"), std::string::npos);
}

TEST(PathStraightening, MaxSegmentCellsBoundsTheReplacedRun)
{
  Grid g;
  g.rows = 5;
  g.cols = 30;
  g.cost.assign(150, 0.0f);
  std::vector<Cell> path;
  for (int c = 0; c < 30; ++c)
    path.push_back(Cell{ 2, c });
  PathStraighteningParams p;
  p.max_segment_cells = 10;
  const StraightenedPath sp = straightenPath(g.view(), path, p);
  const std::vector<Cell> expected{ { 2, 0 }, { 2, 10 }, { 2, 20 }, { 2, 29 } };
  EXPECT_EQ(sp.vertices, expected);
  EXPECT_EQ(straightenPath(g.view(), path).vertices.size(), 2u);
}
