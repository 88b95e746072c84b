// Nodelet dem_global_planner/GlobalPlannerNodelet: the GlobalPlanner class inside a nodelet manager.
#include <memory>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include "dem_global_planner/global_planner_ros.h"

namespace dem_global_planner
{
class GlobalPlannerNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    try
    {
      planner_ = std::make_unique<GlobalPlanner>(getNodeHandle(), getPrivateNodeHandle());
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("global planner not started: %s", e.what());
    }
  }
  std::unique_ptr<GlobalPlanner> planner_;
};
}  // namespace dem_global_planner

PLUGINLIB_EXPORT_CLASS(dem_global_planner::GlobalPlannerNodelet, nodelet::Nodelet)
