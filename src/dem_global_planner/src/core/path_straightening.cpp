// Path straightening: the greedy any-angle post-pass over the A* path (path_straightening.h says what and why).
#include "dem_global_planner/path_straightening.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace dem_global_planner
{
namespace
{
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kEqualCostSlack = 1e-12;  // relative: rounding of two sums of the same terms

void checkCostModel(double resolution_m, double cost_weight)
{
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    throw std::invalid_argument("resolution_m must be a finite number > 0 (metres per cell), got " +
                                std::to_string(resolution_m));
  if (!(cost_weight >= 0.0) || !std::isfinite(cost_weight))
    throw std::invalid_argument("cost_weight must be a finite number >= 0 (dimensionless), got " +
                                std::to_string(cost_weight));
}

std::string describe(Cell c)
{
  return "(row " + std::to_string(c.row) + ", col " + std::to_string(c.col) + ")";
}

// Exact cell traversal of the segment from the centre of a to the centre of b (Amanatides-Woo, decided in
// integers). In cell units the segment is p(t) = a + t (b - a), t in [0, 1]; with dc = |b.col - a.col| it
// crosses the column lines at t = (2i + 1) / (2 dc), i = 0..dc-1, and the row lines at t = (2j + 1) / (2 dr):
// which comes first is the sign of (2i + 1) dr - (2j + 1) dc, an exact integer; 0 is a grid corner.
// visit(cell, t_in, t_out) for each crossed cell in order; touch(cell) for the two cells beside a corner.
template <class Visit, class Touch>
void walkSegment(Cell a, Cell b, Visit&& visit, Touch&& touch)
{
  const long long dr = std::llabs(static_cast<long long>(b.row) - a.row);
  const long long dc = std::llabs(static_cast<long long>(b.col) - a.col);
  const int sr = b.row > a.row ? 1 : -1, sc = b.col > a.col ? 1 : -1;
  Cell cur = a;
  long long i = 0, j = 0;  // column and row lines crossed so far
  double t_prev = 0.0;
  while (i < dc || j < dr)
  {
    // < 0: the column line comes first, > 0: the row line, 0: both at once (a corner).
    long long order;
    if (i >= dc)
      order = 1;
    else if (j >= dr)
      order = -1;
    else
    {
      const long long lhs = (2 * i + 1) * dr, rhs = (2 * j + 1) * dc;
      order = lhs < rhs ? -1 : (lhs > rhs ? 1 : 0);
    }
    const double t = order <= 0 ? static_cast<double>(2 * i + 1) / static_cast<double>(2 * dc)
                                : static_cast<double>(2 * j + 1) / static_cast<double>(2 * dr);
    visit(cur, t_prev, t);
    t_prev = t;
    if (order == 0)
    {
      touch(Cell{ cur.row, cur.col + sc });
      touch(Cell{ cur.row + sr, cur.col });
      cur.row += sr;
      cur.col += sc;
      ++i;
      ++j;
    }
    else if (order < 0)
    {
      cur.col += sc;
      ++i;
    }
    else
    {
      cur.row += sr;
      ++j;
    }
  }
  visit(cur, t_prev, 1.0);
}

double euclidean(Cell a, Cell b, double resolution_m)
{
  return resolution_m * std::hypot(static_cast<double>(b.row - a.row), static_cast<double>(b.col - a.col));
}
}  // namespace

std::vector<SegmentCell> traverseSegment(Cell a, Cell b, double resolution_m)
{
  const double length = euclidean(a, b, resolution_m);
  std::vector<SegmentCell> out;
  out.reserve(static_cast<std::size_t>(std::abs(b.row - a.row) + std::abs(b.col - a.col) + 1));
  walkSegment(
      a, b,
      [&](Cell c, double t0, double t1) {
        out.push_back(SegmentCell{ c, (t1 - t0) * length });
      },
      [&](Cell c) {
        out.push_back(SegmentCell{ c, 0.0 });
      });
  return out;
}

SegmentCost segmentCost(const CostGrid& grid, Cell a, Cell b, double resolution_m, double cost_weight)
{
  checkCostModel(resolution_m, cost_weight);
  SegmentCost out;
  out.length_m = euclidean(a, b, resolution_m);
  bool passable = true;
  const auto open = [&](Cell c) { return grid.contains(c) && std::isfinite(grid.at(c)); };
  double cost = 0.0;
  walkSegment(
      a, b,
      [&](Cell c, double t0, double t1) {
        if (!open(c))
          passable = false;
        else
          cost += (t1 - t0) * (1.0 + cost_weight * grid.at(c));
      },
      [&](Cell c) { passable = passable && open(c); });
  out.passable = passable;
  out.cost = passable ? cost * out.length_m : kInf;
  return out;
}

StraightenedPath straightenPath(const CostGrid& grid, const std::vector<Cell>& path,
                                const PathStraighteningParams& params)
{
  checkCostModel(params.resolution_m, params.cost_weight);
  if (params.patience_cells < 0)
    throw std::invalid_argument("patience_cells must be >= 0 (cells), got " + std::to_string(params.patience_cells));
  if (params.max_segment_cells < 0)
    throw std::invalid_argument("max_segment_cells must be >= 0 (cells; 0 = no limit), got " +
                                std::to_string(params.max_segment_cells));
  StraightenedPath out;
  if (path.empty())
    return out;
  const double res = params.resolution_m, half_k = 0.5 * params.cost_weight;
  // cum[i]: the A*'s cost of the path up to cell i, step by step (its step cost, astar.h).
  std::vector<double> cum(path.size(), 0.0);
  for (std::size_t i = 0; i < path.size(); ++i)
  {
    const Cell c = path[i];
    if (!grid.contains(c) || !std::isfinite(grid.at(c)))
      throw std::invalid_argument("path cell " + std::to_string(i) + " " + describe(c) +
                                  (grid.contains(c) ? " is not traversable" : " is outside the grid") +
                                  "; give the path the A* returned on this grid");
    if (i == 0)
      continue;
    const Cell p = path[i - 1];
    const int dr = std::abs(c.row - p.row), dc = std::abs(c.col - p.col);
    if (std::max(dr, dc) != 1)
      throw std::invalid_argument("path cells " + std::to_string(i - 1) + " " + describe(p) + " and " +
                                  std::to_string(i) + " " + describe(c) +
                                  " are not 8-neighbours; give an 8-connected path (the A*'s)");
    const double step = dr + dc == 2 ? res * kSqrt2 : res;
    cum[i] = cum[i - 1] + step * (1.0 + half_k * (static_cast<double>(grid.at(p)) + grid.at(c)));
    out.grid_length_m += step;
  }
  out.grid_cost = cum.back();

  const std::size_t n = path.size();
  out.vertices.push_back(path.front());
  std::size_t anchor = 0;
  while (anchor + 1 < n)
  {
    std::size_t best = anchor + 1;
    double best_cost = cum[anchor + 1] - cum[anchor];  // the path's own step (kept even if it cuts a corner)
    int misses = 0;
    for (std::size_t j = anchor + 2; j < n; ++j)
    {
      if (params.max_segment_cells > 0 && j - anchor > static_cast<std::size_t>(params.max_segment_cells))
        break;
      const SegmentCost s = segmentCost(grid, path[anchor], path[j], res, params.cost_weight);
      if (!s.passable)
        break;
      // <= the sub-path's cost; the 1e-12 relative slack lets a segment of exactly equal cost (a straight or
      // diagonal run: the same cells, summed in another order) through despite rounding.
      if (s.cost <= (cum[j] - cum[anchor]) * (1.0 + kEqualCostSlack))
      {
        best = j;
        best_cost = s.cost;
        misses = 0;
      }
      else if (++misses > params.patience_cells)
        break;
    }
    out.vertices.push_back(path[best]);
    out.total_cost += best_cost;
    out.length_m += euclidean(path[anchor], path[best], res);
    anchor = best;
  }
  return out;
}

}  // namespace dem_global_planner
