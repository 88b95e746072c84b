// The two nodelets: each wraps its ROS class (which also runs as a standalone node, src/ros/nodes/).
#include "lidar_local_corrector/ros/ground_segmentation_ros.h"
#include "lidar_local_corrector/ros/local_corrector_ros.h"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>

namespace lidar_local_corrector
{

class GroundSegmentationNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    impl_ = std::make_unique<GroundSegmentationRos>(getMTNodeHandle(), getMTPrivateNodeHandle());
  }
  std::unique_ptr<GroundSegmentationRos> impl_;
};

class LocalCorrectorNodelet : public nodelet::Nodelet
{
  void onInit() override { impl_ = std::make_unique<LocalCorrectorRos>(getMTNodeHandle(), getMTPrivateNodeHandle()); }
  std::unique_ptr<LocalCorrectorRos> impl_;
};

}  // namespace lidar_local_corrector

PLUGINLIB_EXPORT_CLASS(lidar_local_corrector::GroundSegmentationNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(lidar_local_corrector::LocalCorrectorNodelet, nodelet::Nodelet)
