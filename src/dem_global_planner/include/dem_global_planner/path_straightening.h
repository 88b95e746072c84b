// Path straightening: an any-angle post-pass over the 8-connected A* path (ROS-free core).
//
// The 8-connected A* (astar.h) returns an optimal path over the grid graph; over open ground it is a
// staircase of 0/45 degree steps. This pass replaces runs of it by straight segments between two of its
// cells (cell centre to cell centre), greedily from the start:
//   from the anchor vertex a (the start first), try the path's later cells j = a+2, a+3, ... in order;
//   segment a -> j is *admissible* when it never enters nor touches (at an edge or a corner) a cell that
//   is not traversable or lies outside the grid, and its exact cost is <= the cost of the sub-path a..j it
//   replaces. The scan stops at the first j whose segment is blocked, after `patience_cells` cells in a
//   row that are not admissible, or at max_segment_cells; the farthest admissible j becomes the next
//   vertex (a + 1, the next path cell, when none is). Then a = j, until the goal.
// Greedy, not optimal over the path's vertices: an optimal choice (a shortest-path search over all
// vertex pairs) costs O(n^2) segment traversals for an n-cell path, the greedy pass O(n * L) for segments
// of L cells, and on the measured routes (README.md) it keeps the cost at or below the 8-connected optimum,
// which it is guaranteed to do by construction.
//
// Cost of a segment: the same cost model as the A* step, integrated exactly over the cells the segment
// crosses:  sum over cells  length_in_cell_m * (1 + k * C_cell).
// An A* step between two neighbours (straight or diagonal, centre to centre) lies half in each cell, so
// this integral is exactly its step cost step_length_m * (1 + k * (C_a + C_b) / 2): the segment and the
// sub-path it replaces are priced by one rule, and every accepted replacement lowers (or keeps) the total.
// The crossed cells come from an exact traversal (Amanatides-Woo) done in integer arithmetic: the segment
// joins two cell centres, so which grid line it crosses first, and whether it passes exactly through a
// grid corner, is decided exactly. At a corner the two cells that the segment only touches are checked as
// well (a vehicle of any width cannot pass between two diagonal obstacles): a straightened segment never
// squeezes between two diagonally adjacent blocked cells. The A* itself allows that diagonal step; such a
// step of the input path is kept as it is, never produced by straightening.
#pragma once

#include <cstddef>
#include <vector>

#include "dem_global_planner/astar.h"

namespace dem_global_planner
{
/// Parameters of straightenPath (validated there: std::invalid_argument names the first one out of range).
struct PathStraighteningParams
{
  double resolution_m = 1.0;  ///< side of one cell, metres (> 0); the A*'s AStarParams::resolution_m
  double cost_weight = 1.0;   ///< k in the cost length * (1 + k * C), dimensionless (>= 0); the A*'s cost_weight
  int patience_cells = 32;    ///< path cells in a row that are not admissible (costlier than the sub-path they
                              ///< replace) before the scan from an anchor stops, cells (>= 0). A blocked segment
                              ///< stops it at once. Larger finds longer segments across uneven cost, slower.
  int max_segment_cells = 0;  ///< most path cells one segment may replace, cells (>= 0; 0 = no limit)
};

/// One cell a segment meets: the length of the segment inside it (0 for a cell it only touches at a corner).
struct SegmentCell
{
  Cell cell;
  double length_m = 0.0;  ///< metres of the segment inside the cell
};

/// The cells the segment from the centre of `a` to the centre of `b` crosses, in order from a to b, with
/// the length inside each (they add up to the segment's length), and the cells it only touches at a grid
/// corner (length 0, listed at the corner). Cells may lie outside any grid (no grid is read).
std::vector<SegmentCell> traverseSegment(Cell a, Cell b, double resolution_m);

/// Exact cost of one straight segment between two cell centres.
struct SegmentCost
{
  bool passable = false;  ///< every cell crossed or touched is inside the grid and traversable (finite cost)
  double cost = 0.0;      ///< sum of length_in_cell_m * (1 + k * C_cell), metres-equivalent; +inf when not passable
  double length_m = 0.0;  ///< Euclidean length, metres
};

/// The cost of the segment a -> b on `grid` (see the top of this file). Throws std::invalid_argument for
/// resolution_m <= 0 or cost_weight < 0 (non-finite included).
SegmentCost segmentCost(const CostGrid& grid, Cell a, Cell b, double resolution_m, double cost_weight);

/// Result of straightenPath.
struct StraightenedPath
{
  std::vector<Cell> vertices;  ///< the kept cells of the input path, start..goal inclusive; consecutive ones are
                               ///< joined by straight segments
  double total_cost = 0.0;     ///< sum of the segments' costs, metres-equivalent (<= grid_cost * (1 + 1e-12):
                               ///< equal-cost runs are merged despite rounding)
  double grid_cost = 0.0;      ///< cost of the input path, step by step (the A*'s total_cost), metres-equivalent
  double length_m = 0.0;       ///< sum of the segments' lengths, metres
  double grid_length_m = 0.0;  ///< length of the input path, metres
};

/// Straightens an 8-connected path (consecutive cells are neighbours, as AStarResult::path): see the top of
/// this file. An empty path gives an empty result, a path of 1 or 2 cells itself. Throws
/// std::invalid_argument for bad params, for a path whose consecutive cells are not 8-neighbours, or that
/// leaves the grid or visits a cell that is not traversable (which no A* path does).
StraightenedPath straightenPath(const CostGrid& grid, const std::vector<Cell>& path,
                                const PathStraighteningParams& params = PathStraighteningParams());

}  // namespace dem_global_planner
