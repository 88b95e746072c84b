#include "terrain_local_planner/scan_registration.h"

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
void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("ScanRegistrationParams: " + what);
}

constexpr double kMaxDtS = 0.5;  // a longer gap between scans (a pause, a dropped scan) moves no faster
constexpr int kSectors = 8;      // azimuth sectors of sectorsAgree
constexpr int kSub = 2;          // fine cells per map cell side: where in its cell a face lies (ObstacleHull)
}  // namespace

ScanRegistration::ScanRegistration(const ScanRegistrationParams& p) : params_(p)
{
  require(std::isfinite(p.search_m) && p.search_m > 0.0, "search_m must be > 0 (metres)");
  require(std::isfinite(p.step_m) && p.step_m > 0.0 && p.step_m <= p.search_m,
          "step_m must be > 0 and <= search_m (metres)");
  require(std::isfinite(p.radius_m) && p.radius_m > 0.0, "radius_m must be > 0 (metres)");
  require(std::isfinite(p.min_height_m) && p.min_height_m >= 0.0, "min_height_m must be >= 0 (metres)");
  require(std::isfinite(p.moved_memory_s) && p.moved_memory_s >= 0.0, "moved_memory_s must be >= 0 (seconds)");
  require(std::isfinite(p.moved_apart_m) && p.moved_apart_m >= 0.0, "moved_apart_m must be >= 0 (metres)");
  require(!std::isnan(p.moved_min_rise_m), "moved_min_rise_m must be a number (metres)");
  require(std::isfinite(p.moved_radius_m) && p.moved_radius_m >= 0.0, "moved_radius_m must be >= 0 (metres)");
  require(p.max_points >= 1, "max_points must be >= 1 (returns)");
  require(p.min_points >= 1, "min_points must be >= 1 (returns)");
  require(std::isfinite(p.min_improvement) && p.min_improvement >= 0.0, "min_improvement must be >= 0 (a fraction)");
  require(p.min_sectors_apart >= 0 && p.min_sectors_apart <= kSectors / 2,
          "min_sectors_apart must be in [0, 4] (azimuth sectors of 45 deg)");
  require(std::isfinite(p.gain) && p.gain > 0.0 && p.gain <= 1.0, "gain must be in (0, 1]");
  require(std::isfinite(p.max_rate_mps) && p.max_rate_mps > 0.0, "max_rate_mps must be > 0 (m/s)");
  points_.reserve(static_cast<std::size_t>(p.max_points));
  sector_.reserve(static_cast<std::size_t>(p.max_points));
}

void ScanRegistration::reset()
{
  offset_.setZero();
  have_stamp_ = false;
  stats_ = RegistrationStats();
}

Eigen::Vector2d ScanRegistration::update(const TerrainMap& map, const PointsView& obstacle,
                                         const Eigen::Vector2d& robot, double stamp)
{
  stats_ = RegistrationStats();
  const double dt = have_stamp_ ? std::min(stamp - last_stamp_, kMaxDtS) : 0.0;
  last_stamp_ = stamp;
  have_stamp_ = true;
  if (!params_.enabled || !(dt > 0.0))
    return Eigen::Vector2d::Zero();
  readOccupancy(map, robot, stamp);
  samplePoints(obstacle, robot);
  stats_.points = points_.size();
  for (const Eigen::Vector2f& q : points_)
    stats_.supported += occupancyAt(q.x(), q.y()) > 0.0 ? 1 : 0;
  if (stats_.supported < static_cast<std::size_t>(params_.min_points))
    return Eigen::Vector2d::Zero();
  stats_.score_zero = score(Eigen::Vector2d::Zero());
  // Coarse to fine: 4 steps wide over the whole search, then halving round the best.
  const double unit = res_ / kSub;  // the fine grid's cell: what score() and search() shift in
  double step = 4.0 * params_.step_m / unit;
  Eigen::Vector2d best = search(Eigen::Vector2d::Zero(), step,
                                static_cast<int>(std::ceil(params_.search_m / unit / step)), stats_.score_best);
  for (step *= 0.5; step >= 0.999 * params_.step_m / unit; step *= 0.5)
    best = search(best, step, 2, stats_.score_best);
  stats_.best = best * unit;
  if (stats_.score_best <= stats_.score_zero * (1.0 + params_.min_improvement) || !sectorsAgree(best))
    return Eigen::Vector2d::Zero();
  const double cap = params_.max_rate_mps * dt;
  Eigen::Vector2d applied = params_.gain * stats_.best;
  for (int k = 0; k < 2; ++k)
    applied[k] = std::clamp(applied[k], -cap, cap);
  offset_ += applied;
  stats_.applied = applied;
  stats_.matched = true;
  return applied;
}

void ScanRegistration::readOccupancy(const TerrainMap& map, const Eigen::Vector2d& robot, double stamp)
{
  res_ = map.resolution();
  const int half = static_cast<int>(std::ceil((params_.radius_m + params_.search_m) / res_)) + 1;
  patch_ = 2 * half + 1;
  const std::size_t cells = static_cast<std::size_t>(patch_) * patch_;
  fine_n_ = patch_ * kSub;
  fine_.assign(static_cast<std::size_t>(fine_n_) * fine_n_, 0.0f);
  ground_.assign(cells, std::numeric_limits<float>::infinity());
  moved_.assign(cells, 0);
  int row0 = 0, col0 = 0;
  if (!map.cellOf(robot.x(), robot.y(), row0, col0))
  {
    patch_x0_ = patch_y0_ = 0.0;
    return;
  }
  row0 -= half;
  col0 -= half;
  patch_x0_ = map.originX() + col0 * res_;
  patch_y0_ = map.originY() + row0 * res_;
  const auto& count = map.countLayer();
  const auto& ground_count = map.groundCountLayer();
  const int r_end = std::min(patch_, map.size() - row0), c_end = std::min(patch_, map.size() - col0);
  for (int r = std::max(0, -row0); r < r_end; ++r)
    for (int c = std::max(0, -col0); c < c_end; ++c)
    {
      const std::size_t i = map.storageIndex(row0 + r, col0 + c);
      if (ground_count[i] > 0)
        ground_[static_cast<std::size_t>(r) * patch_ + c] = map.groundLayer()[i];
    }
  markMoved(map, row0, col0, stamp);
  for (int r = std::max(0, -row0); r < r_end; ++r)
    for (int c = std::max(0, -col0); c < c_end; ++c)
    {
      const std::size_t i = map.storageIndex(row0 + r, col0 + c);
      if (count[i] > ground_count[i] && !moved_[static_cast<std::size_t>(r) * patch_ + c] &&
          map.obstacleMaxZLayer()[i] >= groundAround(r, c) + params_.min_height_m)
        markFine(r, c, map.obstacleHullLayer()[i]);
    }
  blurFine();
}

namespace
{
// Weights of the fine cells along one axis of a cell (index 0 = the fine cell before the cell's first, up to
// kSub + 1 after its last) for returns spanning [lo, hi] (256ths of the cell side): the fine cells the span
// covers, or, for a span thinner than a fine cell (a face seen across), its middle split linearly between the
// two nearest fine cell centres: a face keeps its place to millimetres, not to half a fine cell.
std::array<float, kSub + 2> axisWeights(int lo, int hi)
{
  std::array<float, kSub + 2> w{};
  const double fine_lo = lo * kSub / 256.0, fine_hi = (hi + 1) * kSub / 256.0;  // in fine cells from the cell's edge
  if (fine_hi - fine_lo >= 1.0)
  {
    for (int f = static_cast<int>(fine_lo); f < std::min(kSub, static_cast<int>(std::ceil(fine_hi))); ++f)
      w[static_cast<std::size_t>(f + 1)] = 1.0f;
    return w;
  }
  const double u = 0.5 * (fine_lo + fine_hi) - 0.5;  // from the first fine cell's centre
  const int f = static_cast<int>(std::floor(u));     // -1 .. kSub - 1
  const float t = static_cast<float>(u - f);
  w[static_cast<std::size_t>(f + 1)] = 1.0f - t;
  w[static_cast<std::size_t>(f + 2)] = t;
  return w;
}
}  // namespace

void ScanRegistration::markFine(int r, int c, const ObstacleHull& box)
{
  const auto wx = axisWeights(box.x_lo(), box.x_hi()), wy = axisWeights(box.y_lo(), box.y_hi());
  for (int j = 0; j < kSub + 2; ++j)
    for (int i = 0; i < kSub + 2; ++i)
    {
      const int fr = r * kSub + j - 1, fc = c * kSub + i - 1;
      const float v = wx[static_cast<std::size_t>(i)] * wy[static_cast<std::size_t>(j)];
      if (v > 0.0f && fr >= 0 && fc >= 0 && fr < fine_n_ && fc < fine_n_)
      {
        float& cell = fine_[static_cast<std::size_t>(fr) * fine_n_ + fc];
        cell = std::max(cell, v);
      }
    }
}

void ScanRegistration::blurFine()
{
  // Separable [1 2 1] / 4: a basin a few centimetres wide round each face, what the coarse search step needs.
  blur_.assign(fine_.size(), 0.0f);
  const int n = fine_n_;
  for (int r = 0; r < n; ++r)
    for (int c = 1; c + 1 < n; ++c)
    {
      const float* a = fine_.data() + static_cast<std::size_t>(r) * n + c;
      blur_[static_cast<std::size_t>(r) * n + c] = 0.25f * (a[-1] + 2.0f * a[0] + a[1]);
    }
  for (int r = 1; r + 1 < n; ++r)
    for (int c = 0; c < n; ++c)
    {
      const float* a = blur_.data() + static_cast<std::size_t>(r) * n + c;
      fine_[static_cast<std::size_t>(r) * n + c] = 0.25f * (a[-n] + 2.0f * a[0] + a[n]);
    }
}

void ScanRegistration::markMoved(const TerrainMap& map, int row0, int col0, double stamp)
{
  if (!(params_.moved_memory_s > 0.0))
    return;
  const int reach = static_cast<int>(std::ceil(params_.moved_radius_m / res_));
  const int r_end = std::min(patch_, map.size() - row0), c_end = std::min(patch_, map.size() - col0);
  for (int r = std::max(0, -row0); r < r_end; ++r)
    for (int c = std::max(0, -col0); c < c_end; ++c)
    {
      if (!map.movedFrom(row0 + r, col0 + c, stamp - params_.moved_memory_s, params_.moved_apart_m,
                         params_.moved_min_rise_m))
        continue;
      for (int dr = std::max(0, r - reach); dr <= std::min(patch_ - 1, r + reach); ++dr)
        for (int dc = std::max(0, c - reach); dc <= std::min(patch_ - 1, c + reach); ++dc)
          if ((dr - r) * (dr - r) + (dc - c) * (dc - c) <= reach * reach)
            moved_[static_cast<std::size_t>(dr) * patch_ + dc] = 1;
    }
}

float ScanRegistration::groundAround(int r, int c) const
{
  float low = std::numeric_limits<float>::infinity();
  for (int dr = std::max(0, r - 1); dr <= std::min(patch_ - 1, r + 1); ++dr)
    for (int dc = std::max(0, c - 1); dc <= std::min(patch_ - 1, c + 1); ++dc)
      low = std::min(low, ground_[static_cast<std::size_t>(dr) * patch_ + dc]);
  return low;
}

bool ScanRegistration::matchable(const Eigen::Vector3f& p, const Eigen::Vector2d& robot) const
{
  if (!p.allFinite() || (p.head<2>().cast<double>() - robot).squaredNorm() > params_.radius_m * params_.radius_m)
    return false;
  const int c = static_cast<int>(std::floor((p.x() - patch_x0_) / res_));
  const int r = static_cast<int>(std::floor((p.y() - patch_y0_) / res_));
  if (c < 0 || r < 0 || c >= patch_ || r >= patch_)
    return false;
  // +inf (no ground known round it): not matched
  return !moved_[static_cast<std::size_t>(r) * patch_ + c] && p.z() >= groundAround(r, c) + params_.min_height_m;
}

void ScanRegistration::samplePoints(const PointsView& obstacle, const Eigen::Vector2d& robot)
{
  points_.clear();
  sector_.clear();
  std::size_t usable = 0;
  for (std::size_t i = 0; i < obstacle.count; ++i)
    usable += matchable(obstacle.at(i), robot) ? 1 : 0;
  if (usable == 0)
    return;
  const std::size_t every = (usable + params_.max_points - 1) / static_cast<std::size_t>(params_.max_points);
  std::size_t k = 0;
  for (std::size_t i = 0; i < obstacle.count; ++i)
  {
    const Eigen::Vector3f p = obstacle.at(i);
    if (!matchable(p, robot) || k++ % every != 0)
      continue;
    const double azimuth = std::atan2(p.y() - robot.y(), p.x() - robot.x());  // [-pi, pi]
    sector_.push_back(static_cast<unsigned char>(
        std::min(kSectors - 1, static_cast<int>((azimuth + M_PI) / (2.0 * M_PI) * kSectors))));
    // Patch coordinates with cell centres at integers (what occupancyAt interpolates between).
    points_.emplace_back(static_cast<float>((p.x() - patch_x0_) / res_ * kSub - 0.5),
                         static_cast<float>((p.y() - patch_y0_) / res_ * kSub - 0.5));
  }
}

double ScanRegistration::occupancyAt(double col, double row) const
{
  const double fc = std::floor(col), fr = std::floor(row);
  const int c = static_cast<int>(fc), r = static_cast<int>(fr);
  if (c < 0 || r < 0 || c + 1 >= fine_n_ || r + 1 >= fine_n_)
    return 0.0;
  const double u = col - fc, v = row - fr;
  const int n = fine_n_;
  const float* a = fine_.data() + static_cast<std::size_t>(r) * n + c;
  return (1 - v) * ((1 - u) * a[0] + u * a[1]) + v * ((1 - u) * a[n] + u * a[n + 1]);
}

double ScanRegistration::score(const Eigen::Vector2d& shift_cells, double* sectors) const
{
  double s = 0.0;
  for (std::size_t i = 0; i < points_.size(); ++i)
  {
    const double v = occupancyAt(points_[i].x() + shift_cells.x(), points_[i].y() + shift_cells.y());
    s += v;
    if (sectors != nullptr)
      sectors[sector_[i]] += v;
  }
  return s;
}

bool ScanRegistration::sectorsAgree(const Eigen::Vector2d& best_cells)
{
  double zero[kSectors] = {}, best[kSectors] = {};
  std::size_t support[kSectors] = {};
  bool improved[kSectors] = {};
  score(Eigen::Vector2d::Zero(), zero);
  score(best_cells, best);
  for (std::size_t i = 0; i < points_.size(); ++i)
    support[sector_[i]] += occupancyAt(points_[i].x(), points_[i].y()) > 0.0 ? 1 : 0;
  const std::size_t min_support = static_cast<std::size_t>(std::max(1, params_.min_points / 4));
  for (int k = 0; k < kSectors; ++k)
  {
    if (support[k] < min_support)
      continue;
    if (best[k] > zero[k] * (1.0 + 0.5 * params_.min_improvement))
    {
      ++stats_.sectors_better;
      for (int j = 0; j < k; ++j)  // the widest circular distance between two improving sectors
        if (improved[j])
          stats_.sectors_apart = std::max(stats_.sectors_apart, std::min(k - j, kSectors - (k - j)));
      improved[k] = true;
    }
    stats_.sectors_worse += best[k] < zero[k] * (1.0 - params_.min_improvement) ? 1 : 0;
  }
  return stats_.sectors_better > 0 && stats_.sectors_apart >= params_.min_sectors_apart && stats_.sectors_worse == 0;
}

Eigen::Vector2d ScanRegistration::search(const Eigen::Vector2d& centre, double step, int steps,
                                         double& best_score) const
{
  Eigen::Vector2d best = centre;
  best_score = score(centre);
  for (int i = -steps; i <= steps; ++i)
    for (int j = -steps; j <= steps; ++j)
    {
      const Eigen::Vector2d shift = centre + step * Eigen::Vector2d(i, j);
      const double s = score(shift);
      // A tie (within rounding) goes to the smaller shift: a wall is free along itself.
      if (s > best_score + 1e-6 || (s > best_score - 1e-6 && shift.squaredNorm() < best.squaredNorm()))
      {
        best = shift;
        best_score = s;
      }
    }
  return best;
}

}  // namespace terrain_local_planner
