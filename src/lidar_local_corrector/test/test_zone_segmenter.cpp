// ZoneSegmenter (src/core/zone_segmenter.cpp), mode robust's concentric zones, on scenes whose ground
// is known: the origin it is given, the ranges, region checks, and what it reports.
#include "../src/core/zone_segmenter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace lidar_local_corrector;

namespace
{

struct Scene
{
  std::vector<Eigen::Vector3f> pts;
  std::vector<int> truth;  // 1 ground, 0 other
};

// Rings of flat ground at z = 0 around (cx, cy), radii from r0 to r1 (1 cm noise).
Scene rings(float cx, float cy, float r0, float r1)
{
  Scene s;
  std::mt19937 rng(2);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  for (float r = r0; r < r1; r += 0.3f + 0.04f * r)
    for (int k = 0; k < 720; ++k)
    {
      const float a = static_cast<float>(k * 2.0 * M_PI / 720.0);
      s.pts.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a), noise(rng));
      s.truth.push_back(1);
    }
  return s;
}

struct ZoneRun
{
  bool ok;
  Segmentation result;
  std::vector<std::uint8_t> ground;
};

ZoneRun segment(const GroundSegmenterParams& p, const Scene& s, const Eigen::Vector2f& origin)
{
  ZoneSegmenter zones;
  zones.setLayout(p);
  ParallelChunks pool(p.num_threads);
  ZoneRun run;
  run.ground.assign(s.pts.size(), 0);
  run.ok = zones.segment(p, s.pts, origin, pool, run.ground, run.result);
  return run;
}

GroundSegmenterParams robust()
{
  GroundSegmenterParams p;
  p.mode = SegmentationMode::ROBUST;
  p.auto_origin = false;
  return p;
}

}  // namespace

TEST(ZoneSegmenter, ZonesAreCentredOnTheGivenOriginAndTheRangesHold)
{
  // Ground from 0.5 m to 90 m around the sensor at (5, -3): nearer than min_range (the vehicle) and
  // beyond max_range stays non-ground, everything between is ground.
  const Eigen::Vector2f origin(5.0f, -3.0f);
  Scene s = rings(origin.x(), origin.y(), 0.5f, 90.0f);
  const GroundSegmenterParams p = robust();
  const ZoneRun run = segment(p, s, origin);
  ASSERT_TRUE(run.ok) << run.result.reason;
  EXPECT_EQ(run.result.origin_x, 5.0f);
  EXPECT_EQ(run.result.origin_y, -3.0f);
  int inside = 0;
  for (std::size_t i = 0; i < s.pts.size(); ++i)
  {
    const float r = (s.pts[i].head<2>() - origin).norm();
    if (r < p.min_range || r >= p.max_range)
    {
      EXPECT_EQ(run.ground[i], 0) << "r " << r;
    }
    else
    {
      EXPECT_EQ(run.ground[i], 1) << "r " << r;
      ++inside;
    }
  }
  EXPECT_GT(inside, 10000);
  // Every region holds points (rings of 720 points cover every sector), none is rejected on flat ground.
  int regions = 0;
  for (std::size_t z = 0; z < p.zone_rings.size(); ++z)
    regions += p.zone_rings[z] * p.zone_sectors[z];
  EXPECT_EQ(run.result.regions_total, regions);
  EXPECT_EQ(run.result.regions_rejected, 0);
  EXPECT_NEAR(run.result.plane.normal.z(), 1.0f, 1e-4f);
}

TEST(ZoneSegmenter, AutoOriginFindsTheRingCentreOfACloudNotCentredOnItsSensor)
{
  Scene s = rings(-60.0f, 40.0f, 3.0f, 40.0f);
  GroundSegmenterParams p = robust();
  p.auto_origin = true;
  const ZoneRun run = segment(p, s, Eigen::Vector2f::Zero());  // the guess is 72 m off: no point near it
  ASSERT_TRUE(run.ok) << run.result.reason;
  EXPECT_NEAR(run.result.origin_x, -60.0f, 0.5f);
  EXPECT_NEAR(run.result.origin_y, 40.0f, 0.5f);
  // A guess with enough points around it is kept as given.
  const ZoneRun kept = segment(p, s, Eigen::Vector2f(-58.0f, 41.0f));
  EXPECT_EQ(kept.result.origin_x, -58.0f);
  EXPECT_EQ(kept.result.origin_y, 41.0f);
}

TEST(ZoneSegmenter, AStepUpIsRejectedAndItsPointsStayObstacles)
{
  // Flat ground, and beyond 20 m a plateau 1 m higher (a wall's top, a loading dock): the plateau's
  // region planes jump more than max_height_jump above their inner neighbours and are rejected.
  Scene s = rings(0.0f, 0.0f, 3.0f, 30.0f);
  for (std::size_t i = 0; i < s.pts.size(); ++i)
    if (s.pts[i].head<2>().norm() > 20.0f)
    {
      s.pts[i].z() += 1.0f;
      s.truth[i] = 0;
    }
  const ZoneRun run = segment(robust(), s, Eigen::Vector2f::Zero());
  ASSERT_TRUE(run.ok) << run.result.reason;
  EXPECT_GT(run.result.regions_rejected, 0);
  int false_ground = 0, missed = 0;
  for (std::size_t i = 0; i < s.pts.size(); ++i)
  {
    false_ground += run.ground[i] && !s.truth[i];
    missed += !run.ground[i] && s.truth[i];
  }
  EXPECT_EQ(false_ground, 0);
  EXPECT_LT(missed, static_cast<int>(s.pts.size()) / 100);
}

TEST(ZoneSegmenter, NoGroundNearTheSensorIsReportedNotGuessed)
{
  // Points only beyond local_plane_radius: no local plane, no labels, and the reason names the radius.
  Scene s = rings(0.0f, 0.0f, 15.0f, 40.0f);
  const ZoneRun run = segment(robust(), s, Eigen::Vector2f::Zero());
  EXPECT_FALSE(run.ok);
  EXPECT_NE(run.result.reason.find("local_plane_radius"), std::string::npos) << run.result.reason;
  for (std::uint8_t g : run.ground)
    EXPECT_EQ(g, 0);
}

TEST(ZoneSegmenter, OneLayoutServesCloudsOfAnySize)
{
  // setLayout once, then clouds of different sizes and origins: each labelled as by a fresh segmenter.
  const GroundSegmenterParams p = robust();
  ZoneSegmenter zones;
  zones.setLayout(p);
  ParallelChunks pool(1);
  for (const auto& c : { Eigen::Vector2f(0.0f, 0.0f), Eigen::Vector2f(12.0f, 7.0f), Eigen::Vector2f(-3.0f, 1.0f) })
  {
    const Scene s = rings(c.x(), c.y(), 3.0f, 20.0f + 10.0f * std::abs(c.x()) / 12.0f);
    std::vector<std::uint8_t> ground(s.pts.size(), 0);
    Segmentation result;
    ASSERT_TRUE(zones.segment(p, s.pts, c, pool, ground, result)) << result.reason;
    EXPECT_EQ(ground, segment(p, s, c).ground);
  }
}
