// Tests of the record grid both searches share (src/core/padded_grid.h) and of the huge-page buffers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "huge_pages.h"
#include "padded_grid.h"

using dem_global_planner::Cell;
using dem_global_planner::CostGrid;
using namespace dem_global_planner::detail;

namespace
{
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kFloatInf = std::numeric_limits<float>::infinity();
}  // namespace

TEST(PaddedGrid, CopyWallsTheBorderAndTheImpassableCells)
{
  const int rows = 2, cols = 3;
  const std::vector<float> cost = { 0.5f, kNaN, 2.0f, kFloatInf, 0.0f, -kFloatInf };
  std::vector<Node> nodes;
  const auto [min_cost, max_cost] = copyGrid(CostGrid{ cost.data(), rows, cols }, nodes);
  EXPECT_EQ(min_cost, 0.0f);  // no negative cost: min stays 0
  EXPECT_EQ(max_cost, 2.0f);  // the largest finite cost
  const int width = cols + 2;
  ASSERT_EQ(nodes.size(), static_cast<std::size_t>((rows + 2) * width));
  for (int r = 0; r < rows + 2; ++r)
    for (int c = 0; c < width; ++c)
    {
      const Node& n = nodes[r * width + c];
      const bool border = r == 0 || c == 0 || r == rows + 1 || c == cols + 1;
      const float v = border ? kNaN : cost[(r - 1) * cols + (c - 1)];
      SCOPED_TRACE("padded (" + std::to_string(r) + ", " + std::to_string(c) + ")");
      EXPECT_EQ(n.parent, kNoParent);
      EXPECT_EQ(n.closed, 0);
      if (std::isfinite(v))
      {
        EXPECT_EQ(n.g, kInf);  // unseen
        EXPECT_EQ(n.cost, v);
      }
      else
      {
        EXPECT_EQ(n.g, -kInf);  // a wall: rejected by `new g < g`
        EXPECT_EQ(n.cost, 0.0f);
      }
    }
}

TEST(PaddedGrid, CopyReportsANegativeCostThroughTheMinimum)
{
  const std::vector<float> cost = { 1.0f, -0.25f, 3.0f };
  std::vector<Node> nodes;
  EXPECT_EQ(copyGrid(CostGrid{ cost.data(), 1, 3 }, nodes).first, -0.25f);
}

TEST(PaddedGrid, ASmallerGridReusesTheBuffer)
{
  const std::vector<float> big(50 * 40, 1.0f), small(3 * 4, 1.0f);
  std::vector<Node> nodes;
  copyGrid(CostGrid{ big.data(), 50, 40 }, nodes);
  const Node* const data = nodes.data();
  const std::size_t size = nodes.size();
  copyGrid(CostGrid{ small.data(), 3, 4 }, nodes);
  EXPECT_EQ(nodes.data(), data);  // no reallocation
  EXPECT_EQ(nodes.size(), size);  // never shrunk
  EXPECT_EQ(nodes[0].g, -kInf);
  EXPECT_EQ(nodes[1 * 6 + 1].g, kInf);  // padded (1, 1) = grid (0, 0) with the small grid's width 6
}

TEST(PaddedGrid, TermsMapIndicesAndDistances)
{
  const int width = 7;
  const SearchTerms terms{ width, 1.0 / width, 2.0, 2.0 * kSqrt2, 0.5, 3, 4 };
  const Cell c{ 2, 3 };
  const std::int32_t i = terms.indexOf(c);
  EXPECT_EQ(i, 3 * width + 4);
  EXPECT_EQ(terms.cellOf(i), c);
  EXPECT_EQ(terms.rowOf(i), 3);
  EXPECT_DOUBLE_EQ(terms.heuristic(3, 4), 0.0);
  EXPECT_DOUBLE_EQ(terms.octile(0, 0, 3, 5), 2.0 * 5 + (2.0 * kSqrt2 - 2.0) * 3);  // 3 diagonal + 2 straight steps
  EXPECT_DOUBLE_EQ(terms.slope_straight, 0.5 * 2.0);
}

TEST(PaddedGrid, RelaxStepCostAndTrace)
{
  // A 1 x 3 grid of costs 0, 1, 0: from the middle cell (g = 0) the straight neighbours cost
  // res * (1 + k (C_a + C_b) / 2) = 1 * (1 + 2 * (1 + 0) / 2) = 2.
  const std::vector<float> cost = { 0.0f, 1.0f, 0.0f };
  std::vector<Node> nodes;
  copyGrid(CostGrid{ cost.data(), 1, 3 }, nodes);
  const SearchTerms terms{ 5, 1.0 / 5, 1.0, kSqrt2, 0.5 * 2.0, 0, 0 };
  const std::int32_t middle = terms.indexOf(Cell{ 0, 1 });
  nodes[middle].g = 0.0;
  int relaxed = 0;
  relaxNeighbours(nodes[middle], 0.0, terms, [&](Node& next, int k, double ng) {
    ++relaxed;
    EXPECT_DOUBLE_EQ(ng, 2.0);
    next.g = ng;
    next.parent = static_cast<std::uint8_t>(k);
  });
  EXPECT_EQ(relaxed, 2);  // west and east; the padding rows above and below are walls
  std::vector<Cell> trace;
  appendTrace(nodes.data(), terms.indexOf(Cell{ 0, 2 }), terms.width, trace);
  ASSERT_EQ(trace.size(), 2u);
  EXPECT_EQ(trace[0], (Cell{ 0, 2 }));
  EXPECT_EQ(trace[1], (Cell{ 0, 1 }));  // ends at the source (kNoParent)
}

TEST(HugePages, GrowKeepsALargeEnoughBufferAndZeroesANewOne)
{
  std::vector<double> buffer;
  growOnHugePages(buffer, 1 << 20);  // 8 MiB: several 2 MiB pages to advise
  ASSERT_EQ(buffer.size(), std::size_t(1) << 20);
  EXPECT_EQ(buffer.front(), 0.0);
  EXPECT_EQ(buffer.back(), 0.0);
  buffer[5] = 3.0;
  const double* const data = buffer.data();
  growOnHugePages(buffer, 1000);  // already large enough: untouched
  EXPECT_EQ(buffer.data(), data);
  EXPECT_EQ(buffer[5], 3.0);
  adviseHugePages(nullptr, 0);  // advice on nothing is harmless
}
