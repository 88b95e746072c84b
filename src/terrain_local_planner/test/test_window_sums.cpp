// WindowSums: the plane-fit sums of square windows against sums taken cell by cell, and the same bits
// whichever row a caller starts from.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "terrain_local_planner/window_sums.h"

namespace terrain_local_planner
{
namespace
{
// A grid of heights around 1200 m (a DEM's altitude: the reference must keep z^2 small), a third of the
// cells without a height.
std::vector<float> heightGrid(int n, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> height(1199.0f, 1201.0f), u(0.0f, 1.0f);
  std::vector<float> h(static_cast<std::size_t>(n) * n);
  for (float& v : h)
    v = u(rng) < 0.33f ? std::numeric_limits<float>::quiet_NaN() : height(rng);
  return h;
}

// The oracle: the window's sums, cell by cell.
void bruteForce(const std::vector<float>& h, int n, int row, int col, int radius, float z_ref, double* s)
{
  for (int k = 0; k < kPlaneSums; ++k)
    s[k] = 0.0;
  for (int r = std::max(0, row - radius); r <= std::min(n - 1, row + radius); ++r)
    for (int c = std::max(0, col - radius); c <= std::min(n - 1, col + radius); ++c)
    {
      const float v = h[static_cast<std::size_t>(r) * n + c];
      if (std::isnan(v))
        continue;
      const double x = c, y = r, z = v - z_ref;
      const double term[kPlaneSums] = { 1.0, x, y, z, x * x, x * y, y * y, x * z, y * z, z * z };
      for (int k = 0; k < kPlaneSums; ++k)
        s[k] += term[k];
    }
}

TEST(WindowSums, EveryWindowHoldsTheSumsOfItsCells)
{
  const int n = 70;
  const float z_ref = 1200.0f;
  const std::vector<float> h = heightGrid(n, 7);
  for (int radius : { 1, 4, 10 })
  {
    WindowSums sums;
    sums.reset(h.data(), n, radius, z_ref);
    for (int row = 0; row < n; ++row)  // crosses restarts (every kRestartRows rows)
    {
      sums.moveTo(row);
      for (int col = 0; col < n; ++col)
      {
        double got[kPlaneSums], want[kPlaneSums];
        sums.window(col, got);
        bruteForce(h, n, row, col, radius, z_ref, want);
        EXPECT_EQ(got[kN], want[kN]) << "radius " << radius << " at (" << row << ", " << col << ")";
        for (int k = 1; k < kPlaneSums; ++k)
          ASSERT_NEAR(got[k], want[k], 1e-9 * (1.0 + std::abs(want[k])))
              << "sum " << k << ", radius " << radius << " at (" << row << ", " << col << ")";
      }
    }
  }
}

TEST(WindowSums, ARowHasTheSameBitsWhicheverRowTheCallerStartedFrom)
{
  const int n = 80;
  const std::vector<float> h = heightGrid(n, 11);
  WindowSums from_top, from_band, jumping;
  for (WindowSums* s : { &from_top, &from_band, &jumping })
    s->reset(h.data(), n, 4, 1200.0f);
  std::vector<std::vector<double>> top(static_cast<std::size_t>(n));
  for (int row = 0; row < n; ++row)
  {
    from_top.moveTo(row);
    top[static_cast<std::size_t>(row)].resize(static_cast<std::size_t>(n) * kPlaneSums);
    for (int col = 0; col < n; ++col)
      from_top.window(col, top[static_cast<std::size_t>(row)].data() + static_cast<std::size_t>(col) * kPlaneSums);
  }
  const auto expectSame = [&](WindowSums& s, int row) {
    s.moveTo(row);
    for (int col = 0; col < n; ++col)
    {
      double got[kPlaneSums];
      s.window(col, got);
      for (int k = 0; k < kPlaneSums; ++k)
        ASSERT_EQ(got[k], top[static_cast<std::size_t>(row)][static_cast<std::size_t>(col) * kPlaneSums + k])
            << "sum " << k << " at (" << row << ", " << col << ")";
    }
  };
  for (int row = 45; row < n; ++row)  // a band starting off a restart row
    expectSame(from_band, row);
  for (int row : { 70, 3, 33, 34, 79, 0, 40 })  // backwards, forwards, across restarts
    expectSame(jumping, row);
}

}  // namespace
}  // namespace terrain_local_planner
