// GpfRansac (src/core/gpf_ransac.cpp), the paper's GPF + RANSAC, on scenes whose ground is known.
#include "../src/core/gpf_ransac.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace lidar_local_corrector;

namespace
{

// Rings of flat ground at z = ground_z (radii 3..25 m, 1 cm noise) and, when with_box, a 1.5 m box.
std::vector<Eigen::Vector3f> flatScene(float ground_z, bool with_box, std::vector<int>* truth = nullptr)
{
  std::vector<Eigen::Vector3f> pts;
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  for (float r = 3.0f; r < 25.0f; r += 0.5f + 0.05f * r)
    for (int k = 0; k < 360; ++k)
    {
      const float a = static_cast<float>(k * 2.0 * M_PI / 360.0);
      pts.emplace_back(r * std::cos(a), r * std::sin(a), ground_z + noise(rng));
      if (truth)
        truth->push_back(1);
    }
  if (with_box)
    for (float u = 0.0f; u <= 2.0f; u += 0.1f)
      for (float z = 0.3f; z <= 1.5f; z += 0.1f)
      {
        pts.emplace_back(6.0f + u, -1.0f, ground_z + z);
        if (truth)
          truth->push_back(0);
      }
  return pts;
}

}  // namespace

TEST(GpfRansac, GroundIsWithinTauDistOfThePlaneAndObstaclesAreNot)
{
  std::vector<int> truth;
  const std::vector<Eigen::Vector3f> pts = flatScene(-1.7f, true, &truth);
  GroundSegmenterParams p;
  GpfRansac gpf;
  std::vector<std::uint8_t> ground(pts.size(), 0);
  GroundPlane plane;
  std::string reason;
  ASSERT_TRUE(gpf.segment(p, pts, ground, plane, reason)) << reason;
  EXPECT_TRUE(plane.valid);
  EXPECT_NEAR(plane.normal.z(), 1.0f, 1e-4f);
  EXPECT_NEAR(plane.offset, 1.7f, 0.01f);  // n.x + d = 0 with n = z: d = -ground_z
  int inliers = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    EXPECT_EQ(ground[i] != 0, std::abs(plane.height(pts[i])) < p.distance_threshold) << i;  // eq. 3
    EXPECT_EQ(ground[i], truth[i]) << i;
    inliers += ground[i];
  }
  EXPECT_EQ(plane.inliers, inliers);
  EXPECT_TRUE(reason.empty());
}

TEST(GpfRansac, TheLowPointReferenceChoosesTheSeeds)
{
  // 300 points 4 m below the ground (reflections, as in KITTI) hold the N_LPR = 250 lowest: the seeds
  // and hence the plane are theirs, which is the paper's rule (and why mode robust exists).
  std::vector<Eigen::Vector3f> pts = flatScene(-1.7f, false);
  const std::size_t ground_points = pts.size();
  for (int i = 0; i < 300; ++i)
    pts.emplace_back(10.0f + 0.02f * (i % 30), -5.0f + 0.02f * (i / 30), -5.7f);
  GroundSegmenterParams p;
  GpfRansac gpf;
  std::vector<std::uint8_t> ground(pts.size(), 0);
  GroundPlane plane;
  std::string reason;
  ASSERT_TRUE(gpf.segment(p, pts, ground, plane, reason)) << reason;
  EXPECT_NEAR(plane.offset, 5.7f, 0.01f);
  for (std::size_t i = 0; i < pts.size(); ++i)
    EXPECT_EQ(ground[i], i >= ground_points ? 1 : 0) << i;
  // With tau_seed above the 4 m gap, the seeds hold both layers; RANSAC keeps the larger one, the road.
  p.seed_threshold = 4.5f;
  ASSERT_TRUE(gpf.segment(p, pts, ground, plane, reason)) << reason;
  EXPECT_NEAR(plane.offset, 1.7f, 0.01f);
}

TEST(GpfRansac, SeedsOnALineGiveNoPlaneAndSayWhy)
{
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 500; ++i)
    pts.emplace_back(3.0f + 0.01f * i, 0.0f, -1.7f);
  GroundSegmenterParams p;
  GpfRansac gpf;
  std::vector<std::uint8_t> ground(pts.size(), 0);
  GroundPlane plane;
  plane.offset = 42.0f;  // untouched on failure
  std::string reason;
  EXPECT_FALSE(gpf.segment(p, pts, ground, plane, reason));
  EXPECT_NE(reason.find("RANSAC found no plane in 500 seeds"), std::string::npos) << reason;
  EXPECT_EQ(plane.offset, 42.0f);
  EXPECT_FALSE(plane.valid);
}

TEST(GpfRansac, RepeatedCallsGiveTheSameLabels)
{
  // PCL's RANSAC draws from a fixed seed and the buffers are reused: the same cloud, the same labels.
  const std::vector<Eigen::Vector3f> pts = flatScene(0.3f, true);
  GroundSegmenterParams p;
  GpfRansac gpf;
  std::vector<std::uint8_t> first(pts.size(), 0), again(pts.size(), 0);
  GroundPlane a, b;
  std::string reason;
  ASSERT_TRUE(gpf.segment(p, pts, first, a, reason));
  ASSERT_TRUE(gpf.segment(p, flatScene(-3.0f, false), again, b, reason));  // another cloud in between
  again.assign(pts.size(), 0);
  ASSERT_TRUE(gpf.segment(p, pts, again, b, reason));
  EXPECT_EQ(first, again);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.offset, b.offset);
}
