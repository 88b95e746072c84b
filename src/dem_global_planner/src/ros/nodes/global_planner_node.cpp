// global_planner_node: the GlobalPlanner class as a standalone node.
#include <exception>

#include <ros/ros.h>

#include "dem_global_planner/global_planner_ros.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "global_planner");
  try
  {
    dem_global_planner::GlobalPlanner planner(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("global planner not started: %s", e.what());
    return 1;
  }
  return 0;
}
