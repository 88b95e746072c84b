// Slope monitor (paper section III.B.2, Algorithm 1): slope of the ground plane from its normal, a sliding
// window of recent slopes, and the dynamic thresholds tau_warn / tau_crit. ROS-free.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>

namespace lidar_local_corrector
{

struct SlopeMonitorParams
{
  int window_size = 40;            // N: number of recent slopes kept (sliding window)
  double k_warn = 1.0;             // tau_warn = mean + k_warn * std (eq. 6)
  double k_crit = 3.0;             // tau_crit = mean + k_crit * std (eq. 6)
  double min_warn_margin = 0.035;  // tau_warn is at least mean + this [rad] (2 deg: flat-ground noise,
                                   // where std ~ 0, must never trigger WARN)
  double min_crit_margin = 0.087;  // tau_crit is at least mean + this [rad] (5 deg)
  int min_samples = 10;            // fewer slopes in the window: state stays NOMINAL (statistics of a
                                   // few samples are meaningless), except for max_slope
  double max_slope = 0.5236;       // theta above this is CRITICAL whatever the window says [rad]
                                   // (30 deg; a window that adapted to a slow climb must not hide it);
                                   // <= 0 disables
};

enum class SlopeState
{
  NOMINAL = 0,
  WARN = 1,
  CRITICAL = 2
};
std::string toString(SlopeState state);

struct SlopeReading
{
  double theta = 0.0;     // current slope [rad] (eq. 4)
  double mean = 0.0;      // mean of the window, current slope included [rad] (eq. 5)
  double std = 0.0;       // population standard deviation of the window [rad] (eq. 5)
  double tau_warn = 0.0;  // warning threshold [rad] (eq. 6, with the minimum margin)
  double tau_crit = 0.0;  // critical threshold [rad] (eq. 6, with the minimum margin)
  SlopeState state = SlopeState::NOMINAL;
  int window_size = 0;  // slopes in the window after this update
  bool valid = true;    // false: the normal was zero or not finite; the window was not changed
};

class SlopeMonitor
{
public:
  explicit SlopeMonitor(const SlopeMonitorParams& params = SlopeMonitorParams());
  ~SlopeMonitor();
  SlopeMonitor(SlopeMonitor&&) noexcept;
  SlopeMonitor& operator=(SlopeMonitor&&) noexcept;

  // Throws std::invalid_argument naming the bad field. Clears the window when its size changes.
  void setParams(const SlopeMonitorParams& params);
  const SlopeMonitorParams& params() const;

  // theta = arccos(n.z / |n|) (eq. 4); the sign of n does not matter (a downward normal is flipped).
  static double slopeOf(const Eigen::Vector3f& normal);

  // Adds the slope of this normal to the window and classifies it.
  SlopeReading update(const Eigen::Vector3f& normal);
  void reset();
  const SlopeReading& last() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string validate(const SlopeMonitorParams& params);

}  // namespace lidar_local_corrector
