// ROS wrapper of the LocalCorrector core: obstacle cloud + ground plane (exact-time pairs) and the
// vehicle's pose from TF -> corrector/cmd_vel, corrector/override, corrector/state, corrector/markers and
// diagnostics. It converts messages and TF, calls the core, publishes. Used by the nodelet and the
// standalone node.
#pragma once

#include "lidar_local_corrector/CorrectorState.h"
#include "lidar_local_corrector/GroundPlaneStamped.h"
#include "lidar_local_corrector/LocalCorrectorConfig.h"
#include "lidar_local_corrector/local_corrector.h"
#include "lidar_local_corrector/ros/cloud_conversion.h"

#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace lidar_local_corrector
{

// Start-up parameters of the wrapper (private namespace).
struct LocalCorrectorRosParams
{
  std::string frame_id = "base_link";  // frame of the markers and of BLIND states
  int sync_queue_size = 5;             // exact-time pairing queue of cloud / plane messages (count)
  double check_rate_hz = 20.0;         // rate of the stale-input check and diagnostics (Hz)
  double warn_period_s = 5.0;          // throttle period of the bad-input warnings (s)
  double stale_timeout_s = 0.3;        // no input for this long: BLIND (reconfigurable) (s)
  bool stop_when_blind = true;         // BLIND: override with a zero command (true) or report only
                                       // (reconfigurable)
  std::string memory_frame = "odom";   // fixed frame of the obstacle memory (TF memory_frame -> frame_id
                                       // at the cloud stamp); "" disables the memory (frame id)
  double memory_tf_timeout_s = 0.0;    // longest wait for the TF at the cloud's stamp, else the latest (wall s)
};

class LocalCorrectorRos
{
public:
  // nh: topics (obstacle_points, ground_plane, corrector/*); pnh: parameters.
  LocalCorrectorRos(ros::NodeHandle nh, ros::NodeHandle pnh);

private:
  using Config = lidar_local_corrector::LocalCorrectorConfig;
  using StateMsg = lidar_local_corrector::CorrectorState;

  void onInput(const sensor_msgs::PointCloud2ConstPtr& cloud, const GroundPlaneStampedConstPtr& plane);
  void onReconfigure(Config& config, uint32_t level);
  void onCheck(const ros::TimerEvent& event);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);

  bool readCloud(const sensor_msgs::PointCloud2& cloud, CorrectorInput& input, std::string& error);
  Pose2D memoryPose(const std_msgs::Header& header);  // NaN x: no pose
  void publishDecision(const std_msgs::Header& header, const GroundPlaneStamped& plane,
                       const CorrectorDecision& decision);
  void fillState(const SlopeReading& slope, const SteeringDecision& decision, StateMsg& state) const;
  void publishBlind(const std_msgs::Header& header, const std::string& reason);
  void publish(const boost::shared_ptr<StateMsg>& state);
  void publishMarkers(const StateMsg& state);

  ros::NodeHandle nh_, pnh_;
  LocalCorrectorRosParams ros_params_;
  LocalCorrectorParams core_params_;
  std::unique_ptr<LocalCorrector> corrector_;  // null until a valid configuration arrives
  std::mutex mutex_;                           // everything below (input callback vs timer vs reconfigure)

  pcl::PointCloud<pcl::PointXYZ> cloud_;        // reused conversion buffer
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;  // null when memory_frame is ""
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Time last_input_;                    // ROS time of the last input pair (start-up time before one)
  boost::shared_ptr<StateMsg> last_state_;  // last published state (diagnostics)
  size_t inputs_ = 0;                       // input pairs received (count)

  message_filters::Subscriber<sensor_msgs::PointCloud2> cloud_sub_;
  message_filters::Subscriber<GroundPlaneStamped> plane_sub_;
  std::unique_ptr<message_filters::TimeSynchronizer<sensor_msgs::PointCloud2, GroundPlaneStamped>> sync_;
  ros::Publisher cmd_pub_, override_pub_, state_pub_, marker_pub_;
  ros::Timer check_timer_;
  diagnostic_updater::Updater diagnostics_;
  Config config_;             // last accepted configuration (a rejected one is reverted to it)
  std::string config_error_;  // why no configuration was accepted yet ("" once one was)
  dynamic_reconfigure::Server<Config> reconfigure_;
};

}  // namespace lidar_local_corrector
