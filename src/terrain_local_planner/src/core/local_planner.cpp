#include "terrain_local_planner/local_planner.h"

#include "chamfer_distance.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace terrain_local_planner
{
namespace
{
constexpr float kInfF = std::numeric_limits<float>::infinity();

void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("LocalPlannerParams: " + what);
}

Eigen::Vector2d cellCentre(const TraversabilityGrid& g, int row, int col)
{
  return { g.origin_x + (col + 0.5) * g.resolution_m, g.origin_y + (row + 0.5) * g.resolution_m };
}

// The A* result as a plan: its cells' centres (odom), cost, expansions and goal count.
void takePath(const TraversabilityGrid& grid, const dem_global_planner::AStarResult& r, std::size_t goals,
              LocalPlan& out)
{
  out.cost = r.total_cost;
  out.expansions = r.expansions;
  out.goals = goals;
  out.path.reserve(r.path.size());
  for (const auto& c : r.path)
    out.path.push_back(cellCentre(grid, c.row, c.col));
}

// A cell the inflation grows: an observed hazard, or an unobserved cell the prior says is untraversable (the world's
// or the DEM's edge, a lethal DEM cell): a path beside it otherwise runs with half the vehicle over it (narrow 866
// drove along the simulated world's edge, observed free up to it, and fell off).
bool isGrownHazard(const TraversabilityGrid& grid, std::size_t i)
{
  return isObservedHazard(grid.cls[i]) || (grid.cls[i] == CellClass::kUnknownFar && std::isinf(grid.cost[i]));
}

// An observed hazard as inflate and centreInPassage measure it: a face cell's obstacle returns (the polygon of
// their hull's support points), any other hazard cell's centre; metres, in the frame of the cell's lower-left
// corner given to shapeOf.
struct HazardShape
{
  std::array<Eigen::Vector2d, 8> v;  // counter-clockwise, repeats allowed (all equal: a point)
  double x_lo, x_hi, y_lo, y_hi;     // their bounding box: its distance never exceeds the polygon's
  bool point = false;

  double boxDistance2(const Eigen::Vector2d& p) const
  {
    const double dx = std::max({ x_lo - p.x(), 0.0, p.x() - x_hi }), dy = std::max({ y_lo - p.y(), 0.0, p.y() - y_hi });
    return dx * dx + dy * dy;
  }
  double distance2(const Eigen::Vector2d& p) const
  {
    if (point)
      return (p - v[0]).squaredNorm();
    double best = std::numeric_limits<double>::infinity(), area = 0.0;
    bool inside = true;
    for (std::size_t k = 0; k < v.size(); ++k)
    {
      const Eigen::Vector2d &a = v[k], &b = v[(k + 1) % v.size()];
      const Eigen::Vector2d e = b - a, q = p - a;
      const double len2 = e.squaredNorm();
      const double t = len2 > 0.0 ? std::clamp(q.dot(e) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (q - t * e).squaredNorm());
      inside = inside && e.x() * q.y() - e.y() * q.x() >= 0.0;
      area += a.x() * b.y() - a.y() * b.x();
    }
    return inside && area > 1e-12 ? 0.0 : best;  // a sliver of no area (a line of returns): its edges' distance
  }
  double distance(const Eigen::Vector2d& p) const { return std::sqrt(distance2(p)); }
  // Whether p lies within sqrt(limit2): the box first (most ring cells are decided by it).
  bool within2(const Eigen::Vector2d& p, double limit2) const
  {
    return boxDistance2(p) <= limit2 && distance2(p) <= limit2;
  }
};

// Hazard cell i's shape, its lower-left corner at (x0, y0).
HazardShape shapeOf(const TraversabilityGrid& g, std::size_t i, double x0, double y0)
{
  const double res = g.resolution_m, k = res / 256.0;
  HazardShape h;
  if (g.obstacle_hull.size() == g.cls.size() && !g.obstacle_hull[i].empty())
  {
    const ObstacleHull& o = g.obstacle_hull[i];  // 256ths of the cell: each return's bin, its middle here
    for (std::size_t j = 0; j < h.v.size(); ++j)
      h.v[j] = Eigen::Vector2d(x0 + (o.x[j] + 0.5) * k, y0 + (o.y[j] + 0.5) * k);
    h.x_lo = x0 + (o.x_lo() + 0.5) * k, h.x_hi = x0 + (o.x_hi() + 0.5) * k;
    h.y_lo = y0 + (o.y_lo() + 0.5) * k, h.y_hi = y0 + (o.y_hi() + 0.5) * k;
    return h;
  }
  h.v.fill(Eigen::Vector2d(x0 + 0.5 * res, y0 + 0.5 * res));
  h.x_lo = h.x_hi = h.v[0].x(), h.y_lo = h.y_hi = h.v[0].y();
  h.point = true;
  return h;
}

// The hazards within `reach` cells of odom point p, into `out` (cleared first).
void hazardsNear(const TraversabilityGrid& g, const Eigen::Vector2d& p, int reach, std::vector<HazardShape>& out)
{
  out.clear();
  const double res = g.resolution_m;
  const int r0 = static_cast<int>(std::floor((p.y() - g.origin_y) / res));
  const int c0 = static_cast<int>(std::floor((p.x() - g.origin_x) / res));
  for (int r = std::max(0, r0 - reach); r <= std::min(g.size - 1, r0 + reach); ++r)
    for (int c = std::max(0, c0 - reach); c <= std::min(g.size - 1, c0 + reach); ++c)
      if (isObservedHazard(g.cls[g.index(r, c)]))
        out.push_back(shapeOf(g, g.index(r, c), g.origin_x + c * res, g.origin_y + r * res));
}

double clearanceAmong(const std::vector<HazardShape>& hazards, const Eigen::Vector2d& p)
{
  double best2 = std::numeric_limits<double>::infinity();
  for (const HazardShape& h : hazards)
    if (h.boxDistance2(p) < best2)
      best2 = std::min(best2, h.distance2(p));
  return std::sqrt(best2);
}

// d = each cell's distance (cells, chamfer) from the cells the polyline crosses (half-cell steps; segments
// whose box lies outside the grid skipped); false (d all +inf) when it crosses none.
bool pathDistance(const TraversabilityGrid& grid, const std::vector<Eigen::Vector2d>& path, std::vector<float>& d)
{
  const int n = grid.size;
  const double res = grid.resolution_m;
  d.assign(static_cast<std::size_t>(n) * n, kInfF);
  const Eigen::Vector2d lo(grid.origin_x, grid.origin_y), hi = lo + Eigen::Vector2d::Constant(n * res);
  bool seeded = false;
  for (std::size_t j = 1; j < path.size(); ++j)
  {
    const Eigen::Vector2d a = path[j - 1], b = path[j];
    if ((a.array() < lo.array() && b.array() < lo.array()).any() ||
        (a.array() > hi.array() && b.array() > hi.array()).any())
      continue;
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (0.5 * res))));
    for (int k = 0; k <= steps; ++k)
    {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
      int row = 0, col = 0;
      if (grid.cellOf(p.x(), p.y(), row, col))
      {
        d[grid.index(row, col)] = 0.0f;
        seeded = true;
      }
    }
  }
  if (seeded)
    chamferDistance(d, n);
  return seeded;
}
}  // namespace

const char* toString(PlannerState s)
{
  switch (s)
  {
    case PlannerState::kOk:
      return "OK";
    case PlannerState::kNoPath:
      return "NO_PATH";
    case PlannerState::kBackingOut:
      return "BACKING_OUT";
    case PlannerState::kBlocked:
      return "BLOCKED";
  }
  return "UNKNOWN";
}

LocalPlanner::LocalPlanner(const LocalPlannerParams& p) : params_(p)
{
  require(p.inflation_radius_m >= 0.0, "inflation_radius_m must be >= 0 (metres)");
  require(p.clearance_radius_m >= 0.0, "clearance_radius_m must be >= 0 (metres)");
  require(p.clearance_cost >= 0.0 && std::isfinite(p.clearance_cost), "clearance_cost must be finite and >= 0");
  require(p.footprint_front_m >= 0.0, "footprint_front_m must be >= 0 (metres)");
  require(p.cost_weight >= 0.0 && std::isfinite(p.cost_weight), "cost_weight must be finite and >= 0");
  require(p.start_snap_radius_m >= 0.0, "start_snap_radius_m must be >= 0 (metres)");
  require(p.edge_margin_m >= 0.0, "edge_margin_m must be >= 0 (metres)");
  require(p.exit_band_m >= 0.0 && p.exit_spread_m >= 0.0, "exit_band_m and exit_spread_m must be >= 0 (metres)");
  require(p.resume_free_distance_m >= 0.0, "resume_free_distance_m must be >= 0 (metres)");
  require(p.corridor_half_width_m >= 0.0, "corridor_half_width_m must be >= 0 (metres; 0 = off)");
  require(p.off_path_exit_penalty >= 0.0, "off_path_exit_penalty must be >= 0");
  require(p.narrow_inflation_radius_m >= 0.0, "narrow_inflation_radius_m must be >= 0 (metres; 0 = off)");
  require(p.narrow_centre_shift_m >= 0.0 && p.narrow_centre_shift_m <= 0.5,
          "narrow_centre_shift_m must be in [0, 0.5] (metres; 0 = off)");
  require(p.narrow_speed_mps > 0.0, "narrow_speed_mps must be > 0 (m/s)");
  require(p.narrow_measure_distance_m >= 0.0, "narrow_measure_distance_m must be >= 0 (metres; 0 = off)");
  require(p.narrow_closure_radius_m >= 0.0, "narrow_closure_radius_m must be >= 0 (metres; 0 = off)");
  require(p.keep_side_cost >= 0.0 && std::isfinite(p.keep_side_cost), "keep_side_cost must be finite and >= 0");
  require(p.keep_side_width_m > 0.0, "keep_side_width_m must be > 0 (metres)");
  require(p.max_speed_mps > 0.0 && p.decel_mps2 > 0.0, "max_speed_mps and decel_mps2 must be > 0");
  require(p.stop_margin_m >= 0.0, "stop_margin_m must be >= 0 (metres)");
  require(p.slope_speed_factor >= 0.0 && p.slope_speed_factor <= 1.0, "slope_speed_factor must be in [0, 1]");
  require(p.max_tip_deg > 0.0, "max_tip_deg must be > 0 (degrees)");
  require(p.hazard_slow_radius_m >= 0.0, "hazard_slow_radius_m must be >= 0 (metres; 0 = off)");
  require(p.hazard_slow_speed_mps > 0.0, "hazard_slow_speed_mps must be > 0 (m/s)");
  require(p.hazard_slow_lookahead_m >= 0.0, "hazard_slow_lookahead_m must be >= 0 (metres)");
  require(p.stop_before_backout_s >= 0.0 && p.blocked_after_s >= 0.0, "the no-path times must be >= 0 (seconds)");
  require(p.backout_distance_m >= 0.0 && p.backout_speed_mps >= 0.0,
          "backout_distance_m and backout_speed_mps must be >= 0");
  require(p.backout_tolerance_m > 0.0, "backout_tolerance_m must be > 0 (metres)");
  require(p.track_spacing_m > 0.0 && p.track_length_m >= 0.0, "track_spacing_m must be > 0 and track_length_m >= 0");
  require(p.approach_standoff_m >= 0.0 && p.approach_min_advance_m >= 0.0,
          "approach_standoff_m and approach_min_advance_m must be >= 0 (metres; standoff 0 = off)");
  require(p.approach_speed_mps > 0.0, "approach_speed_mps must be > 0 (m/s)");
  require(p.approach_shadow_m >= 0.0, "approach_shadow_m must be >= 0 (metres)");
  require(p.max_standing_slope_deg >= 0.0, "max_standing_slope_deg must be >= 0 (degrees; 0 = off)");
}

double LocalPlanner::stoppingDistance(double speed_mps) const
{
  return speed_mps * speed_mps / (2.0 * params_.decel_mps2);
}

void LocalPlanner::reset()
{
  previous_.clear();
  state_ = PlannerState::kNoPath;
  episode_ = false;
  backout_points_ = 0;
  track_.clear();
  refused_.clear();
}

void LocalPlanner::newRoute()
{
  previous_.clear();
  state_ = PlannerState::kNoPath;
  episode_ = false;
  backout_points_ = 0;
}

void LocalPlanner::inflate(const TraversabilityGrid& grid, double hard, bool clearance)
{
  const int n = grid.size;
  const double res = grid.resolution_m;
  const double soft = std::max(hard, params_.clearance_radius_m);
  const double half_diagonal = res * std::sqrt(0.5);
  const int reach = static_cast<int>(std::floor(std::max(soft, hard + half_diagonal) / res));
  if (disc_.empty() || disc_res_ != res || disc_hard_ != hard)
  {
    disc_.clear();
    ring_.clear();
    soft_disc_.clear();
    for (int dr = -reach; dr <= reach; ++dr)
      for (int dc = -reach; dc <= reach; ++dc)
      {
        const double d = std::hypot(dr, dc) * res;
        if (dr == 0 && dc == 0)
          continue;
        if (d <= hard - half_diagonal)
          disc_.emplace_back(dr, dc);
        else if (d <= hard + half_diagonal)  // not lethal: the clearance cost of the inflation's edge or beyond
          ring_.push_back({ dr, dc, static_cast<float>(d),
                            soft > hard ? static_cast<float>(params_.clearance_cost *
                                                             std::max(0.0, soft - std::max(d, hard)) / (soft - hard))
                                        : 0.0f });
        else if (d <= soft && soft > hard)  // clearance cost falls linearly from clearance_cost to 0 at soft
          soft_disc_.push_back({ dr, dc, static_cast<float>(params_.clearance_cost * (soft - d) / (soft - hard)) });
      }
    disc_res_ = res;
    disc_hard_ = hard;
  }
  cost_ = grid.cost;
  extra_.assign(cost_.size(), 0.0f);
  const auto hazard = [&](int r, int c) { return isGrownHazard(grid, grid.index(r, c)); };
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
    {
      if (!hazard(r, c))
        continue;
      // A hazard cell whose four neighbours are hazards too adds nothing to the union of its neighbours' discs.
      if (r > 0 && r < n - 1 && c > 0 && c < n - 1 && hazard(r - 1, c) && hazard(r + 1, c) && hazard(r, c - 1) &&
          hazard(r, c + 1))
        continue;
      for (const auto& [dr, dc] : disc_)
      {
        const int rr = r + dr, cc = c + dc;
        if (rr >= 0 && rr < n && cc >= 0 && cc < n)
          cost_[grid.index(rr, cc)] = kInfF;
      }
      inflateRing(grid, r, c, hard, clearance);
      if (!clearance)
        continue;
      for (const SoftCell& s : soft_disc_)
      {
        const int rr = r + s.dr, cc = c + s.dc;
        if (rr >= 0 && rr < n && cc >= 0 && cc < n)
        {
          float& e = extra_[grid.index(rr, cc)];
          e = std::max(e, s.cost);
        }
      }
    }
  for (std::size_t i = 0; i < cost_.size(); ++i)
    cost_[i] += extra_[i];  // +inf stays +inf
}

void LocalPlanner::narrowCost(const TraversabilityGrid& grid, double hard)
{
  // The hard inflation alone; the clearance cost is the full inflation's (full_cost_), and the edge's
  // (clearance_cost) on the cells only the narrow inflation opens: one pass of stamping instead of two.
  inflate(grid, hard, false);
  const float edge = static_cast<float>(params_.clearance_cost);
  for (std::size_t i = 0; i < cost_.size(); ++i)
    if (!std::isinf(cost_[i]))
      cost_[i] = std::isinf(full_cost_[i]) ? cost_[i] + edge : full_cost_[i];
}

void LocalPlanner::inflateRing(const TraversabilityGrid& grid, int r, int c, double hard, bool clearance)
{
  // A cell with an obstacle hull (a wall's face, Traversability says which) is as far as its returns, to
  // millimetres; other hazards (a pit, a wall's top seen as ground) are as far as their centre.
  const int n = grid.size;
  const double res = grid.resolution_m, half = 0.5 * res, hard2 = (hard + 1e-9) * (hard + 1e-9);
  const std::size_t i = grid.index(r, c);
  const bool faced = grid.obstacle_hull.size() == grid.cls.size() && !grid.obstacle_hull[i].empty();
  const HazardShape shape = shapeOf(grid, i, -half, -half);  // from the hazard cell's centre
  for (const RingCell& ring : ring_)
  {
    const int rr = r + ring.dr, cc = c + ring.dc;
    if (rr < 0 || rr >= n || cc < 0 || cc >= n)
      continue;
    const bool lethal =
        faced ? shape.within2(Eigen::Vector2d(ring.dc * res, ring.dr * res), hard2) : ring.d <= hard + 1e-9;
    const std::size_t j = grid.index(rr, cc);
    if (lethal)
      cost_[j] = kInfF;
    else if (clearance)
      extra_[j] = std::max(extra_[j], ring.cost);
  }
}

void LocalPlanner::keepOneSidedClosed(const TraversabilityGrid& grid, const dem_global_planner::Cell& robot)
{
  // A passage that the full inflation closes is narrower than both inflations and a cell: its far side lies
  // within that of a cell's nearest hazard; "opposite": over 95 degrees from the nearest hazard's direction
  // (a straight wall's cells all lie within 90 of it; in a passage's mouth its two corners lie over 95 apart).
  const double res = grid.resolution_m, full = params_.inflation_radius_m;
  const double across = 2.0 * full + res;
  const int n = grid.size;
  // Where the vehicle stands (within its length) it may already be nearer a wall than the full inflation,
  // after a back-out or a turn: the narrow inflation lets it move off.
  const double free_near = 2.0 * params_.footprint_front_m / res;
  const auto hazardsWithin = [&](int r, int c, double radius, auto&& visit) {
    const int reach = static_cast<int>(std::ceil(radius / res));
    for (int rr = std::max(0, r - reach); rr <= std::min(n - 1, r + reach); ++rr)
      for (int cc = std::max(0, c - reach); cc <= std::min(n - 1, c + reach); ++cc)
        if (isObservedHazard(grid.cls[grid.index(rr, cc)]))
        {
          const Eigen::Vector2d d((cc - c) * res, (rr - r) * res);
          if (d.norm() <= radius && visit(d))
            return;
        }
  };
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
    {
      const std::size_t i = grid.index(r, c);
      if (!std::isinf(full_cost_[i]) || std::isinf(cost_[i]) ||
          (r - robot.row) * (r - robot.row) + (c - robot.col) * (c - robot.col) <= free_near * free_near)
        continue;
      Eigen::Vector2d nearest = Eigen::Vector2d::Zero();
      double best = std::numeric_limits<double>::infinity();
      hazardsWithin(r, c, full + res, [&](const Eigen::Vector2d& d) {
        if (d.norm() < best)
          best = d.norm(), nearest = d;
        return false;
      });
      bool hemmed = false;
      if (std::isfinite(best))
        hazardsWithin(r, c, across - best,
                      [&](const Eigen::Vector2d& d) { return hemmed = d.dot(nearest) <= -0.09 * d.norm() * best; });
      if (!hemmed)
        cost_[i] = kInfF;
    }
}

namespace
{
constexpr double kSamePassageM = 0.5;  // refusals this close (metres) are the same passage's
}  // namespace

bool LocalPlanner::refusedNear(const Eigen::Vector2d& at) const
{
  return std::any_of(refused_.begin(), refused_.end(),
                     [&](const Eigen::Vector2d& r) { return (r - at).norm() <= kSamePassageM; });
}

void LocalPlanner::refuse(const Eigen::Vector2d& at)
{
  if (!refusedNear(at))
    refused_.push_back(at);
}

std::vector<std::size_t> LocalPlanner::closedCells(const TraversabilityGrid& grid) const
{
  std::vector<std::size_t> out;
  const double radius = params_.narrow_closure_radius_m, res = grid.resolution_m;
  if (radius <= 0.0)
    return out;
  const int reach = static_cast<int>(std::ceil(radius / res));
  for (const Eigen::Vector2d& at : refused_)
  {
    int row = 0, col = 0;
    if (!grid.cellOf(at.x(), at.y(), row, col))
      continue;  // beyond the map: it has moved on
    for (int r = std::max(0, row - reach); r <= std::min(grid.size - 1, row + reach); ++r)
      for (int c = std::max(0, col - reach); c <= std::min(grid.size - 1, col + reach); ++c)
        if (std::hypot(grid.origin_x + (c + 0.5) * res - at.x(), grid.origin_y + (r + 0.5) * res - at.y()) <= radius)
          out.push_back(grid.index(r, c));
  }
  return out;
}

bool LocalPlanner::approachToMeasure(const Eigen::Vector2d& robot, const Eigen::Vector2d& at,
                                     std::vector<Eigen::Vector2d>& path) const
{
  const double d = params_.narrow_measure_distance_m;
  if (d <= 0.0 || (at - robot).norm() <= d)
    return false;  // off, or measured from nearer: final
  if (refusedNear(at))
    return false;  // refused from nearer before: no approach to it again
  std::size_t keep = 0;
  while (keep < path.size() && (path[keep] - at).norm() > d)
    ++keep;
  if (keep < 2)
    return false;
  path.resize(keep);
  return true;
}

bool LocalPlanner::centreInPassage(const TraversabilityGrid& grid, std::vector<Eigen::Vector2d>& path, std::string& why,
                                   std::size_t& failed_at) const
{
  const double need = params_.narrow_inflation_radius_m, shift = params_.narrow_centre_shift_m;
  const double step = 0.005;                     // metres between the sideways positions tried
  const double slide = 0.5 * grid.resolution_m;  // and along the path (the points keep their order)
  const int reach = static_cast<int>(std::ceil((need + shift + slide) / grid.resolution_m)) + 1;
  const std::size_t n = path.size();
  const double stand = 2.0 * params_.footprint_front_m;
  std::vector<HazardShape> near;
  std::vector<Eigen::Vector2d> offset(n, Eigen::Vector2d::Zero());
  std::vector<bool> moved(n, false);
  std::vector<std::size_t> moved_at;
  std::vector<Eigen::Vector2d> normal(n, Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector2d along = path[std::min(i + 1, n - 1)] - path[i > 0 ? i - 1 : 0];
    if (along.norm() < 1e-9)
      continue;
    normal[i] = Eigen::Vector2d(-along.y(), along.x()).normalized();
    if ((path[i] - path.front()).norm() <= stand)
      continue;  // where the vehicle stands it may be nearer already (keepOneSidedClosed): it moves off
    hazardsNear(grid, path[i], reach, near);  // the candidates below lie within shift + slide of path[i]
    if (clearanceAmong(near, path[i]) >= need)
      continue;
    // The position with the most clearance up to `shift` sideways and half a cell along the path (a path
    // meeting a passage's mouth at an angle has its middle off its own normal); of equals the nearest.
    const Eigen::Vector2d tangent(normal[i].y(), -normal[i].x());
    double best = -1.0;
    for (double a = 0.0; a <= slide + 1e-9; a += 2.0 * step)
      for (const double signed_a : { a, -a })
        for (double t = 0.0; t <= shift + 1e-9; t += step)
          for (const double signed_t : { t, -t })
          {
            const Eigen::Vector2d o = signed_t * normal[i] + signed_a * tangent;
            const double c = clearanceAmong(near, path[i] + o);
            if (c > best + 1e-6)
              best = c, offset[i] = o;
          }
    if (best < need)
    {
      std::ostringstream s;
      s << "at (" << path[i].x() << ", " << path[i].y() << ") the middle keeps " << best
        << " m from the hazards' returns, under narrow_inflation_radius_m " << need;
      why = s.str();
      failed_at = i;
      return false;
    }
    moved[i] = true;
    moved_at.push_back(i);
  }
  // The points before and after a moved one lead to it over one vehicle length (so the vehicle enters the
  // passage on its middle, not on a kink), where that keeps their clearance.
  const double lead = 2.0 * params_.footprint_front_m;
  std::vector<Eigen::Vector2d> lead_in(n, Eigen::Vector2d::Zero());
  for (std::size_t j = 0; j < n; ++j)
  {
    if (moved[j])
      continue;
    double weight = 0.0;
    for (const std::size_t i : moved_at)
    {
      const double w = 1.0 - (path[i] - path[j]).norm() / lead;
      if (w > weight)  // its sideways part only: along the path it would bunch the points up
        weight = w, lead_in[j] = w * offset[i].dot(normal[j]) * normal[j];
    }
    if (weight > 0.0)
      hazardsNear(grid, path[j], reach, near);
    if (weight <= 0.0 || clearanceAmong(near, path[j] + lead_in[j]) < need)
      lead_in[j].setZero();
  }
  for (std::size_t i = 0; i < n; ++i)
    path[i] += moved[i] ? offset[i] : lead_in[i];
  return true;
}

std::string LocalPlanner::exitGoals(const TraversabilityGrid& grid, const Eigen::Vector2d& robot,
                                    const std::vector<Eigen::Vector2d>& path)
{
  goals_.clear();
  route_.clear();
  if (path.empty())
    return "no global path";
  // Nearest point of the global path to the robot: segment `seg`, point q.
  std::size_t seg = 0;
  Eigen::Vector2d q = path.front();
  double best = (q - robot).squaredNorm();
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
  {
    const Eigen::Vector2d ab = path[i + 1] - path[i];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((robot - path[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d p = path[i] + t * ab;
    if ((p - robot).squaredNorm() < best)
    {
      best = (p - robot).squaredNorm();
      seg = i;
      q = p;
    }
  }
  double remaining = path.size() > seg + 1 ? (path[seg + 1] - q).norm() : 0.0;
  for (std::size_t j = seg + 2; j < path.size(); ++j)
    remaining += (path[j] - path[j - 1]).norm();
  route_remaining_ = remaining;

  const double res = grid.resolution_m, n = grid.size;
  const int m = static_cast<int>(std::ceil(params_.edge_margin_m / res - 1e-9));
  const auto inside = [&](const Eigen::Vector2d& p, int& row, int& col) {
    return grid.cellOf(p.x(), p.y(), row, col) && row >= m && row < n - m && col >= m && col < n - m;
  };
  // Walk the path from q in half-cell steps: goals are the points of the last exit_band_m inside the map
  // before it first leaves it (or before its end). Goals are collected in a ring of the band's length.
  const double step = 0.5 * res;
  struct Sample
  {
    int row, col;
    double s;
  };
  std::vector<Sample> band;
  bool started = false, exited = false;
  Eigen::Vector2d exit_point = q;
  double s_exit = 0.0;
  const auto visit = [&](const Eigen::Vector2d& p, double s) {
    int row = 0, col = 0;
    if (inside(p, row, col))
    {
      started = true;
      band.push_back(Sample{ row, col, s });
      if (route_.empty() || route_.back().row != row || route_.back().col != col)
        route_.push_back(RouteSample{ row, col, s });
      else
        route_.back().s = s;  // a cell's farthest sample
      exit_point = p;
      s_exit = s;
      // Drop samples that fell out of the band (keeps it short on long paths).
      if (band.size() > 64 && band.front().s < s - params_.exit_band_m)
      {
        const auto keep =
            std::find_if(band.begin(), band.end(), [&](const Sample& x) { return x.s >= s - params_.exit_band_m; });
        band.erase(band.begin(), keep);
      }
      return true;
    }
    if (started)
      exited = true;
    return !started;  // keep walking until the path first enters, stop when it leaves
  };
  double s0 = 0.0;
  Eigen::Vector2d a = q;
  bool walking = true;
  for (std::size_t j = seg + 1; walking && j < path.size(); ++j)
  {
    const Eigen::Vector2d b = path[j];
    const double len = (b - a).norm();
    const Eigen::Vector2d dir = len > 0.0 ? Eigen::Vector2d((b - a) / len) : Eigen::Vector2d::Zero();
    for (double u = 0.0; walking && u < len; u += step)
      walking = visit(a + dir * u, s0 + u);
    s0 += len;
    a = b;
  }
  if (walking)
    visit(path.back(), s0);  // the path's end
  if (!started)
  {
    std::ostringstream s;
    s << "the global path does not pass through the local map (nearest point " << std::sqrt(best) << " m away)";
    return s.str();
  }
  // Band points short of the exit (or of the goal) are fallbacks for a blocked exit, not equals: each metre
  // short costs off_path_exit_penalty on top of the global remainder, so a free exit is always preferred
  // (else near the goal the nearest band point, a few cm ahead, would be the plan).
  for (const Sample& x : band)
    if (x.s >= s_exit - params_.exit_band_m)
      goals_.push_back({ dem_global_planner::Cell{ x.row, x.col },
                         std::max(0.0, remaining - x.s) + params_.off_path_exit_penalty * (s_exit - x.s) });
  if (exited && params_.exit_spread_m > 0.0)
  {
    const double base = std::max(0.0, remaining - s_exit);
    const auto add = [&](int row, int col) {
      const double d = (cellCentre(grid, row, col) - exit_point).norm();
      if (d <= params_.exit_spread_m)
        goals_.push_back({ dem_global_planner::Cell{ row, col }, base + params_.off_path_exit_penalty * d });
    };
    const int lo = m, hi = static_cast<int>(n) - 1 - m;
    for (int i = lo; i <= hi; ++i)
    {
      add(lo, i);
      add(hi, i);
      if (i > lo && i < hi)
      {
        add(i, lo);
        add(i, hi);
      }
    }
  }
  return "";
}

bool LocalPlanner::markShadows(const TraversabilityGrid& grid)
{
  const std::size_t cells = grid.cls.size();
  hazard_distance_.assign(cells, kInfF);
  const auto unobserved = [&](std::size_t i) {
    return grid.cls[i] == CellClass::kUnknownNear || grid.cls[i] == CellClass::kUnknownFar;
  };
  shadow_queue_.clear();
  for (std::size_t i = 0; i < cells; ++i)
    if (isObservedHazard(grid.cls[i]) || (unobserved(i) && !std::isfinite(grid.cost[i])))
    {
      hazard_distance_[i] = 0.0f;
      shadow_queue_.push_back(static_cast<int>(i));
    }
  const bool any = !shadow_queue_.empty();
  // Breadth first into the unobserved, one ring of 8-neighbours per step, up to the shadow's depth.
  const int depth = static_cast<int>(std::ceil(params_.approach_shadow_m / grid.resolution_m));
  const int n = grid.size;
  std::size_t begin = 0;
  for (int step = 0; step < depth && begin < shadow_queue_.size(); ++step)
  {
    const std::size_t end = shadow_queue_.size();
    for (std::size_t q = begin; q < end; ++q)
    {
      const int r0 = shadow_queue_[q] / n, c0 = shadow_queue_[q] % n;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc)
        {
          const int r = r0 + dr, c = c0 + dc;
          if (r < 0 || r >= n || c < 0 || c >= n)
            continue;
          const std::size_t k = grid.index(r, c);
          if (hazard_distance_[k] != 0.0f && unobserved(k))
          {
            hazard_distance_[k] = 0.0f;
            shadow_queue_.push_back(static_cast<int>(k));
          }
        }
    }
    begin = end;
  }
  return any;
}

bool LocalPlanner::approach(const TraversabilityGrid& grid, const dem_global_planner::Cell& start, LocalPlan& out)
{
  if (params_.approach_standoff_m <= 0.0 || episode_ || route_.empty())
    return false;
  // The stand-off is kept from observed hazards and from the unobserved cells in their shadow: the near rim and
  // the floor of a trench seen from afar are unobserved (finite cost for the real plan), and an approach that
  // kept its distance from the observed hazards alone stopped with its front over one. Other unobserved cells,
  // the bands between the ring lines on open ground, may be driven over as by the real plan (the traversability's
  // unknown-near guard holds the vehicle to what it has seen); an approach over observed ground only could not
  // start from 10 m, where the ground is ring lines.
  const bool any = markShadows(grid);
  for (std::size_t i = 0; i < hazard_distance_.size(); ++i)
    if (hazard_distance_[i] == 0.0f)
      search_cost_[i] = kInfF;
    else if (grid.cls[i] == CellClass::kUnknownFar && std::isfinite(search_cost_[i]))
      search_cost_[i] = 0.0f;  // a band between ring lines costs what the ground the target is on does
  if (any)
    chamferDistance(hazard_distance_, grid.size);
  const float standoff = static_cast<float>(params_.approach_standoff_m / grid.resolution_m);
  // Three times the remaining route as exit cost: each metre further on saves more than it costs to drive.
  constexpr double kAdvanceWeight = 3.0;
  goals_.clear();
  for (const RouteSample& x : route_)
  {
    const std::size_t k = grid.index(x.row, x.col);
    if (x.s >= params_.approach_min_advance_m && grid.cls[k] == CellClass::kFree && hazard_distance_[k] >= standoff &&
        std::isfinite(search_cost_[k]))
      goals_.push_back({ dem_global_planner::Cell{ x.row, x.col }, kAdvanceWeight * (route_remaining_ - x.s) });
  }
  if (goals_.empty())
    return false;
  dem_global_planner::AStarResult r;
  try
  {
    r = astar_.planToAny(dem_global_planner::CostGrid{ search_cost_.data(), grid.size, grid.size }, start, goals_);
  }
  catch (const std::invalid_argument&)
  {
    return false;  // the full inflation covers the robot (it stands in a passage): no approach from there
  }
  if (!r.found)
    return false;
  takePath(grid, r, goals_.size(), out);
  limitSpeed(grid, out);
  out.speed_limit_mps = std::min(out.speed_limit_mps, params_.approach_speed_mps);
  out.approach = true;
  return true;
}

void LocalPlanner::limitSpeed(const TraversabilityGrid& grid, LocalPlan& out) const
{
  double along = 0.0, free = 0.0, max_slope = 0.0;
  bool free_run = true;
  for (std::size_t i = 1; i < out.path.size(); ++i)
  {
    const double seg = (out.path[i] - out.path[i - 1]).norm();
    int row = 0, col = 0;
    grid.cellOf(out.path[i].x(), out.path[i].y(), row, col);
    const std::size_t k = grid.index(row, col);
    const CellClass cls = grid.cls[k];
    free_run = free_run && (cls == CellClass::kFree || cls == CellClass::kSupported);
    if (free_run)
      free += seg;
    if (along <= params_.slope_lookahead_m)
      max_slope = std::max(max_slope, static_cast<double>(grid.slope_deg[k]));
    along += seg;
    if (!free_run && along > params_.slope_lookahead_m)
      break;
  }
  out.free_distance_m = free;
  out.max_slope_deg = max_slope;
  // A path free to its end ends at the global path (an exit, replanned before it is reached, or the goal,
  // where the path follower slows down by itself): its end is no obstacle to stop before. Unobserved
  // cells within the stopping distance are not traversable anyway (Traversability), so the path cannot
  // run into the unknown faster than the vehicle can stop.
  const double room = free_run ? std::numeric_limits<double>::infinity()
                               : std::max(0.0, free - params_.footprint_front_m - params_.stop_margin_m);
  const double factor = 1.0 - (1.0 - params_.slope_speed_factor) * std::min(1.0, max_slope / params_.max_tip_deg);
  out.speed_limit_mps = std::min(params_.max_speed_mps, std::sqrt(2.0 * params_.decel_mps2 * room)) * factor;
  out.hazard_distance_m = hazardNearPath(grid, out.path);
  if (std::isfinite(out.hazard_distance_m) && out.speed_limit_mps > params_.hazard_slow_speed_mps)
  {
    out.speed_limit_mps = params_.hazard_slow_speed_mps;
    std::ostringstream why;
    why.precision(2);
    why << "a hazard " << out.hazard_distance_m << " m from the path ahead (hazard_slow_radius_m)";
    out.reason = why.str();
  }
}

double LocalPlanner::hazardNearPath(const TraversabilityGrid& grid, const std::vector<Eigen::Vector2d>& path) const
{
  const double radius = params_.hazard_slow_radius_m, res = grid.resolution_m;
  double nearest = std::numeric_limits<double>::infinity(), along = 0.0;
  if (radius <= 0.0)
    return nearest;
  const int reach = static_cast<int>(std::ceil(radius / res));
  for (std::size_t i = 0; i < path.size() && along <= params_.hazard_slow_lookahead_m; ++i)
  {
    if (i > 0)
      along += (path[i] - path[i - 1]).norm();
    int row = 0, col = 0;
    if (!grid.cellOf(path[i].x(), path[i].y(), row, col))
      continue;
    for (int r = std::max(0, row - reach); r <= std::min(grid.size - 1, row + reach); ++r)
      for (int c = std::max(0, col - reach); c <= std::min(grid.size - 1, col + reach); ++c)
        if (isGrownHazard(grid, grid.index(r, c)))
          nearest = std::min(nearest, (cellCentre(grid, r, c) - path[i]).norm());
  }
  return nearest <= radius ? nearest : std::numeric_limits<double>::infinity();
}

bool LocalPlanner::observedFree(const LocalPlan& plan) const
{
  double length = 0.0;
  for (std::size_t i = 1; i < plan.path.size(); ++i)
    length += (plan.path[i] - plan.path[i - 1]).norm();
  return plan.free_distance_m >= std::min(params_.resume_free_distance_m, length) - 1e-9;
}

void LocalPlanner::recordTrack(const Eigen::Vector2d& robot)
{
  if (!track_.empty() && (track_.back() - robot).norm() < params_.track_spacing_m)
    return;
  track_.push_back(robot);
  const std::size_t max_points = static_cast<std::size_t>(params_.track_length_m / params_.track_spacing_m) + 1;
  while (track_.size() > max_points)
    track_.pop_front();
}

void LocalPlanner::backOut(const Eigen::Vector2d& robot, double now, LocalPlan& out)
{
  // Track points reached (newest first) are done.
  while (backout_points_ > 0 && !track_.empty() && (track_.back() - robot).norm() <= params_.backout_tolerance_m)
  {
    track_.pop_back();
    --backout_points_;
  }
  if (backout_points_ == 0 || track_.empty())
  {
    backout_points_ = 0;
    state_ = PlannerState::kNoPath;  // stop again, then replan (and maybe back out further)
    stopped_since_ = now;
    return;
  }
  out.path.push_back(robot);
  for (std::size_t i = 0; i < backout_points_ && i < track_.size(); ++i)
    out.path.push_back(track_[track_.size() - 1 - i]);
  out.reverse = true;
  out.speed_limit_mps = params_.backout_speed_mps;
}

double LocalPlanner::slopeAt(const TraversabilityGrid& grid, const Eigen::Vector2d& p) const
{
  int row = 0, col = 0;
  return grid.cellOf(p.x(), p.y(), row, col) ? grid.slope_deg[grid.index(row, col)] : 0.0;
}

bool LocalPlanner::standable(const TraversabilityGrid& grid, const Eigen::Vector2d& p) const
{
  return params_.max_standing_slope_deg <= 0.0 || slopeAt(grid, p) <= params_.max_standing_slope_deg;
}

LocalPlan LocalPlanner::noPath(const TraversabilityGrid& grid, const Eigen::Vector2d& robot, double now,
                               std::string reason)
{
  previous_.clear();  // after a stop there is no side to keep
  LocalPlan out;
  out.reason = std::move(reason);
  out.goals = goals_.size();
  if (!episode_)
  {
    episode_ = true;
    no_path_since_ = stopped_since_ = now;
    state_ = PlannerState::kNoPath;
    backout_points_ = 0;
  }
  if (now - no_path_since_ >= params_.blocked_after_s)
  {
    state_ = PlannerState::kBlocked;
    backout_points_ = 0;
  }
  else if (state_ == PlannerState::kBackingOut)
  {
    backOut(robot, now, out);
  }
  else if (state_ == PlannerState::kNoPath && now - stopped_since_ >= params_.stop_before_backout_s)
  {
    // Back out: the track points (newest first) until backout_distance_m from the robot, and on to ground
    // not steeper than max_standing_slope_deg (the vehicle slides where it stands on more).
    std::size_t count = 0;
    for (std::size_t i = track_.size(); i-- > 0;)
    {
      ++count;
      if ((track_[i] - robot).norm() >= params_.backout_distance_m && standable(grid, track_[i]))
        break;
    }
    const bool far_enough = count > 0 && (track_[track_.size() - count] - robot).norm() > params_.backout_tolerance_m;
    if (far_enough && params_.backout_distance_m > 0.0)
    {
      state_ = PlannerState::kBackingOut;
      backout_points_ = count;
      backOut(robot, now, out);
    }
  }
  if (state_ != PlannerState::kBackingOut && !standable(grid, robot))
  {
    std::ostringstream why;
    why.precision(3);
    why << "; standing on a " << slopeAt(grid, robot) << " deg slope (max_standing_slope_deg "
        << params_.max_standing_slope_deg << "): no less steep ground on the driven track";
    out.reason += why.str();
  }
  out.state = state_;
  return out;
}

double LocalPlanner::corridorHalfWidth(const TraversabilityGrid& grid, const Eigen::Vector2d& robot,
                                       const std::vector<Eigen::Vector2d>& global_path)
{
  if (params_.corridor_half_width_m <= 0.0 || global_path.size() < 2)
    return std::numeric_limits<double>::infinity();
  pathDistance(grid, global_path, path_distance_);
  int row = 0, col = 0;
  grid.cellOf(robot.x(), robot.y(), row, col);  // inside: plan() checked
  const double robot_d = path_distance_[grid.index(row, col)] * grid.resolution_m;
  return std::max(params_.corridor_half_width_m, robot_d + 1.0);
}

void LocalPlanner::searchCost(const TraversabilityGrid& grid, double corridor_half_m, bool keep_side)
{
  search_cost_ = cost_;
  if (std::isfinite(corridor_half_m))
  {
    const float half_cells = static_cast<float>(corridor_half_m / grid.resolution_m);
    for (std::size_t i = 0; i < search_cost_.size(); ++i)
      if (path_distance_[i] > half_cells)
        search_cost_[i] = kInfF;
  }
  if (!keep_side)
    return;
  const float width_cells = static_cast<float>(params_.keep_side_width_m / grid.resolution_m);
  const float cost = static_cast<float>(params_.keep_side_cost);
  for (std::size_t i = 0; i < search_cost_.size(); ++i)
    search_cost_[i] += cost * std::min(1.0f, previous_distance_[i] / width_cells);  // +inf stays +inf
}

LocalPlan LocalPlanner::plan(const TraversabilityGrid& grid, const Eigen::Vector2d& robot, double now,
                             const std::vector<Eigen::Vector2d>& global_path)
{
  if (grid.size <= 0 || grid.cost.size() != static_cast<std::size_t>(grid.size) * grid.size)
    throw std::invalid_argument(
        "LocalPlanner::plan: the traversability grid is empty; run Traversability::compute first");
  int row = 0, col = 0;
  if (!grid.cellOf(robot.x(), robot.y(), row, col))
    throw std::invalid_argument(
        "LocalPlanner::plan: the robot lies outside the traversability grid; call "
        "TerrainMap::moveTo(robot) before Traversability::compute");
  if (astar_.params().resolution_m != grid.resolution_m)
  {
    dem_global_planner::AStarParams ap;
    ap.resolution_m = grid.resolution_m;
    ap.cost_weight = params_.cost_weight;
    ap.snap_to_traversable = true;  // the start only: planToAny never snaps goals
    ap.snap_radius_cells = static_cast<int>(std::ceil(params_.start_snap_radius_m / grid.resolution_m));
    ap.threads = 1;
    disc_.clear();
    astar_.setParams(ap);
  }
  inflate(grid, params_.inflation_radius_m);
  std::string why = exitGoals(grid, robot, global_path);
  if (!why.empty())
    return noPath(grid, robot, now, why);
  // The corridor and the previous plan's distances depend on the paths only: once per cycle, whatever the inflation.
  const double corridor_half = corridorHalfWidth(grid, robot, global_path);
  const bool keep_side =
      params_.keep_side_cost > 0.0 && previous_.size() >= 2 && pathDistance(grid, previous_, previous_distance_);
  dem_global_planner::AStarResult r;
  bool narrow = false;
  std::string no_start;  // why the robot's cell is impassable (AStar's words), "" when it is not
  const auto search = [&] {
    try
    {
      searchCost(grid, corridor_half, keep_side);
      r = astar_.planToAny(dem_global_planner::CostGrid{ search_cost_.data(), grid.size, grid.size },
                           dem_global_planner::Cell{ row, col }, goals_);
      no_start.clear();
    }
    catch (const std::invalid_argument& e)
    {
      r = dem_global_planner::AStarResult();
      no_start = e.what();
    }
  };
  search();
  if (!r.found && params_.narrow_inflation_radius_m > 0.0 &&
      params_.narrow_inflation_radius_m < params_.inflation_radius_m)
  {
    // No way with the full inflation (or it covers the robot: it stands in a passage narrower than twice the
    // inflation, with no cell outside it within the snap radius): a passage only a little wider than the
    // vehicle, taken slowly and centred, with the inflation of half its width + a margin (from cell centres half
    // a cell less, then centreInPassage moves the path's points to the middle).
    const double centring = params_.narrow_centre_shift_m > 0.0 ? 0.5 * grid.resolution_m : 0.0;
    full_cost_ = cost_;
    narrowCost(grid, params_.narrow_inflation_radius_m - centring);
    keepOneSidedClosed(grid, dem_global_planner::Cell{ row, col });
    search();
    narrow = r.found;
  }
  if (!no_start.empty())
    return noPath(grid, robot, now, "no traversable start near the robot: " + no_start);
  LocalPlan out;
  if (!r.found)
  {
    std::ostringstream why;
    why << r.reason;
    if (std::isfinite(corridor_half))
      why << " (searched within " << corridor_half << " m of the global path: corridor_half_width_m)";
    inflate(grid, params_.inflation_radius_m);  // the approach keeps the full inflation
    searchCost(grid, corridor_half, keep_side);
    if (!approach(grid, dem_global_planner::Cell{ row, col }, out))
      return noPath(grid, robot, now, why.str());
    out.reason = "approaching to observe (approach_standoff_m " + std::to_string(params_.approach_standoff_m) +
                 " m): " + why.str();
    out.state = state_ = PlannerState::kOk;
    previous_ = out.path;
    recordTrack(robot);
    return out;
  }
  out.state = PlannerState::kOk;
  takePath(grid, r, goals_.size(), out);
  std::string off_centre;
  std::size_t failed_at = 0;
  bool measuring = false;
  if (narrow && params_.narrow_centre_shift_m > 0.0 && !centreInPassage(grid, out.path, off_centre, failed_at))
  {
    const Eigen::Vector2d at = out.path[failed_at];
    measuring = approachToMeasure(robot, at, out.path);
    if (!measuring)
    {
      refuse(at);
      return noPath(grid, robot, now, "narrow passage: " + off_centre);
    }
  }
  limitSpeed(grid, out);
  if (narrow)
  {
    out.speed_limit_mps = std::min(out.speed_limit_mps, params_.narrow_speed_mps);
    out.reason =
        measuring ? "narrow passage: approaching to measure it from nearer (narrow_measure_distance_m): " + off_centre
                  : "narrow passage: inflation " + std::to_string(params_.narrow_inflation_radius_m) + " m";
  }
  if (state_ == PlannerState::kBlocked && !observedFree(out))
    return noPath(grid, robot, now, "BLOCKED: the path found is not observed free for resume_free_distance_m");
  out.state = state_ = PlannerState::kOk;
  previous_ = out.path;
  episode_ = false;
  backout_points_ = 0;
  recordTrack(robot);
  return out;
}

}  // namespace terrain_local_planner
