#include "lidar_local_corrector/obstacle_steering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector {

namespace {

// Median of values (reordered in place); 0 for an empty set.
double medianOf(std::vector<float>& values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<long>(mid));
  return 0.5 * (lower + upper);
}

std::string fmt(const char* label, double v) {
  std::ostringstream s;
  s.precision(3);
  s << label << v;
  return s.str();
}

}  // namespace

std::string toString(SteeringDecision::Action action) {
  switch (action) {
    case SteeringDecision::NONE: return "NONE";
    case SteeringDecision::AVOID: return "AVOID";
    case SteeringDecision::ESCAPE: return "ESCAPE";
    case SteeringDecision::EMERGENCY_HALT: return "EMERGENCY_HALT";
    case SteeringDecision::EMERGENCY_BACKUP: return "EMERGENCY_BACKUP";
  }
  return "UNKNOWN";
}

std::string validate(const ObstacleSteeringParams& p) {
  std::ostringstream err;
  auto positive = [&err](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) err << name << " must be a finite number > 0 (got " << v << "); ";
  };
  auto nonneg = [&err](const char* name, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) err << name << " must be a finite number >= 0 (got " << v << "); ";
  };
  positive("lookahead_distance", p.lookahead_distance);
  positive("corridor_half_width", p.corridor_half_width);
  nonneg("min_obstacle_height", p.min_obstacle_height);
  if (p.min_obstacle_points < 1) err << "min_obstacle_points must be >= 1; ";
  nonneg("tau_skew", p.tau_skew);
  nonneg("omega_base", p.omega_base);
  nonneg("omega_max", p.omega_max);
  nonneg("v_nominal", p.v_nominal);
  nonneg("v_avoid", p.v_avoid);
  nonneg("v_max", p.v_max);
  nonneg("escape_distance", p.escape_distance);
  nonneg("escape_omega_gain", p.escape_omega_gain);
  if (p.tie_side != 1 && p.tie_side != -1) err << "tie_side must be +1 (left) or -1 (right); ";
  nonneg("halt_duration", p.halt_duration);
  nonneg("backup_duration", p.backup_duration);
  nonneg("backup_speed", p.backup_speed);
  return err.str();
}

ObstacleSteering::ObstacleSteering(const ObstacleSteeringParams& params) { setParams(params); }

void ObstacleSteering::setParams(const ObstacleSteeringParams& params) {
  const std::string err = validate(params);
  if (!err.empty()) throw std::invalid_argument("ObstacleSteeringParams: " + err);
  params_ = params;
}

void ObstacleSteering::reset() { in_emergency_ = false; }

// Fills W, D and the height statistics from the corridor points (eq. 7, 8, 9).
void ObstacleSteering::describe(const std::vector<ObstaclePoint>& points, SteeringDecision& d) {
  corridor_.clear();
  for (const ObstaclePoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.h)) continue;
    if (p.x < 0.0f || p.x > params_.lookahead_distance) continue;
    if (std::abs(p.y) > params_.corridor_half_width) continue;
    if (std::abs(p.h) < params_.min_obstacle_height) continue;
    corridor_.push_back(p);
  }
  d.num_points = static_cast<int>(corridor_.size());
  d.obstacle = d.num_points >= params_.min_obstacle_points;
  if (!d.obstacle) return;
  float y_min = std::numeric_limits<float>::max(), y_max = -y_min, x_min = y_min;
  double sum = 0.0;
  heights_.clear();
  for (const ObstaclePoint& p : corridor_) {
    y_min = std::min(y_min, p.y);
    y_max = std::max(y_max, p.y);
    x_min = std::min(x_min, p.x);
    sum += p.h;
    heights_.push_back(p.h);
  }
  d.W = static_cast<double>(y_max) - y_min;  // W = y_max - y_min (eq. 7)
  d.D = x_min;                                // D = min x (eq. 8)
  d.mean_h = sum / static_cast<double>(corridor_.size());
  double var = 0.0;
  for (const ObstaclePoint& p : corridor_) var += (p.h - d.mean_h) * (p.h - d.mean_h);
  d.std_h = std::sqrt(var / static_cast<double>(corridor_.size()));
  d.median_h = medianOf(heights_);
  // S = 3(mean - median) / std (eq. 9); a constant height profile (std ~ 0) is symmetric.
  d.S = d.std_h > 1e-9 ? 3.0 * (d.mean_h - d.median_h) / d.std_h : 0.0;
  side_heights_.clear();
  for (const ObstaclePoint& p : corridor_) if (p.y >= 0.0f) side_heights_.push_back(p.h);
  d.h_left = medianOf(side_heights_);
  side_heights_.clear();
  for (const ObstaclePoint& p : corridor_) if (p.y < 0.0f) side_heights_.push_back(p.h);
  d.h_right = medianOf(side_heights_);
}

// The paper's turning rule: skewed -> sign of S; symmetric -> away from the higher side.
void ObstacleSteering::chooseSide(SteeringDecision& d) const {
  d.skewed = std::abs(d.S) >= params_.tau_skew;
  if (d.skewed) {
    d.side = d.S > 0.0 ? 1 : -1;
    d.reason = fmt("skewed heights S=", d.S) + (d.side > 0 ? " > 0: turn left" : " < 0: turn right");
  } else if (d.h_left != d.h_right) {
    d.side = d.h_left > d.h_right ? -1 : 1;
    d.reason = fmt("symmetric heights |S|=", std::abs(d.S)) + fmt(", h_left=", d.h_left) +
               fmt(" h_right=", d.h_right) + (d.side > 0 ? ": turn left" : ": turn right");
  } else {
    d.side = params_.tie_side;
    d.reason = fmt("symmetric heights, equal sides h=", d.h_left) + ": tie_side";
  }
}

// Emergency on a CRITICAL slope: halt for halt_duration, then back up for backup_duration.
bool ObstacleSteering::emergency(const SlopeReading& slope, double now, SteeringDecision& d) {
  if (!std::isfinite(now)) now = emergency_start_;
  if (!in_emergency_ && slope.state == SlopeState::CRITICAL) {
    in_emergency_ = true;
    emergency_start_ = now;
  }
  if (!in_emergency_) return false;
  const double elapsed = std::max(0.0, now - emergency_start_);
  const std::string why = fmt("slope CRITICAL (theta=", slope.theta) + fmt(" > tau_crit=", slope.tau_crit) + ")";
  if (elapsed < params_.halt_duration) {
    d.action = SteeringDecision::EMERGENCY_HALT;
    d.v = 0.0;
    d.omega = 0.0;
    d.reason = "emergency halt: " + why;
    return true;
  }
  if (elapsed < params_.halt_duration + params_.backup_duration) {
    d.action = SteeringDecision::EMERGENCY_BACKUP;
    d.v = -params_.backup_speed;
    d.omega = 0.0;
    d.reason = "emergency back-up after halt";
    return true;
  }
  in_emergency_ = false;  // sequence done; a slope still CRITICAL starts a new one next cycle
  return false;
}

SteeringDecision ObstacleSteering::decide(const std::vector<ObstaclePoint>& points,
                                          const SlopeReading& slope, double now) {
  SteeringDecision d;
  describe(points, d);
  if (emergency(slope, now, d)) return d;
  d.v = params_.v_nominal;
  if (!d.obstacle) {
    d.reason = "no obstacle in the corridor (" + std::to_string(d.num_points) + " points)";
    return d;
  }
  if (params_.avoid_only_on_warn && slope.state != SlopeState::WARN) {
    d.reason = "obstacle ahead but slope NOMINAL (avoid_only_on_warn)";
    return d;
  }
  chooseSide(d);
  d.theta_turn = std::atan2(d.W, std::max(0.0, d.D));  // theta_turn = atan(W / D) (eq. 10)
  if (d.D < params_.escape_distance) {
    d.action = SteeringDecision::ESCAPE;
    d.v = params_.v_max;                                           // v = v_max (eq. 12)
    d.omega = d.side * params_.escape_omega_gain * params_.omega_base;  // omega = 5 omega_base (eq. 12)
    d.reason += fmt("; escape: D=", d.D) + fmt(" < ", params_.escape_distance);
    return d;
  }
  d.action = SteeringDecision::AVOID;
  d.v = params_.v_avoid;
  d.omega = d.side * std::min(params_.omega_max, params_.omega_base * d.theta_turn);  // eq. 11
  return d;
}

}  // namespace lidar_local_corrector
