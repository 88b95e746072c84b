// LocalCorrector: the whole local pipeline (heights above the plane, slope monitor, obstacle memory,
// steering, output checks) against hand-computed values and against its parts called one by one.
#include "lidar_local_corrector/local_corrector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

using namespace lidar_local_corrector;

namespace
{

// A row of points across the corridor at x, 0.5 m below the plane z = 0 (a pit floor), n of them.
std::vector<float> pitRow(float x, int n, float z = -0.5f)
{
  std::vector<float> xyz;
  for (int i = 0; i < n; ++i)
  {
    xyz.insert(xyz.end(), { x, -0.4f + 0.8f * i / (n - 1), z });
  }
  return xyz;
}

CorrectorInput input(const std::vector<float>& xyz, double t)
{
  CorrectorInput in;
  in.points = CloudView::fromXyzArray(xyz.data(), xyz.size() / 3);
  in.stamp = t;
  in.now = t;
  return in;
}

}  // namespace

TEST(LocalCorrector, HeightsAreTakenAlongTheUnitNormalOfThePlane)
{
  LocalCorrector corrector;
  // The plane 2 (z - 0.3) = 0 given with a normal of length 2 and offset -0.6: heights are z - 0.3.
  const std::vector<float> xyz = { 2.0f, 0.1f, -0.2f, 3.0f, -0.2f, 0.9f };
  CorrectorInput in = input(xyz, 0.0);
  in.plane.normal = Eigen::Vector3f(0.0f, 0.0f, 2.0f);
  in.plane.offset = -0.6;
  const CorrectorDecision& d = corrector.decide(in);
  ASSERT_EQ(d.status, CorrectorDecision::DECIDED);
  ASSERT_EQ(corrector.points().size(), 2u);
  EXPECT_NEAR(corrector.points()[0].h, -0.5, 1e-6);
  EXPECT_NEAR(corrector.points()[1].h, 0.6, 1e-6);
  EXPECT_FLOAT_EQ(corrector.points()[1].x, 3.0f);
  EXPECT_FLOAT_EQ(corrector.points()[1].y, -0.2f);
}

TEST(LocalCorrector, DecidesAsItsPartsCalledOneByOne)
{
  LocalCorrectorParams p;
  p.steering.side_reset_time = 2.0;
  LocalCorrector corrector(p);
  SlopeMonitor slope(p.slope);
  ObstacleSteering steering(p.steering);
  std::vector<float> xyz = pitRow(2.0f, 30);
  for (int i = 0; i < 6; ++i)
    xyz.insert(xyz.end(), { 2.5f, 0.3f, 0.4f });  // a tail: right-skewed heights
  for (int k = 0; k < 12; ++k)
  {
    const CorrectorDecision& d = corrector.decide(input(xyz, 0.1 * k));
    std::vector<ObstaclePoint> points;
    for (std::size_t i = 0; i < xyz.size(); i += 3)
      points.push_back({ xyz[i], xyz[i + 1], xyz[i + 2] });
    const SlopeReading r = slope.update(Eigen::Vector3f::UnitZ());
    const SteeringDecision expected = steering.decide(points, r, 0.1 * k);
    ASSERT_EQ(d.status, CorrectorDecision::DECIDED);
    EXPECT_EQ(d.slope.window_size, r.window_size);
    EXPECT_EQ(d.steering.action, expected.action);
    EXPECT_EQ(d.steering.side, expected.side);
    EXPECT_EQ(d.steering.v, expected.v);
    EXPECT_EQ(d.steering.omega, expected.omega);
    EXPECT_EQ(d.steering.reason, expected.reason);
  }
  EXPECT_EQ(corrector.decide(input(xyz, 2.0)).steering.action, SteeringDecision::AVOID);
  EXPECT_GT(corrector.decide(input(xyz, 2.1)).steering.S, 0.2);
}

TEST(LocalCorrector, BlindStatesSayWhyAndKeepTheLastSlope)
{
  LocalCorrector corrector;
  const std::vector<float> xyz = pitRow(2.0f, 10);
  ASSERT_FALSE(corrector.decide(input(xyz, 0.0)).blind());
  const int window = corrector.lastSlope().window_size;
  CorrectorInput in = input(xyz, 0.1);
  in.plane.valid = false;
  in.plane.reason = "too few points";
  const CorrectorDecision& none = corrector.decide(in);
  EXPECT_EQ(none.status, CorrectorDecision::NO_PLANE);
  EXPECT_EQ(none.blind_reason, "no ground plane: too few points");
  EXPECT_EQ(none.slope.window_size, window);
  in = input(xyz, 0.2);
  in.plane.normal = Eigen::Vector3f::Zero();  // points but no heights
  EXPECT_EQ(corrector.decide(in).status, CorrectorDecision::BAD_PLANE);
  EXPECT_EQ(corrector.lastSlope().window_size, window);
  in = input({}, 0.3);
  in.plane.normal = Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.0f, 1.0f);
  const CorrectorDecision& bad = corrector.decide(in);  // no points: the slope monitor refuses the normal
  EXPECT_EQ(bad.status, CorrectorDecision::BAD_NORMAL);
  EXPECT_EQ(bad.blind_reason, "ground plane normal is zero or not finite");
  EXPECT_FALSE(bad.slope.valid);
  EXPECT_EQ(bad.slope.window_size, window);
}

TEST(LocalCorrector, TheMemoryHoldsAPitThatLeftTheCloudWhileThePoseIsKnown)
{
  LocalCorrectorParams p;
  p.memory.duration = 2.0;
  p.memory.min_height = 0.0;  // not used: the memory keeps what the corridor counts (|h| >= 0.15 m)
  LocalCorrector corrector(p);
  std::vector<float> xyz;  // 8 pit points at the centres of 8 memory cells, 1.55 m ahead
  for (int i = 0; i < 8; ++i)
    xyz.insert(xyz.end(), { 1.55f, -0.35f + 0.1f * i, -0.5f });
  for (int i = 0; i < 12; ++i)
    xyz.insert(xyz.end(), { 1.0f, 0.0f, 0.05f });  // ground-level: not kept
  CorrectorInput in = input(xyz, 0.0);
  in.pose = Pose2D{ 0.0, 0.0, 0.0 };
  EXPECT_EQ(corrector.decide(in).steering.num_points, 8);
  in = input({}, 0.1);
  in.pose = Pose2D{ 0.5, 0.0, 0.0 };  // 0.5 m on, the cloud is empty (the LiDAR's blind zone)
  const CorrectorDecision& d = corrector.decide(in);
  ASSERT_EQ(d.status, CorrectorDecision::DECIDED);
  EXPECT_TRUE(d.steering.obstacle);
  EXPECT_NEAR(d.steering.D, 1.05, 1e-5);     // the remembered cells' centres, 0.5 m closer
  EXPECT_EQ(corrector.points().size(), 8u);  // the 0.05 m points were not remembered
  in = input({}, 0.2);                       // no pose (no odometry TF): the memory forgets
  EXPECT_FALSE(corrector.decide(in).steering.obstacle);
  EXPECT_TRUE(corrector.points().empty());
}

TEST(LocalCorrector, EmergencyTimersRunOnTheDecisionClock)
{
  LocalCorrector corrector;
  CorrectorInput in = input({}, 100.0);
  in.plane.normal = Eigen::Vector3f(std::sin(0.6f), 0.0f, std::cos(0.6f));  // 34 deg > max_slope 30 deg
  in.now = 5.0;
  EXPECT_EQ(corrector.decide(in).steering.action, SteeringDecision::EMERGENCY_HALT);
  in.plane.normal = Eigen::Vector3f::UnitZ();
  in.stamp = 0.0;  // the cloud's stamp does not drive the timers
  in.now = 6.5;
  const CorrectorDecision& d = corrector.decide(in);
  EXPECT_EQ(d.steering.action, SteeringDecision::EMERGENCY_BACKUP);
  EXPECT_DOUBLE_EQ(d.steering.v, -LocalCorrectorParams().steering.backup_speed);
}

TEST(LocalCorrector, RejectsBadParamsNamingTheFieldAndKeepsTheWindowOnAValidChange)
{
  LocalCorrectorParams p;
  p.slope.k_crit = 0.5;  // < k_warn
  try
  {
    LocalCorrector bad(p);
    FAIL() << "no exception";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("k_crit"), std::string::npos) << e.what();
  }
  p = LocalCorrectorParams();
  p.memory.resolution = 0.0;
  EXPECT_NE(validate(p).find("resolution"), std::string::npos);
  LocalCorrector corrector;
  corrector.decide(input({}, 0.0));
  corrector.decide(input({}, 0.1));
  p = LocalCorrectorParams();
  p.steering.v_nominal = 0.2;
  corrector.setParams(p);
  const CorrectorDecision& d = corrector.decide(input({}, 0.2));
  EXPECT_EQ(d.slope.window_size, 3);
  EXPECT_DOUBLE_EQ(d.steering.v, 0.2);
  p.steering.lookahead_distance = -1.0;
  EXPECT_THROW(corrector.setParams(p), std::invalid_argument);
  EXPECT_DOUBLE_EQ(corrector.params().steering.v_nominal, 0.2);
}
