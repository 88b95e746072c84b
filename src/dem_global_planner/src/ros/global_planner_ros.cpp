#include "dem_global_planner/global_planner_ros.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>

namespace dem_global_planner
{
namespace
{
std::string trim(const std::string& s)
{
  const auto b = s.find_first_not_of(" \t\r\n");
  const auto e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// "(x, y) m" with centimetres, for messages.
std::string describeXY(double x, double y)
{
  std::ostringstream s;
  s.precision(2);
  s << std::fixed << "(" << x << ", " << y << ") m";
  return s.str();
}

bool validQuaternion(const geometry_msgs::Quaternion& q)
{
  const double n = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
  return std::isfinite(n) && n > 0.25;
}
}  // namespace

int8_t occupancyOf(float cost, bool inside_region)
{
  if (!inside_region)
    return kOccupancyUnknown;
  if (!std::isfinite(cost))
    return kOccupancyLethal;
  const long v = std::lround(static_cast<double>(cost) * kOccupancyMaxCost);
  return static_cast<int8_t>(std::clamp(v, 0L, static_cast<long>(kOccupancyMaxCost)));
}

std::vector<float> searchCost(const CostmapBundle& bundle, double filled_cost_penalty, bool filled_traversable)
{
  std::vector<float> cost = bundle.cost;
  if (bundle.filled.empty())
    return cost;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < cost.size(); ++i)
    if (bundle.filled[i])
      cost[i] = filled_traversable ? cost[i] + static_cast<float>(filled_cost_penalty) : nan;
  return cost;
}

GlobalPlannerRosParams loadGlobalPlannerParams(const ros::NodeHandle& pnh)
{
  GlobalPlannerRosParams p;
  pnh.param("bundle", p.bundle, p.bundle);
  p.bundle = trim(p.bundle);
  pnh.param("cost_weight", p.cost_weight, p.cost_weight);
  pnh.param("snap_to_traversable", p.snap_to_traversable, p.snap_to_traversable);
  pnh.param("snap_radius_m", p.snap_radius_m, p.snap_radius_m);
  pnh.param("local_costmap_size_m", p.local_costmap_size_m, p.local_costmap_size_m);
  pnh.param("local_costmap_rate_hz", p.local_costmap_rate_hz, p.local_costmap_rate_hz);
  pnh.param("map_frame", p.map_frame, p.map_frame);
  pnh.param("robot_frame", p.robot_frame, p.robot_frame);
  pnh.param("tf_timeout_s", p.tf_timeout_s, p.tf_timeout_s);
  pnh.param("pose_max_age_s", p.pose_max_age_s, p.pose_max_age_s);
  pnh.param("filled_cost_penalty", p.filled_cost_penalty, p.filled_cost_penalty);
  pnh.param("filled_traversable", p.filled_traversable, p.filled_traversable);
  pnh.param("path_straightening", p.path_straightening, p.path_straightening);
  pnh.param("map_topic", p.map_topic, p.map_topic);
  p.map_topic = trim(p.map_topic);
  pnh.param("observed_topic", p.observed_topic, p.observed_topic);
  pnh.param("overlay_clear_radius_m", p.overlay_clear_radius_m, p.overlay_clear_radius_m);
  pnh.param("same_route_tolerance_m", p.same_route_tolerance_m, p.same_route_tolerance_m);
  const std::string ns = pnh.getNamespace();
  if (p.bundle.empty() && p.map_topic.empty())
    throw std::runtime_error(ns +
                             "/bundle is not set: give the cost-map bundle directory written by "
                             "preprocess_dem (launch argument bundle:=DIR), or ~map_topic to plan on a latched "
                             "OccupancyGrid (launch argument map_topic:=map)");
  if (!(p.overlay_clear_radius_m >= 0.0) || !std::isfinite(p.overlay_clear_radius_m))
    throw std::runtime_error(ns + "/overlay_clear_radius_m must be a finite number >= 0 m, got " +
                             std::to_string(p.overlay_clear_radius_m));
  if (!(p.same_route_tolerance_m >= 0.0))
    throw std::runtime_error(ns + "/same_route_tolerance_m must be >= 0 m, got " +
                             std::to_string(p.same_route_tolerance_m));
  if (!(p.cost_weight >= 0.0))
    throw std::runtime_error(ns + "/cost_weight must be >= 0 (dimensionless), got " + std::to_string(p.cost_weight));
  if (!(p.snap_radius_m >= 0.0))
    throw std::runtime_error(ns + "/snap_radius_m must be >= 0 m, got " + std::to_string(p.snap_radius_m));
  if (!(p.local_costmap_size_m > 0.0))
    throw std::runtime_error(ns + "/local_costmap_size_m must be > 0 m, got " + std::to_string(p.local_costmap_size_m));
  if (!(p.local_costmap_rate_hz >= 0.0))
    throw std::runtime_error(ns + "/local_costmap_rate_hz must be >= 0 Hz (0 = off), got " +
                             std::to_string(p.local_costmap_rate_hz));
  if (!(p.filled_cost_penalty >= 0.0) || !std::isfinite(p.filled_cost_penalty))
    throw std::runtime_error(ns + "/filled_cost_penalty must be a finite number >= 0 (cost units), got " +
                             std::to_string(p.filled_cost_penalty));
  if (!(p.tf_timeout_s >= 0.0))
    throw std::runtime_error(ns + "/tf_timeout_s must be >= 0 s, got " + std::to_string(p.tf_timeout_s));
  if (!(p.pose_max_age_s > 0.0))
    throw std::runtime_error(ns + "/pose_max_age_s must be > 0 s, got " + std::to_string(p.pose_max_age_s));
  return p;
}

GlobalPlanner::GlobalPlanner(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh)
    , params_(loadGlobalPlannerParams(pnh))
    , tf_listener_(tf_buffer_)
    , diagnostics_(nh, pnh, pnh.getNamespace())
{
  // Goals are taken at once (a relayed latched goal comes once) and served when the cost map is there.
  goal_sub_ = nh.subscribe("move_base_simple/goal", 1, &GlobalPlanner::onGoal, this);
  if (!params_.bundle.empty())
  {
    bundle_ = loadCostmapBundle(params_.bundle);
    initialise();
    return;
  }
  map_sub_ = nh.subscribe(params_.map_topic, 1, &GlobalPlanner::onMap, this);
  ROS_INFO("global planner: no ~bundle; waiting for the cost map on %s (OccupancyGrid)",
           nh.resolveName(params_.map_topic).c_str());
}

void GlobalPlanner::onMap(const nav_msgs::OccupancyGridConstPtr& map)
{
  if (ready_)
  {
    ROS_WARN_ONCE("global planner: a new map on %s is ignored: the first one is planned on (restart to change it)",
                  map_sub_.getTopic().c_str());
    return;
  }
  if (!map->header.frame_id.empty() && map->header.frame_id != params_.map_frame)
  {
    ROS_ERROR("global planner: the map on %s is in '%s', not ~map_frame '%s': ignored", map_sub_.getTopic().c_str(),
              map->header.frame_id.c_str(), params_.map_frame.c_str());
    return;
  }
  try
  {
    bundle_ = bundleFromOccupancyGrid(*map);
  }
  catch (const std::runtime_error& e)
  {
    ROS_ERROR("global planner: the map on %s cannot be planned on: %s", map_sub_.getTopic().c_str(), e.what());
    return;
  }
  initialise();
  if (pending_goal_)
    onGoal(pending_goal_);
}

void GlobalPlanner::initialise()
{
  ros::NodeHandle& nh = nh_;
  search_cost_ = searchCost(bundle_, params_.filled_cost_penalty, params_.filled_traversable);
  overlay_ =
      std::make_unique<ObservedOverlay>(bundle_.rows, bundle_.cols, bundle_.resolution_m, bundle_.xmin, bundle_.ymax);
  AStarParams ap;
  ap.resolution_m = bundle_.resolution_m;
  ap.cost_weight = params_.cost_weight;
  ap.snap_to_traversable = params_.snap_to_traversable;
  ap.snap_radius_cells = static_cast<int>(std::ceil(params_.snap_radius_m / bundle_.resolution_m));
  astar_.setParams(ap);
  buildGlobalGrid();
  setUpDiagnostics();  // before any callback that reports to it can run

  global_costmap_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("global_costmap", 1, true);
  local_costmap_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("local_costmap", 1);
  path_pub_ = nh.advertise<nav_msgs::Path>("global_path", 1, true);
  make_plan_srv_ = nh.advertiseService("make_plan", &GlobalPlanner::onMakePlan, this);
  if (!params_.observed_topic.empty())
  {
    observed_sub_ = nh.subscribe(params_.observed_topic, 1, &GlobalPlanner::onObserved, this);
    replan_srv_ = nh.advertiseService("replan", &GlobalPlanner::onReplan, this);
    check_route_srv_ = nh.advertiseService("check_route", &GlobalPlanner::onCheckRoute, this);
  }
  global_costmap_pub_.publish(global_grid_);
  if (params_.local_costmap_rate_hz > 0.0)
    local_timer_ =
        nh.createTimer(ros::Duration(1.0 / params_.local_costmap_rate_hz), &GlobalPlanner::onLocalTimer, this);
  // update() publishes once per ~diagnostic_period (1 s by default); ticking faster keeps that period.
  diagnostics_timer_ = nh.createTimer(ros::Duration(0.25), [this](const ros::TimerEvent&) { diagnostics_.update(); });
  ready_ = true;

  const long n_filled = std::count(bundle_.filled.begin(), bundle_.filled.end(), uint8_t(1));
  const std::string filled_rule = params_.filled_traversable ? "penalty " + std::to_string(params_.filled_cost_penalty)
                                                             : std::string("not traversable");
  ROS_INFO(
      "global planner: cost map %s, %d x %d cells of %.3f m, x [%.1f, %.1f] y [%.1f, %.1f] m in '%s', "
      "region radius %.1f m, cost_weight %.3f, %ld cells filled over DEM voids (%s)",
      bundle_.tif_path.c_str(), bundle_.cols, bundle_.rows, bundle_.resolution_m, bundle_.xmin, bundle_.xmax(),
      bundle_.ymin(), bundle_.ymax, params_.map_frame.c_str(), bundle_.radius_m, params_.cost_weight, n_filled,
      filled_rule.c_str());
}

void GlobalPlanner::buildGlobalGrid()
{
  global_grid_.header.frame_id = params_.map_frame;
  global_grid_.header.stamp = ros::Time::now();
  nav_msgs::MapMetaData& info = global_grid_.info;
  info.map_load_time = global_grid_.header.stamp;
  info.resolution = static_cast<float>(bundle_.resolution_m);
  info.width = static_cast<uint32_t>(bundle_.cols);
  info.height = static_cast<uint32_t>(bundle_.rows);
  info.origin.position.x = bundle_.xmin;
  info.origin.position.y = bundle_.ymin();
  info.origin.orientation.w = 1.0;
  global_grid_.data.resize(static_cast<std::size_t>(bundle_.rows) * bundle_.cols);
  // Raster row 0 is north; OccupancyGrid row 0 is south.
  for (int i = 0; i < bundle_.rows; ++i)
  {
    const int r = bundle_.rows - 1 - i;
    const float* src = search_cost_.data() + static_cast<std::size_t>(r) * bundle_.cols;
    int8_t* dst = global_grid_.data.data() + static_cast<std::size_t>(i) * bundle_.cols;
    for (int j = 0; j < bundle_.cols; ++j)
      dst[j] = occupancyOf(src[j], bundle_.insideRegion(Cell{ r, j }));
  }
  const auto& cells = global_grid_.data;
  global_lethal_ = static_cast<std::size_t>(std::count(cells.begin(), cells.end(), kOccupancyLethal));
  global_unknown_ = static_cast<std::size_t>(std::count(cells.begin(), cells.end(), kOccupancyUnknown));
  const int n = std::max(1, static_cast<int>(std::lround(params_.local_costmap_size_m / bundle_.resolution_m)));
  local_grid_.header.frame_id = params_.map_frame;
  local_grid_.info = info;
  local_grid_.info.width = local_grid_.info.height = static_cast<uint32_t>(n);
  local_grid_.data.assign(static_cast<std::size_t>(n) * n, kOccupancyUnknown);
}

bool GlobalPlanner::robotPose(const ros::Duration& timeout, geometry_msgs::PoseStamped& pose, std::string& why) const
{
  try
  {
    const geometry_msgs::TransformStamped t =
        tf_buffer_.lookupTransform(params_.map_frame, params_.robot_frame, ros::Time(0), timeout);
    pose.header = t.header;
    pose.pose.position.x = t.transform.translation.x;
    pose.pose.position.y = t.transform.translation.y;
    pose.pose.position.z = t.transform.translation.z;
    pose.pose.orientation = t.transform.rotation;
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    why = "no transform " + params_.map_frame + " -> " + params_.robot_frame + " (" + e.what() +
          "); is the robot's localisation publishing TF?";
    return false;
  }
}

bool GlobalPlanner::toMapFrame(const geometry_msgs::PoseStamped& in, geometry_msgs::PoseStamped& out,
                               std::string& why) const
{
  if (in.header.frame_id.empty() || in.header.frame_id == params_.map_frame)
  {
    out = in;
    out.header.frame_id = params_.map_frame;
    return true;
  }
  try
  {
    geometry_msgs::PoseStamped latest = in;
    latest.header.stamp = ros::Time(0);  // the latest transform: map-fixed frames do not move
    out = tf_buffer_.transform(latest, params_.map_frame, ros::Duration(params_.tf_timeout_s));
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    why = "cannot transform a pose from '" + in.header.frame_id + "' to '" + params_.map_frame + "': " + e.what();
    return false;
  }
}

bool GlobalPlanner::cellOf(const geometry_msgs::PoseStamped& pose, const char* what, Cell& cell, std::string& why) const
{
  const double x = pose.pose.position.x, y = pose.pose.position.y;
  const std::optional<Cell> c = bundle_.cellAt(x, y);
  if (!c)
  {
    why = std::string(what) + " " + describeXY(x, y) + " is outside the cost map x [" + std::to_string(bundle_.xmin) +
          ", " + std::to_string(bundle_.xmax()) + "] y [" + std::to_string(bundle_.ymin()) + ", " +
          std::to_string(bundle_.ymax) + "] m in '" + params_.map_frame + "'";
    return false;
  }
  cell = *c;
  return true;
}

bool GlobalPlanner::plan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                         double goal_tolerance_m, nav_msgs::Path& path, std::string& why, double& planning_ms,
                         const std::vector<float>* cost)
{
  Cell s, g;
  if (!cellOf(start, "start", s, why) || !cellOf(goal, "goal", g, why))
    return false;
  const CostGrid grid{ (cost ? *cost : search_cost_).data(), bundle_.rows, bundle_.cols };
  if (goal_tolerance_m > 0.0 && !std::isfinite(grid.at(g)))
  {
    const int radius = static_cast<int>(std::floor(goal_tolerance_m / bundle_.resolution_m));
    if (const std::optional<Cell> moved = nearestTraversable(grid, g, radius))
      g = *moved;
  }
  const auto t0 = std::chrono::steady_clock::now();
  AStarResult result;
  try
  {
    std::lock_guard<std::mutex> lock(plan_mutex_);
    result = astar_.plan(grid, s, g);
  }
  catch (const std::invalid_argument& e)
  {
    why = std::string(e.what()) + " (start " + describeXY(start.pose.position.x, start.pose.position.y) + ", goal " +
          describeXY(goal.pose.position.x, goal.pose.position.y) +
          "; a goal in an untraversable cell can be moved with "
          "~snap_to_traversable or the GetPlan tolerance)";
    return false;
  }
  const auto t1 = std::chrono::steady_clock::now();
  if (!result.found)
  {
    planning_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    why = result.reason;
    return false;
  }
  // The any-angle post-pass (path_straightening.h): never costlier than the A*'s optimum, never through or
  // touching an untraversable cell; the published path is densified to the 8-connected path's spacing.
  StraightenedPath straight;
  if (params_.path_straightening)
  {
    PathStraighteningParams sp;
    sp.resolution_m = bundle_.resolution_m;
    sp.cost_weight = params_.cost_weight;
    straight = straightenPath(grid, result.path, sp);
  }
  const auto t2 = std::chrono::steady_clock::now();
  planning_ms = std::chrono::duration<double, std::milli>(t2 - t0).count();
  const double straighten_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  path = params_.path_straightening ? toPath(straight.vertices, true, goal) : toPath(result.path, false, goal);
  double length = 0.0;
  for (std::size_t i = 1; i < path.poses.size(); ++i)
    length += std::hypot(path.poses[i].pose.position.x - path.poses[i - 1].pose.position.x,
                         path.poses[i].pose.position.y - path.poses[i - 1].pose.position.y);
  char summary[256];
  if (params_.path_straightening)
    std::snprintf(summary, sizeof(summary),
                  "path of %zu poses, %.1f m, cost %.1f, %zu expansions in %.1f ms; straightened to %zu segments "
                  "(8-connected: %.1f m, cost %.1f) in %.1f ms",
                  path.poses.size(), length, straight.total_cost, result.expansions, planning_ms,
                  straight.vertices.size() > 0 ? straight.vertices.size() - 1 : 0, straight.grid_length_m,
                  result.total_cost, straighten_ms);
  else
    std::snprintf(summary, sizeof(summary), "path of %zu poses, %.1f m, cost %.1f, %zu expansions in %.1f ms",
                  path.poses.size(), length, result.total_cost, result.expansions, planning_ms);
  why = summary;  // on success the caller records the summary
  ROS_INFO("global planner: %s", summary);
  return true;
}

nav_msgs::Path GlobalPlanner::toPath(const std::vector<Cell>& cells, bool densify,
                                     const geometry_msgs::PoseStamped& goal) const
{
  nav_msgs::Path path;
  path.header.frame_id = params_.map_frame;
  path.header.stamp = ros::Time::now();
  const auto add = [&](double x, double y) {
    geometry_msgs::PoseStamped p;
    p.header = path.header;
    p.pose.position.x = x;
    p.pose.position.y = y;
    path.poses.push_back(p);
  };
  double x0 = 0.0, y0 = 0.0;
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    double x = 0.0, y = 0.0;
    bundle_.cellCentre(cells[i], x, y);
    if (densify && i > 0)
    {
      // ceil(length / resolution) equal pieces: poses at most one cell apart (the relative 1e-9 keeps a
      // straight step of exactly one cell in one piece).
      const int pieces =
          std::max(1, static_cast<int>(std::ceil(std::hypot(x - x0, y - y0) / bundle_.resolution_m - 1e-9)));
      for (int k = 1; k < pieces; ++k)
        add(x0 + (x - x0) * k / pieces, y0 + (y - y0) * k / pieces);
    }
    add(x, y);
    x0 = x;
    y0 = y;
  }
  // Orientation along the path: towards the next pose; the last pose keeps the goal's orientation.
  double yaw = 0.0;
  for (std::size_t i = 0; i < path.poses.size(); ++i)
  {
    if (i + 1 < path.poses.size())
      yaw = std::atan2(path.poses[i + 1].pose.position.y - path.poses[i].pose.position.y,
                       path.poses[i + 1].pose.position.x - path.poses[i].pose.position.x);
    else if (validQuaternion(goal.pose.orientation))
      yaw = tf2::getYaw(goal.pose.orientation);
    tf2::Quaternion q;
    q.setRPY(0.0, 0.0, yaw);
    path.poses[i].pose.orientation = tf2::toMsg(q);
  }
  return path;
}

void GlobalPlanner::onGoal(const geometry_msgs::PoseStampedConstPtr& goal_msg)
{
  if (!ready_)
  {
    pending_goal_ = goal_msg;
    ROS_INFO("global planner: goal received before the cost map: planned when the map arrives");
    return;
  }
  recordGoal("move_base_simple/goal");
  geometry_msgs::PoseStamped start, goal;
  std::string why;
  double planning_ms = 0.0;
  nav_msgs::Path path;
  const bool goal_ok = toMapFrame(*goal_msg, goal, why);
  if (goal_ok)
    newMission(goal);
  const bool ok = goal_ok && robotPose(ros::Duration(params_.tf_timeout_s), start, why) &&
                  plan(start, goal, 0.0, path, why, planning_ms);
  recordPlan(ok, why, planning_ms);
  route_ = path;
  if (!ok)
  {
    ROS_ERROR_THROTTLE(2.0, "global planner: no path for the goal on move_base_simple/goal: %s", why.c_str());
    path.header.frame_id = params_.map_frame;  // an empty path tells followers there is no plan
    path.header.stamp = ros::Time::now();
    path.poses.clear();
  }
  path_pub_.publish(path);
}

bool GlobalPlanner::onMakePlan(nav_msgs::GetPlan::Request& req, nav_msgs::GetPlan::Response& res)
{
  if (!ready_)
  {
    ROS_WARN_THROTTLE(1.0, "global planner: make_plan before the cost map arrived on ~map_topic: empty plan");
    return true;
  }
  // Start: from the request, or from TF (map -> robot_frame) when the request's start has an empty frame_id.
  // Goal: an empty frame_id means the map frame. tolerance (m) lets an untraversable goal move that far.
  recordGoal("make_plan");
  res.plan.header.frame_id = params_.map_frame;
  res.plan.header.stamp = ros::Time::now();
  geometry_msgs::PoseStamped start, goal;
  std::string why;
  double planning_ms = 0.0;
  const bool start_ok = req.start.header.frame_id.empty() ? robotPose(ros::Duration(params_.tf_timeout_s), start, why)
                                                          : toMapFrame(req.start, start, why);
  nav_msgs::Path path;
  const bool ok =
      start_ok && toMapFrame(req.goal, goal, why) && plan(start, goal, req.tolerance, path, why, planning_ms);
  recordPlan(ok, why, planning_ms);
  if (ok)
  {
    res.plan = path;
    path_pub_.publish(path);
    newMission(goal);
    route_ = path;
  }
  else
  {
    ROS_WARN_THROTTLE(1.0, "global planner: make_plan returns an empty plan: %s", why.c_str());
  }
  return true;
}

void GlobalPlanner::newMission(const geometry_msgs::PoseStamped& goal)
{
  {
    std::lock_guard<std::mutex> lock(overlay_mutex_);
    overlay_->clear();  // a new goal: a new mission with its own observations
  }
  std::lock_guard<std::mutex> lock(status_mutex_);
  goal_ = goal;
  have_goal_ = true;
  status_.overlay_cells = 0;
}

void GlobalPlanner::onObserved(const nav_msgs::OccupancyGridConstPtr& grid)
{
  std::lock_guard<std::mutex> lock(status_mutex_);
  observed_ = grid;
}

bool GlobalPlanner::mergeObserved(std::string& why)
{
  nav_msgs::OccupancyGridConstPtr grid;
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    grid = observed_;
  }
  if (!grid)
    return true;  // nothing observed yet: the overlay stays as it is
  geometry_msgs::TransformStamped t;
  try
  {
    // At the grid's stamp: its cells were placed in its frame (odom) then; map <- odom moves with localisation.
    t = tf_buffer_.lookupTransform(params_.map_frame, grid->header.frame_id, grid->header.stamp,
                                   ros::Duration(params_.tf_timeout_s));
  }
  catch (const tf2::TransformException& e)
  {
    try
    {
      t = tf_buffer_.lookupTransform(params_.map_frame, grid->header.frame_id, ros::Time(0));
    }
    catch (const tf2::TransformException& e2)
    {
      why = "cannot place the observed grid (" + observed_sub_.getTopic() + ") in '" + params_.map_frame +
            "': " + e2.what();
      return false;
    }
  }
  const double yaw = tf2::getYaw(t.transform.rotation), cy = std::cos(yaw), sy = std::sin(yaw);
  const double tx = t.transform.translation.x, ty = t.transform.translation.y;
  merged_ = grid;
  merged_x_ = tx;
  merged_y_ = ty;
  merged_yaw_ = yaw;
  const auto& info = grid->info;
  const double res = info.resolution, ox = info.origin.position.x, oy = info.origin.position.y;
  const double oyaw = tf2::getYaw(info.origin.orientation), ocy = std::cos(oyaw), osy = std::sin(oyaw);
  std::vector<ObservedCell> cells;
  cells.reserve(grid->data.size() / 4);
  for (uint32_t i = 0; i < info.height; ++i)
    for (uint32_t j = 0; j < info.width; ++j)
    {
      const int8_t v = grid->data[static_cast<std::size_t>(i) * info.width + j];
      if (v < 0)
        continue;  // unobserved: says nothing
      const double u = (j + 0.5) * res, w = (i + 0.5) * res;
      const double gx = ox + ocy * u - osy * w, gy = oy + osy * u + ocy * w;  // grid frame
      cells.push_back({ tx + cy * gx - sy * gy, ty + sy * gx + cy * gy, v >= kOccupancyLethal });
    }
  overlay_->merge(cells, res);
  return true;
}

int GlobalPlanner::observedAt(double x, double y) const
{
  if (!merged_)
    return -2;
  // map -> grid frame (the inverse of the merge's transform), then the grid's own origin.
  const double c = std::cos(merged_yaw_), s = std::sin(merged_yaw_);
  const double gx = c * (x - merged_x_) + s * (y - merged_y_), gy = -s * (x - merged_x_) + c * (y - merged_y_);
  const auto& info = merged_->info;
  const double oyaw = tf2::getYaw(info.origin.orientation), oc = std::cos(oyaw), os = std::sin(oyaw);
  const double u = oc * (gx - info.origin.position.x) + os * (gy - info.origin.position.y);
  const double w = -os * (gx - info.origin.position.x) + oc * (gy - info.origin.position.y);
  const double j = std::floor(u / info.resolution), i = std::floor(w / info.resolution);
  if (!(j >= 0.0 && j < info.width && i >= 0.0 && i < info.height))
    return -2;
  return merged_->data[static_cast<std::size_t>(i) * info.width + static_cast<std::size_t>(j)];
}

bool GlobalPlanner::blockWhereNotPassable(const nav_msgs::Path& path, const geometry_msgs::PoseStamped& robot)
{
  // The local planner found no way along this route: from the first pose beyond the cleared disc that the
  // observed grid does not hold free (lethal or unobserved), block block_length_m of the route and a disc
  // round it, so that the search has to find another way there. Poses beyond the grid end the walk.
  const double block_length_m = 3.0;
  // A disc round each pose, wider than same_route_tolerance_m: the route has to leave this way, not shift by a cell.
  const double radius = params_.same_route_tolerance_m + bundle_.resolution_m;
  std::size_t blocked = 0;
  double along = 0.0;
  bool blocking = false;
  const geometry_msgs::Point* first = nullptr;
  for (std::size_t i = 0; i < path.poses.size(); ++i)
  {
    const auto& p = path.poses[i].pose.position;
    if (i > 0)
      along += std::hypot(p.x - path.poses[i - 1].pose.position.x, p.y - path.poses[i - 1].pose.position.y);
    if (std::hypot(p.x - robot.pose.position.x, p.y - robot.pose.position.y) <= params_.overlay_clear_radius_m)
      continue;
    const int v = observedAt(p.x, p.y);
    if (v == -2)
      break;  // beyond the observed grid: it says nothing there
    if (!blocking && v >= 0 && v < kOccupancyLethal)
      continue;  // observed free: passable as far as the map knows
    if (!blocking)
    {
      blocking = true;
      along = 0.0;
      first = &p;
    }
    if (along > block_length_m)
      break;
    blocked += overlay_->markAround(p.x, p.y, radius, robot.pose.position.x, robot.pose.position.y,
                                    params_.overlay_clear_radius_m);
  }
  if (!first)
    return false;
  ROS_INFO(
      "global planner: replan: the route is not passable for the local planner from (%.1f, %.1f) m: %zu "
      "cells round it blocked",
      first->x, first->y, blocked);
  return true;
}

bool GlobalPlanner::sameRoute(const nav_msgs::Path& a, const nav_msgs::Path& b) const
{
  // Every pose of a within the tolerance of some pose of b (paths of cell centres, dense enough).
  if (a.poses.empty() || b.poses.empty())
    return false;
  const double tol = params_.same_route_tolerance_m + bundle_.resolution_m;
  for (const auto& p : a.poses)
  {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& q : b.poses)
      best = std::min(best, std::hypot(p.pose.position.x - q.pose.position.x, p.pose.position.y - q.pose.position.y));
    if (best > tol)
      return false;
  }
  return true;
}

bool GlobalPlanner::onReplan(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  return replan(false, res);
}

bool GlobalPlanner::onCheckRoute(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  return replan(true, res);
}

bool GlobalPlanner::routeClear(const geometry_msgs::PoseStamped& robot) const
{
  // The part of the route from its pose nearest the robot on: clear when none of its cells is observed lethal.
  if (route_.poses.empty())
    return false;
  std::size_t nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < route_.poses.size(); ++i)
  {
    const auto& p = route_.poses[i].pose.position;
    const double d = std::hypot(p.x - robot.pose.position.x, p.y - robot.pose.position.y);
    if (d < best)
    {
      best = d;
      nearest = i;
    }
  }
  for (std::size_t i = nearest; i < route_.poses.size(); ++i)
  {
    const auto c = bundle_.cellAt(route_.poses[i].pose.position.x, route_.poses[i].pose.position.y);
    if (c && overlay_->lethal(*c))
      return false;
  }
  return true;
}

bool GlobalPlanner::replan(bool keep_clear_route, std_srvs::Trigger::Response& res)
{
  // The reply's message starts with the outcome: REPLANNED, SAME_ROUTE, NO_ROUTE or ERROR (DESIGN.md 10).
  const auto reply = [&](bool ok, const std::string& msg) {
    res.success = ok;
    res.message = msg;
    std::lock_guard<std::mutex> lock(status_mutex_);
    ++status_.replans;
    status_.replans_no_route += msg.rfind("NO_ROUTE", 0) == 0 ? 1 : 0;
    status_.last_replan = msg;
    status_.overlay_cells = overlay_->lethalCount();
    if (ok)
      ROS_INFO("global planner: replan: %s", msg.c_str());
    else
      ROS_WARN("global planner: replan: %s", msg.c_str());
    return true;
  };
  std::lock_guard<std::mutex> overlay_lock(overlay_mutex_);  // one replan at a time; goals clear the overlay
  geometry_msgs::PoseStamped goal, start;
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    if (!have_goal_)
      return reply(false, "ERROR: no goal to replan to (send move_base_simple/goal or call make_plan first)");
    goal = goal_;
  }
  std::string why;
  if (!robotPose(ros::Duration(params_.tf_timeout_s), start, why))
    return reply(false, "ERROR: " + why);
  Cell start_cell, goal_cell;
  if (!cellOf(start, "the robot", start_cell, why) || !cellOf(goal, "goal", goal_cell, why))
    return reply(false, "ERROR: " + why);
  if (!mergeObserved(why))
    return reply(false, "ERROR: " + why);
  const std::size_t cleared =
      overlay_->clearAround(start.pose.position.x, start.pose.position.y, params_.overlay_clear_radius_m);
  if (cleared > 0)
    ROS_INFO(
        "global planner: replan: %zu observed-obstacle cells within %.2f m of the vehicle cleared (it stands "
        "there)",
        cleared, params_.overlay_clear_radius_m);
  if (keep_clear_route && routeClear(start))
    return reply(true, "SAME_ROUTE: the route is clear of the " + std::to_string(overlay_->lethalCount()) +
                           " observed-obstacle cells");
  if (overlay_->lethal(goal_cell))
    return reply(false, "NO_ROUTE: the observed obstacles cover the goal " +
                            describeXY(goal.pose.position.x, goal.pose.position.y) + "; the old route is kept");
  overlay_->apply(search_cost_, replan_cost_);
  nav_msgs::Path path;
  double planning_ms = 0.0;
  const bool ok = plan(start, goal, 0.0, path, why, planning_ms, &replan_cost_);
  recordPlan(ok, why, planning_ms);
  const std::size_t lethal = overlay_->lethalCount();
  if (!ok)
    return reply(false, "NO_ROUTE: no route round the " + std::to_string(lethal) + " observed-obstacle cells: " + why);
  // The same route is not published again: followers keep their progress, and a late copy of it cannot
  // arrive after the local planner has given up (a new global_path ends its NO_ROUTE).
  bool same = sameRoute(path, route_);
  if (same && !keep_clear_route && blockWhereNotPassable(path, start))
  {
    // Forced by a local planner without a way: the same route again would leave it where it is.
    overlay_->apply(search_cost_, replan_cost_);
    nav_msgs::Path other;
    if (!plan(start, goal, 0.0, other, why, planning_ms, &replan_cost_))
      return reply(false,
                   "NO_ROUTE: no route round the " + std::to_string(overlay_->lethalCount()) +
                       " observed-obstacle cells once the followed one was blocked where it is not passable: " + why);
    path = other;
    same = sameRoute(path, route_);
  }
  if (!same)
  {
    route_ = path;
    path_pub_.publish(path);
  }
  return reply(true, std::string(same ? "SAME_ROUTE" : "REPLANNED") + ": " + why + " (round " + std::to_string(lethal) +
                         " observed-obstacle cells)");
}

void GlobalPlanner::onLocalTimer(const ros::TimerEvent&)
{
  geometry_msgs::PoseStamped robot;
  std::string why;
  if (!robotPose(ros::Duration(0), robot, why) ||
      !(std::isfinite(robot.pose.position.x) && std::isfinite(robot.pose.position.y)))
  {
    if (why.empty())
      why = "the robot pose from TF is not finite";
    ROS_ERROR_THROTTLE(10.0, "global planner: local_costmap not published: %s", why.c_str());
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_.local_costmap_why = why;
    return;
  }
  // The window is aligned with the global grid so its cells are the global cells around the robot.
  const int n = static_cast<int>(local_grid_.info.width);
  const double res = bundle_.resolution_m;
  // Cell of the robot counted from the south-west corner, clamped so that a far-away robot stays an int.
  const double limit = 1e8;
  const double fc = std::clamp(std::floor((robot.pose.position.x - bundle_.xmin) / res), -limit, limit);
  const double fr = std::clamp(std::floor((robot.pose.position.y - bundle_.ymin()) / res), -limit, limit);
  const int col0 = static_cast<int>(fc) - n / 2;
  const int row0 = static_cast<int>(fr) - n / 2;
  local_grid_.header.stamp = robot.header.stamp.isZero() ? ros::Time::now() : robot.header.stamp;
  local_grid_.info.map_load_time = global_grid_.info.map_load_time;
  local_grid_.info.origin.position.x = bundle_.xmin + col0 * res;
  local_grid_.info.origin.position.y = bundle_.ymin() + row0 * res;
  for (int i = 0; i < n; ++i)
  {
    const int gr = row0 + i;
    for (int j = 0; j < n; ++j)
    {
      const int gc = col0 + j;
      const bool inside = gr >= 0 && gr < bundle_.rows && gc >= 0 && gc < bundle_.cols;
      local_grid_.data[static_cast<std::size_t>(i) * n + j] =
          inside ? global_grid_.data[static_cast<std::size_t>(gr) * bundle_.cols + gc] : kOccupancyUnknown;
    }
  }
  local_costmap_pub_.publish(local_grid_);
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    status_.local_costmap_why.clear();
  }
  if (local_rate_)
    local_rate_->tick();
}

// ---- Diagnostics (what each status means for a person: README_node.md, "Diagnostics") ---------------

void GlobalPlanner::setUpDiagnostics()
{
  diagnostics_.setHardwareID("cost map " + bundle_.tif_path);
  diagnostics_.add("goal", this, &GlobalPlanner::diagnoseGoal);
  diagnostics_.add("robot pose", this, &GlobalPlanner::diagnoseRobotPose);
  diagnostics_.add("planning", this, &GlobalPlanner::diagnosePlanning);
  diagnostics_.add("global_costmap", this, &GlobalPlanner::diagnoseGlobalCostmap);
  if (params_.local_costmap_rate_hz > 0.0)
  {
    // The timer's rate within 10 %, over the last 5 updates.
    local_rate_min_hz_ = local_rate_max_hz_ = params_.local_costmap_rate_hz;
    local_rate_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
        diagnostic_updater::FrequencyStatusParam(&local_rate_min_hz_, &local_rate_max_hz_, 0.1, 5),
        "local_costmap rate");
    diagnostics_.add(*local_rate_);
  }
  diagnostics_.add("local_costmap", this, &GlobalPlanner::diagnoseLocalCostmap);
  if (!params_.observed_topic.empty())
    diagnostics_.add("replanning", this, &GlobalPlanner::diagnoseReplanning);
}

void GlobalPlanner::recordGoal(const char* from)
{
  std::lock_guard<std::mutex> lock(status_mutex_);
  status_.last_goal = ros::Time::now();
  status_.last_goal_from = from;
}

void GlobalPlanner::recordPlan(bool ok, const std::string& outcome, double planning_ms)
{
  std::lock_guard<std::mutex> lock(status_mutex_);
  ++(ok ? status_.plans_ok : status_.plans_failed);
  status_.last_ok = ok;
  status_.last_outcome = outcome;
  status_.last_planning_ms = planning_ms;
  status_.max_planning_ms = std::max(status_.max_planning_ms, planning_ms);
}

void GlobalPlanner::diagnoseGoal(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  // Goals come when a person or a mission sends one: their age is information, never a fault.
  std::lock_guard<std::mutex> lock(status_mutex_);
  using diagnostic_msgs::DiagnosticStatus;
  if (status_.last_goal.isZero())
  {
    status.summary(DiagnosticStatus::OK, "no goal received yet (move_base_simple/goal or make_plan)");
    return;
  }
  const double age_s = (ros::Time::now() - status_.last_goal).toSec();
  status.summaryf(DiagnosticStatus::OK, "last goal %.1f s ago from %s", age_s, status_.last_goal_from.c_str());
  status.add("last goal age (s)", age_s);
  status.add("last goal from", status_.last_goal_from);
}

void GlobalPlanner::diagnoseRobotPose(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  geometry_msgs::PoseStamped robot;
  std::string why;
  status.add("transform", params_.map_frame + " -> " + params_.robot_frame);
  if (!robotPose(ros::Duration(0), robot, why))
  {
    status.summary(DiagnosticStatus::ERROR, why + ": goals without a start and local_costmap cannot be served");
    return;
  }
  if (robot.header.stamp.isZero())
  {
    status.summary(DiagnosticStatus::OK, "static transform");
    return;
  }
  const double age_s = (ros::Time::now() - robot.header.stamp).toSec();
  status.add("age (s)", age_s);
  status.add("pose_max_age_s", params_.pose_max_age_s);
  if (age_s > params_.pose_max_age_s)
    status.summaryf(DiagnosticStatus::WARN,
                    "robot pose is %.2f s old (more than ~pose_max_age_s = %.2f s): is the "
                    "localisation running?",
                    age_s, params_.pose_max_age_s);
  else
    status.summaryf(DiagnosticStatus::OK, "robot pose %.2f s old", age_s);
}

void GlobalPlanner::diagnosePlanning(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  std::lock_guard<std::mutex> lock(status_mutex_);
  status.add("plans ok", status_.plans_ok);
  status.add("plans failed", status_.plans_failed);
  status.add("last planning time (ms)", status_.last_planning_ms);
  status.add("longest planning time (ms)", status_.max_planning_ms);
  if (status_.plans_ok + status_.plans_failed == 0)
    status.summary(DiagnosticStatus::OK, "idle: no plan requested yet");
  else if (status_.last_ok)
    status.summary(DiagnosticStatus::OK, "last plan ok: " + status_.last_outcome);
  else
    status.summary(DiagnosticStatus::WARN, "last plan failed: " + status_.last_outcome);
}

void GlobalPlanner::diagnoseGlobalCostmap(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  const std::size_t cells = global_grid_.data.size();
  const std::size_t traversable = cells - global_lethal_ - global_unknown_;
  status.add("cells", cells);
  status.add("traversable cells", traversable);
  status.add("lethal cells (100)", global_lethal_);
  status.add("unknown cells (-1)", global_unknown_);
  status.add("filled cells (DEM voids)", std::count(bundle_.filled.begin(), bundle_.filled.end(), uint8_t(1)));
  status.add("subscribers", global_costmap_pub_.getNumSubscribers());
  if (traversable == 0)
    status.summary(DiagnosticStatus::ERROR, "published (latched) but no cell is traversable: check the bundle");
  else
    status.summaryf(DiagnosticStatus::OK, "published (latched): %u x %u cells of %.2f m", global_grid_.info.width,
                    global_grid_.info.height, global_grid_.info.resolution);
}

void GlobalPlanner::diagnoseLocalCostmap(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  if (params_.local_costmap_rate_hz <= 0.0)
  {
    status.summary(DiagnosticStatus::OK, "off (~local_costmap_rate_hz = 0)");
    return;
  }
  std::lock_guard<std::mutex> lock(status_mutex_);
  if (!status_.local_costmap_why.empty())
    status.summary(DiagnosticStatus::ERROR, "not published: " + status_.local_costmap_why);
  else
    status.summaryf(DiagnosticStatus::OK, "published at %.2f Hz around the robot", params_.local_costmap_rate_hz);
}

void GlobalPlanner::diagnoseReplanning(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  std::lock_guard<std::mutex> lock(status_mutex_);
  status.add("replans", status_.replans);
  status.add("replans without a route", status_.replans_no_route);
  status.add("observed-obstacle cells", status_.overlay_cells);
  status.add("observed grid", observed_ ? "received" : "none yet");
  if (status_.replans == 0)
    status.summary(DiagnosticStatus::OK, "no replan requested");
  else if (status_.last_replan.rfind("NO_ROUTE", 0) == 0 || status_.last_replan.rfind("ERROR", 0) == 0)
    status.summary(DiagnosticStatus::ERROR, "last replan: " + status_.last_replan);
  else
    status.summary(DiagnosticStatus::OK, "last replan: " + status_.last_replan);
}

}  // namespace dem_global_planner
