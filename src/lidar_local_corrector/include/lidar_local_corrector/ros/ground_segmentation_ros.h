// ROS wrapper of GroundSegmenter: PointCloud2 in any frame and layout -> ground / obstacle clouds and
// the ground plane, all in target_frame (base_link), and its health on /diagnostics (the rate and age of
// `points`, the processing time, the last result). Used by the nodelet and the standalone node.
#pragma once

#include "lidar_local_corrector/GroundSegmentationConfig.h"
#include "lidar_local_corrector/ground_segmenter.h"
#include "lidar_local_corrector/ros/cloud_conversion.h"
#include "lidar_local_corrector/ros/cpu_latency_request.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <dynamic_reconfigure/server.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <memory>
#include <mutex>
#include <string>

namespace lidar_local_corrector
{

// Start-up parameters of the wrapper (private namespace; not reconfigurable).
struct GroundSegmentationRosParams
{
  std::string target_frame = "base_link";  // frame of the outputs; the cloud is transformed into it
  double tf_timeout_s = 0.05;              // longest wait for the sensor -> target transform (s, wall clock)
  double warn_period_s = 5.0;              // throttle period of the bad-input warnings (s)
  int queue_size = 1;                      // input queue (clouds); 1 = always the newest cloud
  int cpu_dma_latency_us = -1;             // PM QoS bound on CPU wake-up latency while running (us); -1 off
  double points_min_rate_hz = 5.0;         // diagnostics: `points` slower than this is a warning (Hz)
  double points_max_rate_hz = 20.0;        // diagnostics: `points` faster than this is a warning (Hz)
  double stale_timeout_s = 0.3;            // diagnostics: no cloud for longer than this is an error (s)
  double max_cloud_delay_s = 0.5;          // diagnostics: a cloud stamped longer ago than this on arrival is late (s)
};

// What the last cloud gave, for the diagnostics (written by the cloud callback, read by the updater).
struct SegmentationHealth
{
  std::string mode;                // segmentation mode in force ("" until a configuration was accepted)
  ros::Time last_cloud;            // arrival of the last cloud, ROS time (zero: none yet)
  std::string error;               // why the last cloud gave no segmentation ("" when it did)
  size_t clouds = 0;               // clouds received
  size_t failed = 0;               // clouds that gave no segmentation (bad layout, TF, parameters, too few points)
  size_t points = 0;               // points of the last cloud
  size_t finite_points = 0;        // of which finite
  size_t ground_points = 0;        // of which ground
  double processing_ms = 0.0;      // arrival to publication of the last cloud (ms, wall time)
  double max_processing_ms = 0.0;  // the largest since the last diagnostics report (ms)
};

class GroundSegmentationRos
{
public:
  // nh: topics (points, ground_points, obstacle_points, ground_plane); pnh: parameters.
  GroundSegmentationRos(ros::NodeHandle nh, ros::NodeHandle pnh);

private:
  using Config = lidar_local_corrector::GroundSegmentationConfig;

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg);
  void onReconfigure(Config& config, uint32_t level);
  bool lookupTransform(const std_msgs::Header& header, Eigen::Affine3f& transform);
  void publishInvalid(const std_msgs::Header& header, const std::string& reason, double received, size_t finite_points);
  void publish(const std_msgs::Header& header, const Segmentation& seg, double received);
  void startDiagnostics();
  void noteCloud(const sensor_msgs::PointCloud2& msg);
  void noteResult(const std::string& error, size_t finite, size_t ground, double received);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);

  ros::NodeHandle nh_, pnh_;
  GroundSegmentationRosParams ros_params_;
  GroundSegmenterParams params_;
  std::unique_ptr<GroundSegmenter> segmenter_;  // null until a valid configuration arrives
  std::mutex mutex_;                            // segmenter_, params_ and cloud_ (cloud callback vs reconfigure)
  ros_wrap::CpuLatencyRequest cpu_latency_;
  boost::shared_ptr<sensor_msgs::PointCloud2> ground_msg_, obstacle_msg_;  // last published, reused when free
  pcl::PointCloud<pcl::PointXYZ> cloud_;  // reused conversion buffer of layouts not read in place (sensor frame)

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  ros::Subscriber sub_;
  ros::Publisher ground_pub_, obstacle_pub_, plane_pub_;
  Config config_;             // last accepted configuration (a rejected one is reverted to it)
  std::string config_error_;  // why no configuration was accepted yet ("" once one was)
  dynamic_reconfigure::Server<Config> reconfigure_;

  std::mutex health_mutex_;  // health_ (cloud callback vs diagnostics timer)
  SegmentationHealth health_;
  diagnostic_updater::Updater diagnostics_;
  std::unique_ptr<diagnostic_updater::TopicDiagnostic> points_rate_;  // rate of `points`
  ros::Timer diagnostics_timer_;
};

}  // namespace lidar_local_corrector
