// ObstacleMemory (an extension, not in the paper): the rolling grid that keeps obstacle points the LiDAR
// no longer sees, against hand-computed positions.
#include "lidar_local_corrector/obstacle_memory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

using lidar_local_corrector::ObstacleMemory;
using lidar_local_corrector::ObstacleMemoryParams;
using lidar_local_corrector::ObstaclePoint;
using lidar_local_corrector::Pose2D;

TEST(ObstacleMemory, RemembersAPitAfterItLeavesTheCloud)
{
  ObstacleMemoryParams mp;
  mp.duration = 5.0;
  mp.resolution = 0.1;
  ObstacleMemory memory(mp);
  std::vector<ObstaclePoint> merged;
  // t = 0: vehicle at (0, 0) heading +x sees a pit point 3.04 m ahead, 0.26 m right (h = -0.4; its cell
  // is [3.0, 3.1] x [-0.3, -0.2]) and a ground-level point (|h| < min_height: not remembered).
  memory.update({ { 3.04f, -0.26f, -0.4f }, { 2.0f, 0.0f, 0.05f } }, Pose2D{ 0.0, 0.0, 0.0 }, 0.0, merged);
  EXPECT_EQ(merged.size(), 2u);  // the current points only
  // t = 1: the vehicle moved to (2, 0) and turned left by 90 degrees; the cloud is empty (blind zone).
  memory.update({}, Pose2D{ 2.0, 0.0, M_PI / 2 }, 1.0, merged);
  ASSERT_EQ(merged.size(), 1u);
  // Hand-computed: the cell centre (3.05, -0.25) in the fixed frame, relative (1.05, -0.25), rotated by
  // -90 degrees: x = -0.25, y = -1.05 (behind-right of the turned vehicle).
  EXPECT_NEAR(merged[0].x, -0.25, 1e-4);
  EXPECT_NEAR(merged[0].y, -1.05, 1e-4);
  EXPECT_NEAR(merged[0].h, -0.4, 1e-6);
  memory.update({}, Pose2D{ 2.0, 0.0, M_PI / 2 }, 5.5, merged);  // older than 5 s: forgotten
  EXPECT_TRUE(merged.empty());
}

TEST(ObstacleMemory, ClearsOnBadPoseOrTimeGoingBackAndIsOffByDefault)
{
  ObstacleMemoryParams mp;
  mp.duration = 5.0;
  ObstacleMemory memory(mp);
  std::vector<ObstaclePoint> merged;
  memory.update({ { 3.0f, 0.0f, -0.4f } }, Pose2D{ 0.0, 0.0, 0.0 }, 2.0, merged);
  memory.update({}, Pose2D{ 0.0, 0.0, 0.0 }, 1.0, merged);  // time went back (simulator reset)
  EXPECT_TRUE(merged.empty());
  memory.update({ { 3.0f, 0.0f, -0.4f } }, Pose2D{ 0.0, 0.0, 0.0 }, 2.0, merged);
  Pose2D bad;
  bad.yaw = std::numeric_limits<double>::quiet_NaN();
  memory.update({}, bad, 2.5, merged);
  EXPECT_TRUE(merged.empty());
  memory.update({}, Pose2D{ 0.0, 0.0, 0.0 }, 2.6, merged);
  EXPECT_TRUE(merged.empty());
  ObstacleMemory off;  // duration 0: only the current points
  off.update({ { 3.0f, 0.0f, -0.4f } }, Pose2D{ 0.0, 0.0, 0.0 }, 0.0, merged);
  off.update({}, Pose2D{ 0.0, 0.0, 0.0 }, 0.1, merged);
  EXPECT_TRUE(merged.empty());
  mp.resolution = 0.0;
  EXPECT_THROW(ObstacleMemory{ mp }, std::invalid_argument);
}

TEST(ObstacleMemory, ACellOfTheRollingGridIsNotRecalledAtAnotherPlace)
{
  // radius 1 m, 0.1 m cells: 22 cells per side. A point in cell kx = 5 shares its slot with kx = 27; a
  // vehicle 2.2 m further on (22 cells) must not see it 0.55 m ahead of itself.
  ObstacleMemoryParams mp;
  mp.duration = 5.0;
  mp.radius = 1.0;
  mp.resolution = 0.1;
  ObstacleMemory memory(mp);
  std::vector<ObstaclePoint> merged;
  memory.update({ { 0.55f, 0.05f, -0.4f } }, Pose2D{ 0.0, 0.0, 0.0 }, 0.0, merged);
  EXPECT_EQ(memory.size(0.0), 1u);
  memory.update({}, Pose2D{ 0.3, 0.0, 0.0 }, 0.1, merged);  // still in reach: recalled 0.25 m ahead
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_NEAR(merged[0].x, 0.25, 1e-4);
  memory.update({}, Pose2D{ 2.2, 0.0, 0.0 }, 0.2, merged);
  EXPECT_TRUE(merged.empty());
}
