// The sums of a least-squares plane fit (n, x, y, z, xx, xy, yy, xz, yz, zz) over square windows of a
// height grid, one row of windows at a time: the traversability's plane and depression windows. Internal
// to the core (public only because Traversability holds them).
//
// For the current row r it keeps, per column, the sums over the rows [r - radius, r + radius] (clipped
// to the grid), and their running totals along the row, so one window's sums are two lookups. Moving to
// the next row adds a row and drops one. Every kRestartRows rows the column sums are recomputed from
// scratch, so a row's sums are the same bits whichever row a caller started from (a band of rows on any
// number of threads) and rounding cannot build up. Everything stays in a few rows' worth of memory,
// where summed-area tables of the grid took 7 MB to write and read back per compute.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace terrain_local_planner
{
/// The sums of the plane fit, in this order.
enum PlaneSum
{
  kN,
  kX,
  kY,
  kZ,
  kXX,
  kXY,
  kYY,
  kXZ,
  kYZ,
  kZZ,
  kPlaneSums
};

class WindowSums
{
public:
  static constexpr int kRestartRows = 32;

  /// heights: n x n, row-major, NaN = no cell (not copied; must outlive the use). A cell's x is its
  /// column, y its row (cells), z its height minus z_ref (metres; a nearby reference keeps z^2 small).
  void reset(const float* heights, int n, int radius, float z_ref)
  {
    heights_ = heights;
    n_ = n;
    radius_ = radius;
    z_ref_ = z_ref;
    row_ = -1;
    column_.resize(static_cast<std::size_t>(n) * kColumnSums);  // zeroed by the first moveTo's restart
    total_.assign(static_cast<std::size_t>(n + 1) * kPlaneSums, 0.0);
  }

  /// Makes `row` (0 .. n - 1) the current row of windows.
  void moveTo(int row)
  {
    if (row_ < 0 || row < row_ || row / kRestartRows != row_ / kRestartRows)
      restart(row - row % kRestartRows);
    while (row_ < row)
      advance();
    runningTotals();
  }

  /// Sums over the window of half side `radius` centred on (current row, col), columns clipped to the
  /// grid, into s[kPlaneSums].
  void window(int col, double* s) const
  {
    const double* hi = total_.data() + static_cast<std::size_t>(std::min(n_, col + radius_ + 1)) * kPlaneSums;
    const double* lo = total_.data() + static_cast<std::size_t>(std::max(0, col - radius_)) * kPlaneSums;
    for (int k = 0; k < kPlaneSums; ++k)
      s[k] = hi[k] - lo[k];
  }

private:
  void restart(int row)
  {
    std::fill(column_.begin(), column_.end(), 0.0);
    row_ = row;
    for (int r = std::max(0, row - radius_); r <= std::min(n_ - 1, row + radius_); ++r)
      addRow(r, 1.0);
  }

  void advance()
  {
    if (row_ - radius_ >= 0)
      addRow(row_ - radius_, -1.0);
    if (row_ + radius_ + 1 < n_)
      addRow(row_ + radius_ + 1, 1.0);
    ++row_;
  }

  // Within a column x is the column's index, so the column sums need only the six sums without x.
  enum ColumnSum
  {
    kColN,
    kColY,
    kColYY,
    kColZ,
    kColYZ,
    kColZZ,
    kColumnSums
  };

  double* column(ColumnSum k) { return column_.data() + static_cast<std::size_t>(k) * n_; }

  // Adds (sign 1) or removes (sign -1) the cells of one grid row to the column sums.
  void addRow(int row, double sign)
  {
    addCells(heights_ + static_cast<std::size_t>(row) * n_, n_, row, z_ref_, sign, column(kColN), column(kColY),
             column(kColYY), column(kColZ), column(kColYZ), column(kColZZ));
  }

  // Branch-free, and restrict-qualified parameters (which GCC honours, unlike restrict locals): the loop
  // vectorises.
  static void addCells(const float* __restrict h, int cols, int row, float z_ref, double sign, double* __restrict n,
                       double* __restrict sy, double* __restrict syy, double* __restrict sz, double* __restrict syz,
                       double* __restrict szz)
  {
    const double y = row;
    for (int c = 0; c < cols; ++c)
    {
      const float v = h[c];
      const bool in = v == v;
      const double d = static_cast<double>(v - z_ref);
      const double one = in ? sign : 0.0, z = in ? sign * d : 0.0, zz = in ? z * d : 0.0;
      n[c] += one;
      sy[c] += one * y;
      syy[c] += one * (y * y);
      sz[c] += z;
      syz[c] += z * y;
      szz[c] += zz;
    }
  }

  void runningTotals()
  {
    const double *n = column(kColN), *sy = column(kColY), *syy = column(kColYY);
    const double *sz = column(kColZ), *syz = column(kColYZ), *szz = column(kColZZ);
    double t[kPlaneSums] = {};
    for (int c = 0; c < n_; ++c)
    {
      const double x = c;
      t[kN] += n[c];
      t[kX] += x * n[c];
      t[kY] += sy[c];
      t[kZ] += sz[c];
      t[kXX] += (x * x) * n[c];
      t[kXY] += x * sy[c];
      t[kYY] += syy[c];
      t[kXZ] += x * sz[c];
      t[kYZ] += syz[c];
      t[kZZ] += szz[c];
      std::copy(t, t + kPlaneSums, total_.data() + static_cast<std::size_t>(c + 1) * kPlaneSums);
    }
  }

  const float* heights_ = nullptr;
  int n_ = 0, radius_ = 0;
  float z_ref_ = 0.0f;
  int row_ = -1;                // current row; -1 before the first moveTo
  std::vector<double> column_;  // kColumnSums x n: per column, the sums over the window's rows
  std::vector<double> total_;   // (n + 1) x kPlaneSums: total_[c] = the plane sums of columns [0, c)
};

}  // namespace terrain_local_planner
