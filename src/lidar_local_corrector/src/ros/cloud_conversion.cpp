#include "lidar_local_corrector/ros/cloud_conversion.h"

#include <sensor_msgs/PointField.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace lidar_local_corrector
{
namespace ros_wrap
{
namespace
{

using sensor_msgs::PointField;

size_t datatypeSize(uint8_t datatype)
{
  switch (datatype)
  {
    case PointField::INT8:
    case PointField::UINT8:
      return 1;
    case PointField::INT16:
    case PointField::UINT16:
      return 2;
    case PointField::INT32:
    case PointField::UINT32:
    case PointField::FLOAT32:
      return 4;
    case PointField::FLOAT64:
      return 8;
    default:
      return 0;
  }
}

// Copies n (<= 8) bytes from src into dst[8], reversing them when the message byte order differs.
void loadBytes(const uint8_t* src, size_t n, bool swap, uint8_t* dst)
{
  n = std::min<size_t>(n, 8);
  if (!swap)
  {
    std::memcpy(dst, src, n);
    return;
  }
  for (size_t i = 0; i < n; ++i)
    dst[i] = src[n - 1 - i];
}

// The scalar of type T in raw (host byte order), as a double.
template <typename T>
double scalarAs(const uint8_t* raw)
{
  T v;
  std::memcpy(&v, raw, sizeof v);
  return static_cast<double>(v);
}

// Reads one scalar of any PointField datatype as a double.
double readScalar(const uint8_t* p, uint8_t datatype, bool swap)
{
  uint8_t raw[8];
  loadBytes(p, datatypeSize(datatype), swap, raw);
  switch (datatype)
  {
    case PointField::INT8:
      return scalarAs<int8_t>(raw);
    case PointField::UINT8:
      return scalarAs<uint8_t>(raw);
    case PointField::INT16:
      return scalarAs<int16_t>(raw);
    case PointField::UINT16:
      return scalarAs<uint16_t>(raw);
    case PointField::INT32:
      return scalarAs<int32_t>(raw);
    case PointField::UINT32:
      return scalarAs<uint32_t>(raw);
    case PointField::FLOAT32:
      return scalarAs<float>(raw);
    case PointField::FLOAT64:
      return scalarAs<double>(raw);
    default:
      return std::nan("");
  }
}

bool hostIsBigEndian()
{
  const uint16_t probe = 1;
  uint8_t first;
  std::memcpy(&first, &probe, 1);
  return first == 0;
}

}  // namespace

XyzLayout findXyzLayout(const sensor_msgs::PointCloud2& msg)
{
  XyzLayout layout;
  const char* names[3] = { "x", "y", "z" };
  for (int axis = 0; axis < 3; ++axis)
  {
    const PointField* found = nullptr;
    for (const auto& field : msg.fields)
    {
      if (field.name == names[axis])
        found = &field;
    }
    if (found == nullptr)
    {
      layout.error = std::string("the cloud has no '") + names[axis] +
                     "' field; publish a cloud with x, y and z fields (sensor_msgs/PointCloud2)";
      return layout;
    }
    const size_t size = datatypeSize(found->datatype);
    if (size == 0 || found->count < 1 || found->offset + size > msg.point_step)
    {
      layout.error = std::string("field '") + names[axis] + "' has an unknown datatype " +
                     std::to_string(found->datatype) + " or lies outside point_step " + std::to_string(msg.point_step) +
                     "; fix the driver's PointField description";
      return layout;
    }
    layout.offset[axis] = found->offset;
    layout.datatype[axis] = found->datatype;
  }
  const uint64_t rows = msg.height, cols = msg.width;
  if (rows * cols > 0 &&
      (msg.row_step < cols * msg.point_step || msg.data.size() < rows * static_cast<uint64_t>(msg.row_step)))
  {
    layout.error = "data holds " + std::to_string(msg.data.size()) + " bytes, less than height " +
                   std::to_string(rows) + " x row_step " + std::to_string(msg.row_step) + " (width " +
                   std::to_string(cols) + " x point_step " + std::to_string(msg.point_step) +
                   "); the message is truncated or mis-described";
    return layout;
  }
  layout.valid = true;
  return layout;
}

namespace
{

void prepareXyzMessage(size_t n, const std_msgs::Header& header, sensor_msgs::PointCloud2& msg)
{
  msg.header = header;
  msg.height = 1;
  msg.width = static_cast<uint32_t>(n);
  msg.fields.resize(3);
  const char* names[3] = { "x", "y", "z" };
  for (int axis = 0; axis < 3; ++axis)
  {
    msg.fields[axis].name = names[axis];
    msg.fields[axis].offset = 4 * axis;
    msg.fields[axis].datatype = PointField::FLOAT32;
    msg.fields[axis].count = 1;
  }
  msg.is_bigendian = hostIsBigEndian();
  msg.point_step = 12;
  msg.row_step = msg.point_step * msg.width;
  msg.is_dense = true;
  msg.data.resize(static_cast<size_t>(msg.row_step));
}

void writePoint(const pcl::PointXYZ& point, uint8_t* dst)
{
  const float xyz[3] = { point.x, point.y, point.z };
  std::memcpy(dst, xyz, sizeof(xyz));
}

bool isFloat32(const XyzLayout& layout)
{
  return layout.datatype[0] == PointField::FLOAT32 && layout.datatype[1] == PointField::FLOAT32 &&
         layout.datatype[2] == PointField::FLOAT32;
}

// Every point of msg, any datatype and byte order, row by row, into out (NaN/inf kept).
void decodeXyz(const sensor_msgs::PointCloud2& msg, const XyzLayout& layout, pcl::PointCloud<pcl::PointXYZ>& out)
{
  const size_t total = static_cast<size_t>(msg.width) * msg.height;
  out.resize(total);  // keeps the capacity of earlier, larger clouds
  const bool swap = static_cast<bool>(msg.is_bigendian) != hostIsBigEndian();
  size_t k = 0;
  for (uint32_t row = 0; row < msg.height; ++row)
  {
    const uint8_t* row_ptr = msg.data.data() + static_cast<size_t>(row) * msg.row_step;
    for (uint32_t col = 0; col < msg.width; ++col, ++k)
    {
      const uint8_t* point = row_ptr + static_cast<size_t>(col) * msg.point_step;
      Eigen::Vector3f v;
      for (int axis = 0; axis < 3; ++axis)
        v[axis] = static_cast<float>(readScalar(point + layout.offset[axis], layout.datatype[axis], swap));
      out.points[k].getVector3fMap() = v;
    }
  }
  out.width = static_cast<uint32_t>(total);
  out.height = 1;
  out.is_dense = false;
}

}  // namespace

CloudView viewOrConvert(const sensor_msgs::PointCloud2& msg, const XyzLayout& layout,
                        pcl::PointCloud<pcl::PointXYZ>& buffer)
{
  const bool host_order = static_cast<bool>(msg.is_bigendian) == hostIsBigEndian();
  const bool packed_rows = msg.height <= 1 || msg.row_step == msg.width * msg.point_step;
  if (isFloat32(layout) && host_order && packed_rows)
  {
    CloudView view;
    view.size = static_cast<size_t>(msg.width) * msg.height;
    view.data = view.size > 0 ? msg.data.data() : nullptr;
    view.point_step = msg.point_step;
    view.x_offset = layout.offset[0];
    view.y_offset = layout.offset[1];
    view.z_offset = layout.offset[2];
    return view;
  }
  decodeXyz(msg, layout, buffer);
  return CloudView::fromPcl(buffer);
}

void fillXyzMessage(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& flags, bool selected,
                    const std_msgs::Header& header, sensor_msgs::PointCloud2& msg)
{
  size_t n = 0;
  for (const uint8_t flag : flags)
    n += (flag != 0) == selected;
  prepareXyzMessage(n, header, msg);
  uint8_t* dst = msg.data.data();
  for (size_t k = 0; k < points.size(); ++k)
  {
    if ((flags[k] != 0) != selected)
      continue;
    std::memcpy(dst, points[k].data(), 3 * sizeof(float));
    dst += msg.point_step;
  }
}

void fillXyzMessage(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std_msgs::Header& header,
                    sensor_msgs::PointCloud2& msg)
{
  prepareXyzMessage(cloud.size(), header, msg);
  uint8_t* dst = msg.data.data();
  for (const auto& point : cloud.points)
  {
    writePoint(point, dst);
    dst += msg.point_step;
  }
}

}  // namespace ros_wrap
}  // namespace lidar_local_corrector
