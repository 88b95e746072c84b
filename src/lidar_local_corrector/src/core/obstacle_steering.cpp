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
  nonneg("side_reset_time", p.side_reset_time);
  nonneg("avoid_corridor_margin", p.avoid_corridor_margin);
  return err.str();
}

ObstacleSteering::ObstacleSteering(const ObstacleSteeringParams& params) { setParams(params); }

void ObstacleSteering::setParams(const ObstacleSteeringParams& params) {
  const std::string err = validate(params);
  if (!err.empty()) throw std::invalid_argument("ObstacleSteeringParams: " + err);
  params_ = params;
}

void ObstacleSteering::reset() {
  in_emergency_ = false;
  kept_side_ = 0;
}

// Fills W, D and the height statistics from the corridor points (eq. 7, 8, 9); counts the points in
// the flank (corridor_half_width < |y| <= flank_half_width) apart.
void ObstacleSteering::describe(const std::vector<ObstaclePoint>& points, double flank_half_width,
                                SteeringDecision& d) {
  corridor_.clear();
  d.half_width = flank_half_width;
  d.flank_points = 0;
  for (const ObstaclePoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.h)) continue;
    if (p.x < 0.0f || p.x > params_.lookahead_distance) continue;
    if (std::abs(p.h) < params_.min_obstacle_height) continue;
    const float ay = std::abs(p.y);
    if (ay <= params_.corridor_half_width) {
      corridor_.push_back(p);
    } else if (ay <= flank_half_width) {
      ++d.flank_points;
    }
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
  d.y_min = y_min;
  d.y_max = y_max;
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

// Side memory: while the same obstacle persists (the corridor not clear for side_reset_time) the side
// chosen when it appeared is kept, so the paper's per-cloud rule cannot flip the turn between clouds.
void ObstacleSteering::keepSide(double now, SteeringDecision& d) {
  if (params_.side_reset_time <= 0.0) return;
  if (kept_side_ != 0) {
    d.side = kept_side_;
    d.side_kept = true;
    d.reason += std::string("; side kept: ") + (kept_side_ > 0 ? "left" : "right") +
                fmt(" (until the corridor is clear for ", params_.side_reset_time) + " s)";
  } else {
    kept_side_ = d.side;
  }
  last_obstacle_time_ = now;
}

SteeringDecision ObstacleSteering::decide(const std::vector<ObstaclePoint>& points,
                                          const SlopeReading& slope, double now) {
  SteeringDecision d;
  if (kept_side_ != 0 && (!std::isfinite(now) || now < last_obstacle_time_ ||
                          now - last_obstacle_time_ > params_.side_reset_time)) {
    kept_side_ = 0;  // clear long enough (or time jumped back): the next obstacle is a new one
  }
  describe(points, params_.corridor_half_width + (kept_side_ != 0 ? params_.avoid_corridor_margin : 0.0), d);
  if (emergency(slope, now, d)) return d;
  d.v = params_.v_nominal;
  if (!d.obstacle && kept_side_ != 0 && d.flank_points >= params_.min_obstacle_points &&
      !(params_.avoid_only_on_warn && slope.state != SlopeState::WARN)) {
    // The obstacle avoided is now beside the vehicle (widened corridor only): keep the override and the
    // heading, so the path follower cannot steer back into it, until the flank is clear.
    d.action = SteeringDecision::AVOID;
    d.side = kept_side_;
    d.side_kept = true;
    d.v = params_.v_avoid;
    d.omega = 0.0;
    d.reason = "obstacle beside the vehicle (" + std::to_string(d.flank_points) + fmt(" points within |y| <= ", d.half_width) +
               " m): hold heading until the flank is clear";
    last_obstacle_time_ = now;
    return d;
  }
  if (!d.obstacle) {
    d.reason = "no obstacle in the corridor (" + std::to_string(d.num_points) + " points)";
    return d;
  }
  if (params_.avoid_only_on_warn && slope.state != SlopeState::WARN) {
    d.reason = "obstacle ahead but slope NOMINAL (avoid_only_on_warn)";
    return d;
  }
  chooseSide(d);
  keepSide(now, d);
  d.W_turn = !params_.clearance_width ? d.W
             : d.side > 0 ? std::max(0.0, d.y_max + params_.corridor_half_width)
                          : std::max(0.0, params_.corridor_half_width - d.y_min);
  d.theta_turn = std::atan2(d.W_turn, std::max(0.0, d.D));  // theta_turn = atan(W / D) (eq. 10)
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

std::string validate(const ObstacleMemoryParams& p) {
  std::ostringstream err;
  if (!(p.duration >= 0.0) || !std::isfinite(p.duration)) err << "memory duration must be >= 0 s (got " << p.duration << "); ";
  if (!(p.radius > 0.0) || !std::isfinite(p.radius)) err << "memory radius must be > 0 m (got " << p.radius << "); ";
  if (!(p.resolution > 0.0) || !std::isfinite(p.resolution) || p.radius / p.resolution > 2000.0)
    err << "memory resolution must be > 0 m and at least radius / 2000 (got " << p.resolution << "); ";
  if (!(p.min_height >= 0.0) || !std::isfinite(p.min_height)) err << "memory min_height must be >= 0 m; ";
  return err.str();
}

ObstacleMemory::ObstacleMemory(const ObstacleMemoryParams& params) { setParams(params); }

void ObstacleMemory::setParams(const ObstacleMemoryParams& params) {
  const std::string err = validate(params);
  if (!err.empty()) throw std::invalid_argument("ObstacleMemoryParams: " + err);
  params_ = params;
  side_ = params_.duration > 0.0 ? 2 * static_cast<int>(std::ceil(params_.radius / params_.resolution)) + 2 : 0;
  cells_.assign(static_cast<std::size_t>(side_) * side_, Cell());
  last_time_ = -1.0;
  stored_ = false;
}

void ObstacleMemory::clear() {
  if (!stored_) return;  // without a pose (no odometry TF) this runs every cloud: skip the empty grid
  for (Cell& c : cells_) c.t = -1.0;
  stored_ = false;
}

std::size_t ObstacleMemory::size(double now) const {
  std::size_t n = 0;
  for (const Cell& c : cells_) n += c.t >= 0.0 && c.t >= now - params_.duration;
  return n;
}

void ObstacleMemory::update(const std::vector<ObstaclePoint>& current, const Pose2D& pose, double now,
                            std::vector<ObstaclePoint>& merged) {
  merged.clear();
  merged.insert(merged.end(), current.begin(), current.end());
  if (cells_.empty()) return;
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw) || !std::isfinite(now) ||
      now < last_time_) {
    clear();  // no usable pose, or time went backwards (bag loop, simulator reset)
    last_time_ = std::isfinite(now) ? now : -1.0;
    return;
  }
  last_time_ = now;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw), res = params_.resolution;
  const double r2 = params_.radius * params_.radius;
  auto slot = [this](int kx, int ky) -> Cell& {
    const int ix = ((kx % side_) + side_) % side_, iy = ((ky % side_) + side_) % side_;
    return cells_[static_cast<std::size_t>(iy) * side_ + ix];
  };
  for (const ObstaclePoint& p : current) {  // base_link -> fixed frame cell
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.h)) continue;
    if (std::abs(p.h) < params_.min_height || p.x * p.x + p.y * p.y > r2) continue;
    const int kx = static_cast<int>(std::floor((pose.x + c * p.x - s * p.y) / res));
    const int ky = static_cast<int>(std::floor((pose.y + s * p.x + c * p.y) / res));
    Cell& cell = slot(kx, ky);
    cell = {kx, ky, p.h, now};
    stored_ = true;
  }
  const int kx0 = static_cast<int>(std::floor(pose.x / res)), ky0 = static_cast<int>(std::floor(pose.y / res));
  const int reach = static_cast<int>(std::ceil(params_.radius / res));
  for (int ky = ky0 - reach; ky <= ky0 + reach; ++ky) {  // remembered cells -> current base_link
    for (int kx = kx0 - reach; kx <= kx0 + reach; ++kx) {
      const Cell& cell = slot(kx, ky);
      if (cell.t < 0.0 || cell.t >= now || cell.t < now - params_.duration || cell.kx != kx || cell.ky != ky) continue;
      const double dx = (kx + 0.5) * res - pose.x, dy = (ky + 0.5) * res - pose.y;
      if (dx * dx + dy * dy > r2) continue;
      merged.push_back({static_cast<float>(c * dx + s * dy), static_cast<float>(-s * dx + c * dy), cell.h});
    }
  }
}

}  // namespace lidar_local_corrector
