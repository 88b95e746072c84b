// GroundSegmenter on synthetic scans with known ground: both modes, tilted planes, pits, outliers, bad input.
#include "lidar_local_corrector/ground_segmenter.h"
#include "lidar_local_corrector/slope_monitor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

using namespace lidar_local_corrector;

namespace
{

constexpr double kDeg = M_PI / 180.0;

// A ring-pattern scan (like a spinning LiDAR) of the plane z = ground_z + ax x + ay y, radii 3..max_r.
struct Scene
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::vector<int> truth;  // 1 ground, 0 other
  void add(float x, float y, float z, int ground)
  {
    cloud.push_back(pcl::PointXYZ(x, y, z));
    truth.push_back(ground);
  }
};

Scene tiltedPlane(double tilt, double azimuth, float ground_z, float max_r, unsigned seed = 1)
{
  Scene s;
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const float gx = static_cast<float>(std::tan(tilt) * std::cos(azimuth));
  const float gy = static_cast<float>(std::tan(tilt) * std::sin(azimuth));
  for (float r = 3.0f; r < max_r; r += 0.5f + 0.05f * r)
  {
    for (int k = 0; k < 720; ++k)
    {
      const float a = static_cast<float>(k * 2.0 * M_PI / 720.0);
      const float x = r * std::cos(a), y = r * std::sin(a);
      s.add(x, y, ground_z + gx * x + gy * y + noise(rng), 1);
    }
  }
  return s;
}

// A box of points (walls and top) standing on the plane z = ground_z.
void addBox(Scene& s, float x0, float y0, float size, float height, float ground_z)
{
  for (float u = 0; u <= size; u += 0.1f)
    for (float z = 0.3f; z <= height; z += 0.1f)
    {
      s.add(x0 + u, y0, ground_z + z, 0);
      s.add(x0, y0 + u, ground_z + z, 0);
    }
}

double recallOf(const Scene& s, const Segmentation& seg)
{
  std::vector<int> mask(s.truth.size(), 0);
  for (int i : seg.ground)
    mask[i] = 1;
  int tp = 0, pos = 0;
  for (std::size_t i = 0; i < s.truth.size(); ++i)
  {
    pos += s.truth[i];
    tp += s.truth[i] && mask[i];
  }
  return pos ? static_cast<double>(tp) / pos : 0.0;
}

int falseGround(const Scene& s, const Segmentation& seg)
{
  int fp = 0;
  for (int i : seg.ground)
    fp += s.truth[i] == 0;
  return fp;
}

void expectPartition(const Segmentation& seg, std::size_t n)
{
  std::set<int> all;
  for (const auto* v : { &seg.ground, &seg.nonground, &seg.invalid })
    for (int i : *v)
      EXPECT_TRUE(all.insert(i).second) << "index " << i << " twice";
  EXPECT_EQ(all.size(), n);
}

GroundSegmenterParams paramsFor(SegmentationMode mode)
{
  GroundSegmenterParams p;
  p.mode = mode;
  return p;
}

}  // namespace

TEST(GroundSegmenter, PaperModeSeparatesBoxesFromFlatGround)
{
  Scene s = tiltedPlane(0.0, 0.0, -1.7f, 25.0f);
  addBox(s, 6.0f, -1.0f, 2.0f, 1.5f, -1.7f);
  addBox(s, -8.0f, 4.0f, 1.5f, 1.0f, -1.7f);
  GroundSegmenter seg(paramsFor(SegmentationMode::PAPER));
  const Segmentation& r = seg.segment(s.cloud);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_GT(recallOf(s, r), 0.999);
  EXPECT_EQ(falseGround(s, r), 0);
  EXPECT_NEAR(r.plane.offset, 1.7f, 0.02f);  // n = z, d = -ground_z
  EXPECT_EQ(r.plane.inliers, static_cast<int>(r.ground.size()));
  expectPartition(r, s.cloud.size());
}

TEST(GroundSegmenter, TiltedPlanesGiveTheirSlopeWithinTwoTenthsOfADegree)
{
  for (SegmentationMode mode : { SegmentationMode::PAPER, SegmentationMode::ROBUST })
  {
    const std::vector<double> tilts =
        mode == SegmentationMode::PAPER ? std::vector<double>{ 0, 3, 8, 15, 25 } : std::vector<double>{ 0, 2, 5, 8 };
    for (double deg : tilts)
    {
      for (double azimuth : { 0.0, 1.0, 2.5 })
      {
        const Scene s = tiltedPlane(deg * kDeg, azimuth, -1.5f, mode == SegmentationMode::PAPER ? 20.0f : 12.0f);
        GroundSegmenter seg(paramsFor(mode));
        const Segmentation& r = seg.segment(s.cloud);
        ASSERT_TRUE(r.ok) << toString(mode) << " " << deg << ": " << r.reason;
        EXPECT_NEAR(SlopeMonitor::slopeOf(r.plane.normal) / kDeg, deg, 0.2) << toString(mode) << " " << azimuth;
        EXPECT_GT(recallOf(s, r), 0.95) << toString(mode) << " " << deg;
      }
    }
  }
}

TEST(GroundSegmenter, RobustModeIgnoresPointsFarBelowTheGround)
{
  // KITTI's failure case for the paper's mode: a few reflections metres below the road take the LPR.
  Scene s = tiltedPlane(0.0, 0.0, -1.73f, 40.0f);
  for (int i = 0; i < 300; ++i)
    s.add(10.0f + 0.01f * i, -5.0f, -6.0f - 0.001f * i, 0);
  GroundSegmenter paper(paramsFor(SegmentationMode::PAPER));
  EXPECT_LT(recallOf(s, paper.segment(s.cloud)), 0.1);  // the paper's mode fails (the finding)
  GroundSegmenter robust(paramsFor(SegmentationMode::ROBUST));
  const Segmentation& r = robust.segment(s.cloud);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_GT(recallOf(s, r), 0.99);
  EXPECT_EQ(falseGround(s, r), 0);
  EXPECT_NEAR(r.plane.offset, 1.73f, 0.02f);
}

TEST(GroundSegmenter, RobustModeKeepsPitFloorsNonGround)
{
  // Flat ground with a 2 m x 2 m pit, 0.5 m deep, 5 m ahead: the floor must not become ground.
  const float ground_z = 0.0f, depth = 0.5f;
  Scene s;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  for (float r = 3.0f; r < 30.0f; r += 0.25f + 0.04f * r)
  {
    for (int k = 0; k < 1440; ++k)
    {
      const float a = static_cast<float>(k * 2.0 * M_PI / 1440.0);
      const float x = r * std::cos(a), y = r * std::sin(a);
      const bool in_pit = x > 5.0f && x < 7.0f && std::abs(y) < 1.0f;
      s.add(x, y, (in_pit ? ground_z - depth : ground_z) + noise(rng), in_pit ? 0 : 1);
    }
  }
  GroundSegmenterParams p = paramsFor(SegmentationMode::ROBUST);
  p.auto_origin = false;
  GroundSegmenter seg(p);
  const Segmentation& r = seg.segment(s.cloud);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(falseGround(s, r), 0) << "pit floor points labelled ground";
  EXPECT_GT(recallOf(s, r), 0.99);
  EXPECT_NEAR(SlopeMonitor::slopeOf(r.plane.normal), 0.0, 0.2 * kDeg);
}

TEST(GroundSegmenter, RobustModeFollowsAGentleBendInTheGround)
{
  // Flat to 15 m, then rising at 6 %: one global plane cannot hold both, the regions can.
  Scene s;
  for (float r = 3.0f; r < 45.0f; r += 0.4f + 0.04f * r)
    for (int k = 0; k < 720; ++k)
    {
      const float a = static_cast<float>(k * 2.0 * M_PI / 720.0);
      const float x = r * std::cos(a), y = r * std::sin(a);
      s.add(x, y, -1.7f + (x > 15.0f ? 0.06f * (x - 15.0f) : 0.0f), 1);
    }
  GroundSegmenter robust(paramsFor(SegmentationMode::ROBUST));
  EXPECT_GT(recallOf(s, robust.segment(s.cloud)), 0.97);
  GroundSegmenter paper(paramsFor(SegmentationMode::PAPER));
  EXPECT_LT(recallOf(s, paper.segment(s.cloud)), 0.9);
}

TEST(GroundSegmenter, RobustModeAcceptsGroundBehindAWallAgainstItsNeighboursOnTheRing)
{
  // Flat to 14 m, then rising at 12 %. A wall at 14-16 m over azimuths 10-44 deg shadows the ground to
  // 22 m: behind it, the regions' inner neighbours hold only the wall or nothing, so their reference
  // is the flat plane from 12 m, 1.2 m below them. The regions beside them on the same ring followed
  // the rise ring by ring: checked against those, the ground behind the wall is ground.
  Scene s;
  const auto ground = [](float r) { return -1.7f + (r > 14.0f ? 0.12f * (r - 14.0f) : 0.0f); };
  const auto behind = [](float a) { return a > 10.0f * kDeg && a < 44.0f * kDeg; };
  std::vector<int> far_behind;  // indices of the ground points behind the wall beyond 22 m
  for (float r = 3.0f; r < 40.0f; r += 0.3f + 0.03f * r)
    for (int k = 0; k < 720; ++k)
    {
      const float a = static_cast<float>(k * 2.0 * M_PI / 720.0);
      if (behind(a) && r > 14.0f && r < 22.0f)
        continue;  // the wall and its shadow
      if (behind(a) && r >= 22.0f)
        far_behind.push_back(static_cast<int>(s.truth.size()));
      s.add(r * std::cos(a), r * std::sin(a), ground(r), 1);
    }
  for (float a = 10.0f; a < 44.0f; a += 0.25f)  // the wall's face, 2.5 m high, seen from the sensor
    for (float z = 0.3f; z < 2.5f; z += 0.1f)
    {
      const float r = 14.2f, ar = static_cast<float>(a * kDeg);
      s.add(r * std::cos(ar), r * std::sin(ar), ground(r) + z, 0);
    }
  GroundSegmenter robust(paramsFor(SegmentationMode::ROBUST));
  const Segmentation seg = robust.segment(s.cloud);
  std::vector<int> mask(s.truth.size(), 0);
  for (int i : seg.ground)
    mask[i] = 1;
  int found = 0;
  for (int i : far_behind)
    found += mask[i];
  ASSERT_GT(far_behind.size(), 1000u);
  EXPECT_GT(static_cast<double>(found) / far_behind.size(), 0.95) << "ground behind the wall";
  EXPECT_GT(recallOf(s, seg), 0.97);
  EXPECT_LT(falseGround(s, seg), 100) << "the wall stays non-ground";
}

TEST(GroundSegmenter, OffCentreScanFindsItsSensorOrigin)
{
  Scene s = tiltedPlane(0.0, 0.0, -1.7f, 40.0f);
  for (auto& q : s.cloud.points)
    q.y -= 100.0f;  // a scan stored in another frame, like KITTI 000700
  GroundSegmenter seg(paramsFor(SegmentationMode::ROBUST));
  const Segmentation& r = seg.segment(s.cloud);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.origin_x, 0.0f, 1.0f);
  EXPECT_NEAR(r.origin_y, -100.0f, 1.0f);
  EXPECT_GT(recallOf(s, r), 0.99);
}

TEST(GroundSegmenter, BadInputsGiveASafeResult)
{
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (SegmentationMode mode : { SegmentationMode::PAPER, SegmentationMode::ROBUST })
  {
    GroundSegmenter seg(paramsFor(mode));
    pcl::PointCloud<pcl::PointXYZ> empty;
    const Segmentation& r0 = seg.segment(empty);
    EXPECT_FALSE(r0.ok);
    EXPECT_FALSE(r0.reason.empty());
    EXPECT_TRUE(r0.ground.empty() && r0.nonground.empty());

    pcl::PointCloud<pcl::PointXYZ> few;  // fewer points than N_LPR
    for (int i = 0; i < 100; ++i)
      few.push_back(pcl::PointXYZ(3.0f + 0.1f * i, 0.0f, -1.7f));
    const Segmentation& r1 = seg.segment(few);
    EXPECT_FALSE(r1.ok);
    EXPECT_NE(r1.reason.find("min_points"), std::string::npos) << r1.reason;
    EXPECT_EQ(r1.nonground.size(), 100u);
    EXPECT_FALSE(r1.plane.valid);

    Scene s = tiltedPlane(0.0, 0.0, -1.7f, 20.0f);
    for (int i = 0; i < 50; ++i)
    {
      s.add(nan, 1.0f, -1.7f, 0);
      s.add(1.0f, inf, -1.7f, 0);
      s.add(5.0f, 1.0f, -inf, 0);
    }
    const Segmentation& r2 = seg.segment(s.cloud);
    ASSERT_TRUE(r2.ok) << r2.reason;
    EXPECT_EQ(r2.invalid.size(), 150u);
    EXPECT_TRUE(r2.plane.normal.allFinite());
    EXPECT_GT(recallOf(s, r2), 0.99);
    expectPartition(r2, s.cloud.size());

    pcl::PointCloud<pcl::PointXYZ> all_nan;
    for (int i = 0; i < 500; ++i)
      all_nan.push_back(pcl::PointXYZ(nan, nan, nan));
    const Segmentation& r3 = seg.segment(all_nan);
    EXPECT_FALSE(r3.ok);
    EXPECT_EQ(r3.invalid.size(), 500u);

    pcl::PointCloud<pcl::PointXYZ> line;  // collinear points: no plane
    for (int i = 0; i < 500; ++i)
      line.push_back(pcl::PointXYZ(3.0f + 0.01f * i, 0.0f, -1.7f));
    const Segmentation& r4 = seg.segment(line);
    EXPECT_EQ(r4.ground.size() + r4.nonground.size(), 500u);
    EXPECT_TRUE(r4.plane.normal.allFinite());
  }
}

TEST(GroundSegmenter, StridedViewMatchesPclCloud)
{
  // A point layout with extra fields (x y z intensity ring time): segmented in place, same result.
  struct Rich
  {
    float x, y, z, intensity;
    std::uint16_t ring;
    double time;
  };
  Scene s = tiltedPlane(0.05, 0.3, -1.7f, 25.0f);
  addBox(s, 6.0f, -1.0f, 2.0f, 1.5f, -1.7f);
  std::vector<Rich> rich;
  for (const auto& q : s.cloud.points)
    rich.push_back({ q.x, q.y, q.z, 1.0f, 7, 0.5 });
  CloudView view;
  view.data = reinterpret_cast<const std::uint8_t*>(rich.data());
  view.size = rich.size();
  view.point_step = sizeof(Rich);
  view.x_offset = offsetof(Rich, x);
  view.y_offset = offsetof(Rich, y);
  view.z_offset = offsetof(Rich, z);
  for (SegmentationMode mode : { SegmentationMode::PAPER, SegmentationMode::ROBUST })
  {
    GroundSegmenter a(paramsFor(mode)), b(paramsFor(mode));
    const std::vector<int> from_pcl = a.segment(s.cloud).ground;
    EXPECT_EQ(b.segment(view).ground, from_pcl) << toString(mode);
    EXPECT_EQ(b.segment(view).ground, from_pcl) << "buffers reused between calls";
  }
}

TEST(GroundSegmenter, RejectsBadParams)
{
  GroundSegmenterParams p;
  p.num_lpr = 0;
  EXPECT_THROW(GroundSegmenter{ p }, std::invalid_argument);
  p = GroundSegmenterParams();
  p.zone_rings = { 2, 4 };  // zone_sectors and zone_edges do not match
  EXPECT_THROW(GroundSegmenter{ p }, std::invalid_argument);
  EXPECT_THROW(parseSegmentationMode("fancy"), std::invalid_argument);
  EXPECT_EQ(parseSegmentationMode("robust"), SegmentationMode::ROBUST);
}

namespace
{

// A scan big enough for several chunks of every parallel pass (~115 k points): four noisy copies of a
// tilted plane, a box, a pit floor, and a NaN point every 997 points.
pcl::PointCloud<pcl::PointXYZ> bigScan()
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (unsigned seed = 1; seed <= 4; ++seed)
  {
    Scene s = tiltedPlane(0.04, 1.0, -1.7f, 60.0f, seed);
    addBox(s, 6.0f, -1.0f, 2.0f, 1.5f, -1.7f);
    for (float x = 8.0f; x < 9.5f; x += 0.05f)
      for (float y = 2.0f; y < 3.5f; y += 0.05f)
        s.add(x, y, -2.4f, 0);
    cloud += s.cloud;
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < cloud.size(); i += 997)
    cloud.points[i].z = nan;
  return cloud;
}

}  // namespace

TEST(GroundSegmenter, LabelsAreTheSameForAnyNumberOfThreads)
{
  const pcl::PointCloud<pcl::PointXYZ> cloud = bigScan();
  for (const std::vector<int>& sectors : { std::vector<int>{ 16, 32, 54, 32 }, std::vector<int>{ 15, 32, 54, 32 } })
  {
    GroundSegmenterParams p = paramsFor(SegmentationMode::ROBUST);
    p.zone_sectors = sectors;  // gcd 2: two wedges fitted in parallel; gcd 1: one
    GroundSegmenter one(p);
    const Segmentation reference = one.segment(cloud);
    ASSERT_TRUE(reference.ok) << reference.reason;
    ASSERT_EQ(reference.invalid.size(), (cloud.size() + 996) / 997);
    for (int threads : { 2, 3 })
    {
      p.num_threads = threads;
      GroundSegmenter many(p);
      for (int repeat = 0; repeat < 3; ++repeat)
      {
        const Segmentation& r = many.segment(cloud);
        EXPECT_EQ(r.ground, reference.ground) << threads << " threads";
        EXPECT_EQ(r.nonground, reference.nonground);
        EXPECT_EQ(r.invalid, reference.invalid);
        EXPECT_EQ(r.regions_total, reference.regions_total);
        EXPECT_EQ(r.regions_rejected, reference.regions_rejected);
        EXPECT_EQ(r.plane.normal, reference.plane.normal);
        EXPECT_EQ(r.plane.offset, reference.plane.offset);
      }
    }
  }
}

TEST(GroundSegmenter, TransformedViewEqualsATransformedCloud)
{
  // The sensor 1.7 m above base_link, turned 30 degrees and tilted 3: the segmenter transforms in place.
  const Eigen::Affine3f to_base = Eigen::Translation3f(0.5f, -0.2f, 1.7f) *
                                  Eigen::AngleAxisf(0.52f, Eigen::Vector3f::UnitZ()) *
                                  Eigen::AngleAxisf(0.05f, Eigen::Vector3f::UnitY());
  const pcl::PointCloud<pcl::PointXYZ> sensor = bigScan();
  pcl::PointCloud<pcl::PointXYZ> base = sensor;
  for (auto& q : base.points)
    q.getVector3fMap() = to_base * q.getVector3fMap();
  for (SegmentationMode mode : { SegmentationMode::PAPER, SegmentationMode::ROBUST })
  {
    GroundSegmenterParams p = paramsFor(mode);
    p.num_threads = 2;
    GroundSegmenter a(p), b(p);
    // The sensor sits at the transform's translation in base_link: the same origin for both calls.
    const Segmentation& expected = a.segment(base, to_base.translation().head<2>().eval());
    const Segmentation& r = b.segment(CloudView::fromPcl(sensor), to_base);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_EQ(r.ground, expected.ground) << toString(mode);
    EXPECT_EQ(r.invalid, expected.invalid);
    // points(), inputIndex() and groundFlags() are aligned, in input order, in base_link.
    ASSERT_EQ(b.points().size(), sensor.size() - r.invalid.size());
    ASSERT_EQ(b.inputIndex().size(), b.points().size());
    ASSERT_EQ(b.groundFlags().size(), b.points().size());
    std::vector<int> flagged;
    for (std::size_t k = 0; k < b.points().size(); ++k)
    {
      const int i = b.inputIndex()[k];
      ASSERT_TRUE(b.points()[k].isApprox(base.points[static_cast<std::size_t>(i)].getVector3fMap()));
      if (b.groundFlags()[k])
        flagged.push_back(i);
    }
    EXPECT_EQ(flagged, r.ground);
  }
}

TEST(GroundSegmenter, TheSensorOriginIsAnInputOfEachCall)
{
  // One scan taken by a sensor at (30, -20): the zones must be centred there, call by call, with the
  // same segmenter (no origin kept from the call before).
  Scene s = tiltedPlane(0.0, 0.0, 0.0f, 40.0f);
  addBox(s, 6.0f, -1.0f, 2.0f, 1.5f, 0.0f);
  const std::size_t vehicle = s.cloud.size();  // a ring of ground 1.5 m around the sensor: within min_range
  for (int k = 0; k < 360; ++k)
    s.add(1.5f * std::cos(k * kDeg), 1.5f * std::sin(k * kDeg), 0.0f, 0);
  pcl::PointCloud<pcl::PointXYZ> moved = s.cloud;
  for (auto& q : moved.points)
  {
    q.x += 30.0f;
    q.y -= 20.0f;
  }
  GroundSegmenterParams p = paramsFor(SegmentationMode::ROBUST);
  p.auto_origin = false;
  GroundSegmenter seg(p);
  const Eigen::Vector2f sensor(30.0f, -20.0f);
  const std::vector<int> at_sensor = seg.segment(moved, sensor).ground;
  EXPECT_EQ(seg.segment(moved, sensor).origin_x, 30.0f);
  EXPECT_EQ(seg.segment(moved, sensor).origin_y, -20.0f);
  EXPECT_GT(recallOf(s, seg.segment(moved, sensor)), 0.99);
  EXPECT_EQ(falseGround(s, seg.segment(moved, sensor)), 0);
  // Another origin in between (the frame's, 36 m off the sensor) is used as given: the ring under the
  // vehicle is ground there; back at the sensor, the first labels again.
  const Segmentation& other = seg.segment(moved);
  EXPECT_EQ(other.origin_x, 0.0f);
  EXPECT_EQ(other.origin_y, 0.0f);
  EXPECT_EQ(
      std::count_if(other.ground.begin(), other.ground.end(), [&](int i) { return i >= static_cast<int>(vehicle); }),
      360);
  EXPECT_EQ(seg.segment(moved, sensor).ground, at_sensor);
  GroundSegmenter fresh(p);
  EXPECT_EQ(fresh.segment(moved, sensor).ground, at_sensor);
}
