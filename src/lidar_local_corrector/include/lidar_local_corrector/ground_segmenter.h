// Ground segmentation for LiDAR clouds: the paper's hybrid GPF + RANSAC (mode PAPER, paper section
// III.B.1, src/core/gpf_ransac.cpp) and a region-wise robust variant for real sensors (mode ROBUST, a
// concentric zone model in the style of Patchwork, src/core/zone_segmenter.cpp). ROS-free: Eigen and PCL
// types only. This header is the API; the algorithms' internals live beside their sources.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace lidar_local_corrector
{

enum class SegmentationMode
{
  PAPER,
  ROBUST
};

// "paper" / "robust" -> mode; throws std::invalid_argument naming the accepted values otherwise.
SegmentationMode parseSegmentationMode(const std::string& name);
std::string toString(SegmentationMode mode);

struct GroundSegmenterParams
{
  SegmentationMode mode = SegmentationMode::PAPER;  // [-] PAPER = the paper exactly; ROBUST = for real sensors

  // --- The paper's GPF + RANSAC (gpf_ransac.cpp; ROBUST uses them for its local plane) ---
  int num_lpr = 250;                // [points] N_LPR: lowest points averaged into the low point reference
  float seed_threshold = 0.8f;      // [m] tau_seed: points at most this far above the LPR height are seeds
  float distance_threshold = 0.1f;  // [m] tau_dist: |n.x + d| below this is ground (eq. 3)
  int num_iterations = 3;           // [-] plane refinements (the ground of one iteration seeds the next)
  int ransac_max_iterations = 100;  // [-] PAPER: RANSAC hypotheses per plane fit
  float ransac_threshold = 0.1f;    // [m] PAPER: RANSAC inlier distance on the seeds
                                    // (PCL's RANSAC uses its fixed internal seed: results are repeatable)
  int min_points = 250;             // [points] fewer finite points than this: no segmentation (reason says so)

  // --- ROBUST mode: outlier rejection (zone_segmenter.cpp) ---
  float ground_z_nominal = 0.0f;           // [m] expected ground height at the sensor origin, input frame
                                           // (0 in base_link on flat ground; -1.73 for KITTI's sensor frame)
  bool auto_ground_z = true;               // [-] estimate the ground height near the sensor from the z histogram
                                           // (the lowest dense 0.1 m layer) instead of using ground_z_nominal
  float auto_ground_min_fraction = 0.05f;  // [-] a layer is dense when it holds this share of the near points
  float below_ground_margin = 1.0f;        // [m] points lower than the ground height - this are never seeds
                                           // (KITTI's spurious reflections lie metres below the road)
  float min_range = 2.7f;                  // [m] points nearer than this (horizontal) are the vehicle itself
  float max_range = 80.0f;                 // [m] points beyond this (horizontal) are left non-ground
  float max_point_height = 4.0f;           // [m] points higher than the ground height + this are never ground
  bool auto_origin = true;                 // [-] estimate the sensor's xy (ring centre) when fewer than
                                           // auto_origin_min_fraction of the points lie in the first zone around
                                           // the sensor origin given to segment(): clouds not centred on their sensor
  float auto_origin_min_fraction = 0.02f;  // [-] see auto_origin

  // --- ROBUST mode: concentric zone model (zone radii are min_range .. max_range) ---
  std::vector<float> zone_edges = { 2.7f, 12.0f, 24.0f, 44.0f, 80.0f };  // [m] zone boundaries
  std::vector<int> zone_rings = { 2, 4, 4, 4 };                          // [-] rings per zone (radial subdivisions)
  std::vector<int> zone_sectors = { 16, 32, 54, 32 };                    // [-] sectors per zone (angular subdivisions)
  int region_num_lpr = 20;                   // [points] lowest points of a region averaged into its LPR
  float region_seed_threshold = 0.2f;        // [m] seeds: at most this above the region's LPR
  float region_distance_threshold = 0.105f;  // [m] ground: at most this above the region plane
  float region_below_threshold = 0.15f;      // [m] ground: at most this below the region plane
  int region_num_iterations = 4;             // [-] plane refinements per region
  int region_min_points = 10;                // [points] regions with fewer points use their reference plane
  float max_region_tilt = 0.6f;              // [rad] region planes tilted more than this from z are not ground
  float max_height_jump = 0.25f;             // [m] a region plane whose height at the region centre is more than
                                             // this above its reference (inner neighbour) plane is rejected
  float max_height_drop = 0.3f;              // [m] ... or more than this below it; points deeper than this
                                             // below the reference never seed: pit floors stay non-ground
  float max_grade_change = 0.05f;            // [m/m] both limits grow by this per metre between the region and
                                             // its reference region (ground may bend gradually)
  float max_normal_change = 0.2f;            // [rad] a region plane whose normal differs from its reference
                                             // normal by more than this is rejected
  float local_plane_radius = 12.0f;          // [m] the reported (local) plane is fitted over points within this
                                             // horizontal range of the sensor

  // --- Both modes: threads ---
  int num_threads = 1;  // [threads] of one segment() call, the caller's included (1: no helper thread).
                        // ROBUST splits its passes into fixed chunks (a cloud's points; azimuth wedges of
                        // the regions, as many as the greatest common divisor of zone_sectors), so the
                        // labels are the same for any number of threads; PAPER uses one thread only.
};

// Plane n.x + d = 0 (eq. 3), n unit with n.z >= 0.
struct GroundPlane
{
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit normal, z up
  float offset = 0.0f;                                // d in n.x + d = 0 [m]
  int inliers = 0;                                    // points within the ground band of this plane
  bool valid = false;                                 // false: no plane could be fitted
  // Signed height of p above the plane [m].
  float height(const Eigen::Vector3f& p) const { return normal.dot(p) + offset; }
};

// Wall time of the steps of one segment() call [s] (ROBUST fills bin, local_plane and regions).
struct SegmentationTiming
{
  double collect = 0.0;      // finite points copied (and transformed)
  double bin = 0.0;          // sensor origin and the counting sort into regions
  double local_plane = 0.0;  // ground height estimate and the plane near the sensor
  double regions = 0.0;      // region planes fitted, points labelled
  double finish = 0.0;       // ground / non-ground index lists
};

struct Segmentation
{
  std::vector<int> ground;     // input indices of ground points, increasing
  std::vector<int> nonground;  // input indices of finite non-ground points, increasing
  std::vector<int> invalid;    // input indices of NaN/inf points (neither ground nor obstacle)
  GroundPlane plane;           // PAPER: the final plane; ROBUST: the local plane near the sensor
  bool ok = false;             // false: not segmented (every finite point is in nonground)
  std::string reason;          // why not ok ("" when ok)
  int regions_total = 0;       // ROBUST: regions holding points
  int regions_rejected = 0;    // ROBUST: regions whose own plane failed the checks against both its inner
                               // neighbour and its accepted neighbours on the ring
  float origin_x = 0.0f;       // ROBUST: sensor origin used (frame of the points) [m]: the one given to
  float origin_y = 0.0f;       // segment(), or auto_origin's estimate
  SegmentationTiming timing;   // how long each step took
};

// A read-only view on xyz float32 coordinates in any point layout (no copy): point i's x is the float
// at data + i * point_step + x_offset (bytes). Fits pcl::PointXYZ, PointCloud2 buffers and numpy rows.
struct CloudView
{
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;        // number of points
  std::size_t point_step = 0;  // bytes from one point to the next
  std::size_t x_offset = 0;    // byte offsets of x, y, z inside a point
  std::size_t y_offset = 4;
  std::size_t z_offset = 8;
  Eigen::Vector3f point(std::size_t i) const
  {
    const std::uint8_t* base = data + i * point_step;
    float x, y, z;
    std::memcpy(&x, base + x_offset, sizeof(float));
    std::memcpy(&y, base + y_offset, sizeof(float));
    std::memcpy(&z, base + z_offset, sizeof(float));
    return { x, y, z };
  }
  static CloudView fromPcl(const pcl::PointCloud<pcl::PointXYZ>& cloud);
  static CloudView fromXyzArray(const float* xyz, std::size_t n, std::size_t floats_per_point = 3);
};

class GroundSegmenter
{
public:
  explicit GroundSegmenter(const GroundSegmenterParams& params = GroundSegmenterParams());
  ~GroundSegmenter();
  GroundSegmenter(const GroundSegmenter&) = delete;
  GroundSegmenter& operator=(const GroundSegmenter&) = delete;

  // Throws std::invalid_argument (naming the field) when a parameter is out of range.
  void setParams(const GroundSegmenterParams& params);
  const GroundSegmenterParams& params() const { return params_; }

  // Segments a cloud whose points are in the frame of the parameters (heights, ranges). sensor_origin is
  // where the sensor was in that frame (its x, y [m]): ROBUST centres its zones there (and auto_origin
  // may move them). The result stays valid until the next call (buffers are reused).
  const Segmentation& segment(const CloudView& cloud, const Eigen::Vector2f& sensor_origin = Eigen::Vector2f::Zero());
  const Segmentation& segment(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                              const Eigen::Vector2f& sensor_origin = Eigen::Vector2f::Zero());
  // Segments a cloud in the sensor frame: every point is transformed by sensor_to_target first (into the
  // frame of the parameters, in the same pass that drops NaN/inf points); the sensor origin is the
  // transform's translation.
  const Segmentation& segment(const CloudView& cloud, const Eigen::Affine3f& sensor_to_target);

  // The finite points of the last cloud after the transform, in input order, and whether each is
  // ground: points()[k] is input point inputIndex()[k] and groundFlags()[k] != 0 when it is ground.
  // Valid until the next segment() or setParams().
  const std::vector<Eigen::Vector3f>& points() const;
  const std::vector<int>& inputIndex() const;
  const std::vector<std::uint8_t>& groundFlags() const;

private:
  const Segmentation& segment(const CloudView& cloud, const Eigen::Affine3f* to_target,
                              const Eigen::Vector2f& sensor_origin);
  struct Impl;
  GroundSegmenterParams params_;
  std::unique_ptr<Impl> impl_;
};

// Validates params; returns "" or a message naming the bad field and the accepted range.
std::string validate(const GroundSegmenterParams& params);

}  // namespace lidar_local_corrector
