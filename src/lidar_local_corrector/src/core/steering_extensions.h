// The steering's extensions beyond the paper (README_core.md, "Closed-loop additions"), each behind a
// parameter of ObstacleSteeringParams that is off by default: side memory (side_reset_time), flank hold
// (avoid_corridor_margin) and clearance width (clearance_width). Internal to the core; the paper's rule
// that calls them is obstacle_steering.cpp.
#pragma once

#include "lidar_local_corrector/obstacle_steering.h"

#include <string>
#include <vector>

namespace lidar_local_corrector
{
namespace steering_extensions
{

// `label` followed by `value` at 3 significant digits: the numbers in a decision's reason.
std::string withValue(const char* label, double value);

// Side memory (side_reset_time > 0): while the same obstacle persists (the corridor not clear for
// side_reset_time) the side chosen when it appeared is kept, so the paper's per-cloud rule cannot flip
// the turn between clouds as S changes sign.
class SideMemory
{
public:
  // Forgets the kept side once the corridor has been clear for longer than reset_time, or when time is
  // not finite or went back (the next obstacle is then a new one).
  void expire(double now, double reset_time);
  bool holding() const { return kept_side_ != 0; }
  int side() const { return kept_side_; }
  // After the paper's rule chose d.side: the kept side replaces it, else d.side is kept from now on.
  void apply(double now, double reset_time, SteeringDecision& d);
  void refresh(double now) { last_obstacle_time_ = now; }  // the kept obstacle is still there
  void forget() { kept_side_ = 0; }

private:
  int kept_side_ = 0;                // side kept for the current obstacle (0: none)
  double last_obstacle_time_ = 0.0;  // when the corridor last held the obstacle [s]
};

// Flank hold (avoid_corridor_margin): half width of the flank test, the corridor widened by the margin
// while a side is kept.
double flankHalfWidth(const ObstacleSteeringParams& params, const SideMemory& side);

// Obstacle points beside the corridor (corridor_half_width < |y| <= flank_half_width) that pass the
// corridor's other tests (finite, 0 <= x <= lookahead_distance, |h| >= min_obstacle_height).
int countFlankPoints(const std::vector<ObstaclePoint>& points, const ObstacleSteeringParams& params,
                     double flank_half_width);

// Flank hold: when the corridor is clear but the obstacle avoided (a side kept) is now beside the vehicle,
// fills d with AVOID and the heading held (omega = 0), so the path follower cannot steer back into it,
// and returns true. d.obstacle and d.flank_points must be filled.
bool holdFlank(const ObstacleSteeringParams& params, SideMemory& side, const SlopeReading& slope, double now,
               SteeringDecision& d);

// Clearance width (clearance_width): the width in eq. 10, W, or the lateral shift that clears the obstacle
// on the chosen side (y_max + corridor_half_width turning left, corridor_half_width - y_min turning right).
double turnWidth(const ObstacleSteeringParams& params, const SteeringDecision& d);

}  // namespace steering_extensions
}  // namespace lidar_local_corrector
