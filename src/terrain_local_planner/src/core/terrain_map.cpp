#include "terrain_local_planner/terrain_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace terrain_local_planner
{
namespace
{
constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr double kNever = -std::numeric_limits<double>::infinity();

void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("TerrainMapParams: " + what);
}
}  // namespace

TerrainMap::TerrainMap(const TerrainMapParams& p) : params_(p)
{
  require(std::isfinite(p.resolution_m) && p.resolution_m > 0.0, "resolution_m must be > 0 (metres per cell)");
  require(p.size_cells >= 4 && p.size_cells % 2 == 0 && p.size_cells <= 20000,
          "size_cells must be even and in [4, 20000] (cells per side), got " + std::to_string(p.size_cells));
  require(p.keep_radius_m >= 0.0, "keep_radius_m must be >= 0 (metres)");
  require(p.max_ground_weight >= 1, "max_ground_weight must be >= 1 (points)");
  require(p.ray_margin_m >= 0.0, "ray_margin_m must be >= 0 (metres)");
  require(p.ray_end_skip_m >= 0.0, "ray_end_skip_m must be >= 0 (metres)");
  require(p.ray_walk_height_m > 0.0, "ray_walk_height_m must be > 0 (metres)");
  require(p.max_ray_length_m > 0.0, "max_ray_length_m must be > 0 (metres)");
  require(p.ray_decimation >= 1, "ray_decimation must be >= 1 (walk every n-th return's ray)");
  n_ = p.size_cells;
  inv_res_ = 1.0 / p.resolution_m;
  const std::size_t cells = static_cast<std::size_t>(n_) * n_;
  ground_.resize(cells);
  min_z_.resize(cells);
  max_z_.resize(cells);
  upper_bound_.resize(cells);
  ground_count_.resize(cells);
  count_.resize(cells);
  last_seen_.resize(cells);
  clear();
}

void TerrainMap::clearStorage(std::size_t i)
{
  ground_[i] = 0.0f;
  min_z_[i] = kInfF;
  max_z_[i] = -kInfF;
  upper_bound_[i] = kInfF;
  ground_count_[i] = 0;
  count_[i] = 0;
  last_seen_[i] = kNever;
}

void TerrainMap::clear()
{
  for (std::size_t i = 0; i < ground_.size(); ++i)
    clearStorage(i);
}

void TerrainMap::clearStorageColumn(int storage_col)
{
  for (int r = 0; r < n_; ++r)
    clearStorage(static_cast<std::size_t>(r) * n_ + storage_col);
}

void TerrainMap::clearStorageRow(int storage_row)
{
  for (int c = 0; c < n_; ++c)
    clearStorage(static_cast<std::size_t>(storage_row) * n_ + c);
}

void TerrainMap::moveTo(double x, double y)
{
  robot_ = Eigen::Vector2d(x, y);
  const long long col = static_cast<long long>(std::floor(x * inv_res_)) - n_ / 2;
  const long long row = static_cast<long long>(std::floor(y * inv_res_)) - n_ / 2;
  if (!placed_)
  {
    origin_col_ = col;
    origin_row_ = row;
    placed_ = true;
    return;  // the map is empty: nothing to keep
  }
  const long long dc = col - origin_col_, dr = row - origin_row_;
  if (std::llabs(dc) >= n_ || std::llabs(dr) >= n_)
  {
    clear();
  }
  else
  {
    // Global columns that leave the window: [old, old + dc) when moving +x, [old + n + dc, old + n) when -x.
    // Their storage columns are exactly those the entering columns take.
    for (long long g = dc > 0 ? origin_col_ : origin_col_ + n_ + dc; g < (dc > 0 ? origin_col_ + dc : origin_col_ + n_);
         ++g)
      clearStorageColumn(wrap(g));
    for (long long g = dr > 0 ? origin_row_ : origin_row_ + n_ + dr; g < (dr > 0 ? origin_row_ + dr : origin_row_ + n_);
         ++g)
      clearStorageRow(wrap(g));
  }
  origin_col_ = col;
  origin_row_ = row;
}

long long TerrainMap::storageOf(double x, double y) const
{
  const double fx = std::floor(x * inv_res_), fy = std::floor(y * inv_res_);
  const double c = fx - static_cast<double>(origin_col_), r = fy - static_cast<double>(origin_row_);
  if (!(c >= 0.0 && c < n_ && r >= 0.0 && r < n_))  // also false for NaN
    return -1;
  return static_cast<long long>(wrap(static_cast<long long>(fy))) * n_ + wrap(static_cast<long long>(fx));
}

bool TerrainMap::cellOf(double x, double y, int& row, int& col) const
{
  const double c = std::floor(x * inv_res_) - static_cast<double>(origin_col_);
  const double r = std::floor(y * inv_res_) - static_cast<double>(origin_row_);
  if (!(c >= 0.0 && c < n_ && r >= 0.0 && r < n_))
    return false;
  row = static_cast<int>(r);
  col = static_cast<int>(c);
  return true;
}

CellState TerrainMap::cell(int row, int col) const
{
  if (row < 0 || row >= n_ || col < 0 || col >= n_)
    throw std::out_of_range("TerrainMap::cell(" + std::to_string(row) + ", " + std::to_string(col) +
                            ") is outside the " + std::to_string(n_) + " x " + std::to_string(n_) + " window");
  const std::size_t i = storageIndex(row, col);
  CellState s;
  s.ground = ground_[i];
  s.obstacle_min_z = min_z_[i];
  s.obstacle_max_z = max_z_[i];
  s.upper_bound = upper_bound_[i];
  s.ground_count = ground_count_[i];
  s.count = count_[i];
  s.last_seen = last_seen_[i];
  return s;
}

void TerrainMap::addReturn(std::size_t i, float z, bool ground, double stamp)
{
  ++count_[i];
  if (ground)
  {
    const std::uint32_t n = ++ground_count_[i];
    // Running mean; after max_ground_weight points an exponential average (follows a changed surface).
    const float w = 1.0f / static_cast<float>(std::min<std::uint32_t>(n, params_.max_ground_weight));
    ground_[i] += (z - ground_[i]) * w;
  }
  else
  {
    min_z_[i] = std::min(min_z_[i], z);
    max_z_[i] = std::max(max_z_[i], z);
  }
  last_seen_[i] = stamp;
}

void TerrainMap::walkRay(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double t_begin, double t_end,
                         double stamp, UpdateStats& stats)
{
  const Eigen::Vector2d o = from.head<2>();
  const Eigen::Vector2d delta = to.head<2>() - o;
  const double length = delta.norm();
  if (!(length > 1e-9))
    return;
  const Eigen::Vector2d d = delta / length;  // horizontal unit direction; t is horizontal distance, metres
  const double dzdt = (to.z() - from.z()) / length;
  // Clip [t_begin, t_end] to the window (slab test per axis).
  const double res = params_.resolution_m;
  const double lo[2] = { originX(), originY() };
  for (int a = 0; a < 2; ++a)
  {
    const double hi = lo[a] + n_ * res;
    if (std::abs(d[a]) < 1e-12)
    {
      if (o[a] < lo[a] || o[a] >= hi)
        return;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi - o[a]) / d[a];
    if (t0 > t1)
      std::swap(t0, t1);
    t_begin = std::max(t_begin, t0);
    t_end = std::min(t_end, t1 - 1e-9);
  }
  if (!(t_begin < t_end))
    return;
  ++stats.rays_walked;

  // 2-D DDA (Amanatides and Woo): visit each cell the horizontal segment crosses, in order.
  const Eigen::Vector2d p = o + d * t_begin;
  long long col = static_cast<long long>(std::floor(p.x() * inv_res_));
  long long row = static_cast<long long>(std::floor(p.y() * inv_res_));
  const int step_c = d.x() > 0.0 ? 1 : -1, step_r = d.y() > 0.0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  double t_next_c = std::abs(d.x()) < 1e-12 ? inf : ((col + (step_c > 0 ? 1 : 0)) * res - o.x()) / d.x();
  double t_next_r = std::abs(d.y()) < 1e-12 ? inf : ((row + (step_r > 0 ? 1 : 0)) * res - o.y()) / d.y();
  const double dt_c = std::abs(d.x()) < 1e-12 ? inf : res / std::abs(d.x());
  const double dt_r = std::abs(d.y()) < 1e-12 ? inf : res / std::abs(d.y());
  const float margin = static_cast<float>(params_.ray_margin_m);
  // Window and storage indices, stepped along with the cell (no modulo per cell).
  long long wc = col - origin_col_, wr = row - origin_row_;
  int sc = wrap(col), sr = wrap(row);
  double t = t_begin;
  std::size_t visited = 0;
  for (;;)
  {
    if (wc < 0 || wc >= n_ || wr < 0 || wr >= n_)
      break;  // rounding at the window edge
    const double t_out = std::min({ t_next_c, t_next_r, t_end });
    // Highest point of the ray over this cell: the ground under that part of the ray lies lower.
    const float bound = static_cast<float>(from.z() + dzdt * (dzdt >= 0.0 ? t_out : t)) + margin;
    const std::size_t i = static_cast<std::size_t>(sr) * n_ + sc;
    float& ub = upper_bound_[i];
    if (bound <= ub + margin)
    {
      ub = std::min(ub, bound);
      last_seen_[i] = stamp;  // the ray confirms the bound: the cell is in view
    }
    ++visited;
    if (t_out >= t_end)
      break;
    if (t_next_c < t_next_r)
    {
      wc += step_c;
      sc += step_c;
      sc = sc == n_ ? 0 : (sc < 0 ? n_ - 1 : sc);
      t_next_c += dt_c;
    }
    else
    {
      wr += step_r;
      sr += step_r;
      sr = sr == n_ ? 0 : (sr < 0 ? n_ - 1 : sr);
      t_next_r += dt_r;
    }
    t = t_out;
  }
  stats.cells_visited += visited;
}

UpdateStats TerrainMap::update(const PointsView& ground, const PointsView& obstacle,
                               const Eigen::Vector3d& sensor_origin, double stamp,
                               const PointsView& no_return_directions)
{
  if (!sensor_origin.allFinite() || !std::isfinite(stamp))
    throw std::invalid_argument("TerrainMap::update: the sensor origin and the stamp must be finite");
  for (const PointsView* v : { &ground, &obstacle, &no_return_directions })
    if (v->count > 0 && (v->data == nullptr || v->stride < 3))
      throw std::invalid_argument("TerrainMap::update: a point view with points needs data and stride >= 3 floats");
  if (!placed_)
    moveTo(sensor_origin.x(), sensor_origin.y());
  UpdateStats stats;
  const double z_max = sensor_origin.z() + params_.max_point_above_sensor_m;
  std::size_t n_returns = 0;  // over both clouds, for ray decimation
  for (const PointsView* cloud : { &ground, &obstacle })
  {
    const bool is_ground = cloud == &ground;
    for (std::size_t k = 0; k < cloud->count; ++k, ++n_returns)
    {
      const Eigen::Vector3f pf = cloud->at(k);
      const long long i = pf.allFinite() && pf.z() <= z_max ? storageOf(pf.x(), pf.y()) : -1;
      if (i < 0)
      {
        ++stats.points_outside;
        continue;
      }
      addReturn(static_cast<std::size_t>(i), pf.z(), is_ground, stamp);
      ++stats.points_binned;
      const Eigen::Vector3d p = pf.cast<double>();
      const double drop = sensor_origin.z() - p.z();
      // A ray rising to its return bounds nothing below the sensor's height: skip it.
      if (n_returns % params_.ray_decimation != 0 || !(drop > 0.0))
        continue;
      const double length = (p.head<2>() - sensor_origin.head<2>()).norm();
      // Walk only where the ray is at most ray_walk_height_m above its return, and stop ray_end_skip_m short.
      const double t_begin = std::max(0.0, length * (1.0 - params_.ray_walk_height_m / drop));
      walkRay(sensor_origin, p, t_begin, length - params_.ray_end_skip_m, stamp, stats);
    }
  }
  for (std::size_t k = 0; k < no_return_directions.count; ++k)
  {
    const Eigen::Vector3d dir = no_return_directions.at(k).cast<double>();
    const double norm = dir.norm();
    if (!(norm > 1e-9) || !(dir.z() < 0.0))
      continue;  // level or rising beams bound nothing below the sensor
    const Eigen::Vector3d end = sensor_origin + dir * (params_.max_ray_length_m / norm);
    walkRay(sensor_origin, end, 0.0, (end - sensor_origin).head<2>().norm(), stamp, stats);
  }
  expire(stamp, stats);
  return stats;
}

std::size_t TerrainMap::assumeGround(double x, double y, double z, double radius_m, double stamp)
{
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !(radius_m >= 0.0) || !std::isfinite(stamp))
    throw std::invalid_argument("TerrainMap::assumeGround: position, height, stamp must be finite and radius_m >= 0");
  if (!placed_)
    moveTo(x, y);
  const int reach = static_cast<int>(std::ceil(radius_m * inv_res_));
  int row = 0, col = 0;
  if (!cellOf(x, y, row, col))
    return 0;
  std::size_t filled = 0;
  const double res = params_.resolution_m;
  for (int r = std::max(0, row - reach); r <= std::min(n_ - 1, row + reach); ++r)
    for (int c = std::max(0, col - reach); c <= std::min(n_ - 1, col + reach); ++c)
    {
      const double dx = (origin_col_ + c + 0.5) * res - x, dy = (origin_row_ + r + 0.5) * res - y;
      const std::size_t i = storageIndex(r, c);
      if (dx * dx + dy * dy > radius_m * radius_m || count_[i] > 0)
        continue;
      addReturn(i, static_cast<float>(z), true, stamp);
      ++filled;
    }
  return filled;
}

void TerrainMap::expire(double stamp, UpdateStats& stats)
{
  if (params_.max_age_s <= 0.0)
    return;
  const double oldest = stamp - params_.max_age_s;
  const double keep2 = params_.keep_radius_m * params_.keep_radius_m;
  const double res = params_.resolution_m;
  const int sr0 = storageRowOffset(), sc0 = storageColOffset();
  for (int r = 0; r < n_; ++r)
  {
    const double dy = (static_cast<double>(origin_row_ + r) + 0.5) * res - robot_.y();
    const std::size_t row_base = static_cast<std::size_t>((sr0 + r) % n_) * n_;
    for (int c = 0; c < n_; ++c)
    {
      const int sc = sc0 + c < n_ ? sc0 + c : sc0 + c - n_;
      const std::size_t i = row_base + sc;
      const double seen = last_seen_[i];
      if (seen == kNever || seen >= oldest)
        continue;
      const double dx = (static_cast<double>(origin_col_ + c) + 0.5) * res - robot_.x();
      if (dx * dx + dy * dy <= keep2)
        continue;  // near the robot: kept while inside the map (blind zone, under the vehicle)
      clearStorage(i);
      ++stats.cells_expired;
    }
  }
}

}  // namespace terrain_local_planner
