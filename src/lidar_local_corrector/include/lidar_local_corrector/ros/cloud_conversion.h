// Conversion between sensor_msgs/PointCloud2 of any layout and the core's xyz points (CloudView).
// Any layout: x/y/z of any numeric type at any offset, extra fields (ring, time, intensity, ...)
// ignored, organised or not, either byte order.
#pragma once

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <sensor_msgs/PointCloud2.h>

#include "lidar_local_corrector/ground_segmenter.h"

#include <cstdint>
#include <string>
#include <vector>

namespace lidar_local_corrector
{
namespace ros_wrap
{

// Where x, y and z sit in a PointCloud2 point, and how to read them.
struct XyzLayout
{
  bool valid = false;                 // all three fields found with a readable numeric type
  std::string error;                  // why the layout is unusable, in words, with the fix
  uint32_t offset[3] = { 0, 0, 0 };   // byte offsets of x, y, z inside a point
  uint8_t datatype[3] = { 0, 0, 0 };  // sensor_msgs::PointField datatype of x, y, z
};

// Finds x, y, z in msg.fields and checks that every point fits inside the data buffer.
XyzLayout findXyzLayout(const sensor_msgs::PointCloud2& msg);

// msg's points as a view, the one way the nodelets decode a cloud: in place (no copy) when x, y, z are
// float32 in the host byte order and the rows have no padding (the layout of most drivers); else every
// point is decoded (any datatype, either byte order, padded rows) into buffer, in message order with
// NaN/inf points kept (so view indices are message indices), and viewed there. buffer keeps its capacity:
// no allocation once grown. layout must be the valid result of findXyzLayout(msg).
CloudView viewOrConvert(const sensor_msgs::PointCloud2& msg, const XyzLayout& layout,
                        pcl::PointCloud<pcl::PointXYZ>& buffer);

// Builds a PointCloud2 (fields x, y, z float32, unorganised, dense) of the points whose flag equals
// `selected` (points and flags aligned, as GroundSegmenter::points() and groundFlags()), stamped with
// header. msg.data keeps its capacity: a reused message allocates only when it grows.
void fillXyzMessage(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& flags, bool selected,
                    const std_msgs::Header& header, sensor_msgs::PointCloud2& msg);

// Same, for every point of cloud.
void fillXyzMessage(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std_msgs::Header& header,
                    sensor_msgs::PointCloud2& msg);

}  // namespace ros_wrap
}  // namespace lidar_local_corrector
