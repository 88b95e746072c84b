// ObstacleSteering: eq. 7-12 and the turning rules of paper section III.B.3, against hand-computed values.
#include "lidar_local_corrector/obstacle_steering.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

using lidar_local_corrector::ObstaclePoint;
using lidar_local_corrector::ObstacleSteering;
using lidar_local_corrector::ObstacleSteeringParams;
using lidar_local_corrector::SlopeReading;
using lidar_local_corrector::SlopeState;
using lidar_local_corrector::SteeringDecision;

namespace
{

// Independent oracle: Pearson's second skewness 3 (mean - median) / std, sorting a copy.
double oracleSkew(std::vector<float> h)
{
  std::sort(h.begin(), h.end());
  const double mean = std::accumulate(h.begin(), h.end(), 0.0) / h.size();
  const double median = h.size() % 2 ? h[h.size() / 2] : 0.5 * (h[h.size() / 2 - 1] + h[h.size() / 2]);
  double var = 0.0;
  for (float v : h)
    var += (v - mean) * (v - mean);
  return 3.0 * (mean - median) / std::sqrt(var / h.size());
}

// Points on a row across the corridor at x (y from -half to +half) with the given heights.
std::vector<ObstaclePoint> row(float x, float half, const std::vector<float>& heights)
{
  std::vector<ObstaclePoint> pts;
  for (std::size_t i = 0; i < heights.size(); ++i)
  {
    const float y = heights.size() == 1 ? 0.0f : -half + 2.0f * half * i / (heights.size() - 1);
    pts.push_back({ x, y, heights[i] });
  }
  return pts;
}

void expectFinite(const SteeringDecision& d)
{
  for (double v : { d.W, d.D, d.mean_h, d.median_h, d.std_h, d.S, d.h_left, d.h_right, d.theta_turn, d.v, d.omega })
    EXPECT_TRUE(std::isfinite(v)) << d.reason;
}

}  // namespace

TEST(ObstacleSteering, RightSkewedPitTurnsLeft)
{
  // The paper's Fig. 6: most heights near -0.5 m, a tail towards positive values: S > 0, turn left.
  std::vector<float> h(40, -0.5f);
  for (int i = 0; i < 40; ++i)
    h[i] += 0.01f * (i % 5);
  for (float t : { -0.2f, 0.25f, 0.2f, 0.4f, 0.5f, 0.6f })
    h.push_back(t);  // |h| >= 0.15: all count
  ObstacleSteering steering;
  const SteeringDecision d = steering.decide(row(2.0f, 0.5f, h), SlopeReading(), 0.0);
  EXPECT_TRUE(d.obstacle);
  EXPECT_NEAR(d.S, oracleSkew(h), 1e-4);
  EXPECT_GT(d.S, 0.2);
  EXPECT_TRUE(d.skewed);
  EXPECT_EQ(d.side, 1);
  EXPECT_GT(d.omega, 0.0);  // REP-103: positive = left
  EXPECT_EQ(d.action, SteeringDecision::AVOID);
}

TEST(ObstacleSteering, LeftSkewedBumpTurnsRight)
{
  std::vector<float> h(40, 0.5f);
  for (float t : { 0.2f, -0.25f, -0.2f, -0.4f, -0.5f })
    h.push_back(t);
  ObstacleSteering steering;
  const SteeringDecision d = steering.decide(row(2.0f, 0.5f, h), SlopeReading(), 0.0);
  EXPECT_NEAR(d.S, oracleSkew(h), 1e-4);
  EXPECT_LT(d.S, -0.2);
  EXPECT_EQ(d.side, -1);
  EXPECT_LT(d.omega, 0.0);
}

TEST(ObstacleSteering, SymmetricObstacleTurnsAwayFromTheHigherSide)
{
  // Right half (y < 0) heights 0.2 0.3 0.4, left half 0.4 0.5 0.6: mean = median = 0.4, S = 0.
  std::vector<ObstaclePoint> pts = { { 2, -0.5f, 0.2f }, { 2, -0.3f, 0.3f }, { 2, -0.1f, 0.4f },
                                     { 2, 0.1f, 0.4f },  { 2, 0.3f, 0.5f },  { 2, 0.5f, 0.6f } };
  ObstacleSteering steering;
  SteeringDecision d = steering.decide(pts, SlopeReading(), 0.0);
  EXPECT_NEAR(d.S, 0.0, 1e-6);
  EXPECT_FALSE(d.skewed);
  EXPECT_NEAR(d.h_left, 0.5, 1e-6);
  EXPECT_NEAR(d.h_right, 0.3, 1e-6);
  EXPECT_EQ(d.side, -1);  // h_L > h_R: right
  EXPECT_LT(d.omega, 0.0);
  for (ObstaclePoint& p : pts)
    p.y = -p.y;  // mirror: higher side on the right, turn left
  d = steering.decide(pts, SlopeReading(), 0.0);
  EXPECT_EQ(d.side, 1);
  EXPECT_GT(d.omega, 0.0);
}

TEST(ObstacleSteering, TurnAngleAndRateFollowEquationsTenAndEleven)
{
  ObstacleSteeringParams p;
  p.omega_base = 0.5;
  p.omega_max = 1.0;
  ObstacleSteering steering(p);
  std::vector<float> h(41, -0.5f);
  for (int i = 0; i < 10; ++i)
    h[i] = 0.3f;  // skewed positive
  const SteeringDecision d = steering.decide(row(2.0f, 0.5f, h), SlopeReading(), 0.0);
  EXPECT_NEAR(d.W, 1.0, 1e-6);
  EXPECT_NEAR(d.D, 2.0, 1e-6);
  EXPECT_NEAR(d.theta_turn, std::atan(0.5), 1e-6);
  EXPECT_NEAR(d.omega, d.side * 0.5 * std::atan(0.5), 1e-6);
  p.omega_base = 5.0;  // 5 * 0.4636 = 2.32 > omega_max: clamped
  steering.setParams(p);
  EXPECT_NEAR(std::abs(steering.decide(row(2.0f, 0.5f, h), SlopeReading(), 0.0).omega), 1.0, 1e-9);
}

TEST(ObstacleSteering, EscapeFiresBelowEscapeDistance)
{
  ObstacleSteeringParams p;
  ObstacleSteering steering(p);
  std::vector<float> h(20, -0.6f);
  h[0] = 0.2f;
  SteeringDecision d = steering.decide(row(0.6f, 0.5f, h), SlopeReading(), 0.0);
  EXPECT_EQ(d.action, SteeringDecision::AVOID);  // D = 0.6 >= 0.5
  d = steering.decide(row(0.3f, 0.5f, h), SlopeReading(), 0.0);
  EXPECT_EQ(d.action, SteeringDecision::ESCAPE);
  EXPECT_DOUBLE_EQ(d.v, p.v_max);                                // eq. 12
  EXPECT_NEAR(d.omega, d.side * 5.0 * p.omega_base, 1e-12);      // eq. 12
  d = steering.decide(row(0.0f, 0.5f, h), SlopeReading(), 0.0);  // D = 0: theta_turn = pi/2
  EXPECT_EQ(d.action, SteeringDecision::ESCAPE);
  EXPECT_NEAR(d.theta_turn, M_PI / 2, 1e-9);
  expectFinite(d);
}

TEST(ObstacleSteering, CriticalSlopeHaltsThenBacksUp)
{
  ObstacleSteeringParams p;
  p.halt_duration = 1.0;
  p.backup_duration = 2.0;
  p.backup_speed = 0.3;
  ObstacleSteering steering(p);
  SlopeReading critical;
  critical.state = SlopeState::CRITICAL;
  SlopeReading nominal;
  EXPECT_EQ(steering.decide({}, critical, 10.0).action, SteeringDecision::EMERGENCY_HALT);
  SteeringDecision d = steering.decide({}, nominal, 10.9);
  EXPECT_EQ(d.action, SteeringDecision::EMERGENCY_HALT);
  EXPECT_EQ(d.v, 0.0);
  d = steering.decide({}, nominal, 11.5);
  EXPECT_EQ(d.action, SteeringDecision::EMERGENCY_BACKUP);
  EXPECT_DOUBLE_EQ(d.v, -0.3);
  EXPECT_EQ(d.omega, 0.0);
  d = steering.decide({}, nominal, 13.1);
  EXPECT_EQ(d.action, SteeringDecision::NONE);
  EXPECT_DOUBLE_EQ(d.v, p.v_nominal);
}

TEST(ObstacleSteering, DegenerateInputsGiveDefinedDecisions)
{
  ObstacleSteering steering;
  SteeringDecision d = steering.decide({}, SlopeReading(), 0.0);  // no points
  EXPECT_FALSE(d.obstacle);
  EXPECT_EQ(d.action, SteeringDecision::NONE);
  EXPECT_EQ(d.omega, 0.0);
  expectFinite(d);
  d = steering.decide(row(2.0f, 0.5f, std::vector<float>(10, -0.5f)), SlopeReading(), 0.0);  // std = 0
  EXPECT_EQ(d.S, 0.0);
  EXPECT_EQ(d.side, steering.params().tie_side);
  expectFinite(d);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<ObstaclePoint> bad = { { nan, 0, -1 }, { 1, inf, -1 }, { 1, 0, nan }, { 2, 0.1f, -0.5f } };
  d = steering.decide(bad, SlopeReading(), nan);
  EXPECT_EQ(d.num_points, 1);  // only the finite point counts; below min_obstacle_points
  EXPECT_FALSE(d.obstacle);
  expectFinite(d);
  d = steering.decide(row(2.0f, 0.0f, std::vector<float>(8, 0.4f)), SlopeReading(), 0.0);  // W = 0
  EXPECT_EQ(d.theta_turn, 0.0);
  expectFinite(d);
}

TEST(ObstacleSteering, OnlyTheCorridorCounts)
{
  ObstacleSteeringParams p;
  p.lookahead_distance = 3.0;
  p.corridor_half_width = 0.5;
  p.min_obstacle_height = 0.15;
  ObstacleSteering steering(p);
  std::vector<ObstaclePoint> pts;
  for (int i = 0; i < 20; ++i)
  {
    pts.push_back({ 4.0f, 0.0f, -0.5f });   // beyond the look-ahead
    pts.push_back({ 1.0f, 0.8f, -0.5f });   // outside the half width
    pts.push_back({ -1.0f, 0.0f, -0.5f });  // behind
    pts.push_back({ 1.0f, 0.0f, 0.05f });   // too low to matter
  }
  EXPECT_EQ(steering.decide(pts, SlopeReading(), 0.0).num_points, 0);
  p.avoid_only_on_warn = true;
  steering.setParams(p);
  const SteeringDecision d = steering.decide(row(2.0f, 0.4f, std::vector<float>(10, -0.5f)), SlopeReading(), 0.0);
  EXPECT_TRUE(d.obstacle);
  EXPECT_EQ(d.action, SteeringDecision::NONE);  // Algorithm 1 literally: avoidance only on WARN
}

TEST(ObstacleSteering, RejectsBadParams)
{
  ObstacleSteeringParams p;
  p.lookahead_distance = -1.0;
  EXPECT_THROW(ObstacleSteering{ p }, std::invalid_argument);
  p = ObstacleSteeringParams();
  p.tie_side = 0;
  EXPECT_THROW(ObstacleSteering{ p }, std::invalid_argument);
}

// --- The extensions (not in the paper): side memory, flank hold, clearance width ---

TEST(ObstacleSteering, KeptSideDoesNotFlipWhileTheObstaclePersists)
{
  ObstacleSteeringParams p;
  p.side_reset_time = 2.0;
  ObstacleSteering steering(p);
  std::vector<float> right_skewed(40, -0.5f);  // S > 0: the paper turns left
  for (float t : { -0.2f, 0.3f, 0.4f, 0.5f, 0.6f })
    right_skewed.push_back(t);
  std::vector<float> left_skewed(40, 0.5f);  // S < 0: the paper turns right
  for (float t : { 0.2f, -0.3f, -0.4f, -0.5f, -0.6f })
    left_skewed.push_back(t);
  SteeringDecision d = steering.decide(row(3.0f, 0.5f, right_skewed), SlopeReading(), 10.0);
  ASSERT_EQ(d.side, 1);
  EXPECT_FALSE(d.side_kept);
  d = steering.decide(row(3.0f, 0.5f, left_skewed), SlopeReading(), 10.1);  // S flips sign next cloud
  EXPECT_LT(d.S, -0.2);
  EXPECT_EQ(d.side, 1);  // kept
  EXPECT_TRUE(d.side_kept);
  EXPECT_GT(d.omega, 0.0);
  d = steering.decide({}, SlopeReading(), 11.5);  // clear for 1.4 s < 2 s: still the same obstacle
  d = steering.decide(row(3.0f, 0.5f, left_skewed), SlopeReading(), 11.6);
  EXPECT_EQ(d.side, 1);
  d = steering.decide({}, SlopeReading(), 14.0);  // clear for 2.4 s > 2 s: a new obstacle next
  d = steering.decide(row(3.0f, 0.5f, left_skewed), SlopeReading(), 14.1);
  EXPECT_EQ(d.side, -1);
  EXPECT_FALSE(d.side_kept);
}

TEST(ObstacleSteering, TheFlankKeepsTheOverrideWhileASideIsKept)
{
  ObstacleSteeringParams p;
  p.side_reset_time = 2.0;
  p.avoid_corridor_margin = 0.5;  // flank: 0.75 < |y| <= 1.25 m
  ObstacleSteering steering(p);
  const std::vector<ObstaclePoint> flank = { { 2.0f, 1.0f, -0.5f }, { 2.1f, 1.1f, -0.5f }, { 2.2f, 1.0f, -0.4f },
                                             { 0.3f, 1.1f, -0.5f }, { 0.2f, 1.0f, -0.6f }, { 2.5f, 1.1f, -0.5f } };
  SteeringDecision d = steering.decide(flank, SlopeReading(), 0.0);  // no side kept: the flank is ignored
  EXPECT_FALSE(d.obstacle);
  EXPECT_EQ(d.action, SteeringDecision::NONE);
  d = steering.decide(row(3.0f, 0.5f, std::vector<float>(10, -0.5f)), SlopeReading(), 0.1);
  ASSERT_EQ(d.action, SteeringDecision::AVOID);
  ASSERT_EQ(d.side, 1);                             // symmetric, equal sides: tie_side
  d = steering.decide(flank, SlopeReading(), 0.2);  // beside the vehicle now: hold heading, keep override
  EXPECT_FALSE(d.obstacle);
  EXPECT_EQ(d.flank_points, 6);
  EXPECT_NEAR(d.half_width, 1.25, 1e-9);
  EXPECT_EQ(d.action, SteeringDecision::AVOID);  // not ESCAPE although points lie 0.2 m ahead
  EXPECT_EQ(d.side, 1);
  EXPECT_DOUBLE_EQ(d.omega, 0.0);
  EXPECT_DOUBLE_EQ(d.v, p.v_avoid);
  d = steering.decide({}, SlopeReading(), 2.1);  // clear 1.9 s: side still kept, nothing to avoid
  EXPECT_EQ(d.action, SteeringDecision::NONE);
  d = steering.decide(flank, SlopeReading(), 4.5);  // clear 4.3 s > 2 s: the flank no longer counts
  EXPECT_EQ(d.action, SteeringDecision::NONE);
}

TEST(ObstacleSteering, ClearanceWidthTurnsHardForASliverDeadAhead)
{
  ObstacleSteeringParams p;
  p.omega_base = 1.0;
  p.omega_max = 10.0;
  // A narrow sliver at y in [-0.05, 0.05], 2 m ahead: W = 0.1 m, the paper's turn is atan(0.1 / 2).
  std::vector<ObstaclePoint> sliver;
  for (int i = 0; i < 11; ++i)
    sliver.push_back({ 2.0f, -0.05f + 0.01f * i, -0.5f + 0.02f * (i % 3) });
  ObstacleSteering paper(p);
  SteeringDecision d = paper.decide(sliver, SlopeReading(), 0.0);
  EXPECT_NEAR(d.theta_turn, std::atan(0.1 / 2.0), 1e-5);
  p.clearance_width = true;
  ObstacleSteering clear(p);
  d = clear.decide(sliver, SlopeReading(), 0.0);
  // Hand-computed: turning left the vehicle's right edge must pass y_max = 0.05: 0.05 + 0.75 = 0.8 m;
  // turning right its left edge must pass y_min = -0.05: 0.75 + 0.05 = 0.8 m.
  EXPECT_NEAR(d.W_turn, 0.8, 1e-5);
  EXPECT_NEAR(d.theta_turn, std::atan(0.8 / 2.0), 1e-5);
  EXPECT_NEAR(std::abs(d.omega), std::atan(0.8 / 2.0), 1e-5);
}
