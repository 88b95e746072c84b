// ROS wrapper of the fused method (see local_planner_ros.h): messages and TF in, the cores, messages out.
#include "terrain_local_planner/ros/local_planner_ros.h"

#include "dem_global_planner/occupancy_grid_bundle.h"

#include <geometry_msgs/Twist.h>
#include <nav_msgs/OccupancyGrid.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/Bool.h>
#include <std_srvs/Trigger.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <stdexcept>

namespace terrain_local_planner
{
namespace
{
// Whether target <- source at stamp is in the buffer, waiting at most wall_timeout_s of wall time. Not tf2's
// canTransform(..., timeout), which sleeps in ROS time: under a lock-stepped simulator ROS time stands still
// while this node works on a cloud, so that wait would end only when the simulator gives up on the node.
bool canTransformWithin(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                        const ros::Time& stamp, double wall_timeout_s)
{
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(std::max(0.0, wall_timeout_s));
  while (!buffer.canTransform(target, source, stamp))
  {
    if (ros::WallTime::now() >= end || !ros::ok())
      return false;
    ros::WallDuration(0.001).sleep();
  }
  return true;
}

template <class T>
void param(const ros::NodeHandle& pnh, const std::string& name, T& value)
{
  pnh.param(name, value, value);
}

void readParams(const ros::NodeHandle& pnh, LocalPlannerRosParams& w, TerrainMapParams& m, TraversabilityParams& t,
                LocalPlannerParams& l, RouteRecoveryParams& r, ScanRegistrationParams& g)
{
  // ScanRegistration: its fields with the prefix registration_
  param(pnh, "registration_enabled", g.enabled);
  param(pnh, "registration_search_m", g.search_m);
  param(pnh, "registration_step_m", g.step_m);
  param(pnh, "registration_radius_m", g.radius_m);
  param(pnh, "registration_min_height_m", g.min_height_m);
  param(pnh, "registration_moved_memory_s", g.moved_memory_s);
  param(pnh, "registration_moved_apart_m", g.moved_apart_m);
  param(pnh, "registration_moved_min_rise_m", g.moved_min_rise_m);
  param(pnh, "registration_moved_radius_m", g.moved_radius_m);
  param(pnh, "registration_max_points", g.max_points);
  param(pnh, "registration_min_points", g.min_points);
  param(pnh, "registration_min_improvement", g.min_improvement);
  param(pnh, "registration_min_sectors_apart", g.min_sectors_apart);
  param(pnh, "registration_gain", g.gain);
  param(pnh, "registration_max_rate_mps", g.max_rate_mps);
  param(pnh, "odom_frame", w.odom_frame);
  param(pnh, "robot_frame", w.robot_frame);
  param(pnh, "sensor_frame", w.sensor_frame);
  param(pnh, "tf_timeout_s", w.tf_timeout_s);
  param(pnh, "base_height_m", w.base_height_m);
  param(pnh, "assume_ground_radius_m", w.assume_ground_radius_m);
  param(pnh, "sync_queue_size", w.sync_queue_size);
  param(pnh, "map_rate_hz", w.map_rate_hz);
  param(pnh, "lethal_cost_scale", w.lethal_cost_scale);
  param(pnh, "reverse_gain", w.reverse_gain);
  param(pnh, "stale_timeout_s", w.stale_timeout_s);
  param(pnh, "expected_rate_hz", w.expected_rate_hz);
  param(pnh, "prior_bundle", w.prior_bundle);
  param(pnh, "map_frame", w.map_frame);
  param(pnh, "prior_resolution_m", w.prior_resolution_m);
  param(pnh, "outside_prior_lethal", w.outside_prior_lethal);
  param(pnh, "replan_service", w.replan_service);
  param(pnh, "check_route_service", w.check_route_service);
  param(pnh, "prior_map_topic", w.prior_map_topic);
  // RouteRecovery
  r.replanning = !w.replan_service.empty();
  param(pnh, "replan_after_s", r.replan_after_s);
  param(pnh, "resume_ok_s", r.resume_ok_s);
  param(pnh, "replan_interval_s", r.replan_interval_s);
  param(pnh, "max_same_route", r.max_same_route);
  param(pnh, "no_route_after_s", r.no_route_after_s);
  param(pnh, "no_route_confirm_s", r.no_route_confirm_s);
  param(pnh, "check_off_route_m", r.check_off_route_m);
  param(pnh, "check_interval_s", r.check_interval_s);
  param(pnh, "no_progress_s", r.no_progress_s);
  param(pnh, "progress_m", r.progress_m);
  // TerrainMap
  param(pnh, "resolution_m", m.resolution_m);
  param(pnh, "size_cells", m.size_cells);
  param(pnh, "keep_radius_m", m.keep_radius_m);
  param(pnh, "max_age_s", m.max_age_s);
  param(pnh, "max_ground_weight", m.max_ground_weight);
  param(pnh, "ray_margin_m", m.ray_margin_m);
  param(pnh, "stale_ground_margin_m", m.stale_ground_margin_m);
  param(pnh, "ray_end_skip_m", m.ray_end_skip_m);
  param(pnh, "ray_walk_height_m", m.ray_walk_height_m);
  param(pnh, "max_ray_length_m", m.max_ray_length_m);
  param(pnh, "max_point_above_sensor_m", m.max_point_above_sensor_m);
  param(pnh, "ray_decimation", m.ray_decimation);
  param(pnh, "ray_azimuth_bins", m.ray_azimuth_bins);
  param(pnh, "num_threads", m.num_threads);
  param(pnh, "clear_after_scans", m.clear_after_scans);  // forgetting (issue 22): updates; dynamic_reconfigure too
  param(pnh, "clear_margin_m", m.clear_margin_m);
  param(pnh, "clear_stand_m", m.clear_stand_m);
  param(pnh, "box_epoch_s", m.box_epoch_s);
  param(pnh, "mover_memory_s", w.mover_memory_s);  // moving bodies ahead (issue 22): LocalPlannerRosParams
  param(pnh, "mover_wait_distance_m", w.mover_wait_distance_m);
  param(pnh, "mover_path_radius_m", w.mover_path_radius_m);
  param(pnh, "mover_slow_radius_m", w.mover_slow_radius_m);
  param(pnh, "mover_slow_speed_mps", w.mover_slow_speed_mps);
  param(pnh, "mover_min_cells", w.mover_min_cells);
  param(pnh, "mover_apart_m", w.mover_apart_m);
  param(pnh, "mover_min_rise_m", w.mover_min_rise_m);
  t.num_threads = m.num_threads;  // one parameter for both cores
  // Traversability
  param(pnh, "max_step_m", t.max_step_m);
  param(pnh, "max_tip_deg", t.max_tip_deg);
  param(pnh, "footprint_radius_m", t.footprint_radius_m);
  param(pnh, "unknown_margin_m", t.unknown_margin_m);
  param(pnh, "plane_window_radius_m", t.plane_window_radius_m);
  param(pnh, "step_window_radius_m", t.step_window_radius_m);
  param(pnh, "negative_window_radius_m", t.negative_window_radius_m);
  param(pnh, "depression_window_radius_m", t.depression_window_radius_m);
  param(pnh, "depression_ground_share", t.depression_ground_share);
  param(pnh, "min_plane_cells", t.min_plane_cells);
  param(pnh, "hole_island_max_m2", t.hole_island_max_m2);
  param(pnh, "hole_island_min_cells", t.hole_island_min_cells);
  param(pnh, "hole_island_range_m", t.hole_island_range_m);
  param(pnh, "hole_island_drop_m", t.hole_island_drop_m);
  param(pnh, "slope_weight", t.slope_weight);
  param(pnh, "step_weight", t.step_weight);
  param(pnh, "roughness_weight", t.roughness_weight);
  param(pnh, "roughness_scale_m", t.roughness_scale_m);
  param(pnh, "unknown_cost", t.unknown_cost);
  param(pnh, "supported_cost", t.supported_cost);
  param(pnh, "prior_weight", t.prior_weight);
  // LocalPlanner
  param(pnh, "inflation_radius_m", l.inflation_radius_m);
  param(pnh, "narrow_inflation_radius_m", l.narrow_inflation_radius_m);
  param(pnh, "narrow_speed_mps", l.narrow_speed_mps);
  param(pnh, "narrow_measure_distance_m", l.narrow_measure_distance_m);
  param(pnh, "narrow_closure_radius_m", l.narrow_closure_radius_m);
  param(pnh, "narrow_centre_shift_m", l.narrow_centre_shift_m);
  param(pnh, "clearance_radius_m", l.clearance_radius_m);
  param(pnh, "clearance_cost", l.clearance_cost);
  param(pnh, "footprint_front_m", l.footprint_front_m);
  param(pnh, "cost_weight", l.cost_weight);
  param(pnh, "start_snap_radius_m", l.start_snap_radius_m);
  param(pnh, "edge_margin_m", l.edge_margin_m);
  param(pnh, "exit_band_m", l.exit_band_m);
  param(pnh, "exit_spread_m", l.exit_spread_m);
  param(pnh, "corridor_half_width_m", l.corridor_half_width_m);
  param(pnh, "keep_side_cost", l.keep_side_cost);
  param(pnh, "keep_side_width_m", l.keep_side_width_m);
  param(pnh, "off_path_exit_penalty", l.off_path_exit_penalty);
  param(pnh, "max_speed_mps", l.max_speed_mps);
  param(pnh, "hazard_slow_radius_m", l.hazard_slow_radius_m);
  param(pnh, "hazard_slow_speed_mps", l.hazard_slow_speed_mps);
  param(pnh, "hazard_slow_lookahead_m", l.hazard_slow_lookahead_m);
  param(pnh, "decel_mps2", l.decel_mps2);
  param(pnh, "stop_margin_m", l.stop_margin_m);
  param(pnh, "slope_speed_factor", l.slope_speed_factor);
  param(pnh, "slope_lookahead_m", l.slope_lookahead_m);
  l.max_tip_deg = t.max_tip_deg;  // one vehicle limit, two users
  param(pnh, "stop_before_backout_s", l.stop_before_backout_s);
  param(pnh, "backout_distance_m", l.backout_distance_m);
  param(pnh, "backout_speed_mps", l.backout_speed_mps);
  param(pnh, "backout_tolerance_m", l.backout_tolerance_m);
  param(pnh, "blocked_after_s", l.blocked_after_s);
  param(pnh, "resume_free_distance_m", l.resume_free_distance_m);
  param(pnh, "track_spacing_m", l.track_spacing_m);
  param(pnh, "track_length_m", l.track_length_m);
  param(pnh, "approach_standoff_m", l.approach_standoff_m);
  param(pnh, "max_standing_slope_deg", l.max_standing_slope_deg);
  param(pnh, "approach_min_advance_m", l.approach_min_advance_m);
  param(pnh, "approach_shadow_m", l.approach_shadow_m);
  param(pnh, "approach_speed_mps", l.approach_speed_mps);
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0))
      throw std::invalid_argument(std::string("~") + name + " must be > 0, got " + std::to_string(v));
  };
  positive(w.tf_timeout_s + 1e-9, "tf_timeout_s");
  positive(w.map_rate_hz, "map_rate_hz");
  positive(w.lethal_cost_scale, "lethal_cost_scale");
  positive(w.stale_timeout_s, "stale_timeout_s");
  positive(w.expected_rate_hz, "expected_rate_hz");
  positive(w.prior_resolution_m, "prior_resolution_m");
  if (w.sync_queue_size < 1)
    throw std::invalid_argument("~sync_queue_size must be >= 1");
  if (!(std::isfinite(w.mover_apart_m) && w.mover_apart_m >= 0.0))
    throw std::invalid_argument("~mover_apart_m must be a finite distance >= 0 m (0: every cleared cell counts), got " +
                                std::to_string(w.mover_apart_m));
  if (!std::isfinite(w.mover_min_rise_m))
    throw std::invalid_argument("~mover_min_rise_m must be a finite height (m), got " +
                                std::to_string(w.mover_min_rise_m));
}

double yawOf(const Eigen::Isometry3d& T)
{
  const Eigen::Vector3d x = T.rotation().col(0);
  return std::atan2(x.y(), x.x());
}

// Distance from p to the polyline (metres; +inf for an empty one).
double distanceToPath(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p)
{
  double best = path.size() == 1 ? (path[0] - p).norm() : std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < path.size(); ++i)
  {
    const Eigen::Vector2d ab = path[i] - path[i - 1];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - path[i - 1]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (path[i - 1] + t * ab - p).norm());
  }
  return best;
}

double wrapAngle(double a)
{
  return std::atan2(std::sin(a), std::cos(a));
}
}  // namespace

LocalPlannerRos::LocalPlannerRos(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), tf_listener_(tf_buffer_), diagnostics_(nh, pnh, pnh.getNamespace())
{
  readParams(pnh_, p_, map_params_, trav_params_, planner_params_, recovery_params_, registration_params_);
  recovery_ = std::make_unique<RouteRecovery>(recovery_params_);
  if (recovery_params_.replanning)
  {
    replan_client_ = nh_.serviceClient<std_srvs::Trigger>(p_.replan_service);
    check_client_ = nh_.serviceClient<std_srvs::Trigger>(p_.check_route_service);
  }
  map_ = std::make_unique<TerrainMap>(map_params_);
  trav_ = std::make_unique<Traversability>(trav_params_);
  planner_ = std::make_unique<LocalPlanner>(planner_params_);
  registration_ = std::make_unique<ScanRegistration>(registration_params_);
  if (!p_.prior_bundle.empty())
  {
    bundle_ = dem_global_planner::loadCostmapBundle(p_.prior_bundle);  // throws naming the problem
    ROS_INFO("local_planner: prior from %s (%dx%d cells at %.1f m)", bundle_->tif_path.c_str(), bundle_->cols,
             bundle_->rows, bundle_->resolution_m);
  }
  path_pub_ = nh_.advertise<nav_msgs::Path>("local_path", 2);
  state_pub_ = nh_.advertise<StateMsg>("local_planner/state", 5);
  cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("local_planner/cmd_vel", 2);
  override_pub_ = nh_.advertise<std_msgs::Bool>("local_planner/override", 2);
  map_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>("local_map", 1, true);
  hazards_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>("local_map/hazards", 1, true);
  cells_pub_ = nh_.advertise<sensor_msgs::PointCloud2>("local_map/cells", 1);
  path_sub_ = nh_.subscribe("global_path", 1, &LocalPlannerRos::onGlobalPath, this);
  if (p_.prior_bundle.empty() && !p_.prior_map_topic.empty())
    prior_map_sub_ = nh_.subscribe(p_.prior_map_topic, 1, &LocalPlannerRos::onPriorMap, this);
  ground_sub_.subscribe(nh_, "ground_points", 2);
  obstacle_sub_.subscribe(nh_, "obstacle_points", 2);
  sync_ = std::make_unique<message_filters::TimeSynchronizer<sensor_msgs::PointCloud2, sensor_msgs::PointCloud2>>(
      ground_sub_, obstacle_sub_, p_.sync_queue_size);
  sync_->registerCallback(&LocalPlannerRos::onClouds, this);

  min_rate_ = 0.5 * p_.expected_rate_hz;
  max_rate_ = 2.0 * p_.expected_rate_hz;
  rate_status_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
      diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.1, 10), "cloud pairs");
  diagnostics_.setHardwareID("terrain_local_planner");
  diagnostics_.add("local planner", this, &LocalPlannerRos::diagnose);
  diagnostics_.add(*rate_status_);
  last_input_ = ros::Time::now();
  // Diagnostics also without clouds: the stale-input ERROR must reach rqt_robot_monitor.
  diag_timer_ = nh_.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    diagnostics_.update();
  });
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<terrain_local_planner::LocalPlannerConfig>>(pnh_);
  reconfigure_->setCallback(
      [this](terrain_local_planner::LocalPlannerConfig& c, uint32_t level) { onReconfigure(c, level); });
  ROS_INFO("local_planner: %dx%d map at %.2f m in %s; step <= %.2f m, slope <= %.0f deg", map_params_.size_cells,
           map_params_.size_cells, map_params_.resolution_m, p_.odom_frame.c_str(), trav_params_.max_step_m,
           trav_params_.max_tip_deg);
}

void LocalPlannerRos::onReconfigure(terrain_local_planner::LocalPlannerConfig& config, uint32_t /*level*/)
{
  TraversabilityParams t = trav_params_;
  LocalPlannerParams l = planner_params_;
  t.max_step_m = config.max_step_m;
  t.max_tip_deg = config.max_tip_deg;
  t.unknown_cost = config.unknown_cost;
  l.max_tip_deg = t.max_tip_deg;
  l.inflation_radius_m = config.inflation_radius_m;
  l.clearance_radius_m = config.clearance_radius_m;
  l.clearance_cost = config.clearance_cost;
  l.max_speed_mps = config.max_speed_mps;
  l.hazard_slow_radius_m = config.hazard_slow_radius_m;
  l.hazard_slow_speed_mps = config.hazard_slow_speed_mps;
  l.decel_mps2 = config.decel_mps2;
  l.blocked_after_s = config.blocked_after_s;
  l.corridor_half_width_m = config.corridor_half_width_m;
  try
  {
    {  // the map's forgetting thresholds (issue 22): changed in place, the map keeps what it holds
      std::lock_guard<std::mutex> lock(mutex_);
      map_->setClearing(config.clear_after_scans, config.clear_margin_m);
      map_params_.clear_after_scans = config.clear_after_scans;
      map_params_.clear_margin_m = config.clear_margin_m;
    }
    auto trav = std::make_unique<Traversability>(t);
    auto planner = std::make_unique<LocalPlanner>(l);
    std::lock_guard<std::mutex> lock(mutex_);
    trav_ = std::move(trav);
    planner_ = std::move(planner);
    trav_params_ = t;
    planner_params_ = l;
    ROS_INFO("local_planner: reconfigured: step <= %.2f m, slope <= %.1f deg, inflation %.2f m, v <= %.2f m/s",
             t.max_step_m, t.max_tip_deg, l.inflation_radius_m, l.max_speed_mps);
  }
  catch (const std::invalid_argument& e)
  {
    ROS_ERROR("local_planner: reconfiguration rejected, the previous thresholds stay: %s", e.what());
  }
}

void LocalPlannerRos::onGlobalPath(const nav_msgs::PathConstPtr& path)
{
  std::lock_guard<std::mutex> lock(mutex_);
  // A goal that moved is a new goal (a replanned route ends where the old one did): progress counts afresh.
  const auto last = [](const nav_msgs::Path& p) { return p.poses.back().pose.position; };
  if (!global_path_ || global_path_->poses.empty() || path->poses.empty() ||
      std::hypot(last(*path).x - last(*global_path_).x, last(*path).y - last(*global_path_).y) > 1.0)
    recovery_->onNewGoal();
  global_path_ = path;
  recovery_->onNewRoute();  // a replanned route or a new goal: a fresh start (and the end of NO_ROUTE)
}

void LocalPlannerRos::onPriorMap(const nav_msgs::OccupancyGridConstPtr& map)
{
  if (!map->header.frame_id.empty() && map->header.frame_id != p_.map_frame)
  {
    ROS_ERROR("local_planner: the prior map on %s is in '%s', not ~map_frame '%s': ignored",
              prior_map_sub_.getTopic().c_str(), map->header.frame_id.c_str(), p_.map_frame.c_str());
    return;
  }
  try
  {
    auto bundle = dem_global_planner::bundleFromOccupancyGrid(*map);
    std::lock_guard<std::mutex> lock(mutex_);
    bundle_ = std::move(bundle);
    prior_lethal_only_ = true;
    ROS_INFO("local_planner: lethal cells of %s (%dx%d cells at %.2f m) are the prior of unobserved cells",
             prior_map_sub_.getTopic().c_str(), bundle_->cols, bundle_->rows, bundle_->resolution_m);
  }
  catch (const std::runtime_error& e)
  {
    ROS_ERROR("local_planner: the prior map on %s is unusable: %s", prior_map_sub_.getTopic().c_str(), e.what());
  }
}

void LocalPlannerRos::requestReplan(const ros::Time& stamp, bool check)
{
  publishMap(stamp);  // what the vehicle sees now is what the global planner routes round
  last_map_pub_ = stamp;
  ros::ServiceClient& client = check ? check_client_ : replan_client_;
  std_srvs::Trigger srv;
  ReplanReply reply = ReplanReply::kUnavailable;
  std::string message = "the global planner's " + client.getService() +
                        " service does not answer (restarted or dead?): stopped, retrying";
  // exists() asks the master once; waiting here would hold the lock-stepped simulation.
  if (client.exists() && client.call(srv))
  {
    reply = parseReplanReply(srv.response.success, srv.response.message);
    message = srv.response.message;
  }
  recovery_->onReply(stamp.toSec(), reply, message, check);
  if (check)
    ROS_INFO_COND(reply == ReplanReply::kReplanned, "local_planner: off the route: %s: %s", client.getService().c_str(),
                  message.c_str());
  else
    ROS_WARN("local_planner: no way on: asked %s for another route: %s", client.getService().c_str(), message.c_str());
}

std::optional<Eigen::Isometry3d> LocalPlannerRos::lookup(const std::string& frame, const ros::Time& stamp)
{
  try
  {
    if (canTransformWithin(tf_buffer_, p_.odom_frame, frame, stamp, p_.tf_timeout_s))
      return tf2::transformToEigen(tf_buffer_.lookupTransform(p_.odom_frame, frame, stamp));
    return tf2::transformToEigen(tf_buffer_.lookupTransform(p_.odom_frame, frame, ros::Time(0)));
  }
  catch (const tf2::TransformException&)
  {
    return std::nullopt;
  }
}

bool LocalPlannerRos::toOdom(const sensor_msgs::PointCloud2& cloud, const Eigen::Isometry3d& T, std::vector<float>& out)
{
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  out.resize(3 * n);
  if (n == 0)
    return true;
  try
  {
    sensor_msgs::PointCloud2ConstIterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    const Eigen::Matrix3f R = T.rotation().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    for (std::size_t i = 0; i < n; ++i, ++x, ++y, ++z)
    {
      const Eigen::Vector3f q = R * Eigen::Vector3f(*x, *y, *z) + t;
      out[3 * i] = q.x();
      out[3 * i + 1] = q.y();
      out[3 * i + 2] = q.z();
    }
  }
  catch (const std::runtime_error& e)  // no x / y / z field
  {
    ROS_WARN_THROTTLE(5.0, "local_planner: cloud without float32 x, y, z (%s); dropped", e.what());
    return false;
  }
  return true;
}

std::vector<Eigen::Vector2d> LocalPlannerRos::globalPathInOdom()
{
  std::vector<Eigen::Vector2d> out;
  if (!global_path_ || global_path_->poses.empty())
    return out;
  const std::string frame = global_path_->header.frame_id.empty() ? p_.map_frame : global_path_->header.frame_id;
  const auto T = lookup(frame, ros::Time(0));
  if (!T)
    return out;
  out.reserve(global_path_->poses.size());
  for (const auto& ps : global_path_->poses)
  {
    const Eigen::Vector3d q = *T * Eigen::Vector3d(ps.pose.position.x, ps.pose.position.y, 0.0);
    out.emplace_back(q.head<2>() + offset_);
  }
  return out;
}

const PriorGrid* LocalPlannerRos::prior(const Eigen::Vector2d& robot)
{
  if (!bundle_)
    return nullptr;
  const auto odom_T_map = lookup(p_.map_frame, ros::Time(0));
  if (!odom_T_map)
    return nullptr;
  const Eigen::Isometry3d map_T_odom = odom_T_map->inverse();
  const double half = 0.5 * map_params_.size_cells * map_params_.resolution_m;
  const int n = static_cast<int>(std::ceil(2.0 * half / p_.prior_resolution_m));
  prior_cost_.resize(static_cast<std::size_t>(n) * n);
  prior_grid_ = PriorGrid{ prior_cost_.data(), n, n, robot.x() - half, robot.y() - half, p_.prior_resolution_m };
  // Outside the prior's extent: lethal, or no prior there (NaN: unknown_cost).
  const float outside =
      p_.outside_prior_lethal ? std::numeric_limits<float>::infinity() : std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
    {
      const Eigen::Vector3d odom_pt(prior_grid_.origin_x + (c + 0.5) * p_.prior_resolution_m - offset_.x(),
                                    prior_grid_.origin_y + (r + 0.5) * p_.prior_resolution_m - offset_.y(), 0.0);
      const Eigen::Vector3d m = map_T_odom * odom_pt;
      const auto cell = bundle_->cellAt(m.x(), m.y());
      float v = outside;
      if (cell && bundle_->insideRegion(*cell))
      {
        v = bundle_->grid().at(*cell);
        if (!std::isfinite(v))
          v = std::numeric_limits<float>::infinity();  // the DEM (or the map) says untraversable
        else if (prior_lethal_only_)
          v = std::numeric_limits<float>::quiet_NaN();  // a map's free cell: no prior, unknown_cost
      }
      prior_cost_[static_cast<std::size_t>(r) * n + c] = v;
    }
  return &prior_grid_;
}

double LocalPlannerRos::speedEstimate(const Eigen::Vector2d& robot, double stamp)
{
  if (last_robot_ && stamp > last_stamp_)
    speed_ = (robot - *last_robot_).norm() / (stamp - last_stamp_);
  else if (last_robot_ && stamp < last_stamp_)  // time went back (bag loop, simulator reset)
  {
    map_->clear();
    registration_->reset();
    planner_->reset();
    ground_assumed_ = false;
    speed_ = 0.0;
  }
  last_robot_ = robot;
  last_stamp_ = stamp;
  return speed_;
}

void LocalPlannerRos::onClouds(const sensor_msgs::PointCloud2ConstPtr& ground,
                               const sensor_msgs::PointCloud2ConstPtr& obstacle)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::WallTime t0 = ros::WallTime::now();
  last_input_ = ros::Time::now();
  rate_status_->tick();
  const std_msgs::Header& header = ground->header;
  const auto odom_T_cloud = lookup(header.frame_id, header.stamp);
  const auto odom_T_robot = lookup(p_.robot_frame, header.stamp);
  const auto odom_T_sensor = lookup(p_.sensor_frame, header.stamp);
  if (!odom_T_cloud || !odom_T_robot || !odom_T_sensor)
  {
    // No odometry: the map cannot place clouds taken from different poses, and must not invent a motion.
    publishStop(header, StateMsg::NO_MOTION,
                "no TF " + p_.odom_frame + " <- " + header.frame_id + " / " + p_.robot_frame + " / " + p_.sensor_frame +
                    ": no odometry, nothing is mapped; publish odom -> " + p_.robot_frame);
    return;
  }
  if (!toOdom(*ground, *odom_T_cloud, ground_odom_) || !toOdom(*obstacle, *odom_T_cloud, obstacle_odom_))
    return;
  const Eigen::Vector2d robot_odom = odom_T_robot->translation().head<2>();
  const double stamp = header.stamp.toSec();
  const double speed = speedEstimate(robot_odom, stamp);  // odometry's: the registration's steps are no motion
  registerScan(robot_odom, stamp);
  const Eigen::Vector2d robot = robot_odom + offset_;  // from here on, the map's frame
  map_->moveTo(robot.x(), robot.y());
  const PointsView g{ ground_odom_.data(), ground_odom_.size() / 3, 3 };
  const PointsView o{ obstacle_odom_.data(), obstacle_odom_.size() / 3, 3 };
  map_->update(g, o, odom_T_sensor->translation() + Eigen::Vector3d(offset_.x(), offset_.y(), 0.0), stamp);
  if (!ground_assumed_ && p_.assume_ground_radius_m > 0)
  {
    // The blind zone's ground: the plane of the ground seen round it (the vehicle may still be settling
    // after its spawn, so its attitude is not the hillside's); the vehicle's own plane without enough of it.
    const double r = p_.assume_ground_radius_m;
    std::optional<Eigen::Vector3d> plane = map_->groundPlane(robot.x(), robot.y(), r, r + 2.5, 200);
    if (!plane)
    {
      const Eigen::Vector3d up = odom_T_robot->rotation().col(2);
      const Eigen::Vector3d contact = odom_T_robot->translation() - p_.base_height_m * up;
      const double nz = std::max(up.z(), 0.5);  // at most 60 deg: beyond that the TF is not a vehicle on ground
      plane = Eigen::Vector3d(
          contact.z() + (up.x() * (contact.x() - robot_odom.x()) + up.y() * (contact.y() - robot_odom.y())) / nz,
          -up.x() / nz, -up.y() / nz);
    }
    map_->assumeGround(robot.x(), robot.y(), plane->x(), r, stamp, plane->y(), plane->z());
    ground_assumed_ = true;
  }
  const ros::WallTime t1 = ros::WallTime::now();
  const TraversabilityGrid& grid = trav_->compute(*map_, planner_->stoppingDistance(speed), prior(robot));
  const ros::WallTime t2 = ros::WallTime::now();
  const std::vector<Eigen::Vector2d> global = globalPathInOdom();
  if (global.empty())
  {
    publishStop(header, StateMsg::WAITING, "no global_path (or no TF " + p_.odom_frame + " <- its frame) yet");
    return;
  }
  if (recovery_->takeRestart())
    planner_->newRoute();
  LocalPlan plan = planner_->plan(grid, robot, stamp, global);
  const RouteRequest ask =
      recovery_->update(stamp, plan.state, distanceToPath(global, robot), (global.back() - robot).norm());
  if (ask != RouteRequest::kNone)
    requestReplan(header.stamp, ask == RouteRequest::kCheck);
  if (recovery_->noRoute())
  {
    publishStop(header, StateMsg::NO_ROUTE, recovery_->reason());
    return;
  }
  if (plan.state != PlannerState::kOk && !recovery_->reason().empty())
    plan.reason += "; last replan: " + recovery_->reason();
  moverSpeedLimit(plan, robot, stamp);  // issue 22: slow down near moving bodies, wait for one crossing ahead
  const ros::WallTime t3 = ros::WallTime::now();
  last_state_.map_update_ms = static_cast<float>((t1 - t0).toSec() * 1e3);
  last_state_.traversability_ms = static_cast<float>((t2 - t1).toSec() * 1e3);
  last_state_.plan_ms = static_cast<float>((t3 - t2).toSec() * 1e3);
  publishPlan(header, plan, *odom_T_robot);
  if ((header.stamp - last_map_pub_).toSec() >= 1.0 / p_.map_rate_hz || header.stamp < last_map_pub_)
  {
    publishMap(header.stamp);
    last_map_pub_ = header.stamp;
  }
}

void LocalPlannerRos::registerScan(const Eigen::Vector2d& robot_odom, double stamp)
{
  auto shift = [](std::vector<float>& xyz, const Eigen::Vector2d& d) {
    const float dx = static_cast<float>(d.x()), dy = static_cast<float>(d.y());
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3)
    {
      xyz[i] += dx;
      xyz[i + 1] += dy;
    }
  };
  const Eigen::Vector2d before = registration_->offset();
  shift(obstacle_odom_, before);
  const PointsView o{ obstacle_odom_.data(), obstacle_odom_.size() / 3, 3 };
  const Eigen::Vector2d step = registration_->update(*map_, o, robot_odom + before, stamp);
  shift(obstacle_odom_, step);
  offset_ = registration_->offset();
  shift(ground_odom_, offset_);
}

void LocalPlannerRos::moverSpeedLimit(LocalPlan& plan, const Eigen::Vector2d& robot, double stamp) const
{
  if (p_.mover_memory_s <= 0.0 || plan.state != PlannerState::kOk)
    return;
  const double since = stamp - p_.mover_memory_s;
  const auto moved = [&](const Eigen::Vector2d& q, double radius) {
    return map_->clearedNear(q.x(), q.y(), radius, since, p_.mover_apart_m, p_.mover_min_rise_m) >=
           static_cast<std::size_t>(std::max(1, p_.mover_min_cells));
  };
  if (!moved(robot, p_.mover_slow_radius_m))
    return;
  plan.speed_limit_mps = std::min(plan.speed_limit_mps, p_.mover_slow_speed_mps);
  if (plan.reason.empty())
    plan.reason = "slow: something moved within mover_slow_radius_m";
  // Along the path ahead, up to mover_wait_distance_m: something crossing there: wait for it.
  double along = 0.0;
  Eigen::Vector2d prev = robot;
  for (const Eigen::Vector2d& q : plan.path)
  {
    along += (q - prev).norm();
    prev = q;
    if (along > p_.mover_wait_distance_m)
      break;
    if (moved(q, p_.mover_path_radius_m))
    {
      plan.speed_limit_mps = 0.0;
      plan.reason = "waiting for a moving body crossing the path ahead";
      return;
    }
  }
}

void LocalPlannerRos::publishPlan(const std_msgs::Header& header, const LocalPlan& plan, const Eigen::Isometry3d& robot)
{
  auto state = boost::make_shared<StateMsg>(last_state_);
  state->header.stamp = header.stamp;
  state->header.frame_id = p_.odom_frame;
  state->state = static_cast<uint8_t>(plan.state);
  state->state_name = toString(plan.state);
  state->speed_limit = static_cast<float>(plan.speed_limit_mps);
  state->free_distance = static_cast<float>(plan.free_distance_m);
  state->slope = static_cast<float>(plan.max_slope_deg * M_PI / 180.0);
  state->path_cost = static_cast<float>(plan.cost);
  state->reason = plan.reason;
  double length = 0.0;
  for (std::size_t i = 1; i < plan.path.size(); ++i)
    length += (plan.path[i] - plan.path[i - 1]).norm();
  state->path_length = static_cast<float>(length);
  int lethal = 0, unknown = 0;
  for (std::size_t i = 0; i < trav_->grid().cls.size(); ++i)
  {
    const CellClass c = trav_->grid().cls[i];
    lethal += isObservedHazard(c) ? 1 : 0;
    unknown += (c == CellClass::kUnknownNear || c == CellClass::kUnknownFar) ? 1 : 0;
  }
  state->lethal_cells = lethal;
  state->unknown_cells = unknown;

  auto path = boost::make_shared<nav_msgs::Path>();
  path->header.stamp = header.stamp;
  path->header.frame_id = p_.odom_frame;
  if (plan.state == PlannerState::kOk)
  {
    path->poses.resize(plan.path.size());
    for (std::size_t i = 0; i < plan.path.size(); ++i)
    {
      auto& ps = path->poses[i];
      ps.header = path->header;
      ps.pose.position.x = plan.path[i].x() - offset_.x();  // back to odom
      ps.pose.position.y = plan.path[i].y() - offset_.y();
      const std::size_t a = i + 1 < plan.path.size() ? i : (i > 0 ? i - 1 : 0);  // segment leaving (or ending at) i
      const Eigen::Vector2d d = plan.path[std::min(a + 1, plan.path.size() - 1)] - plan.path[a];
      const double yaw = d.norm() > 0 ? std::atan2(d.y(), d.x()) : 0.0;
      ps.pose.orientation.z = std::sin(yaw / 2);
      ps.pose.orientation.w = std::cos(yaw / 2);
    }
  }
  path_pub_.publish(path);

  geometry_msgs::Twist cmd;  // zero: NO_PATH, BLOCKED stop the vehicle through the override
  std_msgs::Bool override;
  override.data = plan.state != PlannerState::kOk;
  if (plan.state == PlannerState::kBackingOut && !plan.path.empty())
  {
    // Reverse towards the next track point: the rear leads, so steer by the rear's heading error.
    const Eigen::Vector2d target = plan.path.size() > 1 ? plan.path[1] : plan.path[0];
    const Eigen::Vector2d d = target - offset_ - robot.translation().head<2>();  // robot: odom
    const double err = wrapAngle(std::atan2(d.y(), d.x()) - yawOf(robot) - M_PI);
    cmd.linear.x = -planner_params_.backout_speed_mps;
    cmd.angular.z = std::max(-1.0, std::min(1.0, p_.reverse_gain * err));
  }
  cmd_pub_.publish(cmd);
  override_pub_.publish(override);
  publishState(state);
}

void LocalPlannerRos::publishStop(const std_msgs::Header& header, uint8_t code, const std::string& reason)
{
  auto state = boost::make_shared<StateMsg>();
  state->header.stamp = header.stamp;
  state->header.frame_id = p_.odom_frame;
  state->state = code;
  state->state_name = code == StateMsg::NO_MOTION ? "NO_MOTION" : code == StateMsg::NO_ROUTE ? "NO_ROUTE" : "WAITING";
  state->reason = reason;
  ROS_WARN_THROTTLE(5.0, "local_planner: %s: %s", state->state_name.c_str(), reason.c_str());
  path_pub_.publish(nav_msgs::Path());
  std_msgs::Bool override;
  override.data = code == StateMsg::NO_MOTION;  // no map: stop; no global path: the adjuster is idle anyway
  cmd_pub_.publish(geometry_msgs::Twist());
  override_pub_.publish(override);
  publishState(state);
}

void LocalPlannerRos::publishState(boost::shared_ptr<StateMsg> state)
{
  last_state_ = *state;
  state_pub_.publish(state);
  diagnostics_.update();
}

nav_msgs::OccupancyGridPtr LocalPlannerRos::occupancyGrid(const ros::Time& stamp, const std::vector<float>& cost) const
{
  const TraversabilityGrid& g = trav_->grid();
  auto og = boost::make_shared<nav_msgs::OccupancyGrid>();
  og->header.stamp = stamp;
  og->header.frame_id = p_.odom_frame;
  og->info.map_load_time = stamp;
  og->info.resolution = static_cast<float>(g.resolution_m);
  og->info.width = og->info.height = static_cast<uint32_t>(g.size);
  og->info.origin.position.x = g.origin_x - offset_.x();  // back to odom
  og->info.origin.position.y = g.origin_y - offset_.y();
  og->info.origin.orientation.w = 1.0;
  og->data.resize(g.cost.size());
  for (std::size_t i = 0; i < g.cost.size(); ++i)
  {
    const float c = cost[i];
    const CellClass k = g.cls[i];
    if (k == CellClass::kUnknownFar || k == CellClass::kUnknownNear)
      og->data[i] = -1;  // unobserved (near ones are also not traversable: the planner's cost says so)
    else if (!std::isfinite(c))
      og->data[i] = 100;  // lethal
    else
      og->data[i] = static_cast<int8_t>(std::min(99.0, std::round(99.0 * c / p_.lethal_cost_scale)));
  }
  return og;
}

void LocalPlannerRos::publishMap(const ros::Time& stamp)
{
  const TraversabilityGrid& g = trav_->grid();
  const std::vector<float>& cost = planner_->plannedCost();
  // local_map: the planned cost (hazards inflated); local_map/hazards: the hazards as seen, uninflated, for the
  // global planner's overlay (inflated ones closed every passage narrower than twice the inflation).
  map_pub_.publish(occupancyGrid(stamp, cost.size() == g.cost.size() ? cost : g.cost));
  auto hazards = occupancyGrid(stamp, g.cost);
  for (const std::size_t i : planner_->closedCells(g))
    hazards->data[i] = 100;  // a passage refused as too narrow: closed for the global planner's overlay
  hazards_pub_.publish(hazards);
  if (cells_pub_.getNumSubscribers() == 0)
    return;
  // Observed cells as points: x, y, z = height, with cost, class, step, slope, roughness for RViz.
  auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
  cloud->header.stamp = stamp;
  cloud->header.frame_id = p_.odom_frame;
  sensor_msgs::PointCloud2Modifier mod(*cloud);
  mod.setPointCloud2Fields(8, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z",
                           1, sensor_msgs::PointField::FLOAT32, "cost", 1, sensor_msgs::PointField::FLOAT32, "class", 1,
                           sensor_msgs::PointField::FLOAT32, "step", 1, sensor_msgs::PointField::FLOAT32, "slope_deg",
                           1, sensor_msgs::PointField::FLOAT32, "roughness", 1, sensor_msgs::PointField::FLOAT32);
  std::size_t observed = 0;
  for (float h : g.height_m)
    observed += std::isfinite(h) ? 1 : 0;
  mod.resize(observed);
  sensor_msgs::PointCloud2Iterator<float> it(*cloud, "x");
  for (int r = 0; r < g.size; ++r)
    for (int c = 0; c < g.size; ++c)
    {
      const std::size_t i = g.index(r, c);
      if (!std::isfinite(g.height_m[i]))
        continue;
      it[0] = static_cast<float>(g.origin_x - offset_.x() + (c + 0.5) * g.resolution_m);
      it[1] = static_cast<float>(g.origin_y - offset_.y() + (r + 0.5) * g.resolution_m);
      it[2] = g.height_m[i];
      it[3] = std::isfinite(g.cost[i]) ? g.cost[i] : -1.0f;
      it[4] = static_cast<float>(g.cls[i]);
      it[5] = g.step_m[i];
      it[6] = g.slope_deg[i];
      it[7] = g.roughness_m[i];
      ++it;
    }
  cells_pub_.publish(cloud);
}

void LocalPlannerRos::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  const double age = (ros::Time::now() - last_input_).toSec();
  const auto& s = last_state_;
  if (age > p_.stale_timeout_s)
    status.summaryf(diagnostic_updater::DiagnosticStatusWrapper::ERROR, "no cloud pair for %.1f s", age);
  else if (s.state == StateMsg::OK)
    status.summary(diagnostic_updater::DiagnosticStatusWrapper::OK, "OK");
  else if (s.state == StateMsg::BLOCKED || s.state == StateMsg::NO_MOTION || s.state == StateMsg::NO_ROUTE)
    status.summary(diagnostic_updater::DiagnosticStatusWrapper::ERROR, s.state_name + ": " + s.reason);
  else
    status.summary(diagnostic_updater::DiagnosticStatusWrapper::WARN, s.state_name + ": " + s.reason);
  status.add("state", s.state_name);
  status.add("reason", s.reason);  // also when OK: a slow-down's, an approach's, a narrow passage's
  status.add("step limit (m)", trav_params_.max_step_m);
  status.add("tip limit (deg)", trav_params_.max_tip_deg);
  status.add("max speed (m/s)", planner_params_.max_speed_mps);
  status.add("speed limit (m/s)", s.speed_limit);
  status.add("free distance (m)", s.free_distance);
  status.add("map update (ms)", s.map_update_ms);
  status.add("traversability (ms)", s.traversability_ms);
  status.add("plan (ms)", s.plan_ms);
  status.add("registration offset x (m)", offset_.x());  // the map's frame is odom + this
  status.add("registration offset y (m)", offset_.y());
  status.add("lethal cells", s.lethal_cells);
  status.add("unknown cells", s.unknown_cells);
}

}  // namespace terrain_local_planner
