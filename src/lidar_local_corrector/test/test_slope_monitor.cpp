// SlopeMonitor: eq. 4 (theta), eq. 5 (window statistics), eq. 6 (thresholds) against hand-computed values.
#include "lidar_local_corrector/slope_monitor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using lidar_local_corrector::SlopeMonitor;
using lidar_local_corrector::SlopeMonitorParams;
using lidar_local_corrector::SlopeReading;
using lidar_local_corrector::SlopeState;

namespace
{

constexpr double kDeg = M_PI / 180.0;

// Normal of a plane tilted by theta about an axis in the xy plane at azimuth phi.
Eigen::Vector3f tiltedNormal(double theta, double phi = 0.0)
{
  return Eigen::Vector3f(static_cast<float>(std::sin(theta) * std::cos(phi)),
                         static_cast<float>(std::sin(theta) * std::sin(phi)), static_cast<float>(std::cos(theta)));
}

SlopeMonitorParams bareParams(int window)
{
  SlopeMonitorParams p;
  p.window_size = window;
  p.min_samples = 1;
  p.min_warn_margin = 0.0;
  p.min_crit_margin = 0.0;
  p.max_slope = 0.0;
  return p;
}

}  // namespace

TEST(SlopeMonitor, ThetaOfTiltedNormalsWithinTwoTenthsOfADegree)
{
  for (double deg : { 0.0, 1.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0 })
  {
    for (double phi : { 0.0, 0.7, 2.0, 4.0 })
    {
      EXPECT_NEAR(SlopeMonitor::slopeOf(tiltedNormal(deg * kDeg, phi)) / kDeg, deg, 0.2) << deg << " " << phi;
      // Scale and sign of the normal do not matter (eq. 4 divides by |n|; a downward normal is flipped).
      EXPECT_NEAR(SlopeMonitor::slopeOf(-3.0f * tiltedNormal(deg * kDeg, phi)) / kDeg, deg, 0.2);
    }
  }
}

TEST(SlopeMonitor, WindowAndThresholdsMatchHandComputedValues)
{
  SlopeMonitor monitor(bareParams(4));
  SlopeReading r;
  for (double theta : { 0.1, 0.2, 0.3, 0.4, 0.5 })
    r = monitor.update(tiltedNormal(theta));
  // Window {0.2, 0.3, 0.4, 0.5}: mean 0.35, population std sqrt(0.0125) = 0.1118034.
  EXPECT_EQ(r.window_size, 4);
  EXPECT_NEAR(r.theta, 0.5, 1e-6);
  EXPECT_NEAR(r.mean, 0.35, 1e-6);
  EXPECT_NEAR(r.std, 0.1118034, 1e-6);
  EXPECT_NEAR(r.tau_warn, 0.4618034, 1e-6);
  EXPECT_NEAR(r.tau_crit, 0.6854102, 1e-6);
  EXPECT_EQ(r.state, SlopeState::WARN);  // 0.4618 < 0.5 < 0.6854
}

TEST(SlopeMonitor, SpikeAfterFlatWindowIsCritical)
{
  SlopeMonitorParams p;  // defaults: window 40, margins 2 and 5 degrees
  SlopeMonitor monitor(p);
  for (int i = 0; i < 39; ++i)
    EXPECT_EQ(monitor.update(Eigen::Vector3f::UnitZ()).state, SlopeState::NOMINAL);
  const SlopeReading r = monitor.update(tiltedNormal(0.3));
  // 39 zeros and 0.3: mean 0.0075, std sqrt(0.09/40 - 0.0075^2) = 0.0468375.
  EXPECT_NEAR(r.mean, 0.0075, 1e-6);
  EXPECT_NEAR(r.std, 0.0468375, 1e-6);
  EXPECT_NEAR(r.tau_warn, 0.0075 + 0.0468375, 1e-6);      // 1 std > margin 0.035
  EXPECT_NEAR(r.tau_crit, 0.0075 + 3 * 0.0468375, 1e-5);  // 3 std > margin 0.087
  EXPECT_EQ(r.state, SlopeState::CRITICAL);
}

TEST(SlopeMonitor, FlatGroundNoiseNeverWarns)
{
  SlopeMonitor monitor;
  for (int i = 0; i < 400; ++i)
  {
    const double theta = 0.002 * ((i * 7919) % 11) / 10.0;  // 0 .. 0.002 rad of jitter, std ~ 0.0006
    const SlopeReading r = monitor.update(tiltedNormal(theta, i * 0.3));
    ASSERT_EQ(r.state, SlopeState::NOMINAL) << "sample " << i << " theta " << theta << " tau_warn " << r.tau_warn;
  }
}

TEST(SlopeMonitor, WindowNotFullStaysNominalUntilMinSamples)
{
  SlopeMonitorParams p;
  p.min_samples = 5;
  SlopeMonitor monitor(p);
  for (int i = 0; i < 4; ++i)
  {
    const SlopeReading r = monitor.update(tiltedNormal(i % 2 ? 0.25 : 0.0));
    EXPECT_EQ(r.state, SlopeState::NOMINAL);
    EXPECT_EQ(r.window_size, i + 1);
  }
}

TEST(SlopeMonitor, AbsoluteLimitIsCriticalEvenWhenTheWindowAdapted)
{
  SlopeMonitor monitor;
  SlopeReading r;
  for (int i = 0; i < 40; ++i)
    r = monitor.update(tiltedNormal(0.6));
  EXPECT_GT(r.theta, monitor.params().max_slope);
  EXPECT_EQ(r.state, SlopeState::CRITICAL);
}

TEST(SlopeMonitor, BadNormalsLeaveTheWindowAlone)
{
  SlopeMonitor monitor(bareParams(4));
  monitor.update(tiltedNormal(0.1));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const Eigen::Vector3f& n : { Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(nan, 0, 1),
                                    Eigen::Vector3f(0, std::numeric_limits<float>::infinity(), 1) })
  {
    const SlopeReading r = monitor.update(n);
    EXPECT_FALSE(r.valid);
    EXPECT_EQ(r.window_size, 1);
    EXPECT_TRUE(std::isfinite(r.theta) && std::isfinite(r.mean) && std::isfinite(r.tau_crit));
  }
  monitor.reset();
  EXPECT_EQ(monitor.update(tiltedNormal(0.1)).window_size, 1);
}

TEST(SlopeMonitor, RejectsBadParams)
{
  SlopeMonitorParams p;
  p.window_size = 0;
  EXPECT_THROW(SlopeMonitor{ p }, std::invalid_argument);
  p = SlopeMonitorParams();
  p.k_crit = 0.5;  // below k_warn
  EXPECT_THROW(SlopeMonitor{ p }, std::invalid_argument);
}
