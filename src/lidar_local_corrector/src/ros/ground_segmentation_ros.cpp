#include "lidar_local_corrector/ros/ground_segmentation_ros.h"

#include "lidar_local_corrector/GroundPlaneStamped.h"
#include "lidar_local_corrector/ros/wall_clock_tf.h"

#include <boost/make_shared.hpp>
#include <tf2_eigen/tf2_eigen.h>

#include <stdexcept>

namespace lidar_local_corrector
{
namespace
{

template <typename T>
std::vector<T> vectorParam(const ros::NodeHandle& pnh, const std::string& name, const std::vector<T>& fallback)
{
  std::vector<double> raw;
  if (!pnh.getParam(name, raw))
    return fallback;
  return std::vector<T>(raw.begin(), raw.end());
}

std::vector<int> intVectorParam(const ros::NodeHandle& pnh, const std::string& name, const std::vector<int>& fallback)
{
  std::vector<int> raw;
  return pnh.getParam(name, raw) ? raw : fallback;
}

// Copies the reconfigurable fields of config into params (everything else is kept).
void applyConfig(const GroundSegmentationConfig& c, GroundSegmenterParams& p)
{
  p.mode = parseSegmentationMode(c.mode);
  p.num_lpr = c.num_lpr;
  p.seed_threshold = static_cast<float>(c.seed_threshold);
  p.distance_threshold = static_cast<float>(c.distance_threshold);
  p.num_iterations = c.num_iterations;
  p.ransac_max_iterations = c.ransac_max_iterations;
  p.ransac_threshold = static_cast<float>(c.ransac_threshold);
  p.min_points = c.min_points;
  p.ground_z_nominal = static_cast<float>(c.ground_z_nominal);
  p.auto_ground_z = c.auto_ground_z;
  p.below_ground_margin = static_cast<float>(c.below_ground_margin);
  p.min_range = static_cast<float>(c.min_range);
  p.max_range = static_cast<float>(c.max_range);
  p.max_point_height = static_cast<float>(c.max_point_height);
  p.region_num_lpr = c.region_num_lpr;
  p.region_seed_threshold = static_cast<float>(c.region_seed_threshold);
  p.region_distance_threshold = static_cast<float>(c.region_distance_threshold);
  p.region_below_threshold = static_cast<float>(c.region_below_threshold);
  p.region_num_iterations = c.region_num_iterations;
  p.region_min_points = c.region_min_points;
  p.max_region_tilt = static_cast<float>(c.max_region_tilt);
  p.max_height_jump = static_cast<float>(c.max_height_jump);
  p.max_height_drop = static_cast<float>(c.max_height_drop);
  p.max_grade_change = static_cast<float>(c.max_grade_change);
  p.max_normal_change = static_cast<float>(c.max_normal_change);
  p.local_plane_radius = static_cast<float>(c.local_plane_radius);
}

// The message to fill: the last one when nobody holds it any more (its buffer is reused: no allocation,
// no zero fill of a 1 MB cloud), else a new one. Only this node hands it out, so a message that is unique
// stays so; subscribers get it read-only (ConstPtr).
boost::shared_ptr<sensor_msgs::PointCloud2> reusable(boost::shared_ptr<sensor_msgs::PointCloud2>& last)
{
  if (!last || !last.unique())
    last = boost::make_shared<sensor_msgs::PointCloud2>();
  return last;
}

}  // namespace

GroundSegmentationRos::GroundSegmentationRos(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), tf_listener_(tf_buffer_, nh), reconfigure_(pnh), diagnostics_(nh, pnh, pnh.getNamespace())
{
  pnh_.param("target_frame", ros_params_.target_frame, ros_params_.target_frame);
  pnh_.param("tf_timeout_s", ros_params_.tf_timeout_s, ros_params_.tf_timeout_s);
  pnh_.param("warn_period_s", ros_params_.warn_period_s, ros_params_.warn_period_s);
  pnh_.param("queue_size", ros_params_.queue_size, ros_params_.queue_size);
  pnh_.param("cpu_dma_latency_us", ros_params_.cpu_dma_latency_us, ros_params_.cpu_dma_latency_us);
  pnh_.param("points_min_rate_hz", ros_params_.points_min_rate_hz, ros_params_.points_min_rate_hz);
  pnh_.param("points_max_rate_hz", ros_params_.points_max_rate_hz, ros_params_.points_max_rate_hz);
  pnh_.param("stale_timeout_s", ros_params_.stale_timeout_s, ros_params_.stale_timeout_s);
  pnh_.param("max_cloud_delay_s", ros_params_.max_cloud_delay_s, ros_params_.max_cloud_delay_s);
  const std::string latency_error = cpu_latency_.request(ros_params_.cpu_dma_latency_us);
  if (!latency_error.empty())
    ROS_WARN("GroundSegmentation: no CPU latency request: %s", latency_error.c_str());
  if (cpu_latency_.held())
    ROS_INFO("GroundSegmentation: CPU wake-up latency held at <= %d us (PM QoS)", ros_params_.cpu_dma_latency_us);
  params_.zone_edges = vectorParam<float>(pnh_, "zone_edges", params_.zone_edges);
  params_.zone_rings = intVectorParam(pnh_, "zone_rings", params_.zone_rings);
  params_.zone_sectors = intVectorParam(pnh_, "zone_sectors", params_.zone_sectors);
  pnh_.param("num_threads", params_.num_threads, params_.num_threads);
  double fraction = params_.auto_ground_min_fraction;
  pnh_.param("auto_ground_min_fraction", fraction, fraction);
  params_.auto_ground_min_fraction = static_cast<float>(fraction);
  // The cloud is in target_frame after the transform: the sensor origin is the transform's translation
  // (an input of every segment() call), not estimated from the point density.
  params_.auto_origin = false;

  ground_pub_ = nh_.advertise<sensor_msgs::PointCloud2>("ground_points", 1);
  obstacle_pub_ = nh_.advertise<sensor_msgs::PointCloud2>("obstacle_points", 1);
  plane_pub_ = nh_.advertise<lidar_local_corrector::GroundPlaneStamped>("ground_plane", 1);
  // Loads the YAML values from the parameter server and calls onReconfigure once.
  reconfigure_.setCallback([this](Config& config, uint32_t level) { onReconfigure(config, level); });
  startDiagnostics();  // before the subscription: a nodelet's first cloud may arrive at once
  sub_ = nh_.subscribe("points", static_cast<uint32_t>(std::max(1, ros_params_.queue_size)),
                       &GroundSegmentationRos::onCloud, this, ros::TransportHints().tcpNoDelay());
  ROS_INFO("GroundSegmentation: mode %s, clouds on %s -> %s, %s, %s in frame %s", toString(params_.mode).c_str(),
           sub_.getTopic().c_str(), ground_pub_.getTopic().c_str(), obstacle_pub_.getTopic().c_str(),
           plane_pub_.getTopic().c_str(), ros_params_.target_frame.c_str());
}

void GroundSegmentationRos::startDiagnostics()
{
  const std::string points = nh_.resolveName("points");
  diagnostics_.setHardwareID("ground segmentation of " + points);
  diagnostics_.add("ground segmentation", this, &GroundSegmentationRos::diagnose);
  points_rate_ = std::make_unique<diagnostic_updater::TopicDiagnostic>(
      points, diagnostics_,
      diagnostic_updater::FrequencyStatusParam(&ros_params_.points_min_rate_hz, &ros_params_.points_max_rate_hz, 0.0,
                                               10),
      diagnostic_updater::TimeStampStatusParam(-1.0, ros_params_.max_cloud_delay_s));
  // update() publishes once per ~diagnostic_period (1 s by default); the timer reports a stale input
  // even when no cloud arrives at all.
  diagnostics_timer_ = nh_.createTimer(ros::Duration(0.25), [this](const ros::TimerEvent&) { diagnostics_.update(); });
}

void GroundSegmentationRos::noteCloud(const sensor_msgs::PointCloud2& msg)
{
  points_rate_->tick(msg.header.stamp);
  std::lock_guard<std::mutex> lock(health_mutex_);
  health_.last_cloud = ros::Time::now();
  health_.points = static_cast<size_t>(msg.width) * msg.height;
  ++health_.clouds;
}

void GroundSegmentationRos::noteResult(const std::string& error, size_t finite, size_t ground, double received)
{
  std::lock_guard<std::mutex> lock(health_mutex_);
  SegmentationHealth& h = health_;
  h.error = error;
  h.failed += error.empty() ? 0 : 1;
  h.finite_points = finite;
  h.ground_points = ground;
  h.processing_ms = 1e3 * (ros::WallTime::now().toSec() - received);
  h.max_processing_ms = std::max(h.max_processing_ms, h.processing_ms);
}

void GroundSegmentationRos::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
{
  using diagnostic_msgs::DiagnosticStatus;
  std::lock_guard<std::mutex> lock(health_mutex_);
  SegmentationHealth& h = health_;
  const double age = (ros::Time::now() - h.last_cloud).toSec();
  if (h.last_cloud.isZero())
    status.summaryf(DiagnosticStatus::ERROR, "no cloud received on %s yet", nh_.resolveName("points").c_str());
  else if (age > ros_params_.stale_timeout_s)
    status.summaryf(DiagnosticStatus::ERROR, "no cloud for %.2f s (stale_timeout_s %.2f)", age,
                    ros_params_.stale_timeout_s);
  else if (!h.error.empty())
    status.summary(DiagnosticStatus::ERROR, "last cloud not segmented: " + h.error);
  else
    status.summaryf(DiagnosticStatus::OK, "segmenting (mode %s)", h.mode.c_str());
  status.add("clouds received", h.clouds);
  status.add("clouds not segmented", h.failed);
  status.add("last cloud age (s)", h.last_cloud.isZero() ? -1.0 : age);
  status.add("points", h.points);
  status.add("finite points", h.finite_points);
  status.add("ground points", h.ground_points);
  status.add("processing time (ms)", h.processing_ms);
  status.add("max processing time since last report (ms)", h.max_processing_ms);
  h.max_processing_ms = 0.0;
}

void GroundSegmentationRos::onReconfigure(Config& config, uint32_t /*level*/)
{
  std::lock_guard<std::mutex> lock(mutex_);
  GroundSegmenterParams candidate = params_;
  std::string error;
  try
  {
    applyConfig(config, candidate);
    error = validate(candidate);
  }
  catch (const std::exception& e)
  {
    error = e.what();
  }
  if (!error.empty())
  {
    if (!segmenter_)
    {  // no valid parameters yet: every cloud gets an invalid plane (the corrector stops)
      while (!error.empty() && (error.back() == ' ' || error.back() == ';'))
        error.pop_back();
      config_error_ = "invalid parameters (" + error + "); fix the YAML config (private parameters of " +
                      pnh_.getNamespace() + ") or reconfigure";
      ROS_ERROR("GroundSegmentation: %s", config_error_.c_str());
      return;
    }
    ROS_ERROR("GroundSegmentation: rejected reconfiguration (%s); keeping the previous parameters", error.c_str());
    config = config_;  // the server publishes the parameters in force
    return;
  }
  params_ = candidate;
  config_ = config;
  {
    std::lock_guard<std::mutex> health_lock(health_mutex_);
    health_.mode = toString(params_.mode);
  }
  config_error_.clear();
  if (!segmenter_)
  {
    segmenter_ = std::make_unique<GroundSegmenter>(params_);
  }
  else
  {
    segmenter_->setParams(params_);
  }
}

bool GroundSegmentationRos::lookupTransform(const std_msgs::Header& header, Eigen::Affine3f& transform)
{
  if (header.frame_id.empty())
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s,
                      "GroundSegmentation: cloud without header.frame_id: skipped; "
                      "set the driver's frame_id");
    return false;
  }
  if (header.frame_id == ros_params_.target_frame)
  {
    transform.setIdentity();
    return true;
  }
  try
  {
    // at most tf_timeout_s of wall time; the lookup then names what is missing
    canTransformWithin(tf_buffer_, ros_params_.target_frame, header.frame_id, header.stamp, ros_params_.tf_timeout_s);
    const auto stamped = tf_buffer_.lookupTransform(ros_params_.target_frame, header.frame_id, header.stamp);
    transform = tf2::transformToEigen(stamped).cast<float>();
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s,
                      "GroundSegmentation: no transform %s -> %s (%s): cloud skipped; publish the TF "
                      "(e.g. a static_transform_publisher for the sensor mount)",
                      header.frame_id.c_str(), ros_params_.target_frame.c_str(), e.what());
    return false;
  }
}

void GroundSegmentationRos::onCloud(const sensor_msgs::PointCloud2ConstPtr& msg)
{
  const double received = ros::WallTime::now().toSec();
  noteCloud(*msg);
  std_msgs::Header header = msg->header;
  header.frame_id = ros_params_.target_frame;
  const ros_wrap::XyzLayout layout = ros_wrap::findXyzLayout(*msg);
  if (!layout.valid)
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s, "GroundSegmentation: unusable cloud on %s: %s",
                      sub_.getTopic().c_str(), layout.error.c_str());
    publishInvalid(header, layout.error, received, 0);
    return;
  }
  Eigen::Affine3f transform;
  if (!lookupTransform(msg->header, transform))
  {
    noteResult("no transform " + msg->header.frame_id + " -> " + ros_params_.target_frame, 0, 0, received);
    return;
  }

  std::lock_guard<std::mutex> lock(mutex_);
  if (!segmenter_)
  {
    ROS_ERROR_THROTTLE(ros_params_.warn_period_s, "GroundSegmentation: %s", config_error_.c_str());
    publishInvalid(header, config_error_, received, 0);
    return;
  }
  const Segmentation* result = nullptr;
  try
  {
    // float32 clouds are read in place, other layouts converted first; the segmenter transforms them
    // and centres its zones on the sensor (the transform's translation).
    result = &segmenter_->segment(ros_wrap::viewOrConvert(*msg, layout, cloud_), transform);
  }
  catch (const std::exception& e)
  {  // never let an exception out of a nodelet callback
    ROS_ERROR_THROTTLE(ros_params_.warn_period_s, "GroundSegmentation: segmenter failed: %s", e.what());
    publishInvalid(header, std::string("segmenter failed: ") + e.what(), received, 0);
    return;
  }
  const Segmentation& seg = *result;
  const size_t total = static_cast<size_t>(msg->width) * msg->height, finite = segmenter_->points().size();
  if (finite < total)
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s, "GroundSegmentation: %zu of %zu points are NaN/inf: ignored",
                      total - finite, total);
  }
  const SegmentationTiming& t = seg.timing;
  ROS_DEBUG_NAMED("timing",
                  "GroundSegmentation: %zu points, %.2f ms from arrival: collect %.2f, bin %.2f, "
                  "local plane %.2f, regions %.2f, finish %.2f ms",
                  total, 1e3 * (ros::WallTime::now().toSec() - received), 1e3 * t.collect, 1e3 * t.bin,
                  1e3 * t.local_plane, 1e3 * t.regions, 1e3 * t.finish);
  if (!seg.ok)
  {
    ROS_WARN_THROTTLE(ros_params_.warn_period_s, "GroundSegmentation: cloud not segmented: %s", seg.reason.c_str());
    publishInvalid(header, seg.reason, received, finite);
    return;
  }
  publish(header, seg, received);
}

void GroundSegmentationRos::publishInvalid(const std_msgs::Header& header, const std::string& reason, double received,
                                           size_t finite_points)
{
  auto empty = boost::make_shared<sensor_msgs::PointCloud2>();
  ros_wrap::fillXyzMessage(pcl::PointCloud<pcl::PointXYZ>(), header, *empty);
  auto plane = boost::make_shared<lidar_local_corrector::GroundPlaneStamped>();
  plane->header = header;
  plane->normal.z = 1.0;
  plane->valid = false;
  plane->reason = reason;
  plane->input_points = static_cast<uint32_t>(finite_points);
  plane->obstacle_points = 0;
  plane->received_wall_time = received;
  plane->processing_time = ros::WallTime::now().toSec() - received;
  ground_pub_.publish(empty);
  obstacle_pub_.publish(empty);
  plane_pub_.publish(plane);
  noteResult(reason, finite_points, 0, received);
}

void GroundSegmentationRos::publish(const std_msgs::Header& header, const Segmentation& seg, double received)
{
  auto plane = boost::make_shared<lidar_local_corrector::GroundPlaneStamped>();
  plane->header = header;
  plane->normal.x = seg.plane.normal.x();
  plane->normal.y = seg.plane.normal.y();
  plane->normal.z = seg.plane.normal.z();
  plane->offset = seg.plane.offset;
  plane->inliers = static_cast<uint32_t>(std::max(0, seg.plane.inliers));
  plane->input_points = static_cast<uint32_t>(segmenter_->points().size());
  plane->ground_points = static_cast<uint32_t>(seg.ground.size());
  plane->obstacle_points = static_cast<uint32_t>(seg.nonground.size());
  plane->valid = seg.plane.valid;
  plane->reason = seg.plane.valid ? "" : "no ground plane could be fitted";
  plane->received_wall_time = received;
  if (ground_pub_.getNumSubscribers() > 0)
  {
    auto ground = reusable(ground_msg_);
    ros_wrap::fillXyzMessage(segmenter_->points(), segmenter_->groundFlags(), true, header, *ground);
    ground_pub_.publish(ground);
  }
  auto obstacles = reusable(obstacle_msg_);
  ros_wrap::fillXyzMessage(segmenter_->points(), segmenter_->groundFlags(), false, header, *obstacles);
  obstacle_pub_.publish(obstacles);  // shared_ptr: no copy to subscribers in the same manager
  plane->processing_time = ros::WallTime::now().toSec() - received;
  plane_pub_.publish(plane);
  noteResult(seg.plane.valid ? "" : plane->reason, plane->input_points, plane->ground_points, received);
}

}  // namespace lidar_local_corrector
