// GroundSegmenter: the API of both modes. Collects the finite points of a cloud (transformed), hands
// them to the mode's algorithm (gpf_ransac.cpp: the paper's; zone_segmenter.cpp: robust) and splits the
// labels into index lists.
#include "lidar_local_corrector/ground_segmenter.h"

#include "gpf_ransac.h"
#include "lidar_local_corrector/parallel_chunks.h"
#include "point_chunks.h"
#include "step_timer.h"
#include "zone_segmenter.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lidar_local_corrector
{

SegmentationMode parseSegmentationMode(const std::string& name)
{
  if (name == "paper")
    return SegmentationMode::PAPER;
  if (name == "robust")
    return SegmentationMode::ROBUST;
  throw std::invalid_argument("unknown segmentation mode '" + name + "': use 'paper' or 'robust'");
}

std::string toString(SegmentationMode mode)
{
  return mode == SegmentationMode::PAPER ? "paper" : "robust";
}

CloudView CloudView::fromPcl(const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  CloudView v;
  v.data = cloud.empty() ? nullptr : reinterpret_cast<const std::uint8_t*>(cloud.points.data());
  v.size = cloud.size();
  v.point_step = sizeof(pcl::PointXYZ);
  v.x_offset = offsetof(pcl::PointXYZ, x);
  v.y_offset = offsetof(pcl::PointXYZ, y);
  v.z_offset = offsetof(pcl::PointXYZ, z);
  return v;
}

CloudView CloudView::fromXyzArray(const float* xyz, std::size_t n, std::size_t floats_per_point)
{
  CloudView v;
  v.data = reinterpret_cast<const std::uint8_t*>(xyz);
  v.size = xyz ? n : 0;
  v.point_step = floats_per_point * sizeof(float);
  return v;
}

std::string validate(const GroundSegmenterParams& p)
{
  std::ostringstream err;
  auto positive = [&err](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      err << name << " must be a finite number > 0 (got " << v << "); ";
  };
  if (p.num_lpr < 1)
    err << "num_lpr must be >= 1 (got " << p.num_lpr << "); ";
  positive("seed_threshold", p.seed_threshold);
  positive("distance_threshold", p.distance_threshold);
  if (p.num_iterations < 1)
    err << "num_iterations must be >= 1; ";
  if (p.ransac_max_iterations < 1)
    err << "ransac_max_iterations must be >= 1; ";
  positive("ransac_threshold", p.ransac_threshold);
  if (p.min_points < 3)
    err << "min_points must be >= 3; ";
  if (!std::isfinite(p.ground_z_nominal))
    err << "ground_z_nominal must be finite; ";
  positive("below_ground_margin", p.below_ground_margin);
  positive("max_point_height", p.max_point_height);
  if (!(p.auto_ground_min_fraction > 0.0f && p.auto_ground_min_fraction < 1.0f))
    err << "auto_ground_min_fraction must be in (0, 1); ";
  if (!(p.auto_origin_min_fraction >= 0.0f && p.auto_origin_min_fraction < 1.0f))
    err << "auto_origin_min_fraction must be in [0, 1); ";
  if (!(p.min_range >= 0.0f) || !(p.max_range > p.min_range))
    err << "need 0 <= min_range < max_range; ";
  const std::size_t zones = p.zone_rings.size();
  if (zones == 0 || p.zone_sectors.size() != zones || p.zone_edges.size() != zones + 1)
  {
    err << "zone_edges needs one more entry than zone_rings and zone_sectors (same length, >= 1); ";
  }
  else
  {
    for (std::size_t z = 0; z < zones; ++z)
    {
      if (!(p.zone_edges[z + 1] > p.zone_edges[z]))
        err << "zone_edges must increase; ";
      if (p.zone_rings[z] < 1 || p.zone_sectors[z] < 1)
        err << "zone_rings/zone_sectors must be >= 1; ";
    }
  }
  if (p.region_num_lpr < 1)
    err << "region_num_lpr must be >= 1; ";
  positive("region_seed_threshold", p.region_seed_threshold);
  positive("region_distance_threshold", p.region_distance_threshold);
  if (!(p.region_below_threshold >= 0.0f))
    err << "region_below_threshold must be >= 0 m; ";
  if (p.region_num_iterations < 1)
    err << "region_num_iterations must be >= 1; ";
  if (p.region_min_points < 3)
    err << "region_min_points must be >= 3; ";
  positive("max_region_tilt", p.max_region_tilt);
  positive("max_height_jump", p.max_height_jump);
  positive("max_height_drop", p.max_height_drop);
  if (!(p.max_grade_change >= 0.0f))
    err << "max_grade_change must be >= 0 m/m; ";
  positive("max_normal_change", p.max_normal_change);
  positive("local_plane_radius", p.local_plane_radius);
  if (p.num_threads < 1 || p.num_threads > 64)
    err << "num_threads must be in [1, 64] (got " << p.num_threads << "); ";
  return err.str();
}

// ---------------------------------------------------------------------------------------------------
struct GroundSegmenter::Impl
{
  // Per call, reused between calls (cleared, never shrunk).
  std::vector<Eigen::Vector3f> pts;  // finite points
  std::vector<int> input_index;      // input index of each finite point
  std::vector<std::uint8_t> is_ground;
  std::unique_ptr<ParallelChunks> pool = std::make_unique<ParallelChunks>(1);
  // Per chunk of the collect pass: points kept, NaN/inf inputs.
  std::vector<std::size_t> chunk_kept;
  std::vector<std::vector<int>> chunk_invalid;
  GpfRansac gpf_ransac;  // mode PAPER
  ZoneSegmenter zones;   // mode ROBUST
  Segmentation result;

  void setLayout(const GroundSegmenterParams& p);
  void collect(const CloudView& cloud, const Eigen::Affine3f* to_target);
  void splitLabels();
};

void GroundSegmenter::Impl::setLayout(const GroundSegmenterParams& p)
{
  if (pool->threads() != p.num_threads)
    pool = std::make_unique<ParallelChunks>(p.num_threads);
  zones.setLayout(p);
  chunk_kept.assign(kMaxChunks, 0);
  chunk_invalid.resize(kMaxChunks);
}

// The finite points (transformed) in input order. Each chunk packs its points at the start of its own
// range; the ranges are then closed up (only when a chunk dropped a point).
void GroundSegmenter::Impl::collect(const CloudView& cloud, const Eigen::Affine3f* to_target)
{
  // pts, input_index and the ground / non-ground lists are resized, not cleared: a vector grows by value
  // initialisation (a memset of megabytes for a full cloud), and every element is written anyway.
  result.invalid.clear();
  result.plane = GroundPlane();
  result.ok = false;
  result.reason.clear();
  result.regions_total = result.regions_rejected = 0;
  result.origin_x = result.origin_y = 0.0f;
  if (cloud.data == nullptr)
  {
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
    for (std::size_t i = begin; i < end; ++i)
    {
      const Eigen::Vector3f q = to_target ? Eigen::Vector3f(*to_target * cloud.point(i)) : cloud.point(i);
      pts[n] = q;  // overwritten by the next point when q is not finite
      input_index[n] = static_cast<int>(i);
      if (q.allFinite())
      {
        ++n;
      }
      else
      {
        invalid.push_back(static_cast<int>(i));  // rare; its capacity is kept between calls
      }
    }
    chunk_kept[static_cast<std::size_t>(c)] = n - begin;
  });
  std::size_t n = 0;
  for (int c = 0; c < chunks; ++c)
  {
    const std::size_t begin = chunkBegin(cloud.size, chunks, c), kept = chunk_kept[static_cast<std::size_t>(c)];
    if (n != begin)
    {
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
void GroundSegmenter::Impl::splitLabels()
{
  const std::size_t n = pts.size();
  result.ground.resize(n);
  result.nonground.resize(n);
  std::size_t ng = 0, nn = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const bool g = is_ground[i] != 0;
    result.ground[ng] = input_index[i];
    result.nonground[nn] = input_index[i];
    ng += g;
    nn += !g;
  }
  result.ground.resize(ng);
  result.nonground.resize(nn);
  if (result.plane.valid && result.plane.inliers == 0)
    result.plane.inliers = static_cast<int>(ng);
}

// ---------------------------------------------------------------------------------------------------
GroundSegmenter::GroundSegmenter(const GroundSegmenterParams& params) : impl_(std::make_unique<Impl>())
{
  setParams(params);
}

GroundSegmenter::~GroundSegmenter() = default;

void GroundSegmenter::setParams(const GroundSegmenterParams& params)
{
  const std::string err = validate(params);
  if (!err.empty())
    throw std::invalid_argument("GroundSegmenterParams: " + err);
  params_ = params;
  impl_->setLayout(params_);
}

const Segmentation& GroundSegmenter::segment(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                             const Eigen::Vector2f& sensor_origin)
{
  return segment(CloudView::fromPcl(cloud), nullptr, sensor_origin);
}

const Segmentation& GroundSegmenter::segment(const CloudView& cloud, const Eigen::Vector2f& sensor_origin)
{
  return segment(cloud, nullptr, sensor_origin);
}

const Segmentation& GroundSegmenter::segment(const CloudView& cloud, const Eigen::Affine3f& sensor_to_target)
{
  return segment(cloud, &sensor_to_target, sensor_to_target.translation().head<2>());
}

const std::vector<Eigen::Vector3f>& GroundSegmenter::points() const
{
  return impl_->pts;
}
const std::vector<int>& GroundSegmenter::inputIndex() const
{
  return impl_->input_index;
}
const std::vector<std::uint8_t>& GroundSegmenter::groundFlags() const
{
  return impl_->is_ground;
}

const Segmentation& GroundSegmenter::segment(const CloudView& cloud, const Eigen::Affine3f* to_target,
                                             const Eigen::Vector2f& sensor_origin)
{
  Impl& m = *impl_;
  StepTimer timer;
  m.result.timing = SegmentationTiming();
  m.collect(cloud, to_target);
  Segmentation& r = m.result;
  r.timing.collect = timer.endStep();
  if (static_cast<int>(m.pts.size()) < params_.min_points)
  {
    r.reason = "only " + std::to_string(m.pts.size()) +
               " finite points (min_points = " + std::to_string(params_.min_points) + ")";
  }
  else if (params_.mode == SegmentationMode::PAPER)
  {
    r.ok = m.gpf_ransac.segment(params_, m.pts, m.is_ground, r.plane, r.reason);
  }
  else
  {
    r.ok = m.zones.segment(params_, m.pts, sensor_origin, *m.pool, m.is_ground, r);
  }
  if (!r.ok)
    std::fill(m.is_ground.begin(), m.is_ground.end(), 0);
  timer.endStep();  // the steps of the mode timed themselves
  m.splitLabels();
  r.timing.finish = timer.endStep();
  return r;
}

}  // namespace lidar_local_corrector
