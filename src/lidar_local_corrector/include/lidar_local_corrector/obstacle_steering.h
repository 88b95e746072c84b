// Obstacle avoidance and adaptive steering (paper section III.B.3, eq. 7-12): pits and bumps in the
// corridor ahead are described by their width W, distance D and the skewness S of their heights; the side
// and the turn rate follow the paper's rules; escape below D_escape; emergency manoeuvre on a CRITICAL
// slope (Algorithm 1). The paper's rule is src/core/obstacle_steering.cpp; three extensions for closed
// loop (side memory, flank hold, clearance width; off by default) are src/core/steering_extensions.cpp.
// ROS-free.
#pragma once

#include "lidar_local_corrector/obstacle_point.h"
#include "lidar_local_corrector/slope_monitor.h"

#include <memory>
#include <string>
#include <vector>

namespace lidar_local_corrector
{

struct ObstacleSteeringParams
{
  // --- The paper's rule (eq. 7-12, Algorithm 1) ---
  double lookahead_distance = 4.0;    // corridor ahead: 0 <= x <= this [m] (the paper's "ahead" is vague)
  double corridor_half_width = 0.75;  // corridor: |y| <= this [m] (half the vehicle width plus margin)
  double min_obstacle_height = 0.15;  // |h| below this is not an obstacle [m] (a traversable bump)
  int min_obstacle_points = 5;        // fewer obstacle points in the corridor: no obstacle
  double tau_skew = 0.2;              // tau: |S| >= tau is a skewed distribution (eq. 9)
  double omega_base = 0.5;            // omega_base: nominal turn rate [rad/s] per rad of theta_turn (eq. 11)
  double omega_max = 1.0;             // omega_max: turn-rate limit of the avoidance turn [rad/s] (eq. 11)
  double v_nominal = 0.5;             // forward speed when nothing is ahead [m/s]
  double v_avoid = 0.3;               // forward speed while avoiding [m/s]
  double v_max = 1.0;                 // escape speed (eq. 12) [m/s]
  double escape_distance = 0.5;       // D_escape: D below this triggers the escape (eq. 12) [m]
  double escape_omega_gain = 5.0;     // escape turn rate = this * omega_base (eq. 12) [-]
  int tie_side = 1;                   // side when |S| < tau and h_left == h_right: +1 left, -1 right
  bool avoid_only_on_warn = false;    // true: avoid only when the slope state is WARN (Algorithm 1
                                      // literally); false: avoid whenever an obstacle is in the corridor
  // Emergency on a CRITICAL slope: halt, then back up, then hand back to the normal rules.
  double halt_duration = 1.0;    // seconds of standstill [s]
  double backup_duration = 2.0;  // seconds of reversing after the halt [s]
  double backup_speed = 0.3;     // reversing speed (v = -this) [m/s]
  // --- Extensions (not in the paper, whose rules are per cloud: its side can flip between clouds as S
  // changes sign). The defaults (0, false) are the paper's per-cloud behaviour. ---
  double side_reset_time = 0.0;        // the side chosen for an obstacle is kept until the corridor has been
                                       // clear for this long [s]; 0 = choose afresh every cloud (the paper)
  double avoid_corridor_margin = 0.0;  // while a side is kept, obstacle points up to this beyond the corridor
                                       // (the flank) keep the override, heading held (omega = 0), until the
                                       // obstacle is clear of the vehicle's side; W, D, S use the corridor [m]
  bool clearance_width = false;        // W in eq. 10 = the lateral shift that clears the obstacle on the chosen
                                       // side (y_max + corridor_half_width turning left, corridor_half_width -
                                       // y_min turning right) instead of y_max - y_min: a sliver of pit dead
                                       // ahead then still gives a strong turn (false = the paper's W)
};

struct SteeringDecision
{
  enum Action
  {
    NONE = 0,
    AVOID = 1,
    ESCAPE = 2,
    EMERGENCY_HALT = 3,
    EMERGENCY_BACKUP = 4
  };
  bool obstacle = false;    // enough obstacle points in the corridor
  int num_points = 0;       // obstacle points in the corridor
  double W = 0.0;           // y_max - y_min of the obstacle points [m] (eq. 7)
  double y_min = 0.0;       // rightmost obstacle point [m]
  double y_max = 0.0;       // leftmost obstacle point [m]
  double W_turn = 0.0;      // the width in eq. 10: W, or the clearance width (clearance_width) [m]
  double D = 0.0;           // min x of the obstacle points [m] (eq. 8)
  int flank_points = 0;     // obstacle points beside the corridor, within the widened half width [count]
  double half_width = 0.0;  // half width of the flank test (widened while a side is kept) [m]
  bool side_kept = false;   // the side is the one kept from an earlier cloud (side_reset_time)
  double mean_h = 0.0;      // mean height [m]
  double median_h = 0.0;    // median height [m]
  double std_h = 0.0;       // population standard deviation of the heights [m]
  double S = 0.0;           // Pearson skewness 3(mean - median)/std (eq. 9); 0 when std == 0
  double h_left = 0.0;      // median height of the points with y >= 0 [m] (0 when none)
  double h_right = 0.0;     // median height of the points with y < 0 [m] (0 when none)
  bool skewed = false;      // |S| >= tau_skew
  int side = 0;             // +1 left, -1 right, 0 none
  double theta_turn = 0.0;  // atan(W / D) (eq. 10) [rad]
  double v = 0.0;           // commanded forward speed [m/s]
  double omega = 0.0;       // commanded yaw rate [rad/s], positive = left (REP-103)
  Action action = NONE;
  std::string reason;  // one line explaining the decision
};
std::string toString(SteeringDecision::Action action);

class ObstacleSteering
{
public:
  explicit ObstacleSteering(const ObstacleSteeringParams& params = ObstacleSteeringParams());
  ~ObstacleSteering();
  ObstacleSteering(ObstacleSteering&&) noexcept;
  ObstacleSteering& operator=(ObstacleSteering&&) noexcept;

  void setParams(const ObstacleSteeringParams& params);  // throws std::invalid_argument (names the field)
  const ObstacleSteeringParams& params() const;

  // points: non-ground points in base_link with heights above the ground plane (any extent; the
  // corridor is selected here). now: a monotonic time [s] driving the emergency halt / back-up timers
  // and the side memory. Never returns NaN: degenerate inputs (no points, std = 0, D <= 0, NaN points)
  // give defined values.
  SteeringDecision decide(const std::vector<ObstaclePoint>& points, const SlopeReading& slope, double now);
  void reset();  // leaves any emergency sequence and forgets the kept side

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string validate(const ObstacleSteeringParams& params);

}  // namespace lidar_local_corrector
