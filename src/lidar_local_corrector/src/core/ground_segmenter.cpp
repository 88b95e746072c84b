#include "lidar_local_corrector/ground_segmenter.h"

#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector {

namespace {

constexpr float kTwoPi = 6.28318530717958647692f;
constexpr float kLutPerMetre = 20.0f;
constexpr float kLayer = 0.1f, kLayerLow = -20.0f;  // z histogram of the ground height estimate [m]
constexpr int kLayers = 400;  // radial look-up buckets per metre (ring edges are re-checked)

// Accumulates the mean and covariance of points; plane = eigenvector of the smallest eigenvalue.
struct PlaneAccumulator {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  int n = 0;
  void add(const Eigen::Vector3f& p) {
    const Eigen::Vector3d q = p.cast<double>();
    sum += q;
    outer.noalias() += q * q.transpose();
    ++n;
  }
  // Least-squares plane (n.x + d = 0, eq. 3) with n.z >= 0; false when degenerate.
  bool fit(GroundPlane& plane) const {
    if (n < 3) return false;
    const Eigen::Vector3d mean = sum / n;
    const Eigen::Matrix3d cov = outer / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    if (solver.info() != Eigen::Success) return false;
    Eigen::Vector3d normal = solver.eigenvectors().col(0);
    if (!normal.allFinite() || normal.norm() < 0.5) return false;
    if (normal.z() < 0.0) normal = -normal;
    plane.normal = normal.normalized().cast<float>();
    plane.offset = static_cast<float>(-normal.normalized().dot(mean));
    plane.valid = true;
    return true;
  }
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

// Mean of the k smallest values (values reordered); values must not be empty.
float meanOfLowest(std::vector<float>& values, int k) {
  const std::size_t m = std::min(values.size(), static_cast<std::size_t>(std::max(k, 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(m - 1), values.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < m; ++i) sum += values[i];
  return static_cast<float>(sum / static_cast<double>(m));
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
  return err.str();
}

// ---------------------------------------------------------------------------------------------------
struct GroundSegmenter::Impl {
  // Per call, reused between calls (cleared, never shrunk).
  std::vector<Eigen::Vector3f> pts;  // finite points
  std::vector<int> input_index;      // input index of each finite point
  std::vector<std::uint8_t> is_ground;
  std::vector<float> values;         // scratch: heights
  std::vector<float> ref_heights;    // scratch: heights above a region's reference plane
  std::vector<int> scratch;          // scratch: point indices (seeds)
  pcl::PointCloud<pcl::PointXYZ>::Ptr seed_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::Indices inliers;              // RANSAC inliers of the last fit
  // Robust mode: region layout, counting-sort bins, per-region effective planes.
  std::vector<float> radius;         // horizontal range of each finite point
  std::vector<int> bin_of;           // region of each finite point (-1: outside the zones)
  std::vector<int> bin_start;        // counting sort offsets (size regions + 1)
  std::vector<int> bin_points;       // point indices sorted by region
  std::vector<Eigen::Vector3f> binned; // the points in bin_points order (contiguous per region)
  std::vector<Eigen::Vector3f> local_points;  // candidates of the local plane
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
  void collect(const CloudView& cloud);
  void finish();
  bool paper(const GroundSegmenterParams& p);
  bool robust(const GroundSegmenterParams& p);
  bool fitRansac(const GroundSegmenterParams& p, GroundPlane& plane);
  void estimateOrigin(const GroundSegmenterParams& p, float& ox, float& oy);
  float estimateGroundZ(const GroundSegmenterParams& p);  // after binPoints (uses z_layers)
  bool localPlane(const GroundSegmenterParams& p, float ground_z, GroundPlane& plane);
  void binPoints(const GroundSegmenterParams& p, float ox, float oy);
  void fitRegion(const GroundSegmenterParams& p, int bin, const GroundPlane& ref, float cx, float cy,
                 float spacing);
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
}

void GroundSegmenter::Impl::collect(const CloudView& cloud) {
  pts.clear();
  input_index.clear();
  result.ground.clear();
  result.nonground.clear();
  result.invalid.clear();
  result.plane = GroundPlane();
  result.ok = false;
  result.reason.clear();
  result.regions_total = result.regions_rejected = 0;
  result.origin_x = result.origin_y = 0.0f;
  if (cloud.data == nullptr) return;
  pts.reserve(cloud.size);  // no-ops once the buffers have grown to the cloud size
  input_index.reserve(cloud.size);
  result.ground.reserve(cloud.size);
  result.nonground.reserve(cloud.size);
  for (std::size_t i = 0; i < cloud.size; ++i) {
    const Eigen::Vector3f q = cloud.point(i);
    if (q.allFinite()) {
      pts.push_back(q);
      input_index.push_back(static_cast<int>(i));
    } else {
      result.invalid.push_back(static_cast<int>(i));
    }
  }
  is_ground.assign(pts.size(), 0);
}

void GroundSegmenter::Impl::finish() {
  for (std::size_t i = 0; i < pts.size(); ++i) {
    (is_ground[i] ? result.ground : result.nonground).push_back(input_index[i]);
  }
  if (result.plane.valid) {
    int inliers = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) inliers += is_ground[i];
    if (result.plane.inliers == 0) result.plane.inliers = inliers;
  }
}

// ------------------------------- mode PAPER: GPF + RANSAC -----------------------------------------
// True when the points span a plane (the second-largest spread is not ~0): RANSAC on collinear or
// coincident seeds only fails, loudly.
static bool spansPlane(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  PlaneAccumulator acc;
  for (const pcl::PointXYZ& q : cloud.points) acc.add(q.getVector3fMap());
  if (acc.n < 3) return false;
  const Eigen::Vector3d mean = acc.sum / acc.n;
  const Eigen::Matrix3d cov = acc.outer / acc.n - mean * mean.transpose();
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov, Eigen::EigenvaluesOnly).eigenvalues();
  return ev.allFinite() && ev[1] > 1e-6;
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
  values.clear();
  for (const Eigen::Vector3f& q : pts) values.push_back(q.z());
  const float lpr = meanOfLowest(values, p.num_lpr);  // low point reference: mean of the N_LPR lowest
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
  // The binned points of the rings that start inside local_plane_radius (contiguous in memory).
  int end_ring = 0;
  while (end_ring < static_cast<int>(ring_inner.size()) && ring_inner[end_ring] < p.local_plane_radius) ++end_ring;
  const int k_end = bin_start[ring_first_bin[end_ring]];
  local_points.clear();
  values.clear();
  for (int k = 0; k < k_end; ++k) {
    const Eigen::Vector3f& q = binned[k];
    if (radius[bin_points[k]] > p.local_plane_radius || q.z() < z_min || q.z() > z_max) continue;
    local_points.push_back(q);
    values.push_back(q.z());
  }
  if (static_cast<int>(local_points.size()) < 3) return false;
  const float lpr = meanOfLowest(values, p.num_lpr);
  PlaneAccumulator acc;
  for (const Eigen::Vector3f& q : local_points)
    if (q.z() < lpr + p.seed_threshold) acc.add(q);
  for (int it = 0; it < p.num_iterations; ++it) {
    if (!acc.fit(plane)) return false;
    acc = PlaneAccumulator();
    for (const Eigen::Vector3f& q : local_points)
      if (std::abs(plane.height(q)) < p.distance_threshold) acc.add(q);  // eq. 3
    plane.inliers = acc.n;
  }
  return plane.valid && acc.n >= 3;
}

void GroundSegmenter::Impl::binPoints(const GroundSegmenterParams& p, float ox, float oy) {
  radius.resize(pts.size());
  bin_of.resize(pts.size());
  std::fill(bin_start.begin(), bin_start.end(), 0);
  const float r_lo = std::max(p.min_range, p.zone_edges.front());
  const float r_hi = std::min(p.max_range, p.zone_edges.back());
  const int buckets = static_cast<int>(ring_lut.size());
  z_layers.assign(kLayers, 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float dx = pts[i].x() - ox, dy = pts[i].y() - oy;
    const float r = std::sqrt(dx * dx + dy * dy);
    radius[i] = r;
    bin_of[i] = -1;
    if (r < r_lo || r >= r_hi) continue;
    if (r <= p.local_plane_radius) {  // z layers near the sensor, for estimateGroundZ
      const int layer = static_cast<int>((pts[i].z() - kLayerLow) * (1.0f / kLayer));
      if (layer >= 0 && layer < kLayers) ++z_layers[layer];
    }
    // Ring from the radial look-up table, corrected at a ring edge inside the bucket.
    int ring = ring_lut[std::min(buckets - 1, static_cast<int>(r * kLutPerMetre))];
    if (r >= ring_outer[ring]) ++ring;
    const int sectors = ring_sectors[ring];
    const int sector = std::min(sectors - 1, static_cast<int>(fastAngle(dy, dx) * ring_sector_scale[ring]));
    bin_of[i] = ring_first_bin[ring] + sector;
    ++bin_start[bin_of[i] + 1];
  }
  for (std::size_t b = 1; b < bin_start.size(); ++b) bin_start[b] += bin_start[b - 1];
  bin_points.resize(static_cast<std::size_t>(bin_start.back()));
  binned.resize(bin_points.size());
  scratch.assign(bin_start.begin(), bin_start.end() - 1);  // write cursors
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (bin_of[i] < 0) continue;
    const int k = scratch[bin_of[i]]++;
    bin_points[k] = static_cast<int>(i);
    binned[k] = pts[i];
  }
}

// Fits the region's plane from its lowest points (outliers below the reference excluded), checks it
// against the reference (inner neighbour) plane, and labels the region's points.
void GroundSegmenter::Impl::fitRegion(const GroundSegmenterParams& p, int bin, const GroundPlane& ref,
                                      float cx, float cy, float spacing) {
  const int first = bin_start[bin], last = bin_start[bin + 1];
  effective[bin] = ref;
  if (last == first) return;
  ++result.regions_total;
  const float bend = p.max_grade_change * spacing;
  const float floor = -std::min(p.below_ground_margin, p.max_height_drop + bend);  // deeper: never seeds
  values.clear();
  ref_heights.clear();
  for (int k = first; k < last; ++k) {
    const float h = ref.height(binned[k]);
    ref_heights.push_back(h);
    if (h > floor) values.push_back(h);  // below-ground outliers and pit floors never seed
  }
  bool accepted = false, labelled = false;  // labelled: is_ground already holds this plane's band
  GroundPlane plane;
  if (static_cast<int>(values.size()) >= p.region_min_points) {
    const float lpr = meanOfLowest(values, p.region_num_lpr);
    PlaneAccumulator acc;
    for (int k = first; k < last; ++k) {
      const float h = ref_heights[k - first];
      if (h > floor && h < lpr + p.region_seed_threshold) acc.add(binned[k]);
    }
    for (int it = 0; it < p.region_num_iterations && acc.fit(plane); ++it) {
      const bool last_pass = it + 1 == p.region_num_iterations;  // labels instead of a next fit
      acc = PlaneAccumulator();
      int inliers = 0;
      for (int k = first; k < last; ++k) {
        const float h = plane.height(binned[k]);
        const bool in = h < p.region_distance_threshold && h > -p.region_below_threshold;
        if (last_pass) {
          is_ground[bin_points[k]] = in;
          inliers += in;
        } else if (in) {
          acc.add(binned[k]);
        }
      }
      plane.inliers = last_pass ? inliers : acc.n;
      labelled = last_pass;
    }
    const float jump = planeZ(plane, cx, cy) - planeZ(ref, cx, cy);
    accepted = plane.valid && plane.inliers >= 3 &&
               std::acos(std::min(1.0f, plane.normal.z())) <= p.max_region_tilt &&
               std::acos(std::min(1.0f, plane.normal.dot(ref.normal))) <= p.max_normal_change &&
               jump <= p.max_height_jump + bend && jump >= -(p.max_height_drop + bend);
    if (!accepted) ++result.regions_rejected;
  }
  if (accepted) effective[bin] = plane;
  if (accepted && labelled) return;
  const GroundPlane& use = effective[bin];
  for (int k = first; k < last; ++k) {
    const float h = use.height(binned[k]);
    is_ground[bin_points[k]] = h < p.region_distance_threshold && h > -p.region_below_threshold;
  }
}

bool GroundSegmenter::Impl::robust(const GroundSegmenterParams& p) {
  float ox = 0.0f, oy = 0.0f;
  estimateOrigin(p, ox, oy);
  result.origin_x = ox;
  result.origin_y = oy;
  binPoints(p, ox, oy);
  const float ground_z = estimateGroundZ(p);
  GroundPlane local;
  if (!localPlane(p, ground_z, local)) {
    result.reason = "no ground plane near the sensor (within local_plane_radius of the origin)";
    return false;
  }
  result.plane = local;
  const int rings = static_cast<int>(ring_sectors.size());
  for (int ring = 0; ring < rings; ++ring) {
    const int sectors = ring_sectors[ring];
    const float rc = 0.5f * (ring_inner[ring] + ring_outer[ring]);
    for (int s = 0; s < sectors; ++s) {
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
      fitRegion(p, ring_first_bin[ring] + s, *ref, cx, cy, spacing);
    }
  }
  return true;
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

const Segmentation& GroundSegmenter::segment(const CloudView& cloud) {
  Impl& m = *impl_;
  m.collect(cloud);
  Segmentation& r = m.result;
  if (static_cast<int>(m.pts.size()) < params_.min_points) {
    r.reason = "only " + std::to_string(m.pts.size()) + " finite points (min_points = " +
               std::to_string(params_.min_points) + ")";
  } else {
    r.ok = params_.mode == SegmentationMode::PAPER ? m.paper(params_) : m.robust(params_);
  }
  if (!r.ok) std::fill(m.is_ground.begin(), m.is_ground.end(), 0);
  m.finish();
  return r;
}

}  // namespace lidar_local_corrector
