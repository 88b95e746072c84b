// Local planner of the `fused` method (ROS-free core): A* (dem_global_planner's core, multi-goal
// AStar::planToAny) over the traversability cost with the observed hazards grown by half the vehicle
// width, from the robot to where the global path leaves the map (the global path's remaining length
// as each goal's exit cost); a speed limit to stop within the observed free distance ahead
// (v <= sqrt(2 a d)) and slower on slopes; and a small state machine for when no path exists:
// stop (NO_PATH), back out along the driven track (BACKING_OUT), replan every call, and after
// blocked_after_s without a path report BLOCKED (stopped) rather than wander.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dem_global_planner/astar.h"
#include "terrain_local_planner/traversability.h"

namespace terrain_local_planner
{
struct LocalPlannerParams
{
  // Vehicle (src/nanuk_description/urdf/nanuk.urdf: chassis 0.98 x 0.44 m, wheels 0.669 m apart outside).
  double inflation_radius_m = 0.45;          ///< observed hazards grown by this, metres: half the vehicle width
                                             ///< (0.335) plus the sweep of its front corners 15 deg off the path
                                             ///< heading (0.49 sin 15 + 0.335 cos 15 = 0.45); at 0.335 a vehicle
                                             ///< passing a mound on the tuning seeds grazed its hazard contour
  double narrow_inflation_radius_m = 0.345;  ///< when there is no path with inflation_radius_m, plan again with this
                                             ///< (half the 0.669 m width + 1 cm): a passage little wider than the
                                             ///< vehicle, taken straight and slowly, metres (0 = off)
  double narrow_speed_mps = 0.3;             ///< speed limit on such a path, m/s
  double narrow_measure_distance_m = 3.0;    ///< a passage measured too narrow farther than this from the robot is
                                             ///< approached (the narrow path up to this short of where it failed)
                                             ///< and measured again from there: from 9 m its faces' returns are
                                             ///< sparse (narrow 14 measured a 0.78 m passage 7 cm narrower there).
                                             ///< Nearer, or where one was refused from nearer, it is refused,
                                             ///< metres (0 = off: refused from anywhere)
  double narrow_closure_radius_m = 0.0;      ///< a passage refused as too narrow (nearer than
                                             ///< narrow_measure_distance_m, or anywhere when that is 0) is closed
                                             ///< by a disc of this radius round where its path failed, in
                                             ///< closedCells(): local_map/hazards gives the global planner's
                                             ///< overlay a lethal plug there, so that its replan goes round it
                                             ///< (without it, it blocks the route where the map is unobserved
                                             ///< beyond the passage). Off by default: a refusal is often a
                                             ///< passage measured a few cm too narrow, and closed it is final
                                             ///< (held-out narrow 904, 906: NO_ROUTE at the first replan, their
                                             ///< wall's one passage closed), metres (0 = off; e.g. 0.5)
  double narrow_centre_shift_m = 0.1;        ///< a narrow path's points move up to this far sideways to the middle
                                             ///< of the passage, where they keep narrow_inflation_radius_m from the
                                             ///< hazards' returns (a cell centre is up to half a cell off it);
                                             ///< the search then admits cells half a cell nearer, metres (0 = off)
  double clearance_radius_m = 1.0;           ///< beyond the inflation, cells this close to an observed hazard cost
                                             ///< extra (like costmap_2d's inflation decay): the path keeps its
                                             ///< distance where there is room and still takes a narrow gap, metres
  double clearance_cost = 2.0;               ///< extra cost at the inflation edge, falling linearly to 0 at
                                             ///< clearance_radius_m, dimensionless (0 = off)
  double footprint_front_m = 0.49;           ///< base_link to the vehicle's front, metres
  // Search.
  double cost_weight = 1.0;             ///< k of the A* step cost length * (1 + k C), dimensionless (>= 0)
  double start_snap_radius_m = 0.5;     ///< an impassable robot cell moves to the nearest traversable one
                                        ///< within this, metres (e.g. inflation reaching under the vehicle)
  double edge_margin_m = 0.5;           ///< goals stay this far inside the map edge, metres
  double exit_band_m = 2.0;             ///< global-path points this far (arc length) before the exit, or before
                                        ///< the path's end inside the map, are goals, metres
  double exit_spread_m = 4.0;           ///< cells of the inset map edge this close to the exit point are goals
                                        ///< too (a blocked exit can be left beside it), metres
  double off_path_exit_penalty = 2.0;   ///< their extra exit cost per metre from the exit point, dimensionless
  double keep_side_cost = 0.5;          ///< hysteresis: extra cost of cells away from the previous cycle's path,
                                        ///< rising linearly to this at keep_side_width_m from it, dimensionless
                                        ///< (0 = off): a plan keeps its side of an obstacle unless the other
                                        ///< side is clearly cheaper (issue 19: no swing from side to side)
  double keep_side_width_m = 1.0;       ///< distance from the previous path at which keep_side_cost is reached, m
  double corridor_half_width_m = 10.0;  ///< the search stays within this of the global path, metres (0 =
                                        ///< off): a detour round a hazard is local; a barrier across the
                                        ///< whole corridor ends in BLOCKED instead of a drive along it
                                        ///< looking for its end (when the robot is farther from the path,
                                        ///< its own distance + 1 m)
  // Speed.
  double max_speed_mps = 1.0;            ///< speed limit on open ground, m/s (vehicle: 1.0 m/s)
  double decel_mps2 = 1.0;               ///< braking assumed for the limit, m/s^2 (vehicle limit 1.5)
  double stop_margin_m = 0.2;            ///< left free in front of the vehicle after braking, metres
  double slope_speed_factor = 0.4;       ///< speed factor at the traversability's max_tip_deg, falling
                                         ///< linearly from 1 at 0 deg, dimensionless (0..1)
  double slope_lookahead_m = 2.0;        ///< slopes this far along the path slow the vehicle, metres
  double max_tip_deg = 25.0;             ///< slope of slope_speed_factor, degrees (= TraversabilityParams)
  double hazard_slow_radius_m = 0.7;     ///< a path passing this close to an observed hazard (cell centres) within
                                         ///< hazard_slow_lookahead_m: speed limit hazard_slow_speed_mps, and the
                                         ///< path follower's look-ahead shrinks with it, so it does not cut the
                                         ///< corner round a wall's end or a pit's rim (the disc inflation does
                                         ///< not hold a turning vehicle: a corner turned 56 deg reaches 0.59 m
                                         ///< sideways), metres (0 = off)
  double hazard_slow_speed_mps = 0.4;    ///< that speed limit, m/s
  double hazard_slow_lookahead_m = 2.0;  ///< hazards beside this much of the path ahead slow the vehicle, metres
  // No path.
  double stop_before_backout_s = 1.0;    ///< stand still this long before backing out, seconds
  double backout_distance_m = 1.0;       ///< back out this far along the driven track per attempt, metres
  double backout_speed_mps = 0.3;        ///< backing-out speed, m/s
  double backout_tolerance_m = 0.15;     ///< a track point this close counts as reached, metres
  double blocked_after_s = 10.0;         ///< no path for this long: BLOCKED, seconds
  double resume_free_distance_m = 5.0;   ///< BLOCKED ends on a path observed free for this far (or to its
                                         ///< end), metres: not on one through cells that aged out of view
                                         ///< into the unknown (they cost finite), which would drive the
                                         ///< vehicle back to the barrier it stopped before
  double track_spacing_m = 0.1;          ///< driven-track points at least this far apart, metres
  double track_length_m = 5.0;           ///< driven track kept, metres
  double max_standing_slope_deg = 10.0;  ///< without a path the vehicle does not stop on steeper ground (it slides):
                                         ///< a back-out goes on along the driven track to a cell at most this
                                         ///< steep; with none on the track it stops and says so, degrees (0 = off)
  // Approach to observe: with no way on, drive along the global path up to a stand-off from what blocks it
  // before stopping. From 8-10 m a passage little wider than the vehicle reads closed (face returns a cell
  // outside the wall); from a metre it can be resolved. Ends for good (until a real path) once reached.
  double approach_standoff_m = 1.0;     ///< approach goals keep this far from all but observed ground, m (0 = off)
  double approach_min_advance_m = 0.5;  ///< an approach must get at least this far on along the path, metres
  double approach_speed_mps = 0.8;      ///< speed limit while approaching, m/s (the free distance ahead limits it too)
  double approach_shadow_m = 1.5;       ///< unobserved cells reached from an observed hazard through unobserved cells
                                        ///< within this count as hazards for the approach (a trench's unseen near
                                        ///< rim and floor); other unobserved cells (the bands between the LiDAR's
                                        ///< ring lines) may be crossed, metres
};

enum class PlannerState : std::uint8_t
{
  kOk = 0,          ///< a path: follow it at speed_limit_mps
  kNoPath = 1,      ///< no path: stopped, replanning
  kBackingOut = 2,  ///< no path: reversing along the driven track (path, reverse = true)
  kBlocked = 3,     ///< no path for blocked_after_s: stopped, waiting (a path found later resumes OK)
};
const char* toString(PlannerState s);

struct LocalPlan
{
  PlannerState state = PlannerState::kNoPath;
  std::vector<Eigen::Vector2d> path;  ///< odom, from the robot: the plan (OK) or the track to reverse along
                                      ///< (BACKING_OUT); empty otherwise
  bool reverse = false;               ///< drive the path backwards (BACKING_OUT)
  double speed_limit_mps = 0.0;       ///< 0 when stopped
  double free_distance_m = 0.0;       ///< path length from the robot over observed traversable cells, metres
  double max_slope_deg = 0.0;         ///< steepest cell within slope_lookahead_m along the path, degrees
  /// nearest observed hazard (cell centre) to the path within hazard_slow_lookahead_m, when nearer than
  /// hazard_slow_radius_m (+inf otherwise), metres
  double hazard_distance_m = std::numeric_limits<double>::infinity();
  double cost = std::numeric_limits<double>::infinity();  ///< A* cost + exit cost, metres-equivalent
  std::size_t expansions = 0;                             ///< A* expansions
  std::size_t goals = 0;                                  ///< exit goals given to the A*
  std::string reason;                                     ///< why there is no path ("" when OK)
  bool approach = false;  ///< OK, but only approaching what blocks the way to observe it (approach_standoff_m)
};

class LocalPlanner
{
public:
  /// Throws std::invalid_argument naming the bad parameter.
  explicit LocalPlanner(const LocalPlannerParams& params = LocalPlannerParams());

  /// One planning cycle at time `now` (seconds): robot position and the global path (odom, metres,
  /// in driving order). The grid is the Traversability output for the map around the robot.
  LocalPlan plan(const TraversabilityGrid& grid, const Eigen::Vector2d& robot, double now,
                 const std::vector<Eigen::Vector2d>& global_path);

  /// Braking distance from `speed_mps` at decel_mps2 (what Traversability::compute takes), metres.
  double stoppingDistance(double speed_mps) const;

  /// Forgets the state machine and the driven track.
  void reset();

  /// A new global route: the no-path episode (and BLOCKED) ends, the driven track is kept for backing out.
  void newRoute();

  /// The cost grid the last plan searched (grid order, +inf = impassable incl. inflation): the local
  /// cost map to publish.
  const std::vector<float>& plannedCost() const { return cost_; }
  const std::vector<dem_global_planner::ExitGoal>& lastGoals() const { return goals_; }
  /// Where narrow passages were refused (odom, metres), until reset().
  const std::vector<Eigen::Vector2d>& refusedPassages() const { return refused_; }
  /// The grid's cells (grid.index) within narrow_closure_radius_m of a refused passage: lethal for the global
  /// planner (they close it in its overlay), whatever was observed there.
  std::vector<std::size_t> closedCells(const TraversabilityGrid& grid) const;
  const LocalPlannerParams& params() const { return params_; }
  PlannerState state() const { return state_; }
  const std::deque<Eigen::Vector2d>& track() const { return track_; }

private:
  void inflate(const TraversabilityGrid& grid, double hard_radius_m, bool clearance = true);
  // The narrow search's cost_: hazards grown by hard_radius_m, the clearance cost from full_cost_.
  void narrowCost(const TraversabilityGrid& grid, double hard_radius_m);
  // path_distance_ from the global path; returns the corridor half width to use, metres (+inf: off).
  double corridorHalfWidth(const TraversabilityGrid& grid, const Eigen::Vector2d& robot,
                           const std::vector<Eigen::Vector2d>& global_path);
  // search_cost_ = cost_, impassable beyond the corridor, + keep_side_cost by the distance from the previous
  // plan (previous_distance_) when keep_side.
  void searchCost(const TraversabilityGrid& grid, double corridor_half_m, bool keep_side);
  // Fills goals_ from the global path; returns "" or why there are none.
  std::string exitGoals(const TraversabilityGrid& grid, const Eigen::Vector2d& robot,
                        const std::vector<Eigen::Vector2d>& global_path);
  // With no way on: a path to the farthest global-path cell ahead that is observed free and approach_standoff_m
  // from observed hazards and their shadows (full inflation); false when there is none approach_min_advance_m on.
  bool approach(const TraversabilityGrid& grid, const dem_global_planner::Cell& start, LocalPlan& out);
  // hazard_distance_ = 0 on observed hazards (and lethal priors) and on the unobserved cells within
  // approach_shadow_m of them through unobserved cells; +inf elsewhere. True when there is any.
  bool markShadows(const TraversabilityGrid& grid);
  void limitSpeed(const TraversabilityGrid& grid, LocalPlan& plan) const;
  // hazard_slow_radius_m: the nearest hazard to the path's first hazard_slow_lookahead_m, metres (+inf: none within).
  double hazardNearPath(const TraversabilityGrid& grid, const std::vector<Eigen::Vector2d>& path) const;
  void recordTrack(const Eigen::Vector2d& robot);
  bool observedFree(const LocalPlan& plan) const;  // free_distance_m covers resume_free_distance_m (or the path)
  LocalPlan noPath(const TraversabilityGrid& grid, const Eigen::Vector2d& robot, double now, std::string reason);
  double slopeAt(const TraversabilityGrid& grid, const Eigen::Vector2d& p) const;  // degrees, 0 outside the grid
  bool standable(const TraversabilityGrid& grid, const Eigen::Vector2d& p) const;  // max_standing_slope_deg
  void backOut(const Eigen::Vector2d& robot, double now, LocalPlan& out);

  LocalPlannerParams params_;
  dem_global_planner::AStar astar_;
  std::vector<float> cost_;
  std::vector<float> search_cost_;         // cost_ limited to the corridor (what the A* searches)
  std::vector<float> path_distance_;       // distance of each cell from the global path, metres (reused)
  std::vector<float> previous_distance_;   // distance of each cell from the previous plan, cells (reused)
  std::vector<Eigen::Vector2d> previous_;  // the previous cycle's plan (odom), empty after a cycle without one
  // Offsets from a hazard cell, by the distance d of their centre from its centre: disc_ within the inflation
  // less half a cell's diagonal (lethal wherever in the hazard cell its returns lie), ring_ within half a
  // diagonal of the inflation (lethal when within it of the hazard: its centre, or its obstacle hull), soft_disc_
  // beyond the ring, out to the clearance radius.
  std::vector<std::pair<int, int>> disc_;
  struct RingCell
  {
    int dr, dc;
    float d;     // centre to centre, metres
    float cost;  // clearance cost where it is not lethal
  };
  std::vector<RingCell> ring_;
  struct SoftCell
  {
    int dr, dc;
    float cost;  // clearance cost at this offset
  };
  std::vector<SoftCell> soft_disc_;
  void inflateRing(const TraversabilityGrid& grid, int r, int c, double hard, bool clearance);
  // After narrowCost: the cells the full inflation closed (full_cost_) stay closed unless hazards hem them on opposite
  // sides (a passage, its mouth): along a single wall the vehicle keeps the full inflation (its corners'
  // sweep), so a narrow path meets a passage through its mouth instead of along the wall's face; within a
  // vehicle length of the robot (cell `robot`) the narrow inflation holds: it may stand nearer already.
  void keepOneSidedClosed(const TraversabilityGrid& grid, const dem_global_planner::Cell& robot);
  std::vector<float> full_cost_;  // cost_ of the full inflation while the narrow one is searched (reused)
  // narrow_centre_shift_m: moves the path's points (beyond a vehicle length from the first, where it stands)
  // to the middle of the passage; false where one cannot keep narrow_inflation_radius_m (`why` says where).
  // `failed_at`: the index of the path point where it could not.
  bool centreInPassage(const TraversabilityGrid& grid, std::vector<Eigen::Vector2d>& path, std::string& why,
                       std::size_t& failed_at) const;
  // narrow_measure_distance_m: the narrow path cut where it comes within that of `at`, its point too narrow,
  // when `at` lies farther than that from the robot and no passage was refused near it; false (the path as it
  // was) otherwise.
  bool approachToMeasure(const Eigen::Vector2d& robot, const Eigen::Vector2d& at,
                         std::vector<Eigen::Vector2d>& path) const;
  bool refusedNear(const Eigen::Vector2d& at) const;  // a refusal within kSamePassageM: the same passage
  void refuse(const Eigen::Vector2d& at);             // remembers a refused passage (once per passage)
  std::vector<Eigen::Vector2d> refused_;              // where passages were refused (cleared by reset())
  double disc_res_ = 0.0;                             // resolution the discs were built for, metres
  double disc_hard_ = 0.0;                            // hard radius they were built for, metres
  std::vector<float> extra_;                          // clearance cost per cell (reused)
  std::vector<dem_global_planner::ExitGoal> goals_;
  struct RouteSample
  {
    int row, col;
    double s;  // arc length from the robot's nearest point of the global path, metres
  };
  std::vector<RouteSample> route_;      // the global path's cells inside the inset map, from the robot on (exitGoals)
  double route_remaining_ = 0.0;        // the global path's length from the robot's nearest point, metres
  std::vector<float> hazard_distance_;  // cells to the nearest observed hazard or shadow (approach; reused)
  std::vector<int> shadow_queue_;       // cells of the shadow search (reused)
  bool approach_done_ = false;          // an approach ended: no more until a real path (or a new route)
  PlannerState state_ = PlannerState::kNoPath;
  bool episode_ = false;               // in an episode without a path (NO_PATH, BACKING_OUT or BLOCKED)
  double no_path_since_ = 0.0;         // when the current episode began, seconds
  double stopped_since_ = 0.0;         // when the vehicle last stopped (episode start or end of a back-out)
  std::size_t backout_points_ = 0;     // track points (newest first) the current back-out still drives to
  std::deque<Eigen::Vector2d> track_;  // driven positions, oldest first
};

}  // namespace terrain_local_planner
