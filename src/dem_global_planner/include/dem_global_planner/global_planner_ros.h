// The global planner ROS wrapper: loads a cost-map bundle, publishes it, plans with the A* core, and
// reports its health on /diagnostics (diagnostic_updater; what each status means: README_node.md).
// Used by both global_planner_node and the GlobalPlannerNodelet (the same class, given NodeHandles).
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/GetPlan.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "dem_global_planner/astar.h"
#include "dem_global_planner/costmap_bundle.h"
#include "dem_global_planner/observed_overlay.h"
#include "dem_global_planner/occupancy_grid_bundle.h"
#include "dem_global_planner/path_straightening.h"

namespace dem_global_planner
{
struct GlobalPlannerRosParams
{
  std::string bundle;                     ///< cost-map bundle directory (or its costmap.tif); or empty and map_topic
  std::string map_topic;                  ///< with no bundle: plan on this latched OccupancyGrid (map_server's `map`;
                                          ///< 0-99 cost, 100 lethal, -1 unknown = not traversable), waited for
  double cost_weight = 1.0;               ///< k in the A* step cost, dimensionless (>= 0)
  bool snap_to_traversable = false;       ///< move an untraversable start/goal to the nearest traversable cell
  double snap_radius_m = 50.0;            ///< largest snapping distance, metres
  double local_costmap_size_m = 30.0;     ///< side of the square local_costmap around the robot, metres
  double local_costmap_rate_hz = 1.0;     ///< local_costmap publishing rate, Hz (0 = off)
  std::string map_frame = "map";          ///< frame of the cost map, the paths and the grids
  std::string robot_frame = "base_link";  ///< robot frame looked up in TF for the start and local_costmap
  double tf_timeout_s = 0.5;              ///< how long a goal or plan request waits for TF, seconds
  double pose_max_age_s = 1.0;            ///< diagnostics: a robot pose (TF) older than this is stale, seconds
  double filled_cost_penalty = 1.0;       ///< added to the [0,1] cost of cells filled over DEM voids, cost units
  bool filled_traversable = true;         ///< false: cells filled over DEM voids are not traversable
  bool path_straightening = true;         ///< any-angle post-pass over the A* path (path_straightening.h); the
                                          ///< published path is densified to poses at most one cell apart
  // Replanning round what the vehicle saw (service `replan`, std_srvs/Trigger; DESIGN.md section 10).
  std::string observed_topic = "local_map/hazards";  ///< the local planner's hazards, uninflated (OccupancyGrid,
                                                     ///< 100 = lethal), merged into the overlay at each replan
  double overlay_clear_radius_m = 1.0;  ///< overlay cells this close to the vehicle are cleared before a replan
                                        ///< (the inflation of a wall beside it reaches under it), metres
  double same_route_tolerance_m = 1.0;  ///< a replanned route within this of the old one everywhere is the
                                        ///< same route (the reply says SAME_ROUTE), metres
};

/// Reads the private parameters (see README_node.md); throws std::runtime_error on invalid values.
GlobalPlannerRosParams loadGlobalPlannerParams(const ros::NodeHandle& pnh);

constexpr int8_t kOccupancyUnknown = -1;  ///< outside the DEM region (ROS: unknown)
constexpr int8_t kOccupancyLethal = 100;  ///< inside the region but not traversable (ROS: lethal)
constexpr int8_t kOccupancyMaxCost = 99;  ///< the highest traversable cost

/// OccupancyGrid value of a cell: -1 outside the DEM region (unknown), 100 not traversable (lethal, NaN
/// cost), else round(99 * cost) clamped to 0..99 (cost = the searched cost, penalty included).
int8_t occupancyOf(float cost, bool inside_region);

/// The cost the A* searches: the bundle's cost, plus filled_cost_penalty on cells filled over DEM voids
/// (NaN there when filled_traversable is false).
std::vector<float> searchCost(const CostmapBundle& bundle, double filled_cost_penalty, bool filled_traversable);

class GlobalPlanner
{
public:
  /// Loads the bundle and advertises everything; throws std::runtime_error with the reason on failure.
  GlobalPlanner(ros::NodeHandle nh, ros::NodeHandle pnh);

private:
  /// Everything that needs the cost map: the A*, the grids, the publishers, the diagnostics.
  void initialise();
  void onMap(const nav_msgs::OccupancyGridConstPtr& map);
  void onObserved(const nav_msgs::OccupancyGridConstPtr& grid);
  bool onReplan(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  /// Like replan, but the followed route is kept (SAME_ROUTE) while no observed obstacle lies on it.
  bool onCheckRoute(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool replan(bool keep_clear_route, std_srvs::Trigger::Response& res);
  /// The followed route, from its pose nearest the robot on, crosses no observed-obstacle cell.
  bool routeClear(const geometry_msgs::PoseStamped& robot) const;
  /// Merges the latest observed grid into the overlay (TF map <- its frame at its stamp); false + why on failure.
  bool mergeObserved(std::string& why);
  bool sameRoute(const nav_msgs::Path& a, const nav_msgs::Path& b) const;
  /// The last merged grid's value at a map point (-1: unobserved, -2: outside it or no grid yet).
  int observedAt(double x, double y) const;
  /// Blocks, in the overlay, the stretch of the route where the observed grid does not hold it free; false
  /// when the route is free as far as the grid reaches.
  bool blockWhereNotPassable(const nav_msgs::Path& path, const geometry_msgs::PoseStamped& robot);
  /// A new goal (move_base_simple/goal or make_plan): what replans go to, with a cleared overlay.
  void newMission(const geometry_msgs::PoseStamped& goal);
  /// What the diagnostics report (guarded by status_mutex_: the nodelet's callbacks may run in parallel).
  struct Status
  {
    ros::Time last_goal;         // when the last goal or make_plan request arrived (zero: none yet)
    std::string last_goal_from;  // "move_base_simple/goal" or "make_plan"
    std::size_t plans_ok = 0, plans_failed = 0;
    bool last_ok = false;
    std::string last_outcome;                              // the last plan's summary, or why it failed
    double last_planning_ms = 0.0, max_planning_ms = 0.0;  // wall time of the A* call, milliseconds
    std::string local_costmap_why;                         // why the last local_costmap was not published ("" = it was)
    std::size_t replans = 0, replans_no_route = 0;         // replan requests served, and those without a route
    std::string last_replan;                               // the last replan's reply
    std::size_t overlay_cells = 0;                         // lethal cells of the overlay after the last replan
  };

  void onGoal(const geometry_msgs::PoseStampedConstPtr& goal);
  bool onMakePlan(nav_msgs::GetPlan::Request& req, nav_msgs::GetPlan::Response& res);
  void onLocalTimer(const ros::TimerEvent&);

  bool robotPose(const ros::Duration& timeout, geometry_msgs::PoseStamped& pose, std::string& why) const;
  bool toMapFrame(const geometry_msgs::PoseStamped& in, geometry_msgs::PoseStamped& out, std::string& why) const;
  bool cellOf(const geometry_msgs::PoseStamped& pose, const char* what, Cell& cell, std::string& why) const;
  /// Plans between two poses in the map frame; goal_tolerance_m > 0 lets an untraversable goal move.
  /// `why` gets the reason of a failure, or the path's summary on success; planning_ms the A* wall time.
  bool plan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal, double goal_tolerance_m,
            nav_msgs::Path& path, std::string& why, double& planning_ms, const std::vector<float>* cost = nullptr);
  /// Poses at the centres of `cells`; with `densify`, consecutive cells joined by straight segments sampled at
  /// most one cell (resolution_m) apart, so followers see the spacing of an 8-connected path.
  nav_msgs::Path toPath(const std::vector<Cell>& cells, bool densify, const geometry_msgs::PoseStamped& goal) const;
  void buildGlobalGrid();
  void setUpDiagnostics();
  void recordGoal(const char* from);
  void recordPlan(bool ok, const std::string& outcome, double planning_ms);
  void diagnoseGoal(diagnostic_updater::DiagnosticStatusWrapper& status);
  void diagnoseRobotPose(diagnostic_updater::DiagnosticStatusWrapper& status);
  void diagnosePlanning(diagnostic_updater::DiagnosticStatusWrapper& status);
  void diagnoseGlobalCostmap(diagnostic_updater::DiagnosticStatusWrapper& status);
  void diagnoseLocalCostmap(diagnostic_updater::DiagnosticStatusWrapper& status);
  void diagnoseReplanning(diagnostic_updater::DiagnosticStatusWrapper& status);

  ros::NodeHandle nh_;
  GlobalPlannerRosParams params_;
  bool ready_ = false;  // the cost map is loaded (at once from a bundle, or when map_topic first arrives)
  CostmapBundle bundle_;
  std::unique_ptr<ObservedOverlay> overlay_;  // observed obstacles of this mission, in bundle_'s grid
  std::mutex overlay_mutex_;                  // guards overlay_, replan_cost_ and route_ in replans
  std::vector<float> replan_cost_;            // search_cost_ with the overlay (what a replan searches)
  nav_msgs::OccupancyGridConstPtr observed_;  // the latest observed grid
  nav_msgs::OccupancyGridConstPtr merged_;    // the grid of the last merge, and map <- its frame then
  double merged_x_ = 0.0, merged_y_ = 0.0, merged_yaw_ = 0.0;
  geometry_msgs::PoseStampedConstPtr pending_goal_;  // a goal that came before the map
  bool have_goal_ = false;                           // goal_ holds the last goal (map frame): what a replan goes to
  geometry_msgs::PoseStamped goal_;
  nav_msgs::Path route_;            // the last published route
  std::vector<float> search_cost_;  // bundle_.cost with the filled-cell penalty (what A* searches)
  AStar astar_;
  std::mutex plan_mutex_;                               // one search at a time (the A* object keeps its buffers)
  nav_msgs::OccupancyGrid global_grid_;                 // row 0 = south (ROS convention)
  std::size_t global_lethal_ = 0, global_unknown_ = 0;  // cells of global_grid_ at 100 and at -1
  nav_msgs::OccupancyGrid local_grid_;                  // reused by every local_costmap message
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  ros::Publisher global_costmap_pub_, local_costmap_pub_, path_pub_;
  ros::Subscriber goal_sub_, map_sub_, observed_sub_;
  ros::ServiceServer make_plan_srv_, replan_srv_, check_route_srv_;
  ros::Timer local_timer_;

  std::mutex status_mutex_;
  Status status_;
  double local_rate_min_hz_ = 0.0, local_rate_max_hz_ = 0.0;  // accepted local_costmap rate band, Hz
  diagnostic_updater::Updater diagnostics_;
  std::unique_ptr<diagnostic_updater::FrequencyStatus> local_rate_;  // null when local_costmap is off
  ros::Timer diagnostics_timer_;
};

}  // namespace dem_global_planner
