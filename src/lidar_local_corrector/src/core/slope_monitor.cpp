#include "lidar_local_corrector/slope_monitor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector {

std::string toString(SlopeState state) {
  switch (state) {
    case SlopeState::NOMINAL: return "NOMINAL";
    case SlopeState::WARN: return "WARN";
    case SlopeState::CRITICAL: return "CRITICAL";
  }
  return "UNKNOWN";
}

std::string validate(const SlopeMonitorParams& p) {
  std::ostringstream err;
  if (p.window_size < 1) err << "window_size must be >= 1 (got " << p.window_size << "); ";
  if (!(p.k_warn >= 0.0)) err << "k_warn must be >= 0 (got " << p.k_warn << "); ";
  if (!(p.k_crit >= p.k_warn)) err << "k_crit must be >= k_warn (got " << p.k_crit << "); ";
  if (!(p.min_warn_margin >= 0.0)) err << "min_warn_margin must be >= 0 rad; ";
  if (!(p.min_crit_margin >= p.min_warn_margin))
    err << "min_crit_margin must be >= min_warn_margin rad; ";
  if (p.min_samples < 1 || p.min_samples > p.window_size)
    err << "min_samples must be in [1, window_size] (got " << p.min_samples << "); ";
  if (std::isnan(p.max_slope)) err << "max_slope must be a number (<= 0 disables it); ";
  return err.str();
}

SlopeMonitor::SlopeMonitor(const SlopeMonitorParams& params) { setParams(params); }

void SlopeMonitor::setParams(const SlopeMonitorParams& params) {
  const std::string err = validate(params);
  if (!err.empty()) throw std::invalid_argument("SlopeMonitorParams: " + err);
  const bool resize = static_cast<int>(window_.size()) != params.window_size;
  params_ = params;
  if (resize) {
    window_.assign(static_cast<std::size_t>(params.window_size), 0.0);
    head_ = 0;
    count_ = 0;
  }
}

void SlopeMonitor::reset() {
  head_ = 0;
  count_ = 0;
  last_ = SlopeReading();
}

double SlopeMonitor::slopeOf(const Eigen::Vector3f& normal) {
  const double norm = normal.cast<double>().norm();
  if (!std::isfinite(norm) || norm <= 0.0) return 0.0;
  const double c = std::min(1.0, std::abs(static_cast<double>(normal.z())) / norm);
  return std::acos(c);  // theta = arccos(n.z / |n||z|) (eq. 4)
}

SlopeReading SlopeMonitor::update(const Eigen::Vector3f& normal) {
  SlopeReading r;
  const double norm = normal.cast<double>().norm();
  r.valid = std::isfinite(norm) && norm > 0.0;
  if (r.valid) {
    r.theta = slopeOf(normal);
    window_[head_] = r.theta;
    head_ = (head_ + 1) % window_.size();
    count_ = std::min(count_ + 1, window_.size());
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < count_; ++i) sum += window_[i];
  r.window_size = static_cast<int>(count_);
  r.mean = count_ ? sum / static_cast<double>(count_) : 0.0;  // mu_theta (eq. 5)
  double var = 0.0;
  for (std::size_t i = 0; i < count_; ++i) var += (window_[i] - r.mean) * (window_[i] - r.mean);
  r.std = count_ ? std::sqrt(var / static_cast<double>(count_)) : 0.0;  // sigma_theta (eq. 5)
  r.tau_warn = r.mean + std::max(params_.k_warn * r.std, params_.min_warn_margin);  // eq. 6
  r.tau_crit = r.mean + std::max(params_.k_crit * r.std, params_.min_crit_margin);  // eq. 6
  if (!r.valid) {
    r.state = last_.state;  // keep the last classification; the caller reports the bad normal
    last_ = r;
    return r;
  }
  if (params_.max_slope > 0.0 && r.theta > params_.max_slope) {
    r.state = SlopeState::CRITICAL;
  } else if (r.window_size < params_.min_samples) {
    r.state = SlopeState::NOMINAL;
  } else if (r.theta > r.tau_crit) {
    r.state = SlopeState::CRITICAL;
  } else if (r.theta > r.tau_warn) {
    r.state = SlopeState::WARN;
  } else {
    r.state = SlopeState::NOMINAL;
  }
  last_ = r;
  return r;
}

}  // namespace lidar_local_corrector
