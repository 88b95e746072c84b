// The record grid both A* searches run on, and the neighbour step they share (internal to the core).
//
// Search state of one cell, laid out on the grid padded by one impassable cell on every side (width
// cols + 2), so neighbour indices never leave the array and no bound check is needed. The cell's cost is
// copied in at plan start, so a neighbour test reads one 16-byte record (a quarter cache line).
// g doubles as the state: +inf = not reached yet, -inf = closed, impassable or padding. Then a single
// comparison `new_g < g` rejects closed, impassable and not-improved neighbours alike.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "dem_global_planner/astar.h"

namespace dem_global_planner::detail
{
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Neighbour directions: 4 straight then 4 diagonal.
constexpr int kDr[8] = { -1, 1, 0, 0, -1, -1, 1, 1 };
constexpr int kDc[8] = { 0, 0, -1, 1, -1, 1, -1, 1 };
constexpr std::uint8_t kNoParent = 255;  // parent of a search's source cell

struct Node
{
  double g;             // best known cost from the source, metres (+inf unseen, -inf closed/impassable)
  float cost;           // C of the cell (0 for impassable and padding cells: their g = -inf rejects them)
  std::uint8_t parent;  // neighbour direction 0..7 the cell was reached by (kNoParent = source)
  std::uint8_t closed;  // bidirectional search only: 1 = expanded (g stays exact for the other side)
};

/// Copies the grid into records padded by one wall cell per side (grows `nodes`, on huge pages; never
/// shrinks it): impassable cells and the padding get g = -inf, the others +inf. Returns the cost range of
/// the finite cells (min <= 0 <= max): min < 0 means the grid holds a negative cost.
std::pair<float, float> copyGrid(const CostGrid& grid, std::vector<Node>& nodes);

/// Constant terms of one search. Rows and columns are those of the padded grid (grid cell (r, c) is
/// padded (r + 1, c + 1)).
struct SearchTerms
{
  int width;               // padded row length, cells
  double inv_width;        // 1 / width
  double res;              // straight step length, metres
  double diag;             // diagonal step length, metres
  double half_k;           // k / 2 of the step cost, dimensionless
  int goal_row, goal_col;  // padded goal cell of heuristic() (unused by the searches with their own)
  double diag_minus_res = diag - res;
  double slope_straight = half_k * res, slope_diag = half_k * diag;  // d(step cost) / d(C_b), metres

  double octile(int r, int c, int r0, int c0) const  // octile distance between two cells, metres
  {
    const int dr = std::abs(r - r0), dc = std::abs(c - c0);
    return res * std::max(dr, dc) + diag_minus_res * std::min(dr, dc);
  }
  double heuristic(int r, int c) const { return octile(r, c, goal_row, goal_col); }  // to the goal, metres
  // Row of a padded index without a division: (index + 0.5) / width is at least 0.5 / width away from
  // an integer, far more than the rounding error of the product for any grid below 2^31 cells.
  int rowOf(std::int32_t index) const { return static_cast<int>((index + 0.5) * inv_width); }
  Cell cellOf(std::int32_t index) const { return Cell{ index / width - 1, index % width - 1 }; }
  std::int32_t indexOf(Cell c) const { return (c.row + 1) * width + c.col + 1; }
};

/// Calls relax(next, direction, new_g) for each neighbour of `here` that the step from `here` (whose cost
/// from the source is g_here) improves. Shared by every search, so all use one step cost.
template <class Relax>
[[gnu::always_inline]] inline void relaxNeighbours(Node& here, double g_here, const SearchTerms& t, Relax&& relax)
{
  // Step cost (docs/algorithms.md) length * (1 + k * (C_a + C_b) / 2) = base + length * k/2 * C_b, where
  // base = length * (1 + k/2 * C_a) is the same for the 4 straight and for the 4 diagonal neighbours.
  const double base_straight = g_here + t.res * (1.0 + t.half_k * here.cost);
  const double base_diag = g_here + t.diag * (1.0 + t.half_k * here.cost);
  // The neighbours in kDr/kDc order, as constant displacements off three row pointers (no index
  // arithmetic per neighbour).
  Node* const up = &here - t.width;
  Node* const down = &here + t.width;
  Node* const neighbour[8] = { up, down, &here - 1, &here + 1, up - 1, up + 1, down - 1, down + 1 };
#pragma GCC unroll 8
  for (int k = 0; k < 8; ++k)
  {
    Node& next = *neighbour[k];
    const double ng = k < 4 ? base_straight + t.slope_straight * next.cost : base_diag + t.slope_diag * next.cost;
    if (ng < next.g)  // not closed, impassable, padding (g = -inf) nor without improvement
      relax(next, k, ng);
  }
}

/// Appends the cells from padded index `last` back along the parents to the search's source (inclusive).
void appendTrace(const Node* nodes, std::int32_t last, int width, std::vector<Cell>& out);

/// "(row R, col C)" and "R rows x C cols", for error messages and no-path reasons.
std::string describeCell(Cell c);
std::string describeGrid(const CostGrid& g);

}  // namespace dem_global_planner::detail
