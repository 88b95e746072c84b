#include "padded_grid.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "huge_pages.h"

namespace dem_global_planner::detail
{
std::pair<float, float> copyGrid(const CostGrid& grid, std::vector<Node>& nodes_vec)
{
  const long long width = grid.cols + 2LL;
  const auto cells = static_cast<std::size_t>((grid.rows + 2LL) * width);
  growOnHugePages(nodes_vec, cells);
  // One pass over the grid: copy the costs in, mark impassable cells and the padding closed (g = -inf),
  // every other cell unseen (g = +inf), and find the cost range.
  const Node wall{ -kInf, 0.0f, kNoParent, 0 };
  Node* nodes = nodes_vec.data();
  std::fill(nodes, nodes + width, wall);
  std::fill(nodes + (grid.rows + 1) * width, nodes + cells, wall);
  float max_cost = 0.0f, min_cost = 0.0f;
  for (int r = 0; r < grid.rows; ++r)
  {
    const float* src = grid.data + static_cast<std::size_t>(r) * grid.cols;
    Node* dst = nodes + (r + 1) * width;
    dst[0] = wall;
    dst[grid.cols + 1] = wall;
    for (int c = 0; c < grid.cols; ++c)
    {
      const float v = src[c];
      const bool finite = std::abs(v) <= std::numeric_limits<float>::max();  // false for NaN and +-inf
      max_cost = finite ? std::max(max_cost, v) : max_cost;
      min_cost = finite ? std::min(min_cost, v) : min_cost;
      dst[c + 1] = Node{ finite ? kInf : -kInf, finite ? v : 0.0f, kNoParent, 0 };
    }
  }
  return { min_cost, max_cost };
}

void appendTrace(const Node* nodes, std::int32_t last, int width, std::vector<Cell>& out)
{
  for (std::int32_t i = last;;)
  {
    out.push_back(Cell{ i / width - 1, i % width - 1 });  // padded index -> grid cell
    const std::uint8_t dir = nodes[i].parent;
    if (dir == kNoParent)
      return;
    i -= kDr[dir] * width + kDc[dir];
  }
}

std::string describeCell(Cell c)
{
  std::ostringstream s;
  s << "(row " << c.row << ", col " << c.col << ")";
  return s.str();
}

std::string describeGrid(const CostGrid& g)
{
  std::ostringstream s;
  s << g.rows << " rows x " << g.cols << " cols";
  return s.str();
}

}  // namespace dem_global_planner::detail
