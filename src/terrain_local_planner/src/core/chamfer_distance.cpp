#include "chamfer_distance.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>

namespace terrain_local_planner
{
namespace
{
constexpr float kDiag = 1.41421356f;

// row = min(row, its three neighbours in `prev`, the row the pass came from). No cell depends on another of
// the same row here and the rows are distinct (restrict, which GCC honours on parameters), so the loop
// vectorises; min(a, b) + k equals min(a + k, b + k) exactly (rounding is monotone), so the result is bit
// for bit that of the cell-by-cell scan. n >= 2 (a grid of one row has no row before).
void fromRow(float* __restrict row, const float* __restrict prev, int n)
{
  row[0] = std::min(row[0], std::min(prev[0] + 1.0f, prev[1] + kDiag));
  for (int c = 1; c + 1 < n; ++c)
    row[c] = std::min(row[c], std::min(prev[c] + 1.0f, std::min(prev[c - 1], prev[c + 1]) + kDiag));
  row[n - 1] = std::min(row[n - 1], std::min(prev[n - 1] + 1.0f, prev[n - 2] + kDiag));
}
}  // namespace

void chamferDistance(std::vector<float>& d, int n)
{
  if (n < 0 || d.size() != static_cast<std::size_t>(n) * n)
    throw std::invalid_argument("chamferDistance: the grid must hold n * n cells");
  const auto row = [&](int r) { return d.data() + static_cast<std::size_t>(r) * n; };
  for (int r = 0; r < n; ++r)  // forward: from the previous row and the cell before
  {
    float* v = row(r);
    if (r > 0)
      fromRow(v, row(r - 1), n);
    for (int c = 1; c < n; ++c)
      v[c] = std::min(v[c], v[c - 1] + 1.0f);
  }
  for (int r = n - 1; r >= 0; --r)  // backward: from the next row and the cell after
  {
    float* v = row(r);
    if (r + 1 < n)
      fromRow(v, row(r + 1), n);
    for (int c = n - 2; c >= 0; --c)
      v[c] = std::min(v[c], v[c + 1] + 1.0f);
  }
}
}  // namespace terrain_local_planner
