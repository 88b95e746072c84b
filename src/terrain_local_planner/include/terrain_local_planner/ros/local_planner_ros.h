// ROS wrapper of the fused method: TerrainMap + Traversability + LocalPlanner. Segmented clouds (exact-time
// pairs of ground_points / obstacle_points) and TF odom <- cloud frame at the cloud's stamp feed the map;
// each cloud gives one plan to where global_path leaves the map. Used by the nodelet and the standalone node.
#pragma once

#include "dem_global_planner/costmap_bundle.h"
#include "terrain_local_planner/LocalPlannerConfig.h"
#include "terrain_local_planner/LocalPlannerState.h"
#include "terrain_local_planner/local_planner.h"
#include "terrain_local_planner/route_recovery.h"
#include "terrain_local_planner/scan_registration.h"
#include "terrain_local_planner/terrain_map.h"
#include "terrain_local_planner/traversability.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <dynamic_reconfigure/server.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/Geometry>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace terrain_local_planner
{
// Start-up parameters of the wrapper (private namespace).
struct LocalPlannerRosParams
{
  std::string odom_frame = "odom";        // fixed frame of the map and of local_path (frame id)
  std::string robot_frame = "base_link";  // the vehicle (frame id)
  std::string sensor_frame = "lidar";     // the LiDAR: its origin is where every ray starts (frame id)
  double tf_timeout_s = 0.05;             // longest wait for TF odom <- cloud frame at its stamp (wall s)
  double base_height_m = 0.165;           // base_link above the ground it stands on (m; wheel radius)
  double assume_ground_radius_m = 2.5;    // at the first cloud, unobserved cells this close are taken as the
                                          // ground the vehicle stands on (the sensor's blind zone), m; 0 = off
  int sync_queue_size = 5;                // exact-time pairing queue of the two clouds (count)
  double map_rate_hz = 2.0;               // local_map and local_map/cells publications per second (Hz)
  double lethal_cost_scale = 3.0;         // a finite cost of this maps to 99 in local_map (dimensionless)
  double reverse_gain = 1.5;              // backing out: yaw rate per rad of heading error of the rear (1/s)
  double stale_timeout_s = 0.3;           // no cloud pair for this long: diagnostics ERROR (s)
  double expected_rate_hz = 10.0;         // cloud rate the frequency diagnostic expects (Hz)
  std::string prior_bundle;               // DEM cost-map bundle dir (preprocess_dem): far unobserved cells take
                                          // its cost; "" = none (unknown_cost)
  std::string map_frame = "map";          // the bundle's frame (TF odom <- map places it) (frame id)
  double prior_resolution_m = 0.5;        // the prior is resampled into odom at this cell size (m)
  bool outside_prior_lethal = true;       // with a prior: unobserved cells outside its extent are not traversable
                                          // (the global planner cannot route there; in simulation it is off the
                                          // world); false: unknown_cost
  std::string prior_map_topic;            // without prior_bundle: a latched OccupancyGrid whose lethal (100) cells
                                          // are not traversable while unobserved (the simulator's sim/prior_map:
                                          // the world's edge); its other cells leave them at unknown_cost
  std::string check_route_service = "check_route";  // its route check (std_srvs/Trigger), off the route while driving
  std::string replan_service = "replan";  // the global planner's replan service (std_srvs/Trigger); empty: none
                                          // (a straight global path: BLOCKED ends in NO_ROUTE, route_recovery.h)
  // Moving bodies (issue 22): where the map cleared obstacle returns lately (TerrainMap::clearedNear), something
  // moved. Within mover_wait_distance_m ahead along the local path, within mover_path_radius_m of it: stop and
  // wait (speed limit 0) rather than swerve; within mover_slow_radius_m of the robot: at most mover_slow_speed_mps.
  double mover_memory_s = 1.5;         // cells cleared this recently count (s; 0 = off)
  double mover_wait_distance_m = 4.0;  // how far ahead along the path (m)
  double mover_path_radius_m = 1.0;    // how close to the path (m)
  double mover_slow_radius_m = 6.0;    // how close to the robot for the slow-down (m)
  double mover_slow_speed_mps = 0.4;   // the slow-down's speed limit (m/s)
  int mover_min_cells = 3;             // cleared cells needed (count): one stray cell is noise
  double mover_apart_m = 0.3;          // ... each this far from any obstacle return now: not a static body that
                                       // odometry drift moved (a wall creeps in odom; its face cells clear) (m)
  double mover_min_rise_m = 0.3;       // ... whose cleared returns rose this far above the ground (m): a body
                                       // standing there, not a pit floor the segmenter relabels between scans
};

class LocalPlannerRos
{
public:
  // nh: topics (ground_points, obstacle_points, global_path, local_*); pnh: parameters. Throws
  // std::invalid_argument on a bad parameter.
  LocalPlannerRos(ros::NodeHandle nh, ros::NodeHandle pnh);

private:
  using StateMsg = terrain_local_planner::LocalPlannerState;

  void onClouds(const sensor_msgs::PointCloud2ConstPtr& ground, const sensor_msgs::PointCloud2ConstPtr& obstacle);
  void onGlobalPath(const nav_msgs::PathConstPtr& path);
  void onPriorMap(const nav_msgs::OccupancyGridConstPtr& map);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  // New thresholds from dynamic_reconfigure: the cores are rebuilt with them (the map is kept); a rejected
  // set is logged and the running cores stay.
  void onReconfigure(terrain_local_planner::LocalPlannerConfig& config, uint32_t level);

  // TF odom <- frame at stamp (waiting tf_timeout_s of wall time), else the latest; nullopt without any.
  std::optional<Eigen::Isometry3d> lookup(const std::string& frame, const ros::Time& stamp);
  // x, y, z of a PointCloud2 moved into odom, into `out` (stride 3; reused, grows only).
  bool toOdom(const sensor_msgs::PointCloud2& cloud, const Eigen::Isometry3d& odom_T_cloud, std::vector<float>& out);
  // The global path in the map's frame (odom + offset_).
  std::vector<Eigen::Vector2d> globalPathInOdom();
  // Registers this scan's obstacle returns (in ground_odom_ / obstacle_odom_) on the map and shifts both
  // clouds into the map's frame; sets offset_.
  void registerScan(const Eigen::Vector2d& robot_odom, double stamp);
  const PriorGrid* prior(const Eigen::Vector2d& robot);
  double speedEstimate(const Eigen::Vector2d& robot, double stamp);
  void publishPlan(const std_msgs::Header& header, const LocalPlan& plan, const Eigen::Isometry3d& odom_T_robot);
  // Issue 22: caps plan's speed near where the map cleared obstacles lately (LocalPlannerRosParams mover_*).
  void moverSpeedLimit(LocalPlan& plan, const Eigen::Vector2d& robot, double stamp) const;
  void publishStop(const std_msgs::Header& header, uint8_t state, const std::string& reason);
  void publishState(boost::shared_ptr<StateMsg> state);
  void publishMap(const ros::Time& stamp);
  /// The traversability grid's cells as an OccupancyGrid in odom: -1 unobserved, 100 where cost is not finite.
  nav_msgs::OccupancyGridPtr occupancyGrid(const ros::Time& stamp, const std::vector<float>& cost) const;
  // Calls the replan (or, with check, the check_route) service and hands the reply to recovery_ (the latest
  // local_map is published first).
  void requestReplan(const ros::Time& stamp, bool check);

  ros::NodeHandle nh_, pnh_;
  LocalPlannerRosParams p_;
  TerrainMapParams map_params_;
  TraversabilityParams trav_params_;
  LocalPlannerParams planner_params_;
  std::unique_ptr<TerrainMap> map_;
  std::unique_ptr<Traversability> trav_;
  std::unique_ptr<LocalPlanner> planner_;
  RouteRecoveryParams recovery_params_;
  std::unique_ptr<RouteRecovery> recovery_;
  ScanRegistrationParams registration_params_;
  std::unique_ptr<ScanRegistration> registration_;
  // The map's frame is odom + offset_ (scan-to-map registration): what comes in from odom is shifted by it,
  // what goes out (local_path, local_map, its cells) is shifted back, so everyone else sees plain odom.
  Eigen::Vector2d offset_ = Eigen::Vector2d::Zero();
  ros::ServiceClient replan_client_, check_client_;
  std::mutex mutex_;

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  message_filters::Subscriber<sensor_msgs::PointCloud2> ground_sub_, obstacle_sub_;
  std::unique_ptr<message_filters::TimeSynchronizer<sensor_msgs::PointCloud2, sensor_msgs::PointCloud2>> sync_;
  ros::Subscriber path_sub_, prior_map_sub_;
  ros::Publisher path_pub_, state_pub_, cmd_pub_, override_pub_, map_pub_, hazards_pub_, cells_pub_;

  nav_msgs::PathConstPtr global_path_;
  std::vector<float> ground_odom_, obstacle_odom_;  // reused cloud buffers (odom, stride 3)
  bool ground_assumed_ = false;
  std::optional<Eigen::Vector2d> last_robot_;
  double last_stamp_ = 0.0, speed_ = 0.0;
  ros::Time last_map_pub_;
  ros::Time last_input_;
  std::optional<dem_global_planner::CostmapBundle> bundle_;
  bool prior_lethal_only_ = false;  // bundle_ came from prior_map_topic: only its lethal cells are a prior
  std::vector<float> prior_cost_;
  PriorGrid prior_grid_;
  StateMsg last_state_;

  std::unique_ptr<dynamic_reconfigure::Server<terrain_local_planner::LocalPlannerConfig>> reconfigure_;
  ros::Timer diag_timer_;
  diagnostic_updater::Updater diagnostics_;
  double min_rate_ = 0.0, max_rate_ = 0.0;
  std::unique_ptr<diagnostic_updater::FrequencyStatus> rate_status_;
};

}  // namespace terrain_local_planner
