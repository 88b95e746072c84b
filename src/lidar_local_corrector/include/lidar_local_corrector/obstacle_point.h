// The point type the steering and the obstacle memory share: a non-ground point with its height.
#pragma once

namespace lidar_local_corrector
{

// A non-ground point in base_link (x forward, y left) with its height above the ground plane.
struct ObstaclePoint
{
  float x = 0.0f;  // forward [m]
  float y = 0.0f;  // left [m]
  float h = 0.0f;  // signed height above the ground plane [m] (positive bump, negative pit)
};

}  // namespace lidar_local_corrector
