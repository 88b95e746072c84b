// PlaneMoments, SoaPoints and LowestValues (src/core/plane_moments.h) against plain scalar oracles.
#include "../src/core/plane_moments.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

using namespace lidar_local_corrector;

namespace
{

// n noisy points of the plane z = 0.1 x - 0.05 y + 2 around (40, -30) (far from the origin: the pivot
// keeps the float sums exact).
std::vector<Eigen::Vector3f> planePoints(int n, float noise, unsigned seed = 1)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::normal_distribution<float> e(0.0f, noise);
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < n; ++i)
  {
    const float x = 40.0f + u(rng), y = -30.0f + u(rng);
    out.emplace_back(x, y, 0.1f * x - 0.05f * y + 2.0f + e(rng));
  }
  return out;
}

SoaPoints toSoa(const std::vector<Eigen::Vector3f>& pts)
{
  SoaPoints soa;
  soa.resize(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k)
    soa.set(k, pts[k]);
  return soa;
}

}  // namespace

TEST(PlaneMoments, FitRecoversAnExactPlaneWithAnUpwardNormal)
{
  const std::vector<Eigen::Vector3f> pts = planePoints(500, 0.0f);
  PlaneMoments m(pts[0]);
  for (const auto& p : pts)
    m.add(p);
  GroundPlane plane;
  ASSERT_TRUE(m.fit(plane));
  const Eigen::Vector3f expected = Eigen::Vector3f(-0.1f, 0.05f, 1.0f).normalized();
  EXPECT_TRUE(plane.valid);
  EXPECT_GT(plane.normal.z(), 0.0f);
  EXPECT_NEAR((plane.normal - expected).norm(), 0.0f, 1e-5f);
  for (const auto& p : pts)
    EXPECT_NEAR(plane.height(p), 0.0f, 1e-4f);  // n.x + d = 0 on the plane (eq. 3)
}

TEST(PlaneMoments, AddBandCountsExactlyThePointsOfTheBandAsAScalarLoop)
{
  // Ranges that start and end inside a packet and cross several kBlock partial sums.
  const std::vector<Eigen::Vector3f> pts = planePoints(1237, 0.1f, 2);
  const SoaPoints soa = toSoa(pts);
  GroundPlane plane;
  plane.normal = Eigen::Vector3f(-0.1f, 0.05f, 1.0f).normalized();
  plane.offset = -2.0f * plane.normal.z();
  const std::vector<std::pair<int, int>> ranges = { { 0, 1237 }, { 3, 1001 }, { 257, 258 }, { 5, 5 } };
  for (const auto& range : ranges)
  {
    PlaneMoments band(pts[0]), scalar(pts[0]);
    band.addBand(soa, range.first, range.second, plane, -0.05f, 0.08f);
    for (int k = range.first; k < range.second; ++k)
    {
      const float h = plane.height(pts[static_cast<std::size_t>(k)]);
      if (h > -0.05f && h < 0.08f)
        scalar.add(pts[static_cast<std::size_t>(k)]);
    }
    ASSERT_EQ(band.n, scalar.n) << range.first << ".." << range.second;
    EXPECT_NEAR(band.sx, scalar.sx, 1e-3);
    EXPECT_NEAR(band.sz, scalar.sz, 1e-3);
    EXPECT_NEAR(band.xx, scalar.xx, 1e-2);
    EXPECT_NEAR(band.yz, scalar.yz, 1e-2);
    EXPECT_NEAR(band.zz, scalar.zz, 1e-2);
  }
}

TEST(PlaneMoments, DegeneratePointsGiveNoPlane)
{
  PlaneMoments two;
  two.add({ 0, 0, 0 });
  two.add({ 1, 0, 0 });
  GroundPlane plane;
  EXPECT_FALSE(two.fit(plane));
  EXPECT_FALSE(plane.valid);
  PlaneMoments line;
  for (int i = 0; i < 100; ++i)
    line.add({ 0.1f * i, 0.0f, -1.7f });
  EXPECT_FALSE(line.spansPlane());
  PlaneMoments flat;
  for (const auto& p : planePoints(100, 0.01f))
    flat.add(p);
  EXPECT_TRUE(flat.spansPlane());
}

TEST(SoaPoints, PadsWithZerosBeyondThePoints)
{
  SoaPoints soa;
  soa.resize(5);
  for (std::size_t k = 0; k < 5; ++k)
    soa.set(k, Eigen::Vector3f(1.0f + k, 2.0f, 3.0f));
  soa.resize(2);  // shrinking keeps the zeros after the last point
  ASSERT_EQ(soa.x.size(), 2u + kLanes - 1);
  for (std::size_t k = 2; k < soa.x.size(); ++k)
    EXPECT_EQ(soa.x[k], 0.0f);
  EXPECT_EQ(soa.point(1), Eigen::Vector3f(2.0f, 2.0f, 3.0f));
}

TEST(LowestValues, MeanIsTheMeanOfTheKSmallestOfTheStream)
{
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  LowestValues lowest;
  for (int k : { 1, 7, 250 })
  {
    for (int n : { 3, 250, 1000 })
    {
      std::vector<float> values(static_cast<std::size_t>(n));
      for (float& v : values)
        v = u(rng);
      lowest.reset(k);
      for (float v : values)
        lowest.add(v);
      std::sort(values.begin(), values.end());
      const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(k), values.size());
      const double mean = std::accumulate(values.begin(), values.begin() + static_cast<long>(m), 0.0) / m;
      EXPECT_NEAR(lowest.mean(), mean, 1e-5) << "k " << k << " n " << n;
    }
  }
  lowest.reset(3);
  EXPECT_TRUE(lowest.empty());
}
