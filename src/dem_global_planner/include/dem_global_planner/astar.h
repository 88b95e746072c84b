// 8-connected grid A* over a cost map (ROS-free core): the path search of the paper's section III.A.3.
//
// Step cost from cell a to its neighbour b (docs/algorithms.md; C is the cost of the paper's eq. 2):
//   step_length_m * (1 + k * (C_a + C_b) / 2),  step_length_m = resolution_m or resolution_m * sqrt(2)
// Heuristic: octile distance in metres, admissible and consistent because every step costs at least its
// length (k >= 0, C >= 0). Non-finite cells (NaN, +-inf) are impassable.
//
// AStarParams::threads chooses the search of plan(): 1 = the unidirectional A*; 2 = an exactly optimal
// parallel bidirectional A* on two threads (one from the start, one from the goal); 0 (default) = 2 on
// grids of at least bidirectional_min_cells cells, else 1, because below that size starting the second
// thread costs about what the second core saves (measurements: README_node.md). Both return the same
// optimal total cost; the path may differ among equal-cost paths.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace dem_global_planner
{
/// A grid cell in raster order: row 0 is the first row of the array (north for a north-up raster).
struct Cell
{
  int row = 0;
  int col = 0;
  bool operator==(const Cell& o) const { return row == o.row && col == o.col; }
  bool operator!=(const Cell& o) const { return !(*this == o); }
};

/// A read-only view of a row-major float32 cost grid (not owned, not copied).
struct CostGrid
{
  const float* data = nullptr;  ///< rows * cols values, row-major; non-finite = impassable
  int rows = 0;                 ///< number of rows (cells)
  int cols = 0;                 ///< number of columns (cells)

  bool contains(Cell c) const { return c.row >= 0 && c.row < rows && c.col >= 0 && c.col < cols; }
  float at(Cell c) const { return data[static_cast<std::size_t>(c.row) * cols + c.col]; }
};

/// Parameters of AStar (validated by AStar::setParams; the binding's keyword defaults are these).
struct AStarParams
{
  double resolution_m = 1.0;                   ///< side length of one cell, metres (> 0)
  double cost_weight = 1.0;                    ///< k in the step cost, dimensionless (>= 0); 0 = shortest path
  bool snap_to_traversable = false;            ///< move an impassable start/goal to the nearest traversable cell
  int snap_radius_cells = 50;                  ///< largest snapping distance, cells (Chebyshev ring radius, >= 0)
  int threads = 0;                             ///< 1 = unidirectional, 2 = parallel bidirectional, 0 = auto (see above)
  long long bidirectional_min_cells = 250000;  ///< grid size (rows * cols, cells, >= 0) from which auto uses 2
};

struct AStarResult
{
  bool found = false;          ///< true when a path from start to goal exists
  std::vector<Cell> path;      ///< cells from start to goal inclusive; empty when !found
  double total_cost = 0.0;     ///< sum of step costs, metres-equivalent; +inf when !found
  std::size_t expansions = 0;  ///< number of cells taken off the open list and expanded
  std::string reason;          ///< why no path was found ("" when found)
  Cell start;                  ///< start actually used (after snapping)
  Cell goal;                   ///< goal actually used (after snapping)
};

/// One goal of AStar::planToAny: a cell and the cost of finishing from it (e.g. the rest of a global path).
struct ExitGoal
{
  Cell cell;               ///< goal cell (inside the grid)
  double exit_cost = 0.0;  ///< cost added when the path ends here, metres-equivalent (finite, >= 0)
};

/// Nearest traversable (finite) cell to `from` by Euclidean distance within a Chebyshev radius of
/// `radius_cells`; `from` itself when it is traversable; nullopt when there is none within the radius.
std::optional<Cell> nearestTraversable(const CostGrid& grid, Cell from, int radius_cells);

/// A* planner that keeps its search buffers between calls (one object per thread). Movable, not copyable;
/// a moved-from planner may only be assigned to or destroyed.
class AStar
{
public:
  explicit AStar(const AStarParams& params = AStarParams());
  ~AStar();
  AStar(AStar&&) noexcept;
  AStar& operator=(AStar&&) noexcept;

  /// Plans from start to goal with the search params().threads chooses (see the top of this file).
  /// Throws std::invalid_argument when the grid is empty or holds a negative finite cost (checked in one
  /// pass over the grid), or when start/goal are out of bounds, or impassable and snapping is off (or
  /// finds nothing). An unreachable goal is a result with found == false and a reason. The grid is read
  /// in place, never copied.
  AStarResult plan(const CostGrid& grid, Cell start, Cell goal);

  /// Plans from start to the goal that minimises (path cost + its exit_cost): one unidirectional search
  /// (whatever params.threads says) with the heuristic octile distance to the goals' bounding box plus
  /// the smallest exit cost (admissible and consistent), stopped when the smallest key reaches the best
  /// total found. result.goal is the chosen goal, result.total_cost includes its exit cost. Impassable
  /// goals are skipped (never snapped); none left is a result with found == false and a reason. Throws
  /// std::invalid_argument as plan() does, and for a goal outside the grid or a negative/non-finite exit cost.
  AStarResult planToAny(const CostGrid& grid, Cell start, const std::vector<ExitGoal>& goals);

  const AStarParams& params() const { return params_; }
  /// Throws std::invalid_argument naming the first parameter out of its range.
  void setParams(const AStarParams& params);

private:
  struct Search;  // the searches and the buffers they keep between calls (src/core/astar.cpp)
  AStarParams params_;
  std::unique_ptr<Search> search_;
};

}  // namespace dem_global_planner
