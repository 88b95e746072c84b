// Standalone node of the GroundSegmentation nodelet (same class, own process).
#include "lidar_local_corrector/ros/ground_segmentation_ros.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "ground_segmentation");
  ros::NodeHandle nh, pnh("~");
  try
  {
    lidar_local_corrector::GroundSegmentationRos node(nh, pnh);
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("%s", e.what());
    return 1;
  }
  return 0;
}
