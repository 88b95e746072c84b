#include "steering_extensions.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace lidar_local_corrector
{
namespace steering_extensions
{

std::string withValue(const char* label, double value)
{
  std::ostringstream s;
  s.precision(3);
  s << label << value;
  return s.str();
}

void SideMemory::expire(double now, double reset_time)
{
  if (kept_side_ != 0 && (!std::isfinite(now) || now < last_obstacle_time_ || now - last_obstacle_time_ > reset_time))
  {
    kept_side_ = 0;
  }
}

void SideMemory::apply(double now, double reset_time, SteeringDecision& d)
{
  if (reset_time <= 0.0)
    return;
  if (kept_side_ != 0)
  {
    d.side = kept_side_;
    d.side_kept = true;
    d.reason += std::string("; side kept: ") + (kept_side_ > 0 ? "left" : "right") +
                withValue(" (until the corridor is clear for ", reset_time) + " s)";
  }
  else
  {
    kept_side_ = d.side;
  }
  last_obstacle_time_ = now;
}

double flankHalfWidth(const ObstacleSteeringParams& p, const SideMemory& side)
{
  return p.corridor_half_width + (side.holding() ? p.avoid_corridor_margin : 0.0);
}

int countFlankPoints(const std::vector<ObstaclePoint>& points, const ObstacleSteeringParams& p, double flank_half_width)
{
  if (!(flank_half_width > p.corridor_half_width))
    return 0;
  int n = 0;
  for (const ObstaclePoint& pt : points)
  {
    if (!std::isfinite(pt.x) || !std::isfinite(pt.y) || !std::isfinite(pt.h))
      continue;
    if (pt.x < 0.0f || pt.x > p.lookahead_distance)
      continue;
    if (std::abs(pt.h) < p.min_obstacle_height)
      continue;
    const float ay = std::abs(pt.y);
    n += ay > p.corridor_half_width && ay <= flank_half_width;
  }
  return n;
}

bool holdFlank(const ObstacleSteeringParams& p, SideMemory& side, const SlopeReading& slope, double now,
               SteeringDecision& d)
{
  if (d.obstacle || !side.holding() || d.flank_points < p.min_obstacle_points)
    return false;
  if (p.avoid_only_on_warn && slope.state != SlopeState::WARN)
    return false;
  d.action = SteeringDecision::AVOID;
  d.side = side.side();
  d.side_kept = true;
  d.v = p.v_avoid;
  d.omega = 0.0;
  d.reason = "obstacle beside the vehicle (" + std::to_string(d.flank_points) +
             withValue(" points within |y| <= ", d.half_width) + " m): hold heading until the flank is clear";
  side.refresh(now);
  return true;
}

double turnWidth(const ObstacleSteeringParams& p, const SteeringDecision& d)
{
  if (!p.clearance_width)
    return d.W;
  return d.side > 0 ? std::max(0.0, d.y_max + p.corridor_half_width) : std::max(0.0, p.corridor_half_width - d.y_min);
}

}  // namespace steering_extensions
}  // namespace lidar_local_corrector
