#include "lidar_local_corrector/ground_segmenter.h"

#include "lidar_local_corrector/parallel_chunks.h"

#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector {

namespace {

constexpr float kTwoPi = 6.28318530717958647692f;
constexpr float kLutPerMetre = 20.0f;
constexpr float kLayer = 0.1f, kLayerLow = -20.0f;  // z histogram of the ground height estimate [m]
constexpr int kLayers = 400;  // radial look-up buckets per metre (ring edges are re-checked)

// Structure-of-arrays points (x, y, z each contiguous), so that plane heights and moments are
// computed a packet of kLanes points at a time. Packets are GCC/Clang vector types: SSE on x86-64,
// NEON on ARM, plain scalars elsewhere; their comparisons give lane masks (-1 / 0), so the ground
// band test has no branch (Eigen's Array4f evaluates `&&` and select() lane by lane, with branches).
// Every array holds kLanes - 1 zeros beyond the points: the last packet of a range is loaded whole
// and its extra lanes are masked out (zeros: finite, so masking them gives exact zeros).
typedef float Packet __attribute__((vector_size(16)));
typedef std::int32_t PacketMask __attribute__((vector_size(16)));
constexpr int kLanes = 4;
constexpr int kBlock = 256;  // points per float partial sum before it is added into the double sums
constexpr std::size_t kChunkPoints = 16384;  // points per chunk of a parallel pass (at least)
constexpr int kMaxChunks = 8;                // chunks of a parallel pass over the points (at most)

// Seconds since `since`, and `since` moved to now: the step timings of a Segmentation.
double lap(std::chrono::steady_clock::time_point& since) {
  const auto now = std::chrono::steady_clock::now();
  const double seconds = std::chrono::duration<double>(now - since).count();
  since = now;
  return seconds;
}

// Chunks of a pass over n points: contiguous ranges, chunk c is [n c / chunks, n (c + 1) / chunks).
int pointChunks(std::size_t n) { return static_cast<int>(std::clamp<std::size_t>(n / kChunkPoints, 1, kMaxChunks)); }
std::size_t chunkBegin(std::size_t n, int chunks, int c) { return n * static_cast<std::size_t>(c) / chunks; }

Packet loadPacket(const float* p) {
  Packet v;
  std::memcpy(&v, p, sizeof(v));  // unaligned load
  return v;
}

double laneSum(const Packet& v) {
  return static_cast<double>(v[0]) + static_cast<double>(v[1]) + static_cast<double>(v[2]) +
         static_cast<double>(v[3]);
}

struct SoaPoints {
  std::vector<float> x, y, z;
  void resize(std::size_t n) {  // never shrinks the capacity: no allocation once grown
    for (std::vector<float>* v : {&x, &y, &z}) {
      v->resize(n + kLanes - 1);
      std::fill(v->begin() + static_cast<long>(n), v->end(), 0.0f);
    }
  }
  void set(std::size_t k, const Eigen::Vector3f& q) {
    x[k] = q.x();
    y[k] = q.y();
    z[k] = q.z();
  }
  Eigen::Vector3f point(std::size_t k) const { return {x[k], y[k], z[k]}; }
};

// Accumulates the first and second moments of points about a pivot (one pass, no copy); plane =
// eigenvector of the smallest eigenvalue of their covariance. Moments about a pivot inside the
// points (not the origin) keep float partial sums exact to micrometres; the sums are double.
struct PlaneAccumulator {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  double sx = 0.0, sy = 0.0, sz = 0.0;                                // sums of x, y, z - pivot
  double xx = 0.0, xy = 0.0, xz = 0.0, yy = 0.0, yz = 0.0, zz = 0.0;  // sums of their products
  int n = 0;

  PlaneAccumulator() = default;
  explicit PlaneAccumulator(const Eigen::Vector3f& p) : pivot(p.cast<double>()) {}

  void add(const Eigen::Vector3f& p) {
    const Eigen::Vector3d q = p.cast<double>() - pivot;
    sx += q.x();
    sy += q.y();
    sz += q.z();
    xx += q.x() * q.x();
    xy += q.x() * q.y();
    xz += q.x() * q.z();
    yy += q.y() * q.y();
    yz += q.y() * q.z();
    zz += q.z() * q.z();
    ++n;
  }

  // Adds the points k in [first, last) whose height above `plane` lies in (lo, hi), a packet at a
  // time without a branch (the band test is data dependent). The heights are computed as
  // GroundPlane::height does, so the same points pass as in a scalar loop.
  void addBand(const SoaPoints& pts, int first, int last, const GroundPlane& plane, float lo, float hi) {
    const float a = plane.normal.x(), b = plane.normal.y(), c = plane.normal.z(), e = plane.offset;
    const float px = static_cast<float>(pivot.x()), py = static_cast<float>(pivot.y()),
                pz = static_cast<float>(pivot.z());
    const Packet lane = {0.0f, 1.0f, 2.0f, 3.0f}, one = {1.0f, 1.0f, 1.0f, 1.0f};
    const PacketMask one_bits = (PacketMask)one;  // vector casts reinterpret the bits
    for (int block = first; block < last; block += kBlock) {
      const int end = std::min(last, block + kBlock);
      Packet m[10] = {};
      for (int k = block; k < end; k += kLanes) {
        const Packet x = loadPacket(pts.x.data() + k), y = loadPacket(pts.y.data() + k),
                     z = loadPacket(pts.z.data() + k);
        const Packet h = a * x + b * y + c * z + e;
        const PacketMask in = (h > lo) & (h < hi) & (lane < static_cast<float>(end - k));
        const Packet w = (Packet)(in & one_bits);  // 1 in the band, else 0
        const Packet dx = x - px, dy = y - py, dz = z - pz;
        const Packet wx = w * dx, wy = w * dy, wz = w * dz;
        m[0] += w;
        m[1] += wx;
        m[2] += wy;
        m[3] += wz;
        m[4] += wx * dx;
        m[5] += wx * dy;
        m[6] += wx * dz;
        m[7] += wy * dy;
        m[8] += wy * dz;
        m[9] += wz * dz;
      }
      n += static_cast<int>(laneSum(m[0]));  // exact: at most kBlock / kLanes per lane
      sx += laneSum(m[1]);
      sy += laneSum(m[2]);
      sz += laneSum(m[3]);
      xx += laneSum(m[4]);
      xy += laneSum(m[5]);
      xz += laneSum(m[6]);
      yy += laneSum(m[7]);
      yz += laneSum(m[8]);
      zz += laneSum(m[9]);
    }
  }

  // Covariance of the points added and their mean (absolute coordinates); n >= 1.
  Eigen::Matrix3d covariance(Eigen::Vector3d& mean) const {
    const Eigen::Vector3d m = Eigen::Vector3d(sx, sy, sz) / n;
    Eigen::Matrix3d outer;
    outer << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    mean = m + pivot;
    return outer / n - m * m.transpose();
  }

  // Least-squares plane (n.x + d = 0, eq. 3) with n.z >= 0; false when degenerate.
  bool fit(GroundPlane& plane) const {
    if (n < 3) return false;
    Eigen::Vector3d mean;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance(mean));
    if (solver.info() != Eigen::Success) return false;
    Eigen::Vector3d normal = solver.eigenvectors().col(0);
    if (!normal.allFinite() || normal.norm() < 0.5) return false;
    if (normal.z() < 0.0) normal = -normal;
    plane.normal = normal.normalized().cast<float>();
    plane.offset = static_cast<float>(-normal.normalized().dot(mean));
    plane.valid = true;
    return true;
  }

  // The second-largest spread of the points is not ~0 (they span a plane, not a line or a point).
  bool spansPlane() const {
    if (n < 3) return false;
    Eigen::Vector3d mean;
    const Eigen::Vector3d ev =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance(mean), Eigen::EigenvaluesOnly).eigenvalues();
    return ev.allFinite() && ev[1] > 1e-6;
  }
};

// The k smallest values of a stream, in a max-heap of k: once it is full, a value above its top costs
// one comparison. The low point references (mean of the N lowest) without copying or sorting the
// points. The heap's storage is kept between uses (reset() allocates only on the first use).
class LowestK {
 public:
  void reset(int k) {
    k_ = static_cast<std::size_t>(std::max(k, 1));
    heap_.clear();
    heap_.reserve(k_);
  }
  void add(float v) {
    if (heap_.size() < k_) {
      heap_.push_back(v);  // within the reserved capacity
      std::push_heap(heap_.begin(), heap_.end());
    } else if (v < heap_.front()) {
      std::pop_heap(heap_.begin(), heap_.end());
      heap_.back() = v;
      std::push_heap(heap_.begin(), heap_.end());
    }
  }
  bool empty() const { return heap_.empty(); }
  // Mean of the min(k, values added) smallest values; not empty().
  float mean() const {
    double sum = 0.0;
    for (float v : heap_) sum += v;
    return static_cast<float>(sum / static_cast<double>(heap_.size()));
  }

 private:
  std::vector<float> heap_;
  std::size_t k_ = 1;
};

// atan2 in [0, 2 pi) with a 7th-order minimax polynomial (|error| < 1e-5 rad): sector lookup only.
float fastAngle(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = std::min(ax, ay) / mx, s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0.0f) r = 3.14159274f - r;
  if (y < 0.0f) r = kTwoPi - r;
  return r >= kTwoPi ? 0.0f : r;
}

// Height of the plane's surface at (x, y); the plane is assumed not vertical.
float planeZ(const GroundPlane& plane, float x, float y) {
  const float nz = std::max(plane.normal.z(), 1e-3f);
  return -(plane.normal.x() * x + plane.normal.y() * y + plane.offset) / nz;
}

}  // namespace

SegmentationMode parseSegmentationMode(const std::string& name) {
  if (name == "paper") return SegmentationMode::PAPER;
  if (name == "robust") return SegmentationMode::ROBUST;
  throw std::invalid_argument("unknown segmentation mode '" + name + "': use 'paper' or 'robust'");
}

std::string toString(SegmentationMode mode) { return mode == SegmentationMode::PAPER ? "paper" : "robust"; }

CloudView CloudView::fromPcl(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  CloudView v;
  v.data = cloud.empty() ? nullptr : reinterpret_cast<const std::uint8_t*>(cloud.points.data());
  v.size = cloud.size();
  v.point_step = sizeof(pcl::PointXYZ);
  v.x_offset = offsetof(pcl::PointXYZ, x);
  v.y_offset = offsetof(pcl::PointXYZ, y);
  v.z_offset = offsetof(pcl::PointXYZ, z);
  return v;
}

CloudView CloudView::fromXyzArray(const float* xyz, std::size_t n, std::size_t floats_per_point) {
  CloudView v;
  v.data = reinterpret_cast<const std::uint8_t*>(xyz);
  v.size = xyz ? n : 0;
  v.point_step = floats_per_point * sizeof(float);
  return v;
}

std::string validate(const GroundSegmenterParams& p) {
  std::ostringstream err;
  auto positive = [&err](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) err << name << " must be a finite number > 0 (got " << v << "); ";
  };
  if (p.num_lpr < 1) err << "num_lpr must be >= 1 (got " << p.num_lpr << "); ";
  positive("seed_threshold", p.seed_threshold);
  positive("distance_threshold", p.distance_threshold);
  if (p.num_iterations < 1) err << "num_iterations must be >= 1; ";
  if (p.ransac_max_iterations < 1) err << "ransac_max_iterations must be >= 1; ";
  positive("ransac_threshold", p.ransac_threshold);
  if (p.min_points < 3) err << "min_points must be >= 3; ";
  if (!std::isfinite(p.ground_z_nominal)) err << "ground_z_nominal must be finite; ";
  positive("below_ground_margin", p.below_ground_margin);
  positive("max_point_height", p.max_point_height);
  if (!(p.auto_ground_min_fraction > 0.0f && p.auto_ground_min_fraction < 1.0f))
    err << "auto_ground_min_fraction must be in (0, 1); ";
  if (!(p.auto_origin_min_fraction >= 0.0f && p.auto_origin_min_fraction < 1.0f))
    err << "auto_origin_min_fraction must be in [0, 1); ";
  if (!(p.min_range >= 0.0f) || !(p.max_range > p.min_range)) err << "need 0 <= min_range < max_range; ";
  const std::size_t zones = p.zone_rings.size();
  if (zones == 0 || p.zone_sectors.size() != zones || p.zone_edges.size() != zones + 1) {
    err << "zone_edges needs one more entry than zone_rings and zone_sectors (same length, >= 1); ";
  } else {
    for (std::size_t z = 0; z < zones; ++z) {
      if (!(p.zone_edges[z + 1] > p.zone_edges[z])) err << "zone_edges must increase; ";
      if (p.zone_rings[z] < 1 || p.zone_sectors[z] < 1) err << "zone_rings/zone_sectors must be >= 1; ";
    }
  }
  if (p.region_num_lpr < 1) err << "region_num_lpr must be >= 1; ";
  positive("region_seed_threshold", p.region_seed_threshold);
  positive("region_distance_threshold", p.region_distance_threshold);
  if (!(p.region_below_threshold >= 0.0f)) err << "region_below_threshold must be >= 0 m; ";
  if (p.region_num_iterations < 1) err << "region_num_iterations must be >= 1; ";
  if (p.region_min_points < 3) err << "region_min_points must be >= 3; ";
  positive("max_region_tilt", p.max_region_tilt);
  positive("max_height_jump", p.max_height_jump);
  positive("max_height_drop", p.max_height_drop);
  if (!(p.max_grade_change >= 0.0f)) err << "max_grade_change must be >= 0 m/m; ";
  positive("max_normal_change", p.max_normal_change);
  positive("local_plane_radius", p.local_plane_radius);
  if (p.num_threads < 1 || p.num_threads > 64) err << "num_threads must be in [1, 64] (got " << p.num_threads << "); ";
  return err.str();
}

// ---------------------------------------------------------------------------------------------------
struct GroundSegmenter::Impl {
  // Per call, reused between calls (cleared, never shrunk).
  std::vector<Eigen::Vector3f> pts;  // finite points
  std::vector<int> input_index;      // input index of each finite point
  std::vector<std::uint8_t> is_ground;
  LowestK lowest;                    // scratch: the lowest points of a low point reference
  std::unique_ptr<ParallelChunks> pool = std::make_unique<ParallelChunks>(1);
  struct SlotScratch {               // per thread of the pool
    LowestK lowest;                  // a region's LPR
    SoaPoints region;                // a region's points, structure of arrays for PlaneAccumulator
  };
  std::vector<SlotScratch> slot_scratch;
  // Per chunk of a parallel pass: points kept, NaN/inf inputs, region counts then write cursors
  // (chunks x regions), z layers (chunks x kLayers); per wedge: regions fitted and rejected.
  std::vector<std::size_t> chunk_kept;
  std::vector<std::vector<int>> chunk_invalid;
  std::vector<int> chunk_bins, chunk_layers;
  std::vector<int> wedge_total, wedge_rejected;
  int wedges = 1;                    // azimuth wedges of the regions: gcd of the ring sector counts
  pcl::PointCloud<pcl::PointXYZ>::Ptr seed_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::Indices inliers;              // RANSAC inliers of the last fit
  // Robust mode: region layout, counting-sort bins, per-region effective planes.
  std::vector<int> bin_of;           // region of each finite point (-1: outside the zones)
  std::vector<int> bin_start;        // counting sort offsets (size regions + 1)
  // A point sorted into its region: one 16-byte record, so the counting sort writes one stream per
  // region (not four: x, y, z, index), the cost of the sort on a cold cache.
  struct BinnedPoint {
    float x, y, z;
    std::int32_t index;  // into pts
    Eigen::Vector3f point() const { return {x, y, z}; }
  };
  std::vector<BinnedPoint> binned;   // the points sorted by region (contiguous per region)
  SoaPoints local_points;            // candidates of the local plane
  std::vector<GroundPlane> effective;// plane used to label each region
  std::vector<int> ring_first_bin;   // first region of each global ring
  std::vector<int> ring_sectors;     // sectors of each global ring
  std::vector<float> ring_inner, ring_outer;
  std::vector<float> ring_sector_scale;  // sectors / 2 pi of each ring
  std::vector<int> ring_lut;             // radial bucket -> ring
  std::vector<int> zone_first_ring;
  std::vector<int> histogram;        // origin estimate grid
  std::vector<int> z_layers;         // z histogram near the sensor (filled by binPoints)
  Segmentation result;

  void layout(const GroundSegmenterParams& p);
  void collect(const CloudView& cloud, const Eigen::Affine3f* to_target);
  void finish();
  bool paper(const GroundSegmenterParams& p);
  bool robust(const GroundSegmenterParams& p);
  bool fitRansac(const GroundSegmenterParams& p, GroundPlane& plane);
  void estimateOrigin(const GroundSegmenterParams& p, float& ox, float& oy);
  float estimateGroundZ(const GroundSegmenterParams& p);  // after binPoints (uses z_layers)
  bool localPlane(const GroundSegmenterParams& p, float ground_z, GroundPlane& plane);
  void binPoints(const GroundSegmenterParams& p, float ox, float oy);
  void fitWedge(const GroundSegmenterParams& p, int wedge, const GroundPlane& local, SlotScratch& scratch);
  void fitRegion(const GroundSegmenterParams& p, int bin, const GroundPlane& ref, float cx, float cy,
                 float spacing, SlotScratch& scratch, int wedge);
  int labelRegion(const GroundSegmenterParams& p, int first, const SoaPoints& region, int count,
                  const GroundPlane& plane);
};

void GroundSegmenter::Impl::layout(const GroundSegmenterParams& p) {
  ring_first_bin.clear();
  ring_sectors.clear();
  ring_inner.clear();
  ring_outer.clear();
  zone_first_ring.clear();
  int bins = 0;
  for (std::size_t z = 0; z < p.zone_rings.size(); ++z) {
    zone_first_ring.push_back(static_cast<int>(ring_first_bin.size()));
    const float width = (p.zone_edges[z + 1] - p.zone_edges[z]) / static_cast<float>(p.zone_rings[z]);
    for (int r = 0; r < p.zone_rings[z]; ++r) {
      ring_first_bin.push_back(bins);
      ring_sectors.push_back(p.zone_sectors[z]);
      ring_inner.push_back(p.zone_edges[z] + width * static_cast<float>(r));
      ring_outer.push_back(p.zone_edges[z] + width * static_cast<float>(r + 1));
      bins += p.zone_sectors[z];
    }
  }
  ring_first_bin.push_back(bins);
  ring_sector_scale.clear();
  for (int sectors : ring_sectors) ring_sector_scale.push_back(static_cast<float>(sectors) / kTwoPi);
  // ring_lut[b]: the ring holding radius b / kLutPerMetre (its edge may fall inside the bucket).
  const int buckets = static_cast<int>(std::ceil(p.zone_edges.back() * kLutPerMetre)) + 1;
  ring_lut.assign(static_cast<std::size_t>(buckets), 0);
  int ring = 0;
  for (int b = 0; b < buckets; ++b) {
    const float r = static_cast<float>(b) / kLutPerMetre;
    while (ring + 1 < static_cast<int>(ring_outer.size()) && r >= ring_outer[ring]) ++ring;
    ring_lut[b] = ring;
  }
  effective.assign(static_cast<std::size_t>(bins), GroundPlane());
  bin_start.assign(static_cast<std::size_t>(bins) + 1, 0);
  // A wedge's sector boundaries are sector boundaries in every ring, so the inner neighbour of each of
  // its regions lies in the same wedge: wedges are fitted independently.
  wedges = std::accumulate(ring_sectors.begin(), ring_sectors.end(), 0, [](int a, int b) { return std::gcd(a, b); });
  wedge_total.assign(static_cast<std::size_t>(wedges), 0);
  wedge_rejected.assign(static_cast<std::size_t>(wedges), 0);
  if (pool->threads() != p.num_threads) pool = std::make_unique<ParallelChunks>(p.num_threads);
  slot_scratch.resize(static_cast<std::size_t>(p.num_threads));
  chunk_bins.assign(static_cast<std::size_t>(kMaxChunks) * bins, 0);
  chunk_layers.assign(static_cast<std::size_t>(kMaxChunks) * kLayers, 0);
  chunk_kept.assign(kMaxChunks, 0);
  chunk_invalid.resize(kMaxChunks);
}

// The finite points (transformed) in input order. Each chunk packs its points at the start of its own
// range; the ranges are then closed up (only when a chunk dropped a point).
void GroundSegmenter::Impl::collect(const CloudView& cloud, const Eigen::Affine3f* to_target) {
  // pts, input_index and the ground / non-ground lists are resized, not cleared: a vector grows by value
  // initialisation (a memset of megabytes for a full cloud), and every element is written anyway.
  result.invalid.clear();
  result.plane = GroundPlane();
  result.ok = false;
  result.reason.clear();
  result.regions_total = result.regions_rejected = 0;
  result.origin_x = result.origin_y = 0.0f;
  if (cloud.data == nullptr) {
    pts.clear();
    input_index.clear();
    is_ground.clear();
    return;
  }
  // Sized for the whole cloud, then trimmed: resize never shrinks the capacity, so once the buffers
  // have grown to the cloud size nothing allocates.
  pts.resize(cloud.size);
  input_index.resize(cloud.size);
  const int chunks = pointChunks(cloud.size);
  pool->run(chunks, [&](int c, int) {
    const std::size_t begin = chunkBegin(cloud.size, chunks, c), end = chunkBegin(cloud.size, chunks, c + 1);
    std::vector<int>& invalid = chunk_invalid[static_cast<std::size_t>(c)];
    invalid.clear();
    std::size_t n = begin;
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3f q = to_target ? Eigen::Vector3f(*to_target * cloud.point(i)) : cloud.point(i);
      pts[n] = q;  // overwritten by the next point when q is not finite
      input_index[n] = static_cast<int>(i);
      if (q.allFinite()) {
        ++n;
      } else {
        invalid.push_back(static_cast<int>(i));  // rare; its capacity is kept between calls
      }
    }
    chunk_kept[static_cast<std::size_t>(c)] = n - begin;
  });
  std::size_t n = 0;
  for (int c = 0; c < chunks; ++c) {
    const std::size_t begin = chunkBegin(cloud.size, chunks, c), kept = chunk_kept[static_cast<std::size_t>(c)];
    if (n != begin) {
      std::copy(pts.begin() + begin, pts.begin() + begin + kept, pts.begin() + n);
      std::copy(input_index.begin() + begin, input_index.begin() + begin + kept, input_index.begin() + n);
    }
    n += kept;
    const std::vector<int>& invalid = chunk_invalid[static_cast<std::size_t>(c)];
    result.invalid.insert(result.invalid.end(), invalid.begin(), invalid.end());
  }
  pts.resize(n);
  input_index.resize(n);
  is_ground.assign(n, 0);
}

// Splits the finite points into ground and non-ground (in input order) with one write each: both
// lists get every index, only the matching one advances.
void GroundSegmenter::Impl::finish() {
  const std::size_t n = pts.size();
  result.ground.resize(n);
  result.nonground.resize(n);
  std::size_t ng = 0, nn = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool g = is_ground[i] != 0;
    result.ground[ng] = input_index[i];
    result.nonground[nn] = input_index[i];
    ng += g;
    nn += !g;
  }
  result.ground.resize(ng);
  result.nonground.resize(nn);
  if (result.plane.valid && result.plane.inliers == 0) result.plane.inliers = static_cast<int>(ng);
}

// ------------------------------- mode PAPER: GPF + RANSAC -----------------------------------------
// True when the points span a plane (the second-largest spread is not ~0): RANSAC on collinear or
// coincident seeds only fails, loudly.
static bool spansPlane(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  PlaneAccumulator acc;
  for (const pcl::PointXYZ& q : cloud.points) acc.add(q.getVector3fMap());
  return acc.spansPlane();
}

bool GroundSegmenter::Impl::fitRansac(const GroundSegmenterParams& p, GroundPlane& plane) {
  if (!spansPlane(*seed_cloud)) return false;
  auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(seed_cloud);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, p.ransac_threshold);
  ransac.setMaxIterations(p.ransac_max_iterations);
  if (!ransac.computeModel()) return false;
  Eigen::VectorXf raw, coeffs;
  ransac.getModelCoefficients(raw);
  ransac.getInliers(inliers);
  model->optimizeModelCoefficients(inliers, raw, coeffs);  // least squares on the RANSAC inliers
  if (coeffs.size() != 4 || !coeffs.allFinite()) coeffs = raw;
  if (coeffs.size() != 4 || !coeffs.allFinite()) return false;
  Eigen::Vector3f n = coeffs.head<3>();
  float d = coeffs[3];
  const float norm = n.norm();
  if (!(norm > 1e-6f)) return false;
  n /= norm;
  d /= norm;
  if (n.z() < 0.0f) {
    n = -n;
    d = -d;
  }
  plane.normal = n;
  plane.offset = d;
  plane.valid = true;
  return true;
}

bool GroundSegmenter::Impl::paper(const GroundSegmenterParams& p) {
  lowest.reset(p.num_lpr);
  for (const Eigen::Vector3f& q : pts) lowest.add(q.z());
  const float lpr = lowest.mean();  // low point reference: mean of the N_LPR lowest
  seed_cloud->clear();
  for (const Eigen::Vector3f& q : pts)
    if (q.z() < lpr + p.seed_threshold) seed_cloud->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  GroundPlane plane;
  for (int it = 0; it < p.num_iterations; ++it) {
    if (!fitRansac(p, plane)) {
      result.reason = "RANSAC found no plane in " + std::to_string(seed_cloud->size()) + " seeds";
      return false;
    }
    seed_cloud->clear();
    int inliers = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const bool ground = std::abs(plane.height(pts[i])) < p.distance_threshold;  // |n.x + d| < tau (eq. 3)
      is_ground[i] = ground;
      inliers += ground;
      if (ground) seed_cloud->push_back(pcl::PointXYZ(pts[i].x(), pts[i].y(), pts[i].z()));
    }
    plane.inliers = inliers;
  }
  result.plane = plane;
  return true;
}

// ------------------------------- mode ROBUST: concentric zones ------------------------------------
// Points nearer than min_range (the vehicle itself, and the (0, 0, 0) no-return points some drivers
// emit) and beyond max_range stay non-ground.
void GroundSegmenter::Impl::estimateOrigin(const GroundSegmenterParams& p, float& ox, float& oy) {
  ox = p.origin_x;
  oy = p.origin_y;
  if (!p.auto_origin || pts.empty()) return;
  const float r1 = p.zone_edges[1], r1_sq = r1 * r1;
  std::size_t near = 0;
  for (const Eigen::Vector3f& q : pts) {
    const float dx = q.x() - ox, dy = q.y() - oy;
    near += dx * dx + dy * dy < r1_sq;
  }
  if (static_cast<float>(near) >= p.auto_origin_min_fraction * static_cast<float>(pts.size())) return;
  // Densest cell of a coarse grid, then mean shift on the near rings (they are circles around the sensor).
  Eigen::Vector2f lo(pts[0].x(), pts[0].y()), hi = lo;
  for (const Eigen::Vector3f& q : pts) {
    lo = lo.cwiseMin(q.head<2>());
    hi = hi.cwiseMax(q.head<2>());
  }
  const int cells = 64;
  const Eigen::Vector2f cell = ((hi - lo) / cells).cwiseMax(Eigen::Vector2f(1e-3f, 1e-3f));
  histogram.assign(cells * cells, 0);
  for (const Eigen::Vector3f& q : pts) {
    const int cx = std::min(cells - 1, static_cast<int>((q.x() - lo.x()) / cell.x()));
    const int cy = std::min(cells - 1, static_cast<int>((q.y() - lo.y()) / cell.y()));
    ++histogram[cy * cells + cx];
  }
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 20000);  // a subsample suffices
  const int best = static_cast<int>(std::max_element(histogram.begin(), histogram.end()) - histogram.begin());
  Eigen::Vector2f c = lo + Eigen::Vector2f((best % cells + 0.5f) * cell.x(), (best / cells + 0.5f) * cell.y());
  for (int it = 0; it < 10; ++it) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (std::size_t i = 0; i < pts.size(); i += stride) {
      const Eigen::Vector3f& q = pts[i];
      if ((q.head<2>() - c).squaredNorm() < r1_sq) {
        sum += q.head<2>().cast<double>();
        ++n;
      }
    }
    if (n == 0) break;
    c = (sum / n).cast<float>();
  }
  ox = c.x();
  oy = c.y();
}

// The lowest 0.1 m layer holding auto_ground_min_fraction of the near points (sparse outliers below it).
float GroundSegmenter::Impl::estimateGroundZ(const GroundSegmenterParams& p) {
  if (!p.auto_ground_z) return p.ground_z_nominal;
  int near = 0;
  for (int count : z_layers) near += count;
  const int need = std::max(1, static_cast<int>(p.auto_ground_min_fraction * static_cast<float>(near)));
  for (int k = 0; k + 1 < kLayers; ++k) {
    if (z_layers[k] + z_layers[k + 1] >= need) return kLayerLow + kLayer * static_cast<float>(k + 1);
  }
  return p.ground_z_nominal;
}

// GPF on the points near the sensor, outliers below ground_z - below_ground_margin excluded.
bool GroundSegmenter::Impl::localPlane(const GroundSegmenterParams& p, float ground_z, GroundPlane& plane) {
  const float z_min = ground_z - p.below_ground_margin, z_max = ground_z + p.max_point_height;
  // The binned points of the rings that start inside local_plane_radius (contiguous in memory); only
  // the rings that reach beyond it (the last one) need the range of each point.
  int end_ring = 0, check_ring = 0;
  while (end_ring < static_cast<int>(ring_inner.size()) && ring_inner[end_ring] < p.local_plane_radius) ++end_ring;
  while (check_ring < end_ring && ring_outer[check_ring] <= p.local_plane_radius) ++check_ring;
  const int k_end = bin_start[ring_first_bin[end_ring]];
  const int k_check = bin_start[ring_first_bin[check_ring]];
  const float ox = result.origin_x, oy = result.origin_y;
  local_points.resize(static_cast<std::size_t>(k_end));
  lowest.reset(p.num_lpr);
  int n = 0;
  for (int k = 0; k < k_end; ++k) {
    const BinnedPoint& b = binned[static_cast<std::size_t>(k)];
    const float z = b.z;
    if (z < z_min || z > z_max) continue;
    if (k >= k_check) {
      const float dx = b.x - ox, dy = b.y - oy;
      if (std::sqrt(dx * dx + dy * dy) > p.local_plane_radius) continue;  // as binPoints measures it
    }
    local_points.x[n] = b.x;
    local_points.y[n] = b.y;
    local_points.z[n] = z;
    ++n;
    lowest.add(z);
  }
  local_points.resize(static_cast<std::size_t>(n));
  if (n < 3) return false;
  const float lpr = lowest.mean();
  const Eigen::Vector3f pivot(ox, oy, lpr);
  GroundPlane horizontal;  // height above it = z: the seeds are the points below lpr + seed_threshold
  PlaneAccumulator acc(pivot);
  acc.addBand(local_points, 0, n, horizontal, -std::numeric_limits<float>::infinity(), lpr + p.seed_threshold);
  for (int it = 0; it < p.num_iterations; ++it) {
    if (!acc.fit(plane)) return false;
    acc = PlaneAccumulator(pivot);
    acc.addBand(local_points, 0, n, plane, -p.distance_threshold, p.distance_threshold);  // |n.x + d| < tau (eq. 3)
    plane.inliers = acc.n;
  }
  return plane.valid && acc.n >= 3;
}

// Counting sort of the points into regions: binned holds each region's points contiguously, in input
// order within a region. Each chunk counts its points per region, then writes them behind the points of
// the chunks before it: the order is the one of a single pass, whatever the number of threads.
void GroundSegmenter::Impl::binPoints(const GroundSegmenterParams& p, float ox, float oy) {
  const std::size_t n = pts.size(), bins = bin_start.size() - 1;
  bin_of.resize(n);
  const float r_lo = std::max(p.min_range, p.zone_edges.front());
  const float r_hi = std::min(p.max_range, p.zone_edges.back());
  const int buckets = static_cast<int>(ring_lut.size());
  const int chunks = pointChunks(n);
  pool->run(chunks, [&](int c, int) {
    int* counts = chunk_bins.data() + static_cast<std::size_t>(c) * bins;
    int* layers = chunk_layers.data() + static_cast<std::size_t>(c) * kLayers;
    std::fill(counts, counts + bins, 0);
    std::fill(layers, layers + kLayers, 0);
    for (std::size_t i = chunkBegin(n, chunks, c), end = chunkBegin(n, chunks, c + 1); i < end; ++i) {
      const float dx = pts[i].x() - ox, dy = pts[i].y() - oy;
      const float r = std::sqrt(dx * dx + dy * dy);
      bin_of[i] = -1;
      if (r < r_lo || r >= r_hi) continue;
      if (r <= p.local_plane_radius) {  // z layers near the sensor, for estimateGroundZ
        const int layer = static_cast<int>((pts[i].z() - kLayerLow) * (1.0f / kLayer));
        if (layer >= 0 && layer < kLayers) ++layers[layer];
      }
      // Ring from the radial look-up table, corrected at a ring edge inside the bucket.
      int ring = ring_lut[std::min(buckets - 1, static_cast<int>(r * kLutPerMetre))];
      if (r >= ring_outer[ring]) ++ring;
      const int sectors = ring_sectors[ring];
      const int sector = std::min(sectors - 1, static_cast<int>(fastAngle(dy, dx) * ring_sector_scale[ring]));
      bin_of[i] = ring_first_bin[ring] + sector;
      ++counts[bin_of[i]];
    }
  });
  // Region offsets, and each chunk's write cursor in every region (the counts become the cursors).
  z_layers.assign(kLayers, 0);
  bin_start[0] = 0;
  for (std::size_t b = 0; b < bins; ++b) {
    int offset = bin_start[b];
    for (int c = 0; c < chunks; ++c) {
      int& count = chunk_bins[static_cast<std::size_t>(c) * bins + b];
      const int points = count;
      count = offset;
      offset += points;
    }
    bin_start[b + 1] = offset;
  }
  for (int c = 0; c < chunks; ++c)
    for (int k = 0; k < kLayers; ++k) z_layers[k] += chunk_layers[static_cast<std::size_t>(c) * kLayers + k];
  binned.resize(static_cast<std::size_t>(bin_start.back()));
  pool->run(chunks, [&](int c, int) {
    int* cursor = chunk_bins.data() + static_cast<std::size_t>(c) * bins;
    const int* region = bin_of.data();  // locals: the stores below cannot move them
    const Eigen::Vector3f* in = pts.data();
    BinnedPoint* out = binned.data();
    for (std::size_t i = chunkBegin(n, chunks, c), end = chunkBegin(n, chunks, c + 1); i < end; ++i) {
      if (region[i] < 0) continue;
      out[cursor[region[i]]++] = {in[i].x(), in[i].y(), in[i].z(), static_cast<std::int32_t>(i)};
    }
  });
}

// Fits the region's plane from its lowest points (outliers below the reference excluded), checks it
// against the reference (inner neighbour) plane, and labels the region's points. The first pass
// copies the region into the thread's scratch (structure of arrays, in L1); then one pass per step
// (LPR, seed fit, refits, labels), no sort.
void GroundSegmenter::Impl::fitRegion(const GroundSegmenterParams& p, int bin, const GroundPlane& ref,
                                      float cx, float cy, float spacing, SlotScratch& scratch, int wedge) {
  const int first = bin_start[bin], count = bin_start[bin + 1] - first;
  effective[bin] = ref;
  if (count == 0) return;
  ++wedge_total[wedge];
  const float bend = p.max_grade_change * spacing;
  const float floor = -std::min(p.below_ground_margin, p.max_height_drop + bend);  // deeper: never seeds
  LowestK& lowest_k = scratch.lowest;
  SoaPoints& region = scratch.region;
  region.resize(static_cast<std::size_t>(count));
  lowest_k.reset(p.region_num_lpr);
  int candidates = 0;  // points above the floor: below-ground outliers and pit floors never seed
  for (int j = 0; j < count; ++j) {
    const Eigen::Vector3f q = binned[static_cast<std::size_t>(first + j)].point();
    region.set(static_cast<std::size_t>(j), q);
    const float h = ref.height(q);
    if (h > floor) {
      lowest_k.add(h);
      ++candidates;
    }
  }
  bool accepted = false, labelled = false;  // labelled: is_ground already holds this plane's band
  GroundPlane plane;
  if (candidates >= p.region_min_points) {
    const Eigen::Vector3f pivot = region.point(0);
    PlaneAccumulator acc(pivot);
    acc.addBand(region, 0, count, ref, floor, lowest_k.mean() + p.region_seed_threshold);  // the seeds
    for (int it = 0; it < p.region_num_iterations && acc.fit(plane); ++it) {
      if (it + 1 == p.region_num_iterations) {  // the last plane labels instead of seeding a next fit
        plane.inliers = labelRegion(p, first, region, count, plane);
        labelled = true;
      } else {
        acc = PlaneAccumulator(pivot);
        acc.addBand(region, 0, count, plane, -p.region_below_threshold, p.region_distance_threshold);
        plane.inliers = acc.n;
      }
    }
    const float jump = planeZ(plane, cx, cy) - planeZ(ref, cx, cy);
    accepted = plane.valid && plane.inliers >= 3 &&
               std::acos(std::min(1.0f, plane.normal.z())) <= p.max_region_tilt &&
               std::acos(std::min(1.0f, plane.normal.dot(ref.normal))) <= p.max_normal_change &&
               jump <= p.max_height_jump + bend && jump >= -(p.max_height_drop + bend);
    if (!accepted) ++wedge_rejected[wedge];
  }
  if (accepted) effective[bin] = plane;
  if (accepted && labelled) return;
  labelRegion(p, first, region, count, effective[bin]);
}

// Labels a region's points (region: the scratch copy of binned[first, first + count)) by their height
// above plane (the ground band of eq. 3, asymmetric); returns how many are ground.
int GroundSegmenter::Impl::labelRegion(const GroundSegmenterParams& p, int first, const SoaPoints& region,
                                       int count, const GroundPlane& plane) {
  int ground = 0;
  for (int j = 0; j < count; ++j) {
    const float h = plane.height(region.point(static_cast<std::size_t>(j)));
    const bool in = h < p.region_distance_threshold && h > -p.region_below_threshold;
    is_ground[static_cast<std::size_t>(binned[static_cast<std::size_t>(first + j)].index)] = in;
    ground += in;
  }
  return ground;
}

bool GroundSegmenter::Impl::robust(const GroundSegmenterParams& p) {
  auto clock = std::chrono::steady_clock::now();
  float ox = 0.0f, oy = 0.0f;
  estimateOrigin(p, ox, oy);
  result.origin_x = ox;
  result.origin_y = oy;
  binPoints(p, ox, oy);
  result.timing.bin = lap(clock);
  const float ground_z = estimateGroundZ(p);
  GroundPlane local;
  const bool found = localPlane(p, ground_z, local);
  result.timing.local_plane = lap(clock);
  if (!found) {
    result.reason = "no ground plane near the sensor (within local_plane_radius of the origin)";
    return false;
  }
  result.plane = local;
  std::fill(wedge_total.begin(), wedge_total.end(), 0);
  std::fill(wedge_rejected.begin(), wedge_rejected.end(), 0);
  pool->run(wedges, [&](int wedge, int slot) { fitWedge(p, wedge, local, slot_scratch[static_cast<std::size_t>(slot)]); });
  result.regions_total = std::accumulate(wedge_total.begin(), wedge_total.end(), 0);
  result.regions_rejected = std::accumulate(wedge_rejected.begin(), wedge_rejected.end(), 0);
  result.timing.regions = lap(clock);
  return true;
}

// The regions of one azimuth wedge, ring by ring outwards: each region's reference is its inner
// neighbour (the region of the ring inside at the same azimuth), the local plane for the first ring.
void GroundSegmenter::Impl::fitWedge(const GroundSegmenterParams& p, int wedge, const GroundPlane& local,
                                     SlotScratch& scratch) {
  const float ox = result.origin_x, oy = result.origin_y;
  const int rings = static_cast<int>(ring_sectors.size());
  for (int ring = 0; ring < rings; ++ring) {
    const int sectors = ring_sectors[ring], per_wedge = sectors / wedges;
    const float rc = 0.5f * (ring_inner[ring] + ring_outer[ring]);
    for (int s = wedge * per_wedge; s < (wedge + 1) * per_wedge; ++s) {
      const float angle = (static_cast<float>(s) + 0.5f) * kTwoPi / static_cast<float>(sectors);
      const float cx = ox + rc * std::cos(angle), cy = oy + rc * std::sin(angle);
      const GroundPlane* ref = &local;
      float spacing = 0.0f;  // distance from the reference region's centre [m] (0: the local plane
                             // was fitted over the first ring itself)
      if (ring > 0) {
        spacing = rc - 0.5f * (ring_inner[ring - 1] + ring_outer[ring - 1]);
        const int inner = ring_sectors[ring - 1];
        const int is = std::min(inner - 1, static_cast<int>(angle / kTwoPi * static_cast<float>(inner)));
        ref = &effective[ring_first_bin[ring - 1] + is];
      }
      fitRegion(p, ring_first_bin[ring] + s, *ref, cx, cy, spacing, scratch, wedge);
    }
  }
}

// ---------------------------------------------------------------------------------------------------
GroundSegmenter::GroundSegmenter(const GroundSegmenterParams& params) : impl_(std::make_unique<Impl>()) {
  setParams(params);
}

GroundSegmenter::~GroundSegmenter() = default;

void GroundSegmenter::setParams(const GroundSegmenterParams& params) {
  const std::string err = validate(params);
  if (!err.empty()) throw std::invalid_argument("GroundSegmenterParams: " + err);
  params_ = params;
  impl_->layout(params_);
}

const Segmentation& GroundSegmenter::segment(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  return segment(CloudView::fromPcl(cloud));
}

const Segmentation& GroundSegmenter::segment(const CloudView& cloud) { return segment(cloud, nullptr); }

const Segmentation& GroundSegmenter::segment(const CloudView& cloud, const Eigen::Affine3f& to_target) {
  return segment(cloud, &to_target);
}

const std::vector<Eigen::Vector3f>& GroundSegmenter::points() const { return impl_->pts; }
const std::vector<int>& GroundSegmenter::inputIndex() const { return impl_->input_index; }
const std::vector<std::uint8_t>& GroundSegmenter::groundFlags() const { return impl_->is_ground; }

const Segmentation& GroundSegmenter::segment(const CloudView& cloud, const Eigen::Affine3f* to_target) {
  Impl& m = *impl_;
  auto clock = std::chrono::steady_clock::now();
  m.result.timing = SegmentationTiming();
  m.collect(cloud, to_target);
  Segmentation& r = m.result;
  r.timing.collect = lap(clock);
  if (static_cast<int>(m.pts.size()) < params_.min_points) {
    r.reason = "only " + std::to_string(m.pts.size()) + " finite points (min_points = " +
               std::to_string(params_.min_points) + ")";
  } else {
    r.ok = params_.mode == SegmentationMode::PAPER ? m.paper(params_) : m.robust(params_);
  }
  if (!r.ok) std::fill(m.is_ground.begin(), m.is_ground.end(), 0);
  lap(clock);  // the steps of the mode timed themselves
  m.finish();
  r.timing.finish = lap(clock);
  return r;
}

}  // namespace lidar_local_corrector
