#include "lidar_local_corrector/ros/local_corrector_ros.h"

#include "lidar_local_corrector/ros/corrector_markers.h"
#include "lidar_local_corrector/ros/wall_clock_tf.h"

#include <boost/bind/bind.hpp>
#include <boost/make_shared.hpp>
#include <geometry_msgs/Twist.h>
#include <std_msgs/Bool.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>  // getYaw
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace lidar_local_corrector
{
namespace
{

// Every reconfigurable parameter, by the name it has in cfg/LocalCorrector.cfg and config/*.yaml: the
// core's field of the same name (the memory's carry their unit in the ROS name).
void applyConfig(const LocalCorrectorConfig& c, LocalCorrectorParams& p, LocalCorrectorRosParams& r)
{
  p.slope.window_size = c.window_size;
  p.slope.k_warn = c.k_warn;
  p.slope.k_crit = c.k_crit;
  p.slope.min_warn_margin = c.min_warn_margin;
  p.slope.min_crit_margin = c.min_crit_margin;
  p.slope.min_samples = c.min_samples;
  p.slope.max_slope = c.max_slope;
  p.steering.lookahead_distance = c.lookahead_distance;
  p.steering.corridor_half_width = c.corridor_half_width;
  p.steering.min_obstacle_height = c.min_obstacle_height;
  p.steering.min_obstacle_points = c.min_obstacle_points;
  p.steering.tau_skew = c.tau_skew;
  p.steering.omega_base = c.omega_base;
  p.steering.omega_max = c.omega_max;
  p.steering.v_nominal = c.v_nominal;
  p.steering.v_avoid = c.v_avoid;
  p.steering.v_max = c.v_max;
  p.steering.escape_distance = c.escape_distance;
  p.steering.escape_omega_gain = c.escape_omega_gain;
  p.steering.tie_side = c.tie_side;
  p.steering.avoid_only_on_warn = c.avoid_only_on_warn;
  p.steering.halt_duration = c.halt_duration;
  p.steering.backup_duration = c.backup_duration;
  p.steering.backup_speed = c.backup_speed;
  p.steering.side_reset_time = c.side_reset_time;
  p.steering.avoid_corridor_margin = c.avoid_corridor_margin;
  p.steering.clearance_width = c.clearance_width;
  p.memory.duration = c.memory_duration_s;
  p.memory.radius = c.memory_radius_m;
  r.stale_timeout_s = c.stale_timeout_s;
  r.stop_when_blind = c.stop_when_blind;
}

uint8_t toStateAction(SteeringDecision::Action action)
{
  switch (action)
  {
    case SteeringDecision::AVOID:
      return CorrectorState::AVOID;
    case SteeringDecision::ESCAPE:
      return CorrectorState::ESCAPE;
    case SteeringDecision::EMERGENCY_HALT:
      return CorrectorState::EMERGENCY_HALT;
    case SteeringDecision::EMERGENCY_BACKUP:
      return CorrectorState::EMERGENCY_BACKUP;
    case SteeringDecision::NONE:
    default:
      return CorrectorState::NONE;
  }
}

const char* actionName(uint8_t action)
{
  switch (action)
  {
    case CorrectorState::NONE:
      return "NONE";
    case CorrectorState::AVOID:
      return "AVOID";
    case CorrectorState::ESCAPE:
      return "ESCAPE";
    case CorrectorState::EMERGENCY_HALT:
      return "EMERGENCY_HALT";
    case CorrectorState::EMERGENCY_BACKUP:
      return "EMERGENCY_BACKUP";
    case CorrectorState::BLIND:
      return "BLIND";
    default:
      return "UNKNOWN";
  }
}

}  // namespace

LocalCorrectorRos::LocalCorrectorRos(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), diagnostics_(nh, pnh, pnh.getNamespace()), reconfigure_(pnh)
{
  pnh_.param("frame_id", ros_params_.frame_id, ros_params_.frame_id);
  pnh_.param("sync_queue_size", ros_params_.sync_queue_size, ros_params_.sync_queue_size);
  pnh_.param("check_rate_hz", ros_params_.check_rate_hz, ros_params_.check_rate_hz);
  pnh_.param("warn_period_s", ros_params_.warn_period_s, ros_params_.warn_period_s);
  pnh_.param("memory_frame", ros_params_.memory_frame, ros_params_.memory_frame);
  pnh_.param("memory_tf_timeout_s", ros_params_.memory_tf_timeout_s, ros_params_.memory_tf_timeout_s);
  pnh_.param("memory_resolution_m", core_params_.memory.resolution, core_params_.memory.resolution);
  if (!ros_params_.memory_frame.empty())
  {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh_);
  }
  if (!(ros_params_.check_rate_hz > 0.0))
  {
    throw std::invalid_argument("LocalCorrector: check_rate_hz must be > 0 (Hz), got " +
                                std::to_string(ros_params_.check_rate_hz));
  }
  cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("corrector/cmd_vel", 1);
  override_pub_ = nh_.advertise<std_msgs::Bool>("corrector/override", 1);
  state_pub_ = nh_.advertise<StateMsg>("corrector/state", 1);
  marker_pub_ = nh_.advertise<visualization_msgs::MarkerArray>("corrector/markers", 1);
  reconfigure_.setCallback([this](Config& config, uint32_t level) { onReconfigure(config, level); });

  diagnostics_.setHardwareID("lidar_local_corrector");
  diagnostics_.add("local corrector", this, &LocalCorrectorRos::diagnose);
  last_input_ = ros::Time::now();
  const uint32_t queue = static_cast<uint32_t>(std::max(1, ros_params_.sync_queue_size));
  cloud_sub_.subscribe(nh_, "obstacle_points", queue, ros::TransportHints().tcpNoDelay());
  plane_sub_.subscribe(nh_, "ground_plane", queue, ros::TransportHints().tcpNoDelay());
  sync_ = std::make_unique<message_filters::TimeSynchronizer<sensor_msgs::PointCloud2, GroundPlaneStamped>>(
      cloud_sub_, plane_sub_, queue);
  sync_->registerCallback(
      boost::bind(&LocalCorrectorRos::onInput, this, boost::placeholders::_1, boost::placeholders::_2));
  check_timer_ = nh_.createTimer(ros::Duration(1.0 / ros_params_.check_rate_hz), &LocalCorrectorRos::onCheck, this);
  ROS_INFO("LocalCorrector: %s + %s -> %s, %s, %s; BLIND after %.2f s without input", cloud_sub_.getTopic().c_str(),
           plane_sub_.getTopic().c_str(), cmd_pub_.getTopic().c_str(), override_pub_.getTopic().c_str(),
           state_pub_.getTopic().c_str(), ros_params_.stale_timeout_s);
}

void LocalCorrectorRos::onReconfigure(Config& config, uint32_t /*level*/)
{
  std::lock_guard<std::mutex> lock(mutex_);
  LocalCorrectorParams params = core_params_;
  LocalCorrectorRosParams ros_params = ros_params_;
  applyConfig(config, params, ros_params);
  std::string error = validate(params);
  if (!error.empty())
  {
    if (!corrector_)
    {  // no valid parameters yet: BLIND until a valid reconfiguration
      while (!error.empty() && (error.back() == ' ' || error.back() == ';'))
        error.pop_back();
      config_error_ = "invalid parameters (" + error + "); fix the YAML config (private parameters of " +
                      pnh_.getNamespace() + ") or reconfigure";
      ROS_ERROR("LocalCorrector: %s", config_error_.c_str());
      return;
    }
    ROS_ERROR("LocalCorrector: rejected reconfiguration (%s); keeping the previous parameters", error.c_str());
    config = config_;  // the server publishes the parameters in force
    return;
  }
  core_params_ = params;
  ros_params_ = ros_params;
  config_ = config;
  config_error_.clear();
  if (!corrector_)
  {
    corrector_ = std::make_unique<LocalCorrector>(core_params_);
  }
  else
  {
    corrector_->setParams(core_params_);
  }
}

void LocalCorrectorRos::onInput(const sensor_msgs::PointCloud2ConstPtr& cloud, const GroundPlaneStampedConstPtr& plane)
{
  std::lock_guard<std::mutex> lock(mutex_);
  last_input_ = ros::Time::now();
  ++inputs_;
  std_msgs::Header header = plane->header;
  if (!corrector_)
  {
    publishBlind(header, config_error_);
    return;
  }
  CorrectorInput input;
  input.plane.normal = Eigen::Vector3f(plane->normal.x, plane->normal.y, plane->normal.z);
  input.plane.offset = plane->offset;
  input.plane.valid = plane->valid;
  input.plane.reason = plane->reason;
  if (plane->valid)
  {  // the message checks (an invalid plane is BLIND whatever the cloud: the core says so)
    std::string error;
    if (!readCloud(*cloud, input, error))
    {
      publishBlind(header, error);
      return;
    }
    input.pose = memoryPose(cloud->header);
  }
  input.stamp = cloud->header.stamp.toSec();
  input.now = ros::Time::now().toSec();
  try
  {
    publishDecision(header, *plane, corrector_->decide(input));
  }
  catch (const std::exception& e)
  {  // never let an exception out of a nodelet callback
    ROS_ERROR_THROTTLE(ros_params_.warn_period_s, "LocalCorrector: decision failed: %s", e.what());
    publishBlind(header, std::string("decision failed: ") + e.what());
  }
}

// The obstacle cloud as the core's view (in place, or converted into cloud_); false with the reason when
// it is in another frame or has no usable x/y/z.
bool LocalCorrectorRos::readCloud(const sensor_msgs::PointCloud2& cloud, CorrectorInput& input, std::string& error)
{
  if (cloud.header.frame_id != ros_params_.frame_id)
  {
    error = "obstacle cloud in frame '" + cloud.header.frame_id + "', expected '" + ros_params_.frame_id +
            "'; set GroundSegmentation's target_frame and LocalCorrector's frame_id to the same frame";
    ROS_WARN_THROTTLE(ros_params_.warn_period_s, "LocalCorrector: %s", error.c_str());
    return false;
  }
  if (static_cast<size_t>(cloud.width) * cloud.height == 0)
    return true;  // no obstacle: an empty view
  const ros_wrap::XyzLayout layout = ros_wrap::findXyzLayout(cloud);
  if (!layout.valid)
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s, "LocalCorrector: %s", layout.error.c_str());
    error = "unusable obstacle cloud (no x/y/z fields)";
    return false;
  }
  input.points = ros_wrap::viewOrConvert(cloud, layout, cloud_);  // GroundSegmentation's: in place
  return true;
}

// The vehicle pose in memory_frame at the cloud's stamp for the obstacle memory; without it (no TF,
// memory off) NaN, and only the current cloud counts.
Pose2D LocalCorrectorRos::memoryPose(const std_msgs::Header& header)
{
  Pose2D pose;
  pose.x = std::numeric_limits<double>::quiet_NaN();
  if (!tf_buffer_ || !(core_params_.memory.duration > 0.0))
    return pose;
  try
  {
    // The pose at the cloud's stamp when it is there (waiting at most memory_tf_timeout_s), else the latest
    // one: odometry a few ms older than the cloud moves the memory by millimetres, while waiting for it
    // would add that delay to every command.
    const bool exact = canTransformWithin(*tf_buffer_, ros_params_.memory_frame, header.frame_id, header.stamp,
                                          ros_params_.memory_tf_timeout_s);
    const geometry_msgs::TransformStamped t =
        tf_buffer_->lookupTransform(ros_params_.memory_frame, header.frame_id, exact ? header.stamp : ros::Time(0));
    const auto& q = t.transform.rotation;
    pose.x = t.transform.translation.x;
    pose.y = t.transform.translation.y;
    pose.yaw = tf2::getYaw(tf2::Quaternion(q.x, q.y, q.z, q.w));
  }
  catch (const tf2::TransformException& e)
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s,
                      "LocalCorrector: obstacle memory off for this cloud, no "
                      "transform %s -> %s (%s); check the odometry TF or set memory_frame to \"\"",
                      ros_params_.memory_frame.c_str(), header.frame_id.c_str(), e.what());
  }
  return pose;
}

void LocalCorrectorRos::publishDecision(const std_msgs::Header& header, const GroundPlaneStamped& plane,
                                        const CorrectorDecision& decision)
{
  switch (decision.status)
  {
    case CorrectorDecision::DECIDED:
      break;
    case CorrectorDecision::NO_PLANE:
      ROS_WARN_THROTTLE(ros_params_.warn_period_s, "LocalCorrector: no ground plane in the cloud: %s",
                        plane.reason.c_str());
      publishBlind(header, decision.blind_reason);
      return;
    case CorrectorDecision::NON_FINITE_COMMAND:
      ROS_ERROR_THROTTLE(ros_params_.warn_period_s,
                         "LocalCorrector: the core returned a non-finite command "
                         "(v %f, omega %f): this is a bug in ObstacleSteering; stopping",
                         decision.steering.v, decision.steering.omega);
      publishBlind(header, decision.blind_reason);
      return;
    default:
      publishBlind(header, decision.blind_reason);
      return;
  }
  auto state = boost::make_shared<StateMsg>();
  state->header = header;
  fillState(decision.slope, decision.steering, *state);
  state->ground_points = plane.ground_points;
  state->obstacle_points = plane.obstacle_points;
  state->segmentation_time = plane.processing_time;
  const double received = plane.received_wall_time;
  state->latency = received > 0.0 ? ros::WallTime::now().toSec() - received : 0.0;
  publish(state);
}

namespace
{

void fillSlope(const SlopeReading& slope, CorrectorState& s)
{
  s.slope = slope.theta;
  s.slope_mean = slope.mean;
  s.slope_std = slope.std;
  s.tau_warn = slope.tau_warn;
  s.tau_crit = slope.tau_crit;
  s.window_fill = static_cast<uint32_t>(std::max(0, slope.window_size));
  s.slope_state = static_cast<uint8_t>(slope.state);
}

}  // namespace

void LocalCorrectorRos::fillState(const SlopeReading& slope, const SteeringDecision& d, StateMsg& s) const
{
  fillSlope(slope, s);
  s.obstacle = d.obstacle;
  s.corridor_points = static_cast<uint32_t>(std::max(0, d.num_points));
  s.width = d.W;
  s.distance = d.D;
  s.height_mean = d.mean_h;
  s.height_median = d.median_h;
  s.height_std = d.std_h;
  s.skewness = d.S;
  s.height_left = d.h_left;
  s.height_right = d.h_right;
  s.side = static_cast<int8_t>(d.side);
  s.turn_angle = d.theta_turn;
  s.y_min = d.y_min;
  s.y_max = d.y_max;
  s.turn_width = d.W_turn;
  s.skewed = d.skewed;
  s.side_kept = d.side_kept;
  s.flank_points = static_cast<uint32_t>(std::max(0, d.flank_points));
  s.flank_half_width = d.half_width;
  s.action = toStateAction(d.action);
  s.override = d.action != SteeringDecision::NONE;
  s.linear_velocity = d.v;
  s.angular_velocity = d.omega;
  s.reason = d.reason;
}

void LocalCorrectorRos::publishBlind(const std_msgs::Header& header, const std::string& reason)
{
  auto state = boost::make_shared<StateMsg>();
  state->header = header;
  state->header.frame_id = ros_params_.frame_id;
  fillSlope(corrector_ ? corrector_->lastSlope() : SlopeReading(), *state);
  state->action = StateMsg::BLIND;
  state->override = ros_params_.stop_when_blind;
  state->linear_velocity = 0.0;
  state->angular_velocity = 0.0;
  const char* prefix = ros_params_.stop_when_blind ? "stop, cannot see: " : "cannot see (no correction): ";
  state->reason = prefix + reason;
  publish(state);
}

void LocalCorrectorRos::publish(const boost::shared_ptr<StateMsg>& state)
{
  auto cmd = boost::make_shared<geometry_msgs::Twist>();
  cmd->linear.x = state->linear_velocity;
  cmd->angular.z = state->angular_velocity;
  auto override_flag = boost::make_shared<std_msgs::Bool>();
  override_flag->data = state->override;
  cmd_pub_.publish(cmd);
  override_pub_.publish(override_flag);
  state_pub_.publish(state);
  if (marker_pub_.getNumSubscribers() > 0)
    publishMarkers(*state);
  last_state_ = state;
}

void LocalCorrectorRos::publishMarkers(const StateMsg& state)
{
  auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
  CorridorGeometry corridor;
  corridor.lookahead = core_params_.steering.lookahead_distance;
  corridor.half_width = core_params_.steering.corridor_half_width;
  corridor.min_height = core_params_.steering.min_obstacle_height;
  static const std::vector<ObstaclePoint> none;
  fillCorrectorMarkers(state, corridor, corrector_ ? corrector_->points() : none, *markers);
  marker_pub_.publish(markers);
}

void LocalCorrectorRos::onCheck(const ros::TimerEvent& /*event*/)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::Time now = ros::Time::now();
    if (now < last_input_)
      last_input_ = now;  // time went backwards (bag loop, simulator reset)
    const double age = (now - last_input_).toSec();
    if (age > ros_params_.stale_timeout_s)
    {
      ROS_WARN_THROTTLE(ros_params_.warn_period_s,
                        "LocalCorrector: no obstacle_points/ground_plane pair for %.2f s "
                        "(stale_timeout_s %.2f): "
                        "BLIND; check that GroundSegmentation runs, gets clouds and has its TF",
                        age, ros_params_.stale_timeout_s);
      std_msgs::Header header;
      header.stamp = now;
      char reason[128];
      std::snprintf(reason, sizeof(reason), "no input for %.2f s (stale_timeout_s %.2f)", age,
                    ros_params_.stale_timeout_s);
      publishBlind(header, config_error_.empty() ? std::string(reason) : config_error_ + "; " + reason);
    }
  }
  diagnostics_.update();
}

void LocalCorrectorRos::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (!last_state_)
  {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no decision yet");
    return;
  }
  const StateMsg& s = *last_state_;
  using diagnostic_msgs::DiagnosticStatus;
  uint8_t level = DiagnosticStatus::OK;
  if (s.action == StateMsg::BLIND)
  {
    level = DiagnosticStatus::ERROR;
  }
  else if (s.action != StateMsg::NONE && s.action != StateMsg::AVOID)
  {
    level = DiagnosticStatus::WARN;
  }
  else if (s.slope_state != StateMsg::NOMINAL)
  {
    level = DiagnosticStatus::WARN;
  }
  status.summaryf(level, "%s: %s", actionName(s.action), s.reason.c_str());
  status.add("inputs received", inputs_);
  status.add("input age (s)", (ros::Time::now() - last_input_).toSec());
  status.add("slope (rad)", s.slope);
  status.add("tau_warn (rad)", s.tau_warn);
  status.add("tau_crit (rad)", s.tau_crit);
  status.add("slope state", static_cast<int>(s.slope_state));
  status.add("obstacle", static_cast<bool>(s.obstacle));
  status.add("W (m)", s.width);
  status.add("D (m)", s.distance);
  status.add("skewness S", s.skewness);
  status.add("side", static_cast<int>(s.side));
  status.add("v (m/s)", s.linear_velocity);
  status.add("omega (rad/s)", s.angular_velocity);
  status.add("override", static_cast<bool>(s.override));
  status.add("latency (s)", s.latency);
}

}  // namespace lidar_local_corrector
