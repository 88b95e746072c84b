#include "zone_segmenter.h"

#include "point_chunks.h"
#include "step_timer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace lidar_local_corrector
{
namespace
{

constexpr float kTwoPi = 6.28318530717958647692f;
constexpr float kLutPerMetre = 20.0f;               // radial look-up buckets per metre (ring edges are re-checked)
constexpr float kLayer = 0.1f, kLayerLow = -20.0f;  // z histogram of the ground height estimate [m]
constexpr int kLayers = 400;                        // layers of that histogram
constexpr int kOriginGridCells = 64;                // cells per side of the origin estimate's grid

// atan2 in [0, 2 pi) with a 7th-order minimax polynomial (|error| < 1e-5 rad): sector lookup only.
float fastAngle(float y, float x)
{
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay);
  if (mx == 0.0f)
    return 0.0f;
  const float a = std::min(ax, ay) / mx, s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  if (ay > ax)
    r = 1.57079637f - r;
  if (x < 0.0f)
    r = 3.14159274f - r;
  if (y < 0.0f)
    r = kTwoPi - r;
  return r >= kTwoPi ? 0.0f : r;
}

// Height of the plane's surface at (x, y); the plane is assumed not vertical.
float planeZ(const GroundPlane& plane, float x, float y)
{
  const float nz = std::max(plane.normal.z(), 1e-3f);
  return -(plane.normal.x() * x + plane.normal.y() * y + plane.offset) / nz;
}

}  // namespace

void ZoneSegmenter::setLayout(const GroundSegmenterParams& p)
{
  ring_first_bin_.clear();
  ring_sectors_.clear();
  ring_inner_.clear();
  ring_outer_.clear();
  int bins = 0;
  for (std::size_t z = 0; z < p.zone_rings.size(); ++z)
  {
    const float width = (p.zone_edges[z + 1] - p.zone_edges[z]) / static_cast<float>(p.zone_rings[z]);
    for (int r = 0; r < p.zone_rings[z]; ++r)
    {
      ring_first_bin_.push_back(bins);
      ring_sectors_.push_back(p.zone_sectors[z]);
      ring_inner_.push_back(p.zone_edges[z] + width * static_cast<float>(r));
      ring_outer_.push_back(p.zone_edges[z] + width * static_cast<float>(r + 1));
      bins += p.zone_sectors[z];
    }
  }
  ring_first_bin_.push_back(bins);
  ring_sector_scale_.clear();
  for (int sectors : ring_sectors_)
    ring_sector_scale_.push_back(static_cast<float>(sectors) / kTwoPi);
  // ring_lut_[b]: the ring holding radius b / kLutPerMetre (its edge may fall inside the bucket).
  const int buckets = static_cast<int>(std::ceil(p.zone_edges.back() * kLutPerMetre)) + 1;
  ring_lut_.assign(static_cast<std::size_t>(buckets), 0);
  int ring = 0;
  for (int b = 0; b < buckets; ++b)
  {
    const float r = static_cast<float>(b) / kLutPerMetre;
    while (ring + 1 < static_cast<int>(ring_outer_.size()) && r >= ring_outer_[ring])
      ++ring;
    ring_lut_[b] = ring;
  }
  effective_.assign(static_cast<std::size_t>(bins), GroundPlane());
  own_.assign(static_cast<std::size_t>(bins), GroundPlane());
  state_.assign(static_cast<std::size_t>(bins), RegionState::kNoPlane);
  bin_start_.assign(static_cast<std::size_t>(bins) + 1, 0);
  // A wedge's sector boundaries are sector boundaries in every ring, so the inner neighbour of each of
  // its regions lies in the same wedge: wedges are fitted independently.
  wedges_ = std::accumulate(ring_sectors_.begin(), ring_sectors_.end(), 0, [](int a, int b) { return std::gcd(a, b); });
  wedge_total_.assign(static_cast<std::size_t>(wedges_), 0);
  wedge_rejected_.assign(static_cast<std::size_t>(wedges_), 0);
  slot_scratch_.resize(static_cast<std::size_t>(p.num_threads));
  chunk_bins_.assign(static_cast<std::size_t>(kMaxChunks) * bins, 0);
  chunk_layers_.assign(static_cast<std::size_t>(kMaxChunks) * kLayers, 0);
}

bool ZoneSegmenter::segment(const GroundSegmenterParams& p, const std::vector<Eigen::Vector3f>& points,
                            const Eigen::Vector2f& sensor_origin, ParallelChunks& pool,
                            std::vector<std::uint8_t>& is_ground, Segmentation& result)
{
  pts_ = &points;
  is_ground_ = is_ground.data();
  StepTimer timer;
  const Eigen::Vector2f origin = estimateOrigin(p, sensor_origin);
  const float ox = origin.x(), oy = origin.y();
  result.origin_x = ox;
  result.origin_y = oy;
  binPoints(p, ox, oy, pool);
  result.timing.bin = timer.endStep();
  const float ground_z = estimateGroundZ(p);
  GroundPlane local;
  const bool found = fitLocalPlane(p, ground_z, ox, oy, local);
  result.timing.local_plane = timer.endStep();
  if (!found)
  {
    result.reason = "no ground plane near the sensor (within local_plane_radius of the origin)";
    return false;
  }
  result.plane = local;
  std::fill(wedge_total_.begin(), wedge_total_.end(), 0);
  std::fill(wedge_rejected_.begin(), wedge_rejected_.end(), 0);
  pool.run(wedges_, [&](int wedge, int slot) {
    fitWedge(p, wedge, local, ox, oy, slot_scratch_[static_cast<std::size_t>(slot)]);
  });
  result.regions_total = std::accumulate(wedge_total_.begin(), wedge_total_.end(), 0);
  result.regions_rejected = std::accumulate(wedge_rejected_.begin(), wedge_rejected_.end(), 0);
  result.timing.regions = timer.endStep();
  return true;
}

// The guess, unless auto_origin is on and fewer than auto_origin_min_fraction of the points lie in the
// first zone around it (a cloud not centred on its sensor): then the densest cell of a coarse grid,
// refined by mean shift on the near rings (they are circles around the sensor).
Eigen::Vector2f ZoneSegmenter::estimateOrigin(const GroundSegmenterParams& p, const Eigen::Vector2f& guess)
{
  const std::vector<Eigen::Vector3f>& pts = *pts_;
  const float ox = guess.x(), oy = guess.y();
  if (!p.auto_origin || pts.empty())
    return guess;
  const float r1 = p.zone_edges[1], r1_sq = r1 * r1;
  std::size_t near = 0;
  for (const Eigen::Vector3f& q : pts)
  {
    const float dx = q.x() - ox, dy = q.y() - oy;
    near += dx * dx + dy * dy < r1_sq;
  }
  if (static_cast<float>(near) >= p.auto_origin_min_fraction * static_cast<float>(pts.size()))
    return guess;
  Eigen::Vector2f lo(pts[0].x(), pts[0].y()), hi = lo;
  for (const Eigen::Vector3f& q : pts)
  {
    lo = lo.cwiseMin(q.head<2>());
    hi = hi.cwiseMax(q.head<2>());
  }
  const int cells = kOriginGridCells;
  const Eigen::Vector2f cell = ((hi - lo) / cells).cwiseMax(Eigen::Vector2f(1e-3f, 1e-3f));
  origin_grid_.assign(cells * cells, 0);
  for (const Eigen::Vector3f& q : pts)
  {
    const int cx = std::min(cells - 1, static_cast<int>((q.x() - lo.x()) / cell.x()));
    const int cy = std::min(cells - 1, static_cast<int>((q.y() - lo.y()) / cell.y()));
    ++origin_grid_[cy * cells + cx];
  }
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 20000);  // a subsample suffices
  const int best = static_cast<int>(std::max_element(origin_grid_.begin(), origin_grid_.end()) - origin_grid_.begin());
  Eigen::Vector2f c = lo + Eigen::Vector2f((best % cells + 0.5f) * cell.x(), (best / cells + 0.5f) * cell.y());
  for (int it = 0; it < 10; ++it)
  {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (std::size_t i = 0; i < pts.size(); i += stride)
    {
      const Eigen::Vector3f& q = pts[i];
      if ((q.head<2>() - c).squaredNorm() < r1_sq)
      {
        sum += q.head<2>().cast<double>();
        ++n;
      }
    }
    if (n == 0)
      break;
    c = (sum / n).cast<float>();
  }
  return c;
}

// Counting sort of the points into regions: binned_ holds each region's points contiguously, in input
// order within a region. Each chunk counts its points per region, then writes them behind the points of
// the chunks before it: the order is the one of a single pass, whatever the number of threads. Points
// nearer than min_range (the vehicle itself, and the (0, 0, 0) no-return points some drivers emit) and
// beyond max_range are in no region: they stay non-ground.
void ZoneSegmenter::binPoints(const GroundSegmenterParams& p, float ox, float oy, ParallelChunks& pool)
{
  const std::vector<Eigen::Vector3f>& pts = *pts_;
  const std::size_t n = pts.size(), bins = bin_start_.size() - 1;
  bin_of_.resize(n);
  const float r_lo = std::max(p.min_range, p.zone_edges.front());
  const float r_hi = std::min(p.max_range, p.zone_edges.back());
  const int buckets = static_cast<int>(ring_lut_.size());
  const int chunks = pointChunks(n);
  pool.run(chunks, [&](int c, int) {
    int* counts = chunk_bins_.data() + static_cast<std::size_t>(c) * bins;
    int* layers = chunk_layers_.data() + static_cast<std::size_t>(c) * kLayers;
    std::fill(counts, counts + bins, 0);
    std::fill(layers, layers + kLayers, 0);
    for (std::size_t i = chunkBegin(n, chunks, c), end = chunkBegin(n, chunks, c + 1); i < end; ++i)
    {
      const float dx = pts[i].x() - ox, dy = pts[i].y() - oy;
      const float r = std::sqrt(dx * dx + dy * dy);
      bin_of_[i] = -1;
      if (r < r_lo || r >= r_hi)
        continue;
      if (r <= p.local_plane_radius)
      {  // z layers near the sensor, for estimateGroundZ
        const int layer = static_cast<int>((pts[i].z() - kLayerLow) * (1.0f / kLayer));
        if (layer >= 0 && layer < kLayers)
          ++layers[layer];
      }
      // Ring from the radial look-up table, corrected at a ring edge inside the bucket.
      int ring = ring_lut_[std::min(buckets - 1, static_cast<int>(r * kLutPerMetre))];
      if (r >= ring_outer_[ring])
        ++ring;
      const int sectors = ring_sectors_[ring];
      const int sector = std::min(sectors - 1, static_cast<int>(fastAngle(dy, dx) * ring_sector_scale_[ring]));
      bin_of_[i] = ring_first_bin_[ring] + sector;
      ++counts[bin_of_[i]];
    }
  });
  // Region offsets, and each chunk's write cursor in every region (the counts become the cursors).
  z_layers_.assign(kLayers, 0);
  bin_start_[0] = 0;
  for (std::size_t b = 0; b < bins; ++b)
  {
    int offset = bin_start_[b];
    for (int c = 0; c < chunks; ++c)
    {
      int& count = chunk_bins_[static_cast<std::size_t>(c) * bins + b];
      const int points = count;
      count = offset;
      offset += points;
    }
    bin_start_[b + 1] = offset;
  }
  for (int c = 0; c < chunks; ++c)
    for (int k = 0; k < kLayers; ++k)
      z_layers_[k] += chunk_layers_[static_cast<std::size_t>(c) * kLayers + k];
  binned_.resize(static_cast<std::size_t>(bin_start_.back()));
  pool.run(chunks, [&](int c, int) {
    int* cursor = chunk_bins_.data() + static_cast<std::size_t>(c) * bins;
    const int* region = bin_of_.data();  // locals: the stores below cannot move them
    const Eigen::Vector3f* in = pts.data();
    BinnedPoint* out = binned_.data();
    for (std::size_t i = chunkBegin(n, chunks, c), end = chunkBegin(n, chunks, c + 1); i < end; ++i)
    {
      if (region[i] < 0)
        continue;
      out[cursor[region[i]]++] = { in[i].x(), in[i].y(), in[i].z(), static_cast<std::int32_t>(i) };
    }
  });
}

// The lowest 0.1 m layer holding auto_ground_min_fraction of the near points (sparse outliers below it).
float ZoneSegmenter::estimateGroundZ(const GroundSegmenterParams& p) const
{
  if (!p.auto_ground_z)
    return p.ground_z_nominal;
  int near = 0;
  for (int count : z_layers_)
    near += count;
  const int need = std::max(1, static_cast<int>(p.auto_ground_min_fraction * static_cast<float>(near)));
  for (int k = 0; k + 1 < kLayers; ++k)
  {
    if (z_layers_[k] + z_layers_[k + 1] >= need)
      return kLayerLow + kLayer * static_cast<float>(k + 1);
  }
  return p.ground_z_nominal;
}

// GPF (least-squares fits, no RANSAC) on the points near the sensor, outliers below
// ground_z - below_ground_margin and above ground_z + max_point_height excluded.
bool ZoneSegmenter::fitLocalPlane(const GroundSegmenterParams& p, float ground_z, float ox, float oy,
                                  GroundPlane& plane)
{
  const float z_min = ground_z - p.below_ground_margin, z_max = ground_z + p.max_point_height;
  // The binned points of the rings that start inside local_plane_radius (contiguous in memory); only
  // the rings that reach beyond it (the last one) need the range of each point.
  int end_ring = 0, check_ring = 0;
  while (end_ring < static_cast<int>(ring_inner_.size()) && ring_inner_[end_ring] < p.local_plane_radius)
    ++end_ring;
  while (check_ring < end_ring && ring_outer_[check_ring] <= p.local_plane_radius)
    ++check_ring;
  const int k_end = bin_start_[ring_first_bin_[end_ring]];
  const int k_check = bin_start_[ring_first_bin_[check_ring]];
  local_points_.resize(static_cast<std::size_t>(k_end));
  lowest_.reset(p.num_lpr);
  int n = 0;
  for (int k = 0; k < k_end; ++k)
  {
    const BinnedPoint& b = binned_[static_cast<std::size_t>(k)];
    const float z = b.z;
    if (z < z_min || z > z_max)
      continue;
    if (k >= k_check)
    {
      const float dx = b.x - ox, dy = b.y - oy;
      if (std::sqrt(dx * dx + dy * dy) > p.local_plane_radius)
        continue;  // as binPoints measures it
    }
    local_points_.x[n] = b.x;
    local_points_.y[n] = b.y;
    local_points_.z[n] = z;
    ++n;
    lowest_.add(z);
  }
  local_points_.resize(static_cast<std::size_t>(n));
  if (n < 3)
    return false;
  const float lpr = lowest_.mean();
  const Eigen::Vector3f pivot(ox, oy, lpr);
  GroundPlane horizontal;  // height above it = z: the seeds are the points below lpr + seed_threshold
  PlaneMoments moments(pivot);
  moments.addBand(local_points_, 0, n, horizontal, -std::numeric_limits<float>::infinity(), lpr + p.seed_threshold);
  for (int it = 0; it < p.num_iterations; ++it)
  {
    if (!moments.fit(plane))
      return false;
    moments = PlaneMoments(pivot);
    moments.addBand(local_points_, 0, n, plane, -p.distance_threshold,
                    p.distance_threshold);  // |n.x + d| < tau (eq. 3)
    plane.inliers = moments.n;
  }
  return plane.valid && moments.n >= 3;
}

// The regions of one azimuth wedge, ring by ring outwards: each region's reference is its inner
// neighbour (the region of the ring inside at the same azimuth), the local plane for the first ring.
void ZoneSegmenter::fitWedge(const GroundSegmenterParams& p, int wedge, const GroundPlane& local, float ox, float oy,
                             SlotScratch& scratch)
{
  const int rings = static_cast<int>(ring_sectors_.size());
  for (int ring = 0; ring < rings; ++ring)
  {
    const int sectors = ring_sectors_[ring], per_wedge = sectors / wedges_;
    for (int s = wedge * per_wedge; s < (wedge + 1) * per_wedge; ++s)
    {
      const float angle = sectorAngle(ring, s);
      const Eigen::Vector2f c = regionCentre(ring, s, ox, oy);
      const GroundPlane* ref = &local;
      float spacing = 0.0f;  // distance from the reference region's centre [m] (0: the local plane
                             // was fitted over the first ring itself)
      if (ring > 0)
      {
        spacing = ringRadius(ring) - ringRadius(ring - 1);
        const int inner = ring_sectors_[ring - 1];
        const int is = std::min(inner - 1, static_cast<int>(angle / kTwoPi * static_cast<float>(inner)));
        ref = &effective_[ring_first_bin_[ring - 1] + is];
      }
      fitRegion(p, ring_first_bin_[ring] + s, *ref, c.x(), c.y(), spacing, scratch, wedge);
    }
    acceptLaterally(p, ring, wedge * per_wedge, (wedge + 1) * per_wedge, ox, oy, scratch, wedge);
  }
}

float ZoneSegmenter::ringRadius(int ring) const
{
  return 0.5f * (ring_inner_[ring] + ring_outer_[ring]);
}

float ZoneSegmenter::sectorAngle(int ring, int s) const
{
  return (static_cast<float>(s) + 0.5f) * kTwoPi / static_cast<float>(ring_sectors_[ring]);
}

Eigen::Vector2f ZoneSegmenter::regionCentre(int ring, int s, float ox, float oy) const
{
  const float rc = ringRadius(ring), angle = sectorAngle(ring, s);
  return { ox + rc * std::cos(angle), oy + rc * std::sin(angle) };
}

// A region rejected against its inner neighbour (whose plane may be one it only carried from farther
// in, behind a wall or an empty region, or a bank the ring inside has not yet bent into) is checked
// again against an accepted neighbour of the same ring: the same tests, the arc between the two
// centres as the spacing. Ground then needs to agree with one accepted neighbour, radial or lateral.
// Sweeps repeat until nothing changes, so acceptance spreads along the ring, before the next ring
// takes these planes as references. Only sectors of this wedge (wedges are fitted in parallel).
void ZoneSegmenter::acceptLaterally(const GroundSegmenterParams& p, int ring, int s_begin, int s_end, float ox,
                                    float oy, SlotScratch& scratch, int wedge)
{
  const int first_bin = ring_first_bin_[ring];
  const float spacing = ringRadius(ring) * kTwoPi / static_cast<float>(ring_sectors_[ring]);  // the arc between centres
  for (bool changed = true; changed;)
  {
    changed = false;
    for (int s = s_begin; s < s_end; ++s)
    {
      const int bin = first_bin + s;
      if (state_[bin] != RegionState::kRejected)
        continue;
      const Eigen::Vector2f c = regionCentre(ring, s, ox, oy);
      for (int nb : { s - 1, s + 1 })
      {
        if (nb < s_begin || nb >= s_end || state_[first_bin + nb] != RegionState::kAccepted ||
            !agrees(p, own_[bin], effective_[first_bin + nb], c.x(), c.y(), spacing))
          continue;
        state_[bin] = RegionState::kAccepted;
        effective_[bin] = own_[bin];
        const int first = bin_start_[bin], count = bin_start_[bin + 1] - first;
        scratch.region.resize(static_cast<std::size_t>(count));
        for (int j = 0; j < count; ++j)
          scratch.region.set(static_cast<std::size_t>(j), binned_[static_cast<std::size_t>(first + j)].point());
        labelRegion(p, first, scratch.region, count, own_[bin]);
        --wedge_rejected_[wedge];
        changed = true;
        break;
      }
    }
  }
}

// The checks of a region plane against a reference plane, at the region centre (cx, cy), spacing
// metres apart: tilt, normal change, height jump or drop (both limits grow with the spacing).
bool ZoneSegmenter::agrees(const GroundSegmenterParams& p, const GroundPlane& plane, const GroundPlane& ref, float cx,
                           float cy, float spacing)
{
  const float bend = p.max_grade_change * spacing;
  const float jump = planeZ(plane, cx, cy) - planeZ(ref, cx, cy);
  return plane.valid && plane.inliers >= 3 && std::acos(std::min(1.0f, plane.normal.z())) <= p.max_region_tilt &&
         std::acos(std::min(1.0f, plane.normal.dot(ref.normal))) <= p.max_normal_change &&
         jump <= p.max_height_jump + bend && jump >= -(p.max_height_drop + bend);
}

// Fits the region's plane from its lowest points (outliers below the reference excluded), checks it
// against the reference (inner neighbour) plane, and labels the region's points. The first pass copies
// the region into the thread's scratch (structure of arrays, in L1); then one pass per step (LPR, seed
// fit, refits, labels), no sort.
void ZoneSegmenter::fitRegion(const GroundSegmenterParams& p, int bin, const GroundPlane& ref, float cx, float cy,
                              float spacing, SlotScratch& scratch, int wedge)
{
  const int first = bin_start_[bin], count = bin_start_[bin + 1] - first;
  effective_[bin] = ref;
  state_[bin] = RegionState::kNoPlane;
  if (count == 0)
    return;
  ++wedge_total_[wedge];
  const float bend = p.max_grade_change * spacing;
  const float floor = -std::min(p.below_ground_margin, p.max_height_drop + bend);  // deeper: never seeds
  LowestValues& lowest = scratch.lowest;
  SoaPoints& region = scratch.region;
  region.resize(static_cast<std::size_t>(count));
  lowest.reset(p.region_num_lpr);
  int candidates = 0;  // points above the floor: below-ground outliers and pit floors never seed
  for (int j = 0; j < count; ++j)
  {
    const Eigen::Vector3f q = binned_[static_cast<std::size_t>(first + j)].point();
    region.set(static_cast<std::size_t>(j), q);
    const float h = ref.height(q);
    if (h > floor)
    {
      lowest.add(h);
      ++candidates;
    }
  }
  bool accepted = false, labelled = false;  // labelled: is_ground_ already holds this plane's band
  GroundPlane plane;
  if (candidates >= p.region_min_points)
  {
    const Eigen::Vector3f pivot = region.point(0);
    PlaneMoments moments(pivot);
    moments.addBand(region, 0, count, ref, floor, lowest.mean() + p.region_seed_threshold);  // the seeds
    for (int it = 0; it < p.region_num_iterations && moments.fit(plane); ++it)
    {
      if (it + 1 == p.region_num_iterations)
      {  // the last plane labels instead of seeding a next fit
        plane.inliers = labelRegion(p, first, region, count, plane);
        labelled = true;
      }
      else
      {
        moments = PlaneMoments(pivot);
        moments.addBand(region, 0, count, plane, -p.region_below_threshold, p.region_distance_threshold);
        plane.inliers = moments.n;
      }
    }
    accepted = agrees(p, plane, ref, cx, cy, spacing);
    if (!accepted)
      ++wedge_rejected_[wedge];
    own_[bin] = plane;
    state_[bin] = accepted ? RegionState::kAccepted : RegionState::kRejected;
  }
  if (accepted)
    effective_[bin] = plane;
  if (accepted && labelled)
    return;
  labelRegion(p, first, region, count, effective_[bin]);
}

// Labels a region's points (region: the scratch copy of binned_[first, first + count)) by their height
// above plane (the ground band of eq. 3, asymmetric); returns how many are ground.
int ZoneSegmenter::labelRegion(const GroundSegmenterParams& p, int first, const SoaPoints& region, int count,
                               const GroundPlane& plane)
{
  int ground = 0;
  for (int j = 0; j < count; ++j)
  {
    const float h = plane.height(region.point(static_cast<std::size_t>(j)));
    const bool in = h < p.region_distance_threshold && h > -p.region_below_threshold;
    is_ground_[static_cast<std::size_t>(binned_[static_cast<std::size_t>(first + j)].index)] = in;
    ground += in;
  }
  return ground;
}

}  // namespace lidar_local_corrector
