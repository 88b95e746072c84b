#include "lidar_local_corrector/obstacle_memory.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector
{

struct ObstacleMemory::Impl
{
  struct Cell
  {
    int kx = 0, ky = 0;  // global cell index (detects a wrapped-around stale cell)
    float h = 0.0f;      // height above the ground plane it was seen on [m]
    double t = -1.0;     // time seen [s]; < 0: empty
  };
  ObstacleMemoryParams params;
  int side = 0;             // cells per grid side
  std::vector<Cell> cells;  // side x side, indexed by global index modulo side
  double last_time = -1.0;
  bool stored = false;  // a cell was written since the last clear (else clear() has nothing to do)

  Cell& slot(int kx, int ky)
  {
    const int ix = ((kx % side) + side) % side, iy = ((ky % side) + side) % side;
    return cells[static_cast<std::size_t>(iy) * side + ix];
  }
  void store(const std::vector<ObstaclePoint>& current, const Pose2D& pose, double now);
  void recall(const Pose2D& pose, double now, std::vector<ObstaclePoint>& merged);
};

std::string validate(const ObstacleMemoryParams& p)
{
  std::ostringstream err;
  if (!(p.duration >= 0.0) || !std::isfinite(p.duration))
    err << "memory duration must be >= 0 s (got " << p.duration << "); ";
  if (!(p.radius > 0.0) || !std::isfinite(p.radius))
    err << "memory radius must be > 0 m (got " << p.radius << "); ";
  if (!(p.resolution > 0.0) || !std::isfinite(p.resolution) || p.radius / p.resolution > 2000.0)
    err << "memory resolution must be > 0 m and at least radius / 2000 (got " << p.resolution << "); ";
  if (!(p.min_height >= 0.0) || !std::isfinite(p.min_height))
    err << "memory min_height must be >= 0 m; ";
  return err.str();
}

ObstacleMemory::ObstacleMemory(const ObstacleMemoryParams& params) : impl_(std::make_unique<Impl>())
{
  setParams(params);
}
ObstacleMemory::~ObstacleMemory() = default;
ObstacleMemory::ObstacleMemory(ObstacleMemory&&) noexcept = default;
ObstacleMemory& ObstacleMemory::operator=(ObstacleMemory&&) noexcept = default;

const ObstacleMemoryParams& ObstacleMemory::params() const
{
  return impl_->params;
}

void ObstacleMemory::setParams(const ObstacleMemoryParams& params)
{
  const std::string err = validate(params);
  if (!err.empty())
    throw std::invalid_argument("ObstacleMemoryParams: " + err);
  Impl& m = *impl_;
  m.params = params;
  m.side = params.duration > 0.0 ? 2 * static_cast<int>(std::ceil(params.radius / params.resolution)) + 2 : 0;
  m.cells.assign(static_cast<std::size_t>(m.side) * m.side, Impl::Cell());
  m.last_time = -1.0;
  m.stored = false;
}

void ObstacleMemory::clear()
{
  if (!impl_->stored)
    return;  // without a pose (no odometry TF) this runs every cloud: skip the empty grid
  for (Impl::Cell& c : impl_->cells)
    c.t = -1.0;
  impl_->stored = false;
}

std::size_t ObstacleMemory::size(double now) const
{
  std::size_t n = 0;
  for (const Impl::Cell& c : impl_->cells)
    n += c.t >= 0.0 && c.t >= now - impl_->params.duration;
  return n;
}

void ObstacleMemory::update(const std::vector<ObstaclePoint>& current, const Pose2D& pose, double now,
                            std::vector<ObstaclePoint>& merged)
{
  merged.clear();
  merged.insert(merged.end(), current.begin(), current.end());
  Impl& m = *impl_;
  if (m.cells.empty())
    return;
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw) || !std::isfinite(now) ||
      now < m.last_time)
  {
    clear();  // no usable pose, or time went backwards (bag loop, simulator reset)
    m.last_time = std::isfinite(now) ? now : -1.0;
    return;
  }
  m.last_time = now;
  m.store(current, pose, now);
  m.recall(pose, now, merged);
}

// The current points, base_link -> the fixed frame's cells (the latest point of a cell wins).
void ObstacleMemory::Impl::store(const std::vector<ObstaclePoint>& current, const Pose2D& pose, double now)
{
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw), res = params.resolution;
  const double r2 = params.radius * params.radius;
  for (const ObstaclePoint& p : current)
  {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.h))
      continue;
    if (std::abs(p.h) < params.min_height || p.x * p.x + p.y * p.y > r2)
      continue;
    const int kx = static_cast<int>(std::floor((pose.x + c * p.x - s * p.y) / res));
    const int ky = static_cast<int>(std::floor((pose.y + s * p.x + c * p.y) / res));
    slot(kx, ky) = { kx, ky, p.h, now };
    stored = true;
  }
}

// The remembered cells (older than this cloud, younger than duration, within radius) at their centres,
// moved into the current base_link.
void ObstacleMemory::Impl::recall(const Pose2D& pose, double now, std::vector<ObstaclePoint>& merged)
{
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw), res = params.resolution;
  const double r2 = params.radius * params.radius;
  const int kx0 = static_cast<int>(std::floor(pose.x / res)), ky0 = static_cast<int>(std::floor(pose.y / res));
  const int reach = static_cast<int>(std::ceil(params.radius / res));
  for (int ky = ky0 - reach; ky <= ky0 + reach; ++ky)
  {
    for (int kx = kx0 - reach; kx <= kx0 + reach; ++kx)
    {
      const Cell& cell = slot(kx, ky);
      if (cell.t < 0.0 || cell.t >= now || cell.t < now - params.duration || cell.kx != kx || cell.ky != ky)
        continue;
      const double dx = (kx + 0.5) * res - pose.x, dy = (ky + 0.5) * res - pose.y;
      if (dx * dx + dy * dy > r2)
        continue;
      merged.push_back({ static_cast<float>(c * dx + s * dy), static_cast<float>(-s * dx + c * dy), cell.h });
    }
  }
}

}  // namespace lidar_local_corrector
