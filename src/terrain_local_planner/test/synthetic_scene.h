// Test scenes: an analytic height field and a VLP-16-like sensor cast against it by marching along each
// beam (independent of the code under test). Header-only, shared by the gtest files.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "terrain_local_planner/terrain_map.h"

namespace scene
{
constexpr double kPi = 3.14159265358979323846;

struct Terrain
{
  std::function<double(double, double)> height;            // z of the surface at (x, y), metres
  std::function<bool(double, double)> obstacle = nullptr;  // hit here is a non-ground point (segmenter's view)
  std::function<bool(double, double)> absorbs = nullptr;   // a beam hitting here returns nothing
};

struct Beams
{
  int channels = 16;
  double min_elevation_deg = -15.0, max_elevation_deg = 15.0;
  double azimuth_min_deg = -180.0, azimuth_max_deg = 180.0, azimuth_step_deg = 0.4;
  double min_range_m = 0.4, max_range_m = 40.0;
};

struct Cloud
{
  std::vector<float> ground, obstacle;  // x, y, z triplets (odom)
  terrain_local_planner::PointsView groundView() const { return { ground.data(), ground.size() / 3, 3 }; }
  terrain_local_planner::PointsView obstacleView() const { return { obstacle.data(), obstacle.size() / 3, 3 }; }
};

// First surface crossing along origin + t * dir, t in [min, max] (marching 2 cm, then bisection).
inline bool castBeam(const Terrain& terrain, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                     double t_max, Eigen::Vector3d& hit)
{
  const auto below = [&](double t) {
    const Eigen::Vector3d p = origin + t * dir;
    return p.z() <= terrain.height(p.x(), p.y());
  };
  const double step = 0.02;
  double prev = t_min;
  if (below(prev))
    return false;
  for (double t = t_min + step; t <= t_max; t += step)
  {
    if (!below(t))
    {
      prev = t;
      continue;
    }
    double lo = prev, hi = t;
    for (int i = 0; i < 30; ++i)
    {
      const double mid = 0.5 * (lo + hi);
      (below(mid) ? hi : lo) = mid;
    }
    hit = origin + hi * dir;
    hit.z() = std::min(hit.z(), terrain.height(hit.x(), hit.y()));  // on the surface (walls: on the face)
    return true;
  }
  return false;
}

inline Cloud scan(const Terrain& terrain, const Eigen::Vector3d& sensor, const Beams& beams = Beams(),
                  double yaw_rad = 0.0)
{
  Cloud cloud;
  for (int ch = 0; ch < beams.channels; ++ch)
  {
    const double el = (beams.min_elevation_deg +
                       (beams.max_elevation_deg - beams.min_elevation_deg) * ch / std::max(1, beams.channels - 1)) *
                      kPi / 180.0;
    if (el >= 0.0)
      continue;  // level and rising beams never reach this terrain within range
    for (double az = beams.azimuth_min_deg; az < beams.azimuth_max_deg; az += beams.azimuth_step_deg)
    {
      const double a = az * kPi / 180.0 + yaw_rad;
      const Eigen::Vector3d dir(std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), std::sin(el));
      Eigen::Vector3d hit;
      if (!castBeam(terrain, sensor, dir, beams.min_range_m, beams.max_range_m, hit))
        continue;
      if (terrain.absorbs && terrain.absorbs(hit.x(), hit.y()))
        continue;
      auto& out = terrain.obstacle && terrain.obstacle(hit.x(), hit.y()) ? cloud.obstacle : cloud.ground;
      out.insert(out.end(), { static_cast<float>(hit.x()), static_cast<float>(hit.y()), static_cast<float>(hit.z()) });
    }
  }
  return cloud;
}

// Ground points on a regular grid (spacing metres) over [x0, x1] x [y0, y1], heights from the terrain,
// split into ground / obstacle as the terrain says: a dense, fully observed patch.
inline Cloud sample(const Terrain& terrain, double x0, double x1, double y0, double y1, double spacing)
{
  Cloud cloud;
  for (double y = y0; y <= y1 + 1e-9; y += spacing)
    for (double x = x0; x <= x1 + 1e-9; x += spacing)
    {
      auto& out = terrain.obstacle && terrain.obstacle(x, y) ? cloud.obstacle : cloud.ground;
      out.insert(out.end(), { static_cast<float>(x), static_cast<float>(y), static_cast<float>(terrain.height(x, y)) });
    }
  return cloud;
}

// The cloud as the simulator's segmenter labels it: obstacle returns lower than below_z (metres) are ground
// (it calls the lowest 0.1-0.3 m of a wall's face ground). Returns how many were relabelled.
inline std::size_t lowObstacleAsGround(Cloud& cloud, double below_z)
{
  std::vector<float> kept;
  std::size_t moved = 0;
  for (std::size_t k = 0; k + 2 < cloud.obstacle.size(); k += 3)
  {
    const bool low = cloud.obstacle[k + 2] < below_z;
    moved += low;
    auto& out = low ? cloud.ground : kept;
    out.insert(out.end(), cloud.obstacle.begin() + k, cloud.obstacle.begin() + k + 3);
  }
  cloud.obstacle.swap(kept);
  return moved;
}

inline bool inBox(double x, double y, double x0, double x1, double y0, double y1)
{
  return x >= x0 && x < x1 && y >= y0 && y < y1;
}
}  // namespace scene
