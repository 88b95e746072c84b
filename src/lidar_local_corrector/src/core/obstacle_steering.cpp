// The paper's obstacle avoidance and adaptive steering (section III.B.3, eq. 7-12) and the emergency
// manoeuvre of Algorithm 1. The extensions beyond the paper are called at the points marked
// "extension" and live in steering_extensions.cpp.
#include "lidar_local_corrector/obstacle_steering.h"

#include "steering_extensions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector
{

using steering_extensions::withValue;

namespace
{

// Median of values (reordered in place); 0 for an empty set.
double medianOf(std::vector<float>& values)
{
  if (values.empty())
    return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1)
    return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<long>(mid));
  return 0.5 * (lower + upper);
}

}  // namespace

struct ObstacleSteering::Impl
{
  ObstacleSteeringParams params;
  std::vector<ObstaclePoint> corridor;  // reused buffers
  std::vector<float> heights;
  std::vector<float> side_heights;
  steering_extensions::SideMemory side_memory;  // extension: side_reset_time
  bool in_emergency = false;
  double emergency_start = 0.0;  // [s]

  void describeCorridor(const std::vector<ObstaclePoint>& points, SteeringDecision& d);
  void chooseSide(SteeringDecision& d) const;
  bool emergency(const SlopeReading& slope, double now, SteeringDecision& d);
  void command(SteeringDecision& d) const;
};

std::string toString(SteeringDecision::Action action)
{
  switch (action)
  {
    case SteeringDecision::NONE:
      return "NONE";
    case SteeringDecision::AVOID:
      return "AVOID";
    case SteeringDecision::ESCAPE:
      return "ESCAPE";
    case SteeringDecision::EMERGENCY_HALT:
      return "EMERGENCY_HALT";
    case SteeringDecision::EMERGENCY_BACKUP:
      return "EMERGENCY_BACKUP";
  }
  return "UNKNOWN";
}

std::string validate(const ObstacleSteeringParams& p)
{
  std::ostringstream err;
  auto positive = [&err](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      err << name << " must be a finite number > 0 (got " << v << "); ";
  };
  auto nonneg = [&err](const char* name, double v) {
    if (!(v >= 0.0) || !std::isfinite(v))
      err << name << " must be a finite number >= 0 (got " << v << "); ";
  };
  positive("lookahead_distance", p.lookahead_distance);
  positive("corridor_half_width", p.corridor_half_width);
  nonneg("min_obstacle_height", p.min_obstacle_height);
  if (p.min_obstacle_points < 1)
    err << "min_obstacle_points must be >= 1; ";
  nonneg("tau_skew", p.tau_skew);
  nonneg("omega_base", p.omega_base);
  nonneg("omega_max", p.omega_max);
  nonneg("v_nominal", p.v_nominal);
  nonneg("v_avoid", p.v_avoid);
  nonneg("v_max", p.v_max);
  nonneg("escape_distance", p.escape_distance);
  nonneg("escape_omega_gain", p.escape_omega_gain);
  if (p.tie_side != 1 && p.tie_side != -1)
    err << "tie_side must be +1 (left) or -1 (right); ";
  nonneg("halt_duration", p.halt_duration);
  nonneg("backup_duration", p.backup_duration);
  nonneg("backup_speed", p.backup_speed);
  nonneg("side_reset_time", p.side_reset_time);
  nonneg("avoid_corridor_margin", p.avoid_corridor_margin);
  return err.str();
}

ObstacleSteering::ObstacleSteering(const ObstacleSteeringParams& params) : impl_(std::make_unique<Impl>())
{
  setParams(params);
}
ObstacleSteering::~ObstacleSteering() = default;
ObstacleSteering::ObstacleSteering(ObstacleSteering&&) noexcept = default;
ObstacleSteering& ObstacleSteering::operator=(ObstacleSteering&&) noexcept = default;

const ObstacleSteeringParams& ObstacleSteering::params() const
{
  return impl_->params;
}

void ObstacleSteering::setParams(const ObstacleSteeringParams& params)
{
  const std::string err = validate(params);
  if (!err.empty())
    throw std::invalid_argument("ObstacleSteeringParams: " + err);
  impl_->params = params;
}

void ObstacleSteering::reset()
{
  impl_->in_emergency = false;
  impl_->side_memory.forget();
}

// The corridor's obstacle points (0 <= x <= lookahead_distance, |y| <= corridor_half_width,
// |h| >= min_obstacle_height, finite) and their W, D and height statistics (eq. 7, 8, 9).
void ObstacleSteering::Impl::describeCorridor(const std::vector<ObstaclePoint>& points, SteeringDecision& d)
{
  corridor.clear();
  for (const ObstaclePoint& p : points)
  {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.h))
      continue;
    if (p.x < 0.0f || p.x > params.lookahead_distance)
      continue;
    if (std::abs(p.h) < params.min_obstacle_height)
      continue;
    if (std::abs(p.y) <= params.corridor_half_width)
      corridor.push_back(p);
  }
  d.num_points = static_cast<int>(corridor.size());
  d.obstacle = d.num_points >= params.min_obstacle_points;
  if (!d.obstacle)
    return;
  float y_min = std::numeric_limits<float>::max(), y_max = -y_min, x_min = y_min;
  double sum = 0.0;
  heights.clear();
  for (const ObstaclePoint& p : corridor)
  {
    y_min = std::min(y_min, p.y);
    y_max = std::max(y_max, p.y);
    x_min = std::min(x_min, p.x);
    sum += p.h;
    heights.push_back(p.h);
  }
  d.W = static_cast<double>(y_max) - y_min;  // W = y_max - y_min (eq. 7)
  d.y_min = y_min;
  d.y_max = y_max;
  d.D = x_min;  // D = min x (eq. 8)
  d.mean_h = sum / static_cast<double>(corridor.size());
  double var = 0.0;
  for (const ObstaclePoint& p : corridor)
    var += (p.h - d.mean_h) * (p.h - d.mean_h);
  d.std_h = std::sqrt(var / static_cast<double>(corridor.size()));
  d.median_h = medianOf(heights);
  // S = 3(mean - median) / std (eq. 9); a constant height profile (std ~ 0) is symmetric.
  d.S = d.std_h > 1e-9 ? 3.0 * (d.mean_h - d.median_h) / d.std_h : 0.0;
  side_heights.clear();
  for (const ObstaclePoint& p : corridor)
    if (p.y >= 0.0f)
      side_heights.push_back(p.h);
  d.h_left = medianOf(side_heights);
  side_heights.clear();
  for (const ObstaclePoint& p : corridor)
    if (p.y < 0.0f)
      side_heights.push_back(p.h);
  d.h_right = medianOf(side_heights);
}

// The paper's turning decision: skewed (|S| >= tau) -> left if S > 0, right if S < 0; symmetric -> away
// from the higher side (h_L > h_R: right); equal sides (the paper leaves it open) -> tie_side.
void ObstacleSteering::Impl::chooseSide(SteeringDecision& d) const
{
  d.skewed = std::abs(d.S) >= params.tau_skew;
  if (d.skewed)
  {
    d.side = d.S > 0.0 ? 1 : -1;
    d.reason = withValue("skewed heights S=", d.S) + (d.side > 0 ? " > 0: turn left" : " < 0: turn right");
  }
  else if (d.h_left != d.h_right)
  {
    d.side = d.h_left > d.h_right ? -1 : 1;
    d.reason = withValue("symmetric heights |S|=", std::abs(d.S)) + withValue(", h_left=", d.h_left) +
               withValue(" h_right=", d.h_right) + (d.side > 0 ? ": turn left" : ": turn right");
  }
  else
  {
    d.side = params.tie_side;
    d.reason = withValue("symmetric heights, equal sides h=", d.h_left) + ": tie_side";
  }
}

// Algorithm 1's emergency manoeuvre on a CRITICAL slope: halt for halt_duration, then back up for
// backup_duration; true while the sequence runs (d filled).
bool ObstacleSteering::Impl::emergency(const SlopeReading& slope, double now, SteeringDecision& d)
{
  if (!std::isfinite(now))
    now = emergency_start;
  if (!in_emergency && slope.state == SlopeState::CRITICAL)
  {
    in_emergency = true;
    emergency_start = now;
  }
  if (!in_emergency)
    return false;
  const double elapsed = std::max(0.0, now - emergency_start);
  const std::string why =
      withValue("slope CRITICAL (theta=", slope.theta) + withValue(" > tau_crit=", slope.tau_crit) + ")";
  if (elapsed < params.halt_duration)
  {
    d.action = SteeringDecision::EMERGENCY_HALT;
    d.v = 0.0;
    d.omega = 0.0;
    d.reason = "emergency halt: " + why;
    return true;
  }
  if (elapsed < params.halt_duration + params.backup_duration)
  {
    d.action = SteeringDecision::EMERGENCY_BACKUP;
    d.v = -params.backup_speed;
    d.omega = 0.0;
    d.reason = "emergency back-up after halt";
    return true;
  }
  in_emergency = false;  // sequence done; a slope still CRITICAL starts a new one next cycle
  return false;
}

// The turn for the chosen side and d.W_turn: avoidance (eq. 10, 11), or the escape below
// escape_distance (eq. 12; the paper gives the escape no sign: the chosen side).
void ObstacleSteering::Impl::command(SteeringDecision& d) const
{
  d.theta_turn = std::atan2(d.W_turn, std::max(0.0, d.D));  // theta_turn = atan(W / D) (eq. 10)
  if (d.D < params.escape_distance)
  {
    d.action = SteeringDecision::ESCAPE;
    d.v = params.v_max;                                               // v = v_max (eq. 12)
    d.omega = d.side * params.escape_omega_gain * params.omega_base;  // omega = 5 omega_base (eq. 12)
    d.reason += withValue("; escape: D=", d.D) + withValue(" < ", params.escape_distance);
    return;
  }
  d.action = SteeringDecision::AVOID;
  d.v = params.v_avoid;
  d.omega = d.side * std::min(params.omega_max, params.omega_base * d.theta_turn);  // eq. 11
}

SteeringDecision ObstacleSteering::decide(const std::vector<ObstaclePoint>& points, const SlopeReading& slope,
                                          double now)
{
  namespace ext = steering_extensions;
  Impl& m = *impl_;
  const ObstacleSteeringParams& p = m.params;
  SteeringDecision d;
  m.side_memory.expire(now, p.side_reset_time);          // extension: side memory
  d.half_width = ext::flankHalfWidth(p, m.side_memory);  // extension: flank hold
  d.flank_points = ext::countFlankPoints(points, p, d.half_width);
  m.describeCorridor(points, d);  // eq. 7-9
  if (m.emergency(slope, now, d))
    return d;
  d.v = p.v_nominal;
  if (ext::holdFlank(p, m.side_memory, slope, now, d))
    return d;  // extension: flank hold
  if (!d.obstacle)
  {
    d.reason = "no obstacle in the corridor (" + std::to_string(d.num_points) + " points)";
    return d;
  }
  if (p.avoid_only_on_warn && slope.state != SlopeState::WARN)
  {
    d.reason = "obstacle ahead but slope NOMINAL (avoid_only_on_warn)";
    return d;
  }
  m.chooseSide(d);
  m.side_memory.apply(now, p.side_reset_time, d);  // extension: side memory
  d.W_turn = ext::turnWidth(p, d);                 // extension: clearance width
  m.command(d);                                    // eq. 10-12
  return d;
}

}  // namespace lidar_local_corrector
