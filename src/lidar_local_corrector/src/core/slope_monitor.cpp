#include "lidar_local_corrector/slope_monitor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace lidar_local_corrector
{

struct SlopeMonitor::Impl
{
  SlopeMonitorParams params;
  std::vector<double> window;  // ring buffer of size window_size
  std::size_t head = 0;        // next slot to write
  std::size_t count = 0;       // filled slots
  SlopeReading last;
};

std::string toString(SlopeState state)
{
  switch (state)
  {
    case SlopeState::NOMINAL:
      return "NOMINAL";
    case SlopeState::WARN:
      return "WARN";
    case SlopeState::CRITICAL:
      return "CRITICAL";
  }
  return "UNKNOWN";
}

std::string validate(const SlopeMonitorParams& p)
{
  std::ostringstream err;
  if (p.window_size < 1)
    err << "window_size must be >= 1 (got " << p.window_size << "); ";
  if (!(p.k_warn >= 0.0))
    err << "k_warn must be >= 0 (got " << p.k_warn << "); ";
  if (!(p.k_crit >= p.k_warn))
    err << "k_crit must be >= k_warn (got " << p.k_crit << "); ";
  if (!(p.min_warn_margin >= 0.0))
    err << "min_warn_margin must be >= 0 rad; ";
  if (!(p.min_crit_margin >= p.min_warn_margin))
    err << "min_crit_margin must be >= min_warn_margin rad; ";
  if (p.min_samples < 1 || p.min_samples > p.window_size)
    err << "min_samples must be in [1, window_size] (got " << p.min_samples << "); ";
  if (std::isnan(p.max_slope))
    err << "max_slope must be a number (<= 0 disables it); ";
  return err.str();
}

SlopeMonitor::SlopeMonitor(const SlopeMonitorParams& params) : impl_(std::make_unique<Impl>())
{
  setParams(params);
}
SlopeMonitor::~SlopeMonitor() = default;
SlopeMonitor::SlopeMonitor(SlopeMonitor&&) noexcept = default;
SlopeMonitor& SlopeMonitor::operator=(SlopeMonitor&&) noexcept = default;

const SlopeMonitorParams& SlopeMonitor::params() const
{
  return impl_->params;
}
const SlopeReading& SlopeMonitor::last() const
{
  return impl_->last;
}

void SlopeMonitor::setParams(const SlopeMonitorParams& params)
{
  const std::string err = validate(params);
  if (!err.empty())
    throw std::invalid_argument("SlopeMonitorParams: " + err);
  Impl& m = *impl_;
  const bool resize = static_cast<int>(m.window.size()) != params.window_size;
  m.params = params;
  if (resize)
  {
    m.window.assign(static_cast<std::size_t>(params.window_size), 0.0);
    m.head = 0;
    m.count = 0;
  }
}

void SlopeMonitor::reset()
{
  impl_->head = 0;
  impl_->count = 0;
  impl_->last = SlopeReading();
}

double SlopeMonitor::slopeOf(const Eigen::Vector3f& normal)
{
  const double norm = normal.cast<double>().norm();
  if (!std::isfinite(norm) || norm <= 0.0)
    return 0.0;
  const double c = std::min(1.0, std::abs(static_cast<double>(normal.z())) / norm);
  return std::acos(c);  // theta = arccos(n.z / |n||z|) (eq. 4)
}

SlopeReading SlopeMonitor::update(const Eigen::Vector3f& normal)
{
  Impl& m = *impl_;
  const SlopeMonitorParams& p = m.params;
  SlopeReading r;
  const double norm = normal.cast<double>().norm();
  r.valid = std::isfinite(norm) && norm > 0.0;
  if (r.valid)
  {
    r.theta = slopeOf(normal);
    m.window[m.head] = r.theta;
    m.head = (m.head + 1) % m.window.size();
    m.count = std::min(m.count + 1, m.window.size());
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < m.count; ++i)
    sum += m.window[i];
  r.window_size = static_cast<int>(m.count);
  r.mean = m.count ? sum / static_cast<double>(m.count) : 0.0;  // mu_theta (eq. 5)
  double var = 0.0;
  for (std::size_t i = 0; i < m.count; ++i)
    var += (m.window[i] - r.mean) * (m.window[i] - r.mean);
  r.std = m.count ? std::sqrt(var / static_cast<double>(m.count)) : 0.0;  // sigma_theta (eq. 5)
  r.tau_warn = r.mean + std::max(p.k_warn * r.std, p.min_warn_margin);    // eq. 6
  r.tau_crit = r.mean + std::max(p.k_crit * r.std, p.min_crit_margin);    // eq. 6
  if (!r.valid)
  {
    r.state = m.last.state;  // keep the last classification; the caller reports the bad normal
    m.last = r;
    return r;
  }
  if (p.max_slope > 0.0 && r.theta > p.max_slope)
  {
    r.state = SlopeState::CRITICAL;
  }
  else if (r.window_size < p.min_samples)
  {
    r.state = SlopeState::NOMINAL;
  }
  else if (r.theta > r.tau_crit)
  {
    r.state = SlopeState::CRITICAL;
  }
  else if (r.theta > r.tau_warn)
  {
    r.state = SlopeState::WARN;
  }
  else
  {
    r.state = SlopeState::NOMINAL;
  }
  m.last = r;
  return r;
}

}  // namespace lidar_local_corrector
