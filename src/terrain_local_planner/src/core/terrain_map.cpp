#include "terrain_local_planner/terrain_map.h"

#include "row_bands.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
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
constexpr int kBinChunksPerThread = 4;  // ranges of azimuth bins per thread in the ray sort (interleaved)

// floor() as a cell index, inline: std::floor is a library call on x86-64 without SSE4.1, and the map
// update takes one per point and per ray. v finite, |v| < 2^62.
inline long long floorIndex(double v)
{
  const long long i = static_cast<long long>(v);
  return i - (v < static_cast<double>(i) ? 1 : 0);
}

// A point's offset within its cell (0 <= f < 1, cells) in 256ths of the cell side.
inline std::uint8_t subCell(double f)
{
  return static_cast<std::uint8_t>(std::clamp(static_cast<int>(f * 256.0), 0, 255));
}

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
  require(p.ray_azimuth_bins >= 0 && p.ray_azimuth_bins <= 1 << 20,
          "ray_azimuth_bins must be in [0, 2^20] (azimuth bins of the ray walk; 0 = every ray whole)");
  require(p.clear_after_scans >= 0 && p.clear_after_scans <= 255,
          "clear_after_scans must be in [0, 255] (updates; 0 = never clear by rays)");
  require(std::isfinite(p.clear_margin_m) && p.clear_margin_m >= 0.0, "clear_margin_m must be >= 0 (metres)");
  require(std::isfinite(p.clear_stand_m) && p.clear_stand_m >= 0.0, "clear_stand_m must be >= 0 (metres)");
  require(std::isfinite(p.box_epoch_s) && p.box_epoch_s >= 0.0, "box_epoch_s must be >= 0 (seconds; 0 = off)");
  require(
      p.num_threads >= 1 && p.num_threads <= kMaxThreads,
      "num_threads must be in [1, " + std::to_string(kMaxThreads) + "] (threads of one update, the caller's included)");
  n_ = p.size_cells;
  inv_res_ = 1.0 / p.resolution_m;
  const std::size_t cells = static_cast<std::size_t>(n_) * n_;
  ground_.resize(cells);
  min_z_.resize(cells);
  max_z_.resize(cells);
  obstacle_hull_.resize(cells);
  hull_now_.resize(cells);
  box_epoch_.resize(cells);
  upper_bound_.resize(cells);
  ground_count_.resize(cells);
  count_.resize(cells);
  last_seen_.resize(cells);
  contradictions_.resize(cells);
  hit_seq_.resize(cells);
  ground_seq_.resize(cells);
  ub_seq_.resize(cells);
  miss_seq_.resize(cells);
  cleared_at_.resize(cells);
  cleared_rise_.resize(cells);
  clear();
  // Which of update()'s bands (one per thread) holds each window row, so that the pass over the points
  // can sort the returns to the bands.
  const int bands = bandCount(n_, p.num_threads, 1);
  band_of_row_.resize(static_cast<std::size_t>(n_));
  for (int b = 0; b < bands; ++b)
    std::fill(band_of_row_.begin() + bandBegin(n_, bands, b), band_of_row_.begin() + bandBegin(n_, bands, b + 1), b);
  // Which thread moves and trims each azimuth bin's rays: interleaved ranges of bins (a sensor that sees
  // only ahead fills few bins).
  const int bins = std::max(1, p.ray_azimuth_bins);  // without the gap walk, one bin of every ray
  sort_threads_ = bandThreads(bins, p.num_threads);
  bin_ranges_ = bandCount(bins, sort_threads_, kBinChunksPerThread);
  bin_owner_.resize(static_cast<std::size_t>(bins));
  for (int r = 0; r < bin_ranges_; ++r)
    std::fill(bin_owner_.begin() + bandBegin(bins, bin_ranges_, r),
              bin_owner_.begin() + bandBegin(bins, bin_ranges_, r + 1), r % sort_threads_);
}

void TerrainMap::clearStorage(std::size_t i)
{
  ground_[i] = 0.0f;
  min_z_[i] = kInfF;
  max_z_[i] = -kInfF;
  obstacle_hull_[i] = hull_now_[i] = ObstacleHull();
  box_epoch_[i] = std::numeric_limits<std::int64_t>::min();
  upper_bound_[i] = kInfF;
  ground_count_[i] = 0;
  count_[i] = 0;
  last_seen_[i] = kNever;
  contradictions_[i] = 0;
  hit_seq_[i] = miss_seq_[i] = ground_seq_[i] = ub_seq_[i] = ~0u;
  cleared_at_[i] = kNever;
  cleared_rise_[i] = 0.0f;
}

void TerrainMap::setClearing(int clear_after_scans, double clear_margin_m)
{
  require(clear_after_scans >= 0 && clear_after_scans <= 255,
          "clear_after_scans must be in [0, 255] (updates; 0 = never clear by rays)");
  require(std::isfinite(clear_margin_m) && clear_margin_m >= 0.0, "clear_margin_m must be >= 0 (metres)");
  params_.clear_after_scans = clear_after_scans;
  params_.clear_margin_m = clear_margin_m;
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
    storage_col0_ = wrap(origin_col_);
    storage_row0_ = wrap(origin_row_);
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
  storage_col0_ = wrap(origin_col_);
  storage_row0_ = wrap(origin_row_);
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
  s.contradictions = contradictions_[i];
  s.obstacle_hull = obstacle_hull_[i];
  return s;
}

inline void TerrainMap::addReturn(std::size_t i, float z, bool ground, double stamp, std::uint8_t fx, std::uint8_t fy)
{
  ++count_[i];
  if (ground)
  {
    // A ground return of a new update far from the remembered mean: the memory is outdated (odometry drift on
    // a hillside, a changed surface); the mean starts again from this update's returns.
    const float stale = static_cast<float>(params_.stale_ground_margin_m);
    if (stale > 0.0f && ground_count_[i] > 0 && ground_seq_[i] != update_seq_ && std::abs(z - ground_[i]) > stale)
    {
      count_[i] -= ground_count_[i];  // the old ground returns (this one is counted: ++count_ above)
      ground_count_[i] = 0;
    }
    ground_seq_[i] = update_seq_;
    const std::uint32_t n = ++ground_count_[i];
    // Running mean; after max_ground_weight points an exponential average (follows a changed surface).
    const float w = 1.0f / static_cast<float>(std::min<std::uint32_t>(n, params_.max_ground_weight));
    ground_[i] += (z - ground_[i]) * w;
    if (params_.stale_ground_margin_m > 0.0 && z > upper_bound_[i] + static_cast<float>(params_.stale_ground_margin_m))
      upper_bound_[i] = kInfF;  // ground above a ray that passed over it: the bound is outdated (drift, a change)
  }
  else
  {
    min_z_[i] = std::min(min_z_[i], z);
    max_z_[i] = std::max(max_z_[i], z);
    if (params_.box_epoch_s > 0.0 && box_epoch_[i] != epoch_now_)
    {
      obstacle_hull_[i] = hull_now_[i];  // the last epoch with returns; older ones are forgotten
      hull_now_[i] = ObstacleHull();
      box_epoch_[i] = epoch_now_;
    }
    hull_now_[i].add(fx, fy);
    obstacle_hull_[i].add(fx, fy);
    contradictions_[i] = 0;  // seen again: whatever contradicted it before is outdated
    hit_seq_[i] = update_seq_;
  }
  last_seen_[i] = stamp;
}

inline bool TerrainMap::throughSpan(float lo, float bottom, float end_z) const
{
  // Above the lowest return, and not ending lower than it: a ray ending below the returns went into a pit
  // or hole past its walls (the floor is no contradiction of them).
  const float margin = static_cast<float>(params_.clear_margin_m);
  return lo > bottom + margin && end_z >= bottom - margin;
}

inline bool TerrainMap::underStanding(float lo, float bottom, float end_z) const
{
  // At or below the lowest return, which lies at most clear_stand_m above the ground the ray ended on: the
  // ray skimmed the ground where something stood (a walker seen from 9 m has its lowest return 0.2 m up, the
  // ring below it lands in front of it). Higher returns are an overhang the ray passed under (a bar).
  const float margin = static_cast<float>(params_.clear_margin_m);
  return lo <= bottom + margin && bottom >= end_z - margin &&
         bottom <= end_z + static_cast<float>(params_.clear_stand_m);
}

inline void TerrainMap::contradict(std::size_t i, float lo, float hi, float end_z, double stamp, UpdateStats& stats)
{
  // Only cells with obstacle returns, none of them from this update, counted once per update.
  if (count_[i] == ground_count_[i] || hit_seq_[i] == update_seq_ || miss_seq_[i] == update_seq_)
    return;
  const float margin = static_cast<float>(params_.clear_margin_m);
  const float bottom = min_z_[i], top = max_z_[i];
  // The ray passed below the top of the returns (above it: over a pit's floor, a low obstacle's top), and
  // through their span or under an obstacle that stood on the ground the ray ended on.
  if (!(hi < top - margin) || !(throughSpan(lo, bottom, end_z) || underStanding(lo, bottom, end_z)))
    return;
  miss_seq_[i] = update_seq_;
  if (++contradictions_[i] < params_.clear_after_scans)
    return;
  count_[i] = ground_count_[i];
  if (ground_seq_[i] != update_seq_)
  {
    // Ground returns from before this update were measured while the body stood here: the segmenter takes its
    // lowest few centimetres (a walker's feet) for ground, and they stay a step above the ground around. Forgotten;
    // this update's (the stale-ground rule restarted or confirmed the mean) are the ground seen through it.
    count_[i] = 0;
    ground_count_[i] = 0;
    ground_[i] = 0.0f;
  }
  min_z_[i] = kInfF;
  max_z_[i] = -kInfF;
  obstacle_hull_[i] = hull_now_[i] = ObstacleHull();
  contradictions_[i] = 0;
  cleared_at_[i] = stamp;
  cleared_rise_[i] = top - end_z;
  ++stats.cells_cleared;
}

std::size_t TerrainMap::clearedNear(double x, double y, double radius_m, double since, double apart_m,
                                    double min_rise_m) const
{
  int row = 0, col = 0;
  if (!std::isfinite(radius_m) || radius_m < 0.0 || !cellOf(x, y, row, col))
    return 0;
  const int reach = static_cast<int>(std::ceil(radius_m * inv_res_));
  const double res = params_.resolution_m;
  std::size_t n = 0;
  for (int r = std::max(0, row - reach); r <= std::min(n_ - 1, row + reach); ++r)
    for (int c = std::max(0, col - reach); c <= std::min(n_ - 1, col + reach); ++c)
    {
      const double dx = (origin_col_ + c + 0.5) * res - x, dy = (origin_row_ + r + 0.5) * res - y;
      n += dx * dx + dy * dy <= radius_m * radius_m && movedFrom(r, c, since, apart_m, min_rise_m);
    }
  return n;
}

bool TerrainMap::movedFrom(int row, int col, double since, double apart_m, double min_rise_m) const
{
  const std::size_t i = storageIndex(row, col);
  return cleared_at_[i] >= since && cleared_rise_[i] >= min_rise_m && !obstacleWithin(row, col, apart_m);
}

bool TerrainMap::obstacleWithin(int row, int col, double radius_m) const
{
  // A cleared cell next to obstacle returns is a static body that odometry drift moved by a cell, not one
  // that left: a wall in odom creeps by centimetres a second and its face cells are cleared behind it.
  if (!(radius_m > 0.0))
    return false;  // 0: every cleared cell counts
  const int reach = static_cast<int>(std::floor(radius_m * inv_res_ + 1e-9));
  for (int r = std::max(0, row - reach); r <= std::min(n_ - 1, row + reach); ++r)
    for (int c = std::max(0, col - reach); c <= std::min(n_ - 1, col + reach); ++c)
    {
      const std::size_t i = storageIndex(r, c);
      if (count_[i] != ground_count_[i] && std::hypot(r - row, c - col) <= reach + 1e-9)
        return true;
    }
  return false;
}

inline void TerrainMap::forgetStaleGround(std::size_t i, float ray_low)
{
  // The ray passed below the ground this cell remembers: no ground is there now (the heights were seen from a
  // pose that odometry has since moved, or the surface changed). Its ground returns are forgotten; new returns
  // fill it again. (Cells touched in this update, last_seen == stamp, are not judged by their own rays.)
  const float margin = static_cast<float>(params_.stale_ground_margin_m);
  if (!(margin > 0.0f) || !(ray_low < ground_[i] - margin))
    return;
  count_[i] -= ground_count_[i];
  ground_count_[i] = 0;
  ground_[i] = 0.0f;
}

void TerrainMap::walkRay(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double t_begin, double t_end,
                         double stamp, const RowBand& band, UpdateStats& stats, bool clears)
{
  const Eigen::Vector2d o = from.head<2>();
  const Eigen::Vector2d delta = to.head<2>() - o;
  const double length = delta.norm();
  if (!(length > 1e-9))
    return;
  const double inv_length = 1.0 / length;
  const Eigen::Vector2d d = delta * inv_length;  // horizontal unit direction; t is horizontal distance, metres
  const double dzdt = (to.z() - from.z()) * inv_length;
  // Reciprocals of the direction (+inf along an axis it does not move on): three divisions per ray.
  const double inf = std::numeric_limits<double>::infinity();
  const double inv_d[2] = { std::abs(d.x()) < 1e-12 ? inf : 1.0 / d.x(), std::abs(d.y()) < 1e-12 ? inf : 1.0 / d.y() };
  // Clip [t_begin, t_end] to the window's columns and the band's rows (slab test per axis).
  const double res = params_.resolution_m;
  for (int a = 0; a < 2; ++a)
  {
    const double window_lo = a == 0 ? originX() : originY(), window_hi = window_lo + n_ * res;
    const double lo = a == 0 ? window_lo : window_lo + band.begin * res;
    const double hi = a == 0 ? window_hi : window_lo + band.end * res;
    if (std::isinf(inv_d[a]))
    {
      if (o[a] < lo || o[a] >= hi)
        return;
      continue;
    }
    double t0 = (lo - o[a]) * inv_d[a], t1 = (hi - o[a]) * inv_d[a];
    if (t0 > t1)
      std::swap(t0, t1);
    t_begin = std::max(t_begin, t0);
    t_end = std::min(t_end, t1 - 1e-9);
  }
  if (!(t_begin < t_end))
    return;

  // 2-D DDA (Amanatides and Woo): visit each cell the horizontal segment crosses, in order.
  const Eigen::Vector2d p = o + d * t_begin;
  const long long col = floorIndex(p.x() * inv_res_), row = floorIndex(p.y() * inv_res_);
  const int step_c = d.x() > 0.0 ? 1 : -1, step_r = d.y() > 0.0 ? 1 : -1;
  double t_next_c = std::isinf(inv_d[0]) ? inf : ((col + (step_c > 0 ? 1 : 0)) * res - o.x()) * inv_d[0];
  double t_next_r = std::isinf(inv_d[1]) ? inf : ((row + (step_r > 0 ? 1 : 0)) * res - o.y()) * inv_d[1];
  const double dt_c = res * std::abs(inv_d[0]), dt_r = res * std::abs(inv_d[1]);
  const float margin = static_cast<float>(params_.ray_margin_m);
  // Window and storage indices, stepped along with the cell (no modulo per cell).
  long long wc = col - origin_col_, wr = row - origin_row_;
  // Storage column / row of the window cell (wc, wr may be one off the window by rounding at its edge).
  const auto storage = [this](long long window, int offset) {
    const long long k = window + offset;
    return static_cast<int>(k < 0 ? k + n_ : (k >= n_ ? k - n_ : k));
  };
  int sc = storage(wc, storage_col0_), sr = storage(wr, storage_row0_);
  double t = t_begin;
  std::size_t visited = 0;
  for (;;)
  {
    if (wc < 0 || wc >= n_)
      break;  // rounding at the window edge
    const double t_out = std::min({ t_next_c, t_next_r, t_end });
    if (wr >= band.begin && wr < band.end)  // else rounding at the band's edge: another band's cell
    {
      // Highest point of the ray over this cell: the ground under that part of the ray lies lower.
      const float bound = static_cast<float>(from.z() + dzdt * (dzdt >= 0.0 ? t_out : t)) + margin;
      const std::size_t i = static_cast<std::size_t>(sr) * n_ + sc;
      // Lowest point of the ray over this cell.
      const float low = static_cast<float>(from.z() + dzdt * (dzdt >= 0.0 ? t : t_out));
      if (clears && count_[i] != ground_count_[i])
        contradict(i, low, bound - margin, static_cast<float>(to.z()), stamp, stats);
      if (ground_count_[i] > 0 && last_seen_[i] != stamp)
        forgetStaleGround(i, low);
      float& ub = upper_bound_[i];
      if (params_.stale_ground_margin_m > 0.0 && ub_seq_[i] != update_seq_)
      {
        // The first ray of an update over the cell replaces the bound the earlier updates left: those rays
        // were cast from poses odometry has moved since (the lowest of them all sank under a drifting hill).
        ub_seq_[i] = update_seq_;
        ub = bound;
        last_seen_[i] = stamp;
      }
      else if (bound <= ub + margin)
      {
        ub = std::min(ub, bound);
        last_seen_[i] = stamp;  // the ray confirms the bound: the cell is in view
      }
      ++visited;
    }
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

namespace
{
// A monotone stand-in for the azimuth of (dx, dy) in [0, 4) ("diamond angle"): no atan2 per ray. Its
// bins are 0.7 to 1.4 times as wide as bins of the true angle.
inline double diamondAngle(double dx, double dy)
{
  const double s = std::abs(dx) + std::abs(dy);
  if (!(s > 0.0))
    return 0.0;
  const double t = dy / s;  // in [-1, 1]
  return dx >= 0.0 ? (dy >= 0.0 ? t : 4.0 + t) : 2.0 - t;
}
}  // namespace

Eigen::Vector3d TerrainMap::noReturnEnd(const PointsView& directions, std::size_t k,
                                        const Eigen::Vector3d& sensor_origin) const
{
  const Eigen::Vector3d dir = directions.at(k).cast<double>();
  const double norm = dir.norm();
  if (!(norm > 1e-9) || !(dir.z() < 0.0))
    return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  // level or rising: bounds nothing
  return sensor_origin + dir * (params_.max_ray_length_m / norm);
}

void TerrainMap::planRays(const PointsView& ground, const PointsView& obstacle, const Eigen::Vector3d& sensor_origin)
{
  const int bands = bandCount(n_, params_.num_threads, 1);  // update()'s, as band_of_row_ numbers them
  const std::size_t total = ground.count + obstacle.count;
  const int groups = static_cast<int>(bin_owner_.size());
  // Contiguous chunks of the points, one per thread: joined in chunk order, the returns of a band and
  // the rays of a bin are in point order for any number of threads.
  point_chunks_ = forRowBands(static_cast<int>(total), params_.num_threads, 1, [&](int begin, int end, int chunk) {
    locatePoints(ground, obstacle, sensor_origin, static_cast<std::size_t>(begin), static_cast<std::size_t>(end), bands,
                 chunks_[static_cast<std::size_t>(chunk)]);
  });
  // Bin b's rays go to rays_[bin_begin_[b], bin_begin_[b + 1]), in point order (chunks in order).
  bin_begin_.assign(static_cast<std::size_t>(groups) + 1, 0);
  for (int c = 0; c < point_chunks_; ++c)
    for (int b = 0; b < groups; ++b)
      bin_begin_[static_cast<std::size_t>(b) + 1] +=
          chunks_[static_cast<std::size_t>(c)].bin_count[static_cast<std::size_t>(b)];
  for (int b = 0; b < groups; ++b)
    bin_begin_[static_cast<std::size_t>(b) + 1] += bin_begin_[static_cast<std::size_t>(b)];
  rays_.resize(static_cast<std::size_t>(bin_begin_.back()));
  bin_cursor_.assign(bin_begin_.begin(), bin_begin_.end() - 1);
  // Each thread moves and trims the rays of the bins it owns (bin_owner_).
  std::array<std::size_t, kMaxThreads> live{};
  forRowBands(sort_threads_, sort_threads_, 1, [&](int thread, int, int) {  // one call per thread
    live[static_cast<std::size_t>(thread)] = sortRays(thread, sensor_origin);
  });
  live_rays_ = 0;
  for (std::size_t n : live)
    live_rays_ += n;
}

void TerrainMap::locatePoints(const PointsView& ground, const PointsView& obstacle,
                              const Eigen::Vector3d& sensor_origin, std::size_t begin, std::size_t end, int bands,
                              PointChunk& chunk)
{
  // Buffers sized for the worst case and written in place (push_back of a struct built on the stack
  // stalled on store forwarding, and every member read was reloaded after each store).
  const std::size_t points = end - begin;
  const std::size_t decimation = static_cast<std::size_t>(params_.ray_decimation);
  const int bins = params_.ray_azimuth_bins;
  for (int b = 0; b < bands; ++b)
    if (chunk.band[static_cast<std::size_t>(b)].size() < points)
      chunk.band[static_cast<std::size_t>(b)].resize(points);
  if (chunk.rays.size() < points / decimation + 1)
    chunk.rays.resize(points / decimation + 1);
  chunk.bin_count.assign(static_cast<std::size_t>(std::max(1, bins)), 0);
  std::array<std::size_t, kMaxThreads> count{}, ground_count{};
  std::size_t outside = 0, rays = 0;
  const double z_max = sensor_origin.z() + params_.max_point_above_sensor_m;
  const double walk_height = params_.ray_walk_height_m, end_skip = params_.ray_end_skip_m;
  const int* band_of_row = band_of_row_.data();
  for (std::size_t i = begin; i < end; ++i)
  {
    const bool is_ground = i < ground.count;
    const Eigen::Vector3f pf = is_ground ? ground.at(i) : obstacle.at(i - ground.count);
    int row = 0, col = 0;
    if (!(pf.allFinite() && pf.z() <= z_max && cellOf(pf.x(), pf.y(), row, col)))
    {
      ++outside;
      continue;
    }
    const std::size_t b = static_cast<std::size_t>(band_of_row[row]);
    BandPoint& point = chunk.band[b][count[b]++];
    point.storage = static_cast<std::uint32_t>(storageIndex(row, col));
    point.z = pf.z();
    point.fx = subCell(pf.x() * inv_res_ - static_cast<double>(origin_col_ + col));
    point.fy = subCell(pf.y() * inv_res_ - static_cast<double>(origin_row_ + row));
    if (is_ground)
      ground_count[b] = count[b];
    const double drop = sensor_origin.z() - pf.z();
    // A ray rising to its return bounds nothing below the sensor's height: skip it.
    if (i % decimation != 0 || !(drop > 0.0))
      continue;
    const double dx = pf.x() - sensor_origin.x(), dy = pf.y() - sensor_origin.y();
    const double length = std::sqrt(dx * dx + dy * dy);
    // Walk only where the ray is at most ray_walk_height_m above its return, and stop ray_end_skip_m short.
    const float t_begin = static_cast<float>(std::max(0.0, length * (1.0 - walk_height / drop)));
    const float t_end = static_cast<float>(length - end_skip);
    if (!(t_begin < t_end))
      continue;
    RaySegment& ray = chunk.rays[rays++];
    ray.end = pf;
    ray.dir_y = static_cast<float>(dy / length);
    ray.t_begin = t_begin;
    ray.t_end = t_end;
    ray.ground_end = is_ground;
    ray.bin = bins > 0 ? std::min(bins - 1, static_cast<int>(diamondAngle(dx, dy) * 0.25 * bins)) : 0;
    ++chunk.bin_count[static_cast<std::size_t>(ray.bin)];
  }
  chunk.count = count;
  chunk.ground = ground_count;
  chunk.outside = outside;
  chunk.ray_count = rays;
}

std::size_t TerrainMap::sortRays(int thread, const Eigen::Vector3d& sensor_origin)
{
  for (int c = 0; c < point_chunks_; ++c)
    for (std::size_t k = 0; k < chunks_[static_cast<std::size_t>(c)].ray_count; ++k)
      if (const RaySegment& ray = chunks_[static_cast<std::size_t>(c)].rays[k];
          bin_owner_[static_cast<std::size_t>(ray.bin)] == thread)
        rays_[static_cast<std::size_t>(bin_cursor_[static_cast<std::size_t>(ray.bin)]++)] = ray;
  const int groups = static_cast<int>(bin_owner_.size());
  std::size_t live = 0;
  for (int r = thread; r < bin_ranges_; r += sort_threads_)
    for (int b = bandBegin(groups, bin_ranges_, r); b < bandBegin(groups, bin_ranges_, r + 1); ++b)
      live += trimBin(b, sensor_origin);
  return live;
}

std::size_t TerrainMap::trimBin(int b, const Eigen::Vector3d& sensor_origin)
{
  const auto first = rays_.begin() + bin_begin_[static_cast<std::size_t>(b)];
  const auto last = rays_.begin() + bin_begin_[static_cast<std::size_t>(b) + 1];
  if (params_.ray_azimuth_bins > 0)
  {
    // Rays of one azimuth bin, nearest return first: over the stretch between two returns the lowest ray
    // is the one that returned next (on a height field a steeper ray returns no farther), so each ray is
    // walked only from where the previous one ended.
    std::sort(first, last, [](const RaySegment& u, const RaySegment& v) { return u.t_end < v.t_end; });
    float walked = 0.0f;  // how far the bin's nearer rays reached, metres (horizontal)
    for (auto ray = first; ray != last; ++ray)
    {
      // Where a ray starts beyond `walked` (the shadow behind an obstacle, where it flew higher than
      // ray_walk_height_m above its return), this ray leaves the hole unwalked as it does walked whole.
      ray->t_begin = std::max(ray->t_begin, walked);
      walked = std::max(walked, ray->t_end);
    }
  }
  // The window rows each ray's part spans (a cell of slack for rounding): a band skips the rays outside it.
  std::size_t live = 0;
  for (auto ray = first; ray != last; ++ray)
  {
    if (ray->ground_end && endsAtAnObstaclesFoot(*ray))
      ray->ground_end = false;
    if (!(ray->t_begin < ray->t_end))
    {
      ray->row_lo = n_;  // nothing left: in no band
      ray->row_hi = -1;
      continue;
    }
    const auto rowAt = [&](double t) {
      return floorIndex((sensor_origin.y() + ray->dir_y * t) * inv_res_) - origin_row_;
    };
    const long long lo = rowAt(ray->t_begin), hi = rowAt(ray->t_end);
    ray->row_lo = static_cast<int>(std::clamp<long long>(std::min(lo, hi) - 1, 0, n_ - 1));
    ray->row_hi = static_cast<int>(std::clamp<long long>(std::max(lo, hi) + 1, 0, n_ - 1));
    ++live;
  }
  return live;
}

bool TerrainMap::endsAtAnObstaclesFoot(const RaySegment& ray) const
{
  // The segmenter labels the lowest returns of a wall's face ground: a ray ending there passed through the
  // cells in front of the face, which hold the face's own returns (the world's face slopes across a cell),
  // and would clear a static wall. Its end cell's earlier obstacle returns rising above it tell. Read before
  // the bands write (planRays), so no other thread is changing the cell.
  int row = 0, col = 0;
  if (!cellOf(ray.end.x(), ray.end.y(), row, col))
    return false;
  const std::size_t i = storageIndex(row, col);
  return count_[i] != ground_count_[i] && max_z_[i] > ray.end.z() + static_cast<float>(params_.clear_margin_m);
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
  if (ground.count + obstacle.count > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::invalid_argument("TerrainMap::update: more than 2^31 - 1 points in one cloud");
  ++update_seq_;
  if (update_seq_ == ~0u)
    update_seq_ = 0;  // ~0u marks "never" in hit_seq_ / miss_seq_
  if (params_.box_epoch_s > 0.0)
    epoch_now_ = static_cast<std::int64_t>(std::floor(stamp / params_.box_epoch_s));
  planRays(ground, obstacle, sensor_origin);
  // One band of rows per thread: each bins the returns and walks the parts of the rays that fall in its
  // rows, so no cell is written by two threads and the result does not depend on num_threads.
  std::array<UpdateStats, kMaxThreads> band_stats{};
  const int bands = forRowBands(n_, params_.num_threads, 1, [&](int begin, int end, int b) {
    UpdateStats band;  // local, not in band_stats: neighbouring stats share a cache line
    updateBand(sensor_origin, stamp, no_return_directions, RowBand{ begin, end, b }, band);
    band_stats[static_cast<std::size_t>(b)] = band;
  });
  UpdateStats stats;
  for (int c = 0; c < point_chunks_; ++c)
    stats.points_outside += chunks_[static_cast<std::size_t>(c)].outside;
  stats.rays_walked = live_rays_;
  for (std::size_t k = 0; k < no_return_directions.count; ++k)
    stats.rays_walked += noReturnEnd(no_return_directions, k, sensor_origin).allFinite() ? 1 : 0;
  for (int k = 0; k < bands; ++k)
  {
    const UpdateStats& b = band_stats[static_cast<std::size_t>(k)];
    stats.points_binned += b.points_binned;
    stats.cells_visited += b.cells_visited;
    stats.cells_expired += b.cells_expired;
    stats.cells_cleared += b.cells_cleared;
  }
  return stats;
}

void TerrainMap::updateBand(const Eigen::Vector3d& sensor_origin, double stamp, const PointsView& no_return_directions,
                            const RowBand& band, UpdateStats& stats)
{
  const std::size_t b = static_cast<std::size_t>(band.index);
  for (int c = 0; c < point_chunks_; ++c)  // in chunk order: the band's returns in point order
  {
    const PointChunk& points = chunks_[static_cast<std::size_t>(c)];
    const BandPoint* returns = points.band[b].data();
    for (std::size_t j = 0; j < points.count[b]; ++j)
      addReturn(returns[j].storage, returns[j].z, j < points.ground[b], stamp, returns[j].fx, returns[j].fy);
    stats.points_binned += points.count[b];
  }
  for (const RaySegment& ray : rays_)
    if (ray.row_hi >= band.begin && ray.row_lo < band.end)
      walkRay(sensor_origin, ray.end.cast<double>(), ray.t_begin, ray.t_end, stamp, band, stats,
              ray.ground_end && params_.clear_after_scans > 0);
  for (std::size_t k = 0; k < no_return_directions.count; ++k)
  {
    const Eigen::Vector3d end = noReturnEnd(no_return_directions, k, sensor_origin);
    if (end.allFinite())
      walkRay(sensor_origin, end, 0.0, (end - sensor_origin).head<2>().norm(), stamp, band, stats);
  }
  expire(stamp, band, stats);
}

std::size_t TerrainMap::assumeGround(double x, double y, double z, double radius_m, double stamp, double dz_dx,
                                     double dz_dy)
{
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !(radius_m >= 0.0) || !std::isfinite(stamp) ||
      !std::isfinite(dz_dx) || !std::isfinite(dz_dy))
    throw std::invalid_argument(
        "TerrainMap::assumeGround: position, height, gradient, stamp must be finite and radius_m >= 0");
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
      addReturn(i, static_cast<float>(z + dz_dx * dx + dz_dy * dy), true, stamp);
      ++filled;
    }
  return filled;
}

std::optional<Eigen::Vector3d> TerrainMap::groundPlane(double x, double y, double r_in_m, double r_out_m,
                                                       std::size_t min_cells) const
{
  int row = 0, col = 0;
  if (!std::isfinite(x) || !std::isfinite(y) || !(r_out_m > r_in_m) || !cellOf(x, y, row, col))
    return std::nullopt;
  const int reach = static_cast<int>(std::ceil(r_out_m * inv_res_));
  const double res = params_.resolution_m;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (int r = std::max(0, row - reach); r <= std::min(n_ - 1, row + reach); ++r)
    for (int c = std::max(0, col - reach); c <= std::min(n_ - 1, col + reach); ++c)
    {
      const double dx = (origin_col_ + c + 0.5) * res - x, dy = (origin_row_ + r + 0.5) * res - y;
      const double d2 = dx * dx + dy * dy;
      const std::size_t i = storageIndex(r, c);
      if (d2 < r_in_m * r_in_m || d2 > r_out_m * r_out_m || ground_count_[i] == 0)
        continue;
      const Eigen::Vector3d u(1.0, dx, dy);
      A += u * u.transpose();
      b += u * static_cast<double>(ground_[i]);
      ++n;
    }
  if (n < std::max<std::size_t>(min_cells, 3))
    return std::nullopt;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    return std::nullopt;
  const Eigen::Vector3d p = ldlt.solve(b);
  if (!p.allFinite())
    return std::nullopt;
  return p;
}

void TerrainMap::expire(double stamp, const RowBand& band, UpdateStats& stats)
{
  if (params_.max_age_s <= 0.0)
    return;
  const double oldest = stamp - params_.max_age_s;
  const double keep2 = params_.keep_radius_m * params_.keep_radius_m;
  const double res = params_.resolution_m;
  const int sr0 = storageRowOffset(), sc0 = storageColOffset();
  for (int r = band.begin; r < band.end; ++r)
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
