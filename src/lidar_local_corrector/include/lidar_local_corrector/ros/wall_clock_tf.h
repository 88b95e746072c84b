#pragma once
#include <ros/ros.h>
#include <tf2_ros/buffer.h>

#include <algorithm>
#include <string>

namespace lidar_local_corrector
{
// Whether target <- source at stamp is in the buffer, waiting for it at most wall_timeout_s of wall time.
// Not tf2's canTransform(..., timeout): that sleeps in ROS time, and under a lock-stepped simulator ROS time
// stands still while this node works on a message (the simulator waits for its answer), so the wait ends only
// when the simulator gives up on the node. On a robot ROS time is wall time and the two waits are the same.
inline bool canTransformWithin(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                               const ros::Time& stamp, double wall_timeout_s)
{
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(std::max(0.0, wall_timeout_s));
  while (!buffer.canTransform(target, source, stamp))
  {
    if (ros::WallTime::now() >= end || !ros::ok())
      return false;
    ros::WallDuration(0.001).sleep();
  }
  return true;
}
}  // namespace lidar_local_corrector
