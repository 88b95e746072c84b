// Short-term memory of obstacle points (an extension, not in the paper): a LiDAR sees nothing near the
// vehicle (a VLP-16 0.5 m up first hits flat ground about 1.9 m ahead), so a pit beside or just ahead of
// the vehicle vanishes from the cloud while it is passed; the memory keeps it in the corridor test.
// ROS-free.
#pragma once

#include "lidar_local_corrector/obstacle_point.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace lidar_local_corrector
{

struct ObstacleMemoryParams
{
  double duration = 0.0;     // remembered points are dropped after this long [s]; 0 disables the memory
  double radius = 8.0;       // only points within this horizontal distance of the vehicle are kept [m]
  double resolution = 0.1;   // the memory is a grid of cells this wide (one point per cell, the latest) [m]
  double min_height = 0.15;  // only points with |h| >= this are kept (set to min_obstacle_height) [m]
};
std::string validate(const ObstacleMemoryParams& params);

// Vehicle pose in a fixed frame (odom): the obstacle memory's reference.
struct Pose2D
{
  double x = 0.0;    // [m]
  double y = 0.0;    // [m]
  double yaw = 0.0;  // [rad], counter-clockwise from the fixed frame's x axis
};

// A rolling (toroidal) grid around the vehicle in a fixed frame: fixed size, no allocation per cloud.
class ObstacleMemory
{
public:
  explicit ObstacleMemory(const ObstacleMemoryParams& params = ObstacleMemoryParams());
  ~ObstacleMemory();
  ObstacleMemory(ObstacleMemory&&) noexcept;
  ObstacleMemory& operator=(ObstacleMemory&&) noexcept;

  void setParams(const ObstacleMemoryParams& params);  // throws std::invalid_argument; clears the memory
  const ObstacleMemoryParams& params() const;
  // Remembers the current points (base_link, vehicle at `pose` in the fixed frame at time `now`), then
  // merged = current points + the cells not refreshed by them, moved into the current base_link.
  // Non-finite pose or time, or time going backwards: the memory is cleared first.
  void update(const std::vector<ObstaclePoint>& current, const Pose2D& pose, double now,
              std::vector<ObstaclePoint>& merged);
  void clear();
  std::size_t size(double now) const;  // cells holding a point younger than duration

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lidar_local_corrector
