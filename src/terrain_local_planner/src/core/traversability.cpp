#include "terrain_local_planner/traversability.h"

#include "row_bands.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace terrain_local_planner
{
namespace
{
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr std::uint8_t kFaceOverGround = 1;  // face_: obstacle returns rise a step above the cell's own ground
                                             // (or span a step and rise above it by kFaceAboveGround)
constexpr float kFaceAboveGround = 0.02f;    // metres: above range noise of returns at the ground's height
constexpr std::uint8_t kFaceAlone = 2;       // face_: obstacle returns and no ground return
constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr int kChunksPerThread = 4;  // bands of rows per thread (interleaved: observed cells are uneven)
void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("TraversabilityParams: " + what);
}

// atan(t) in degrees for t >= 0, inline and branch-free: the library call was a tenth of the traversability
// pass, and a row of these vectorises. Abramowitz and Stegun 4.4.49 on [0, 1] (error <= 2e-8 rad),
// atan(t) = pi/2 - atan(1/t) above (min(t, 1/t) picks the argument; 1/0 = inf is not picked).
inline double slopeDegrees(double t)
{
  const double x = std::min(t, 1.0 / t), x2 = x * x;
  const double a =
      x * (1.0 + x2 * (-0.3333314528 +
                       x2 * (0.1999355085 +
                             x2 * (-0.1420889944 +
                                   x2 * (0.1065626393 +
                                         x2 * (-0.0752896400 +
                                               x2 * (0.0429096138 + x2 * (-0.0161657367 + x2 * 0.0028662257))))))));
  return (t > 1.0 ? 0.5 * kPi - a : a) * (180.0 / kPi);
}

int cellsOf(double metres, double res)
{
  return static_cast<int>(std::lround(metres / res));
}

// Separable 2-D window extreme over an n x n grid (square window of half side r, clipped at the edges):
// out = max (take_max) or min of `in` over the window. `in` holds no NaN (callers use -inf / +inf for
// "none"). Both passes run along rows (contiguous, vectorisable): rows of `in` into tmp (slideRows),
// then rows of tmp into out (slideColumns), each over the band of rows [begin, end).
void slideRows(const std::vector<float>& in, std::vector<float>& tmp, int n, int r, bool take_max, int begin, int end)
{
  const auto pick = [take_max](float a, float b) { return take_max ? std::max(a, b) : std::min(a, b); };
  for (int row = begin; row < end; ++row)
  {
    const float* src = in.data() + static_cast<std::size_t>(row) * n;
    float* dst = tmp.data() + static_cast<std::size_t>(row) * n;
    std::copy(src, src + n, dst);
    for (int k = 1; k <= std::min(r, n - 1); ++k)
    {
      for (int c = 0; c + k < n; ++c)  // the neighbour k to the right; then to the left (no test per element)
        dst[c] = pick(dst[c], src[c + k]);
      for (int c = k; c < n; ++c)
        dst[c] = pick(dst[c], src[c - k]);
    }
  }
}

void slideColumns(const std::vector<float>& tmp, std::vector<float>& out, int n, int r, bool take_max, int begin,
                  int end)
{
  const auto pick = [take_max](float a, float b) { return take_max ? std::max(a, b) : std::min(a, b); };
  for (int row = begin; row < end; ++row)
  {
    float* dst = out.data() + static_cast<std::size_t>(row) * n;
    const float* mid = tmp.data() + static_cast<std::size_t>(row) * n;
    std::copy(mid, mid + n, dst);
    for (int rr = std::max(0, row - r); rr <= std::min(n - 1, row + r); ++rr)
    {
      if (rr == row)
        continue;
      const float* src = tmp.data() + static_cast<std::size_t>(rr) * n;
      for (int c = 0; c < n; ++c)
        dst[c] = pick(dst[c], src[c]);
    }
  }
}

// The least-squares plane z = mz + gx (x - mx) + gy (y - my) of a window's heights from its sums s (x, y
// in cells, z relative to the sums' reference), and its sum of squared residuals. `enough`: at least
// min_cells cells; `determined`: they do not lie on one line.
struct WindowFit
{
  bool enough = false, determined = false;
  double n = 0.0, mx = 0.0, my = 0.0, mz = 0.0, gx = 0.0, gy = 0.0, ssr = 0.0;
};

inline WindowFit fitWindow(const double* s, double min_cells)
{
  WindowFit f;
  f.n = s[kN];
  f.enough = f.n >= min_cells - 0.5;
  if (!f.enough)
    return f;
  const double inv_n = 1.0 / f.n;
  f.mx = s[kX] * inv_n;
  f.my = s[kY] * inv_n;
  f.mz = s[kZ] * inv_n;
  // Centred second moments.
  const double cxx = s[kXX] - s[kX] * f.mx, cxy = s[kXY] - s[kX] * f.my, cyy = s[kYY] - s[kY] * f.my;
  const double cxz = s[kXZ] - s[kX] * f.mz, cyz = s[kYZ] - s[kY] * f.mz, czz = s[kZZ] - s[kZ] * f.mz;
  const double det = cxx * cyy - cxy * cxy;
  f.determined = det > 1e-6 * (cxx + cyy) * (cxx + cyy);
  if (!f.determined)
    return f;
  const double inv_det = 1.0 / det;
  f.gx = (cyy * cxz - cxy * cyz) * inv_det;
  f.gy = (cxx * cyz - cxy * cxz) * inv_det;
  f.ssr = std::max(0.0, czz - f.gx * cxz - f.gy * cyz);
  return f;
}
}  // namespace

bool PriorGrid::sample(double x, double y, float& cost) const
{
  if (data == nullptr || rows <= 0 || cols <= 0 || !(resolution_m > 0.0))
    return false;
  const double c = std::floor((x - origin_x) / resolution_m), r = std::floor((y - origin_y) / resolution_m);
  if (!(c >= 0.0 && c < cols && r >= 0.0 && r < rows))
    return false;
  const float v = data[static_cast<std::size_t>(r) * cols + static_cast<std::size_t>(c)];
  if (std::isnan(v))
    return false;  // no prior here (outside the DEM, a map's free cell): unknown_cost
  cost = v;
  return true;
}

bool TraversabilityGrid::cellOf(double x, double y, int& row, int& col) const
{
  const double c = std::floor((x - origin_x) / resolution_m), r = std::floor((y - origin_y) / resolution_m);
  if (!(c >= 0.0 && c < size && r >= 0.0 && r < size))
    return false;
  row = static_cast<int>(r);
  col = static_cast<int>(c);
  return true;
}

Traversability::Traversability(const TraversabilityParams& p) : params_(p)
{
  require(p.max_step_m > 0.0, "max_step_m must be > 0 (metres)");
  require(p.max_tip_deg > 0.0 && p.max_tip_deg < 90.0, "max_tip_deg must be in (0, 90) degrees");
  require(p.footprint_radius_m >= 0.0, "footprint_radius_m must be >= 0 (metres)");
  require(p.unknown_margin_m >= 0.0, "unknown_margin_m must be >= 0 (metres)");
  require(p.plane_window_radius_m > 0.0, "plane_window_radius_m must be > 0 (metres)");
  require(p.step_window_radius_m > 0.0, "step_window_radius_m must be > 0 (metres)");
  require(p.negative_window_radius_m > 0.0, "negative_window_radius_m must be > 0 (metres)");
  require(p.depression_window_radius_m >= 0.0, "depression_window_radius_m must be >= 0 (metres; 0 = off)");
  require(p.depression_ground_share >= 0.0, "depression_ground_share must be >= 0 (share of cells; > 1: never)");
  require(p.min_plane_cells >= 3, "min_plane_cells must be >= 3 (a plane needs three cells)");
  require(p.roughness_scale_m > 0.0, "roughness_scale_m must be > 0 (metres)");
  require(p.slope_weight >= 0.0 && p.step_weight >= 0.0 && p.roughness_weight >= 0.0 && p.prior_weight >= 0.0,
          "the cost weights must be >= 0");
  require(p.unknown_cost >= 0.0 && std::isfinite(p.unknown_cost), "unknown_cost must be finite and >= 0");
  require(p.supported_cost >= 0.0 && std::isfinite(p.supported_cost), "supported_cost must be finite and >= 0");
  require(p.hole_island_max_m2 >= 0.0 && p.hole_island_min_cells >= 1 && p.hole_island_range_m >= 0.0 &&
              p.hole_island_drop_m >= 0.0,
          "hole_island_max_m2, hole_island_range_m and hole_island_drop_m must be >= 0, hole_island_min_cells >= 1");
  require(p.num_threads >= 1 && p.num_threads <= kMaxThreads,
          "num_threads must be in [1, " + std::to_string(kMaxThreads) + "] (threads of one compute)");
  tan_tip_ = std::tan(p.max_tip_deg * kPi / 180.0);
}

const TraversabilityGrid& Traversability::compute(const TerrainMap& map, double stopping_distance_m,
                                                  const PriorGrid* prior)
{
  if (!(stopping_distance_m >= 0.0) || !std::isfinite(stopping_distance_m))
    throw std::invalid_argument("Traversability::compute: stopping_distance_m must be finite and >= 0 (metres)");
  const double res = map.resolution();
  if (map.size() != n_ || res != out_.resolution_m)
  {
    n_ = map.size();
    const std::size_t cells = static_cast<std::size_t>(n_) * n_;
    for (auto* v : { &g_, &gnd_, &top_, &floor_, &grad_x_, &grad_y_, &tmp_g_, &tmp_gnd_, &min_g_, &max_g_, &g_in_,
                     &gnd_in_, &low_, &ref_, &floor_in_, &face_step_, &tmp_face_, &near_face_ })
      v->assign(cells, 0.0f);
    face_.assign(cells, 0);
    tan_slope_.assign(static_cast<std::size_t>(kMaxThreads) * n_, 0.0);
    dep_blocks_ = (n_ + kBlock - 1) / kBlock;
    dep_planes_.assign(static_cast<std::size_t>(dep_blocks_) * dep_blocks_, LocalPlane{});
    out_.size = n_;
    out_.resolution_m = res;
    for (auto* v : { &out_.cost, &out_.step_m, &out_.slope_deg, &out_.roughness_m, &out_.height_m })
      v->assign(cells, 0.0f);
    out_.cls.assign(cells, CellClass::kFree);
    out_.obstacle_hull.assign(cells, ObstacleHull());
    plane_r_ = std::max(1, cellsOf(params_.plane_window_radius_m, res));
    step_r_ = std::max(1, cellsOf(params_.step_window_radius_m, res));
    neg_r_ = std::max(1, cellsOf(params_.negative_window_radius_m, res));
    dep_r_ =
        params_.depression_window_radius_m > 0.0 ? std::max(1, cellsOf(params_.depression_window_radius_m, res)) : 0;
    neg_offsets_.clear();
    for (int dr = -neg_r_; dr <= neg_r_; ++dr)
      for (int dc = -neg_r_; dc <= neg_r_; ++dc)
      {
        const double d = res * std::hypot(dr, dc);
        neg_offsets_.push_back(static_cast<float>(std::max(0.0, d - res) * tan_tip_));
      }
  }
  out_.origin_x = map.originX();
  out_.origin_y = map.originY();
  // Bands of rows on num_threads threads; a pass reads other bands' rows only of what an earlier pass wrote.
  const int threads = params_.num_threads;
  forRowBands(n_, threads, kChunksPerThread, [&](int begin, int end, int) {
    unwrap(map, begin, end);
    windowInputs(begin, end);
  });
  forRowBands(n_, threads, kChunksPerThread, [&](int begin, int end, int) {
    faceReferences(begin, end);
    slideRows(face_step_, tmp_face_, n_, plane_r_, true, begin, end);
  });
  resetWindowSums(threads);
  forRowBands(n_, threads, kChunksPerThread, [&](int begin, int end, int thread) {
    slideColumns(tmp_face_, near_face_, n_, plane_r_, true, begin, end);
    fitPlanes(begin, end, thread);
    fitDepressionPlanes(begin, end, thread);
    slideRows(g_in_, tmp_g_, n_, step_r_, false, begin, end);
    slideRows(gnd_in_, tmp_gnd_, n_, neg_r_, true, begin, end);
  });
  forRowBands(n_, threads, kChunksPerThread, [&](int begin, int end, int) {
    windowExtremes(begin, end);
    classify(map, stopping_distance_m, prior, begin, end);
    keepFaceHulls(begin, end);
  });
  markHoleIslands(map);
  return out_;
}

void Traversability::unwrap(const TerrainMap& map, int begin, int end)
{
  const auto& ground = map.groundLayer();
  const auto& min_z = map.obstacleMinZLayer();
  const auto& max_z = map.obstacleMaxZLayer();
  const auto& ub = map.upperBoundLayer();
  const auto& gc = map.groundCountLayer();
  const auto& count = map.countLayer();
  const auto& hull = map.obstacleHullLayer();
  const int sr0 = map.storageRowOffset(), sc0 = map.storageColOffset();
  const float step_max = static_cast<float>(params_.max_step_m);
  for (int r = begin; r < end; ++r)
  {
    const std::size_t srow = static_cast<std::size_t>((sr0 + r) % n_) * n_;
    for (int c = 0; c < n_; ++c)
    {
      const std::size_t s = srow + (sc0 + c < n_ ? sc0 + c : sc0 + c - n_);
      const std::size_t w = static_cast<std::size_t>(r) * n_ + c;
      const bool has_ground = gc[s] > 0, has_obstacle = count[s] > gc[s];
      g_[w] = has_ground ? ground[s] : (has_obstacle ? min_z[s] : kNaN);
      // A cell whose obstacle returns rise a step above its ground holds a wall or a box: its "ground" is the
      // foot of that face (the segmenter takes it for ground), no reference a negative obstacle is below. So
      // does one whose obstacle returns span a step and rise above its ground at all: its ground is the face's
      // top (narrow 760: a 0.55 m wall's cells with ground 0.42-0.46 m from its top, returns up to 0.49-0.50 m,
      // made the 0.77 m passage beside them a hole). A hole's rim holds returns of its wall only below its ground.
      const bool obstacle_cell = has_obstacle && has_ground &&
                                 (max_z[s] > ground[s] + step_max ||
                                  (max_z[s] > ground[s] + kFaceAboveGround && max_z[s] - min_z[s] > step_max));
      gnd_[w] = has_ground && !obstacle_cell ? ground[s] : kNaN;
      top_[w] = has_ground || has_obstacle ? std::max(has_ground ? ground[s] : -kInfF, has_obstacle ? max_z[s] : -kInfF)
                                           : kNaN;
      floor_[w] = std::min({ has_ground ? ground[s] : kInfF, has_obstacle ? min_z[s] : kInfF, ub[s] });
      low_[w] = std::min(has_ground ? ground[s] : kInfF, has_obstacle ? min_z[s] : kInfF);
      face_[w] = obstacle_cell ? kFaceOverGround : (has_obstacle && !has_ground ? kFaceAlone : 0);
      out_.height_m[w] = g_[w];
      out_.obstacle_hull[w] = hull[s];
    }
  }
}

void Traversability::resetWindowSums(int threads)
{
  // Heights relative to one reference (the first observed cell) keep the sums of z^2 small.
  float z_ref = 0.0f;
  for (float v : g_)
    if (v == v)
    {
      z_ref = v;
      break;
    }
  z_ref_ = z_ref;
  plane_sums_.resize(static_cast<std::size_t>(threads));
  dep_sums_.resize(static_cast<std::size_t>(threads));
  dep_gnd_sums_.resize(static_cast<std::size_t>(threads));
  floor_sums_.resize(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t)
  {
    plane_sums_[static_cast<std::size_t>(t)].reset(g_.data(), n_, plane_r_, z_ref);
    dep_sums_[static_cast<std::size_t>(t)].reset(g_.data(), n_, dep_r_, z_ref);
    dep_gnd_sums_[static_cast<std::size_t>(t)].reset(gnd_.data(), n_, dep_r_, z_ref);
    floor_sums_[static_cast<std::size_t>(t)].reset(floor_in_.data(), n_, plane_r_, z_ref);
  }
}

void Traversability::fitPlanes(int begin, int end, int thread)
{
  const double inv_res = 1.0 / out_.resolution_m;
  double* tan_slope = tan_slope_.data() + static_cast<std::size_t>(thread) * n_;  // this thread's row
  WindowSums& sums = plane_sums_[static_cast<std::size_t>(thread)];
  WindowSums& floor_sums = floor_sums_[static_cast<std::size_t>(thread)];
  double s[kPlaneSums];
  for (int r = begin; r < end; ++r)
  {
    sums.moveTo(r);
    floor_sums.moveTo(r);
    const std::size_t row0 = static_cast<std::size_t>(r) * n_;
    for (int c = 0; c < n_; ++c)
    {
      const std::size_t w = row0 + c;
      grad_x_[w] = grad_y_[w] = 0.0f;
      out_.roughness_m[w] = 0.0f;
      tan_slope[c] = 0.0;
      if (!(top_[w] == top_[w]))
        continue;  // unobserved: classified as unknown, no plane needed
      // The floor within a window of a wall: its own plane, not one tilted by the wall's face and top.
      (face_[w] == 0 && near_face_[w] > 0.0f ? floor_sums : sums).window(c, s);
      const WindowFit f = fitWindow(s, params_.min_plane_cells);
      if (!f.determined)
        continue;                         // too few cells, or (nearly) on one line: no plane, slope 0
      const double gx = f.gx, gy = f.gy;  // metres per cell
      grad_x_[w] = static_cast<float>(gx * inv_res);
      grad_y_[w] = static_cast<float>(gy * inv_res);
      tan_slope[c] = std::sqrt(gx * gx + gy * gy) * inv_res;
      out_.roughness_m[w] = static_cast<float>(std::sqrt(f.ssr / f.n));
    }
    // The row's slopes in a loop of their own: the polynomial is a chain of dependent steps, which
    // independent cells overlap (and vectorise) here but not inside the fit's loop.
    float* slope = out_.slope_deg.data() + row0;
    for (int c = 0; c < n_; ++c)
      slope[c] = static_cast<float>(slopeDegrees(tan_slope[c]));
  }
}

void Traversability::fitDepressionPlanes(int begin, int end, int thread)
{
  if (dep_r_ == 0)
    return;
  // One plane per block of kBlock x kBlock cells, fitted over the window centred on the block's first
  // cell: the window is 2 dep_r_ + 1 cells wide, so moving its centre by a cell changes the plane little.
  WindowSums& sums = dep_sums_[static_cast<std::size_t>(thread)];
  WindowSums& gnd_sums = dep_gnd_sums_[static_cast<std::size_t>(thread)];
  double s[kPlaneSums], s_gnd[kPlaneSums];
  for (int r = begin + (kBlock - begin % kBlock) % kBlock; r < end; r += kBlock)
  {
    sums.moveTo(r);
    gnd_sums.moveTo(r);
    for (int bc = 0; bc < dep_blocks_; ++bc)
    {
      const int c = bc * kBlock;
      sums.window(c, s);
      gnd_sums.window(c, s_gnd);
      const bool ground_only = s_gnd[kN] >= params_.depression_ground_share * s[kN];
      const WindowFit f = fitWindow(ground_only ? s_gnd : s, params_.min_plane_cells);
      LocalPlane& plane = dep_planes_[static_cast<std::size_t>(r / kBlock) * dep_blocks_ + bc];
      if (!f.enough)
        plane = { std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f };
      else  // cells on one line (not determined): gx = gy = 0, their mean, level
        plane = { static_cast<float>(f.mz + f.gx * (c - f.mx) + f.gy * (r - f.my) + z_ref_), static_cast<float>(f.gx),
                  static_cast<float>(f.gy) };
    }
  }
}

inline float Traversability::depressionPlane(int row, int col) const
{
  const LocalPlane& p = dep_planes_[static_cast<std::size_t>(row / kBlock) * dep_blocks_ + col / kBlock];
  return p.height + p.grad_x * static_cast<float>(col % kBlock) + p.grad_y * static_cast<float>(row % kBlock);
}

void Traversability::windowInputs(int begin, int end)
{
  // The filters take -inf / +inf for "none": NaN would need a test per element.
  for (std::size_t i = static_cast<std::size_t>(begin) * n_; i < static_cast<std::size_t>(end) * n_; ++i)
  {
    g_in_[i] = g_[i] == g_[i] ? g_[i] : kInfF;
    gnd_in_[i] = gnd_[i] == gnd_[i] ? gnd_[i] : -kInfF;
  }
}

void Traversability::windowExtremes(int begin, int end)
{
  slideColumns(tmp_g_, min_g_, n_, step_r_, false, begin, end);
  slideColumns(tmp_gnd_, max_g_, n_, neg_r_, true, begin, end);
}

void Traversability::faceReferences(int begin, int end)
{
  // A wall's face returns the segmenter takes for ground lift the mean of a cell beside the face a step above the
  // floor next to it; as a reference that floor would read as a hole round the wall, and a passage between
  // two walls would close by a cell or two each side. A hole's rim has no face standing a step above it beside it
  // (a hole's cells may hold deep ground returns under higher obstacle ones: a "face" below the rim).
  // The floor's plane near a face standing a step above its neighbours is fitted on the floor alone (floor_in_:
  // neither faces nor the ground they lifted): a wall's face and top tilted the planes of the floor cells within a
  // window of it past max_tip_deg, and a passage's floor beside its walls read slope. A bank seen as obstacle
  // returns, steep but without a step between its cells, keeps the one plane of everything.
  const float step = static_cast<float>(params_.max_step_m);
  for (int r = begin; r < end; ++r)
    for (int c = 0; c < n_; ++c)
    {
      const std::size_t w = static_cast<std::size_t>(r) * n_ + c;
      ref_[w] = gnd_[w];
      floor_in_[w] = face_[w] == 0 ? g_[w] : kNaN;
      face_step_[w] = 0.0f;
      if (!(top_[w] == top_[w]))
        continue;
      bool beside_face = false;
      float lowest = kInfF;
      for (int rr = std::max(0, r - 1); rr <= std::min(n_ - 1, r + 1); ++rr)
        for (int cc = std::max(0, c - 1); cc <= std::min(n_ - 1, c + 1); ++cc)
        {
          const std::size_t v = static_cast<std::size_t>(rr) * n_ + cc;
          beside_face |= face_[v] != 0 && top_[v] > g_[w] + step;  // a wall standing above it, not a hole's wall
          lowest = std::min(lowest, low_[v]);
        }
      face_step_[w] = face_[w] != 0 && top_[w] > lowest + step ? 1.0f : 0.0f;
      if (gnd_[w] == gnd_[w] && beside_face && gnd_[w] > lowest + step)
        ref_[w] = floor_in_[w] = kNaN;
    }
}

void Traversability::keepFaceHulls(int begin, int end)
{
  for (std::size_t w = static_cast<std::size_t>(begin) * n_; w < static_cast<std::size_t>(end) * n_; ++w)
  {
    // A step cell whose returns are a face (over its ground or alone), a negative one holding a face over its
    // ground (a wall's foot); elsewhere the returns need not lie where the hazard is (a pit floor's, a ledge
    // edge's stray return): the cell's centre, as before the hulls.
    const CellClass cls = out_.cls[w];
    if (!((cls == CellClass::kStep && face_[w] != 0) || (cls == CellClass::kNegative && face_[w] == kFaceOverGround)))
      out_.obstacle_hull[w] = ObstacleHull();
  }
}

bool Traversability::isNegative(int row, int col) const
{
  const float limit = floor_[static_cast<std::size_t>(row) * n_ + col] + static_cast<float>(params_.max_step_m);
  const int side = 2 * neg_r_ + 1;
  const int c0 = std::max(0, col - neg_r_), c1 = std::min(n_ - 1, col + neg_r_);
  for (int r = std::max(0, row - neg_r_); r <= std::min(n_ - 1, row + neg_r_); ++r)
  {
    const float* g = ref_.data() + static_cast<std::size_t>(r) * n_ + c0;
    const float* allowance =
        neg_offsets_.data() + static_cast<std::size_t>(r - row + neg_r_) * side + (c0 - col + neg_r_);
    bool below = false;  // no early exit within a row: the loop vectorises (NaN g compares false)
    for (int k = 0; k <= c1 - c0; ++k)
      below |= limit + allowance[k] < g[k];
    if (below)
      return true;
  }
  return false;
}

namespace
{
// The median of v (reordered in place); 0 when empty.
double median(std::vector<double>& v)
{
  if (v.empty())
    return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// How far the lowest of the rim's cells (column, row, ground height) lies below their median once the ground's slope
// is taken out (the rim cells' median plane gradient, metres per cell, gx along columns, gy along rows): a least
// squares plane would tilt towards a hole's far wall, which all lies on one side. 0 for fewer than 4 cells.
double rimDrop(const std::vector<Eigen::Vector3d>& rim, double gx, double gy, std::vector<double>& buf)
{
  if (rim.size() < 4)
    return 0.0;
  buf.clear();
  for (const auto& q : rim)
    buf.push_back(q.z() - gx * q.x() - gy * q.y());
  const double lowest = *std::min_element(buf.begin(), buf.end());
  return median(buf) - lowest;
}
}  // namespace

void Traversability::markHoleIslands(const TerrainMap& map)
{
  const double res = out_.resolution_m;
  const std::size_t max_cells = static_cast<std::size_t>(params_.hole_island_max_m2 / (res * res));
  if (max_cells == 0)
    return;
  const std::size_t cells = static_cast<std::size_t>(n_) * n_;
  island_seen_.assign(cells, 0);
  const auto unobserved = [&](std::size_t i) { return !(top_[i] == top_[i]) && out_.cls[i] != CellClass::kNegative; };
  const Eigen::Vector2d robot = map.robot();
  const double range2 = params_.hole_island_range_m * params_.hole_island_range_m;
  const float step = static_cast<float>(params_.max_step_m);
  // Only a box round the robot is searched: the range plus the span of a round island of max_cells, its edge
  // counting as the window's (no island reaching it is enclosed, so a longer one is not a hole): most of the
  // window beyond is unobserved, and searching it cost the most.
  const int reach = static_cast<int>(std::ceil(params_.hole_island_range_m / res) + std::sqrt(2.0 * max_cells)) + 1;
  int robot_r = 0, robot_c = 0;
  out_.cellOf(robot.x(), robot.y(), robot_r, robot_c);
  const int r_lo = std::max(0, robot_r - reach), r_hi = std::min(n_ - 1, robot_r + reach);
  const int c_lo = std::max(0, robot_c - reach), c_hi = std::min(n_ - 1, robot_c + reach);
  for (int seed_r = r_lo; seed_r <= r_hi; ++seed_r)
    for (int seed_c = c_lo; seed_c <= c_hi; ++seed_c)
    {
      const std::size_t seed = static_cast<std::size_t>(seed_r) * n_ + seed_c;
      if (island_seen_[seed] || !unobserved(seed))
        continue;
      // One 4-connected island of unobserved cells: enclosed when it reaches neither the box's edge nor the cells
      // under the vehicle; searched to its end even when too big, so its cells are not searched again.
      island_cells_.clear();
      island_queue_.assign(1, static_cast<int>(seed));
      island_seen_[seed] = 1;
      bool enclosed = true, in_range = false, beside_obstacle = false;
      island_rim_.clear();  // the observed free or negative cells round it (a cell once per side it borders)
      rim_gx_.clear();
      rim_gy_.clear();
      while (!island_queue_.empty())
      {
        const int i = island_queue_.back();
        island_queue_.pop_back();
        island_cells_.push_back(i);
        const int r = i / n_, c = i % n_;
        enclosed &= r > r_lo && c > c_lo && r < r_hi && c < c_hi && out_.cls[i] != CellClass::kSupported;
        const double dx = out_.origin_x + (c + 0.5) * res - robot.x(), dy = out_.origin_y + (r + 0.5) * res - robot.y();
        in_range |= dx * dx + dy * dy <= range2;
        const int next[4][2] = { { r - 1, c }, { r + 1, c }, { r, c - 1 }, { r, c + 1 } };
        for (const auto& rc : next)
        {
          if (rc[0] < r_lo || rc[0] > r_hi || rc[1] < c_lo || rc[1] > c_hi)
            continue;
          const std::size_t k = static_cast<std::size_t>(rc[0]) * n_ + rc[1];
          if (unobserved(k))
          {
            if (!island_seen_[k])
            {
              island_seen_[k] = 1;
              island_queue_.push_back(static_cast<int>(k));
            }
          }
          else if ((out_.cls[k] == CellClass::kFree || out_.cls[k] == CellClass::kNegative) &&
                   !(top_[k] > g_[k] + step))
          {
            island_rim_.emplace_back(rc[1], rc[0], g_[k]);
            rim_gx_.push_back(grad_x_[k]);
            rim_gy_.push_back(grad_y_[k]);
          }
          else
            beside_obstacle = true;  // the shadow of a wall, a box or a bump (its top a step above its ground)
        }
      }
      if (!enclosed || !in_range || beside_obstacle || island_cells_.size() > max_cells ||
          island_cells_.size() < static_cast<std::size_t>(params_.hole_island_min_cells) ||
          rimDrop(island_rim_, median(rim_gx_) * res, median(rim_gy_) * res, rim_buf_) < params_.hole_island_drop_m)
        continue;
      for (const int i : island_cells_)
      {
        out_.cls[i] = CellClass::kNegative;
        out_.cost[i] = kInfF;
      }
    }
}

void Traversability::classify(const TerrainMap& map, double stopping_distance_m, const PriorGrid* prior, int begin,
                              int end)
{
  const double res = out_.resolution_m;
  const double tip = params_.max_tip_deg, step_max = params_.max_step_m;
  const double step_reach = step_r_ * res;  // from the cell's centre to its window's edge
  const double near_r = params_.footprint_radius_m + stopping_distance_m + params_.unknown_margin_m;
  const double near2 = near_r * near_r, foot2 = params_.footprint_radius_m * params_.footprint_radius_m;
  const Eigen::Vector2d robot = map.robot();
  for (int r = begin; r < end; ++r)
  {
    const double dy = out_.origin_y + (r + 0.5) * res - robot.y();
    for (int c = 0; c < n_; ++c)
    {
      const std::size_t w = static_cast<std::size_t>(r) * n_ + c;
      const double dx = out_.origin_x + (c + 0.5) * res - robot.x();
      const double d2 = dx * dx + dy * dy;
      float& cost = out_.cost[w];
      CellClass& cls = out_.cls[w];
      out_.step_m[w] = 0.0f;
      const float floor = floor_[w];
      // Quick reject: no neighbour's g is above the negative window's maximum of g.
      const bool below_neighbour = floor < max_g_[w] - static_cast<float>(step_max) && isNegative(r, c);
      const bool depression =
          dep_r_ > 0 && floor < kInfF && floor < depressionPlane(r, c) - static_cast<float>(step_max);
      if (below_neighbour || depression)
      {
        cls = CellClass::kNegative;
        cost = kInfF;
        continue;
      }
      if (!(top_[w] == top_[w]))  // no return: unobserved
      {
        if (d2 <= foot2)
        {
          cls = CellClass::kSupported;
          cost = static_cast<float>(params_.supported_cost);
        }
        else if (d2 <= near2)
        {
          cls = CellClass::kUnknownNear;
          cost = kInfF;
        }
        else
        {
          cls = CellClass::kUnknownFar;
          float p = 0.0f;
          const bool has =
              prior != nullptr && prior->sample(out_.origin_x + (c + 0.5) * res, out_.origin_y + (r + 0.5) * res, p);
          cost = has ? (std::isfinite(p) ? static_cast<float>(params_.prior_weight * p) : kInfF)
                     : static_cast<float>(params_.unknown_cost);
        }
        continue;
      }
      const double ax = std::min<double>(std::abs(grad_x_[w]), tan_tip_);
      const double ay = std::min<double>(std::abs(grad_y_[w]), tan_tip_);
      // The cell's own top over its window's lowest ground: a wall is a step on its own cells, not on the ground
      // beside it (inflation keeps the vehicle off; counting both sides made walls a cell thicker each side).
      const double step = std::max(0.0, static_cast<double>(top_[w]) - min_g_[w] - (ax + ay) * step_reach);
      out_.step_m[w] = static_cast<float>(step);
      const double slope = out_.slope_deg[w];
      if (step > step_max)
      {
        cls = CellClass::kStep;
        cost = kInfF;
      }
      else if (slope > tip)
      {
        cls = CellClass::kSlope;
        cost = kInfF;
      }
      else
      {
        cls = CellClass::kFree;
        cost = static_cast<float>(params_.slope_weight * slope / tip + params_.step_weight * step / step_max +
                                  params_.roughness_weight * out_.roughness_m[w] / params_.roughness_scale_m);
      }
    }
  }
}

}  // namespace terrain_local_planner
