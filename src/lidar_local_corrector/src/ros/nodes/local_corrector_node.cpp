// Standalone node of the LocalCorrector nodelet (same class, own process).
#include "lidar_local_corrector/ros/local_corrector_ros.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "local_corrector");
  ros::NodeHandle nh, pnh("~");
  try
  {
    lidar_local_corrector::LocalCorrectorRos node(nh, pnh);
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("%s", e.what());
    return 1;
  }
  return 0;
}
