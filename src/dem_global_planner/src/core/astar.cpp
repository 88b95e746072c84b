// The A* search of the paper (section III.A.3: the least-cost path over the cost map C of eq. 2), its
// multi-goal variant planToAny, endpoint snapping and the validation of the grid and the parameters.
//
// Which search plan() runs is decided in AStar::plan below. The speed-ups live beside this file, each in
// its own: the open list (bucket_queue.h), the padded record grid and the step both searches share
// (padded_grid.h), huge-page buffers (huge_pages.h) and the two-thread bidirectional search
// (bidirectional_astar.cpp).
#include "dem_global_planner/astar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "bidirectional_astar.h"
#include "bucket_queue.h"
#include "padded_grid.h"

namespace dem_global_planner
{
using detail::BucketQueue;
using detail::describeCell;
using detail::describeGrid;
using detail::kDc;
using detail::kDr;
using detail::kInf;
using detail::kSqrt2;
using detail::Node;
using detail::QueueEntry;
using detail::SearchTerms;

namespace
{
bool traversable(float c)
{
  return std::isfinite(c);
}

[[noreturn]] void throwNegativeCost(Cell c, float value)
{
  std::ostringstream s;
  s << "cost grid holds a negative cost " << value << " at " << describeCell(c)
    << "; costs must be >= 0 (non-finite = impassable) for the octile heuristic to stay admissible";
  throw std::invalid_argument(s.str());
}

// Validates the grid and copies it into `nodes` (padded records); returns the largest finite cost.
float loadGrid(const CostGrid& grid, std::vector<Node>& nodes)
{
  if (grid.data == nullptr || grid.rows <= 0 || grid.cols <= 0)
    throw std::invalid_argument("cost grid is empty (" + describeGrid(grid) + "); give a rows x cols float32 grid");
  const long long padded = (grid.rows + 2LL) * (grid.cols + 2LL);
  if (padded >= std::numeric_limits<std::int32_t>::max())
    throw std::invalid_argument("cost grid of " + describeGrid(grid) +
                                " is too large (at most (rows + 2) x (cols + 2) < 2^31 cells)");
  const auto [min_cost, max_cost] = detail::copyGrid(grid, nodes);
  if (min_cost < 0.0f)
  {
    std::size_t i = 0;
    while (!(grid.data[i] < 0.0f && std::isfinite(grid.data[i])))
      ++i;
    throwNegativeCost(Cell{ static_cast<int>(i / grid.cols), static_cast<int>(i % grid.cols) }, grid.data[i]);
  }
  return max_cost;
}

// The endpoint itself when it is traversable, else (with snapping on) the nearest traversable cell.
Cell resolveEndpoint(const CostGrid& grid, Cell c, const char* name, const AStarParams& params)
{
  if (!grid.contains(c))
    throw std::invalid_argument(std::string(name) + " cell " + describeCell(c) + " is outside the grid of " +
                                describeGrid(grid));
  const float value = grid.at(c);
  if (traversable(value))
    return c;
  std::ostringstream s;
  s << name << " cell " << describeCell(c) << " is not traversable (cost = " << value << ")";
  if (!params.snap_to_traversable)
  {
    s << "; choose a traversable cell or enable snapping to the nearest traversable cell";
    throw std::invalid_argument(s.str());
  }
  const std::optional<Cell> snapped = nearestTraversable(grid, c, params.snap_radius_cells);
  if (!snapped)
  {
    s << " and no traversable cell lies within snap_radius_cells = " << params.snap_radius_cells;
    throw std::invalid_argument(s.str());
  }
  return *snapped;
}

// threads = 2, or 0 (auto) on a grid of at least bidirectional_min_cells cells.
bool useBidirectional(const CostGrid& grid, const AStarParams& params)
{
  if (grid.data == nullptr || grid.rows <= 0 || grid.cols <= 0 ||
      (grid.rows + 2LL) * (grid.cols + 2LL) >= std::numeric_limits<std::int32_t>::max())
    return false;  // the unidirectional path reports the error
  if (params.threads == 0)
    return static_cast<long long>(grid.rows) * grid.cols >= params.bidirectional_min_cells;
  return params.threads == 2;
}

// The terms of a search on `grid` with the step cost of `params`, heuristic towards padded (goal_row, goal_col).
SearchTerms searchTerms(const CostGrid& grid, const AStarParams& params, int goal_row, int goal_col)
{
  const int width = grid.cols + 2;
  const double res = params.resolution_m;
  return SearchTerms{ width, 1.0 / width, res, res * kSqrt2, 0.5 * params.cost_weight, goal_row, goal_col };
}

// Bucket queue key window: no step raises f by more than sqrt(2) * res * (2 + k * max cost) (bucket_queue.h).
double keyWindow(const SearchTerms& terms, const AStarParams& params, float max_cost)
{
  return terms.diag * (2.0 + params.cost_weight * max_cost);
}

// The traversable goals of planToAny as (padded index, exit cost), sorted by index (one per cell, its
// smallest exit cost), and their bounding box in padded rows/columns for the heuristic.
struct ExitTargets
{
  std::vector<std::pair<std::int32_t, double>> cells;
  int row_min = std::numeric_limits<int>::max(), row_max = -1;
  int col_min = std::numeric_limits<int>::max(), col_max = -1;
  double exit_min = kInf;  // smallest exit cost, metres-equivalent
};

ExitTargets exitTargets(const CostGrid& grid, const std::vector<ExitGoal>& goals, int width)
{
  ExitTargets t;
  t.cells.reserve(goals.size());
  for (const ExitGoal& goal : goals)
  {
    if (!grid.contains(goal.cell))
      throw std::invalid_argument("goal cell " + describeCell(goal.cell) + " is outside the grid of " +
                                  describeGrid(grid));
    if (!(goal.exit_cost >= 0.0) || !std::isfinite(goal.exit_cost))
      throw std::invalid_argument("goal cell " + describeCell(goal.cell) + " has exit cost " +
                                  std::to_string(goal.exit_cost) + "; exit costs must be finite and >= 0");
    if (!traversable(grid.at(goal.cell)))
      continue;
    const int r = goal.cell.row + 1, c = goal.cell.col + 1;
    t.cells.emplace_back(r * width + c, goal.exit_cost);
    t.row_min = std::min(t.row_min, r);
    t.row_max = std::max(t.row_max, r);
    t.col_min = std::min(t.col_min, c);
    t.col_max = std::max(t.col_max, c);
    t.exit_min = std::min(t.exit_min, goal.exit_cost);
  }
  std::sort(t.cells.begin(), t.cells.end());
  t.cells.erase(
      std::unique(t.cells.begin(), t.cells.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
      t.cells.end());
  return t;
}
}  // namespace

// The buffers are kept between calls (no allocation once grown): the records and queue of the
// unidirectional search, which the bidirectional search uses for its forward side, and the backward ones.
struct AStar::Search
{
  std::vector<Node> nodes;
  BucketQueue open;
  detail::BidirectionalAStar bidirectional;

  AStarResult unidirectional(const AStarParams& params, const CostGrid& grid, Cell start, Cell goal);
  AStarResult toAny(const AStarParams& params, const CostGrid& grid, Cell start, const std::vector<ExitGoal>& goals);
};

std::optional<Cell> nearestTraversable(const CostGrid& grid, Cell from, int radius_cells)
{
  if (grid.contains(from) && traversable(grid.at(from)))
    return from;
  std::optional<Cell> best;
  long long best_d2 = std::numeric_limits<long long>::max();
  auto consider = [&](int r, int c) {
    if (r < 0 || r >= grid.rows || c < 0 || c >= grid.cols)
      return;
    const Cell cell{ r, c };
    if (!traversable(grid.at(cell)))
      return;
    const long long dr = r - from.row, dc = c - from.col;
    const long long d2 = dr * dr + dc * dc;
    if (d2 < best_d2)
    {
      best_d2 = d2;
      best = cell;
    }
  };
  for (int ring = 1; ring <= radius_cells; ++ring)
  {
    for (int dc = -ring; dc <= ring; ++dc)
    {
      consider(from.row - ring, from.col + dc);
      consider(from.row + ring, from.col + dc);
    }
    for (int dr = -ring + 1; dr <= ring - 1; ++dr)
    {
      consider(from.row + dr, from.col - ring);
      consider(from.row + dr, from.col + ring);
    }
    // Every cell of the next ring is at least ring+1 cells away (Euclidean).
    if (best && best_d2 <= static_cast<long long>(ring + 1) * (ring + 1))
      break;
  }
  return best;
}

AStar::AStar(const AStarParams& params) : search_(std::make_unique<Search>())
{
  setParams(params);
}
AStar::~AStar() = default;
AStar::AStar(AStar&&) noexcept = default;
AStar& AStar::operator=(AStar&&) noexcept = default;

void AStar::setParams(const AStarParams& params)
{
  if (!(params.resolution_m > 0.0) || !std::isfinite(params.resolution_m))
    throw std::invalid_argument("resolution_m must be a finite number > 0 (metres per cell), got " +
                                std::to_string(params.resolution_m));
  if (!(params.cost_weight >= 0.0) || !std::isfinite(params.cost_weight))
    throw std::invalid_argument("cost_weight must be a finite number >= 0, got " + std::to_string(params.cost_weight));
  if (params.snap_radius_cells < 0)
    throw std::invalid_argument("snap_radius_cells must be >= 0, got " + std::to_string(params.snap_radius_cells));
  if (params.threads < 0 || params.threads > 2)
    throw std::invalid_argument("threads must be 0 (auto), 1 (unidirectional) or 2 (bidirectional), got " +
                                std::to_string(params.threads));
  if (params.bidirectional_min_cells < 0)
    throw std::invalid_argument("bidirectional_min_cells must be >= 0 (cells), got " +
                                std::to_string(params.bidirectional_min_cells));
  params_ = params;
}

AStarResult AStar::plan(const CostGrid& grid, Cell start, Cell goal)
{
  // Which search runs: with threads = 2, or threads = 0 (the default) on a grid of at least
  // bidirectional_min_cells cells (default 250 000 = 500^2), the parallel bidirectional A*
  // (bidirectional_astar.cpp: one thread from each end, the same optimal cost, about a third fewer
  // expansions), because from that size on the second core saves more than starting it costs (figures:
  // README_node.md). Otherwise the unidirectional A* of the paper (Search::unidirectional below).
  if (!useBidirectional(grid, params_))
    return search_->unidirectional(params_, grid, start, goal);
  AStarResult result;
  const auto load_forward = [&] {
    const float max_cost = loadGrid(grid, search_->nodes);
    result.start = resolveEndpoint(grid, start, "start", params_);
    result.goal = resolveEndpoint(grid, goal, "goal", params_);
    return max_cost;
  };
  search_->bidirectional.plan(grid, params_.resolution_m, params_.cost_weight, search_->nodes, search_->open,
                              load_forward, result);
  return result;
}

AStarResult AStar::planToAny(const CostGrid& grid, Cell start, const std::vector<ExitGoal>& goals)
{
  return search_->toAny(params_, grid, start, goals);
}

AStarResult AStar::Search::unidirectional(const AStarParams& params, const CostGrid& grid, Cell start, Cell goal)
{
  const float max_cost = loadGrid(grid, nodes);
  AStarResult result;
  result.start = resolveEndpoint(grid, start, "start", params);
  result.goal = resolveEndpoint(grid, goal, "goal", params);
  result.total_cost = kInf;

  const SearchTerms terms = searchTerms(grid, params, result.goal.row + 1, result.goal.col + 1);
  const std::int32_t goal_node = terms.indexOf(result.goal);
  const std::int32_t start_node = terms.indexOf(result.start);
  Node* const records = nodes.data();
  records[start_node].g = 0.0;
  const double h0 = terms.heuristic(result.start.row + 1, result.start.col + 1);
  open.reset(keyWindow(terms, params, max_cost), h0);
  open.push(h0, start_node);

  // A*: take the open cell of least f = g + h; with a consistent h its g is final (closed, never reopened).
  while (!open.empty())
  {
    const std::int32_t index = open.pop().index;
    Node& here = records[index];
    const double g_here = here.g;
    if (g_here == -kInf)
      continue;      // stale entry: an earlier, better entry closed the cell (lazy deletion)
    here.g = -kInf;  // closed; its g is never needed again except at the goal (g_here below)
    if (index == goal_node)
    {
      result.found = true;
      result.total_cost = g_here;
      detail::appendTrace(records, goal_node, terms.width, result.path);
      std::reverse(result.path.begin(), result.path.end());
      return result;
    }
    ++result.expansions;
    const int r = terms.rowOf(index), c = index - r * terms.width;
    detail::relaxNeighbours(here, g_here, terms, [&](Node& next, int k, double ng) {
      next.g = ng;
      next.parent = static_cast<std::uint8_t>(k);
      open.push(ng + terms.heuristic(r + kDr[k], c + kDc[k]), static_cast<std::int32_t>(&next - records));
    });
  }
  std::ostringstream s;
  s << "goal " << describeCell(result.goal) << " is unreachable from start " << describeCell(result.start)
    << ": the search exhausted all " << result.expansions << " traversable cells connected to the start";
  result.reason = s.str();
  return result;
}

AStarResult AStar::Search::toAny(const AStarParams& params, const CostGrid& grid, Cell start,
                                 const std::vector<ExitGoal>& goals)
{
  const float max_cost = loadGrid(grid, nodes);
  AStarResult result;
  result.start = resolveEndpoint(grid, start, "start", params);
  result.total_cost = kInf;
  const int width = grid.cols + 2;
  const ExitTargets targets = exitTargets(grid, goals, width);
  if (targets.cells.empty())
  {
    result.reason = "none of the " + std::to_string(goals.size()) + " goals is traversable";
    return result;
  }

  const SearchTerms terms = searchTerms(grid, params, 0, 0);
  const double res = terms.res;
  // Octile distance to the goals' box + the smallest exit cost: a minimum of consistent heuristics.
  const auto heuristic = [&](int r, int c) {
    const int dr = std::max({ 0, targets.row_min - r, r - targets.row_max });
    const int dc = std::max({ 0, targets.col_min - c, c - targets.col_max });
    return res * std::max(dr, dc) + terms.diag_minus_res * std::min(dr, dc) + targets.exit_min;
  };
  const std::int32_t start_node = terms.indexOf(result.start);
  Node* const records = nodes.data();
  records[start_node].g = 0.0;
  const double h0 = heuristic(result.start.row + 1, result.start.col + 1);
  open.reset(keyWindow(terms, params, max_cost), h0);  // same key window as plan()
  open.push(h0, start_node);

  double best = kInf;
  std::int32_t best_node = -1;
  while (!open.empty())
  {
    const QueueEntry top = open.pop();
    if (top.f >= best)
      break;  // keys are lower bounds of every total still reachable: none beats the best
    Node& here = records[top.index];
    const double g_here = here.g;
    if (g_here == -kInf)
      continue;  // stale entry (lazy deletion)
    here.g = -kInf;
    const auto it = std::lower_bound(targets.cells.begin(), targets.cells.end(), std::make_pair(top.index, -kInf));
    if (it != targets.cells.end() && it->first == top.index && g_here + it->second < best)
    {
      best = g_here + it->second;  // a goal is still expanded: a path may pass it to a cheaper exit
      best_node = top.index;
    }
    ++result.expansions;
    const int r = terms.rowOf(top.index), c = top.index - r * width;
    detail::relaxNeighbours(here, g_here, terms, [&](Node& next, int k, double ng) {
      next.g = ng;
      next.parent = static_cast<std::uint8_t>(k);
      open.push(ng + heuristic(r + kDr[k], c + kDc[k]), static_cast<std::int32_t>(&next - records));
    });
  }
  if (best_node < 0)
  {
    std::ostringstream s;
    s << "none of the " << targets.cells.size() << " traversable goals is reachable from start "
      << describeCell(result.start) << ": the search exhausted all " << result.expansions
      << " traversable cells connected to the start";
    result.reason = s.str();
    return result;
  }
  result.found = true;
  result.total_cost = best;
  result.goal = terms.cellOf(best_node);
  detail::appendTrace(records, best_node, width, result.path);
  std::reverse(result.path.begin(), result.path.end());
  return result;
}

}  // namespace dem_global_planner
