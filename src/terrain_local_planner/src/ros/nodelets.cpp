// The nodelet: wraps the ROS class (which also runs as a standalone node, src/ros/nodes/).
#include "terrain_local_planner/ros/local_planner_ros.h"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>

namespace terrain_local_planner
{
class LocalPlannerNodelet : public nodelet::Nodelet
{
  void onInit() override { impl_ = std::make_unique<LocalPlannerRos>(getMTNodeHandle(), getMTPrivateNodeHandle()); }
  std::unique_ptr<LocalPlannerRos> impl_;
};
}  // namespace terrain_local_planner

PLUGINLIB_EXPORT_CLASS(terrain_local_planner::LocalPlannerNodelet, nodelet::Nodelet)
