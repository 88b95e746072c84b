// Mode `robust`: ground segmentation region by region on a concentric zone model (in the style of
// Patchwork), for real sensors where one plane cannot hold the cloud (internal; GroundSegmenter is the
// API). README_core.md, "mode robust", describes the steps.
#pragma once

#include "lidar_local_corrector/ground_segmenter.h"
#include "lidar_local_corrector/parallel_chunks.h"
#include "plane_moments.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace lidar_local_corrector
{

class ZoneSegmenter
{
public:
  // Rings, regions, wedges and per-thread scratch for params (zone_edges, zone_rings, zone_sectors,
  // num_threads); allocates. Call before segment() and whenever those parameters change.
  void setLayout(const GroundSegmenterParams& params);

  // Labels the points (is_ground[i] for points[i], sized as points, all 0 on entry) with the zones
  // centred on sensor_origin (the sensor's x, y in the points' frame [m]; auto_origin may move it).
  // Fills result's origin, and on success its plane (the local plane near the sensor), region counts,
  // and the bin / local_plane / regions timings. False with result.reason when there is no ground plane
  // near the sensor. pool runs the passes (chunks of points, wedges of regions).
  bool segment(const GroundSegmenterParams& params, const std::vector<Eigen::Vector3f>& points,
               const Eigen::Vector2f& sensor_origin, ParallelChunks& pool, std::vector<std::uint8_t>& is_ground,
               Segmentation& result);

private:
  struct SlotScratch
  {                       // per thread of the pool
    LowestValues lowest;  // a region's LPR
    SoaPoints region;     // a region's points, structure of arrays for PlaneMoments
  };
  // A point sorted into its region: one 16-byte record, so the counting sort writes one stream per
  // region (not four: x, y, z, index), the cost of the sort on a cold cache.
  struct BinnedPoint
  {
    float x, y, z;
    std::int32_t index;  // into the points
    Eigen::Vector3f point() const { return { x, y, z }; }
  };

  Eigen::Vector2f estimateOrigin(const GroundSegmenterParams& p, const Eigen::Vector2f& guess);
  void binPoints(const GroundSegmenterParams& p, float ox, float oy, ParallelChunks& pool);
  float estimateGroundZ(const GroundSegmenterParams& p) const;  // after binPoints (uses z_layers_)
  bool fitLocalPlane(const GroundSegmenterParams& p, float ground_z, float ox, float oy, GroundPlane& plane);
  void fitWedge(const GroundSegmenterParams& p, int wedge, const GroundPlane& local, float ox, float oy,
                SlotScratch& scratch);
  void fitRegion(const GroundSegmenterParams& p, int bin, const GroundPlane& ref, float cx, float cy, float spacing,
                 SlotScratch& scratch, int wedge);
  int labelRegion(const GroundSegmenterParams& p, int first, const SoaPoints& region, int count,
                  const GroundPlane& plane);
  float ringRadius(int ring) const;                                         // radius of ring's region centres [m]
  float sectorAngle(int ring, int s) const;                                 // azimuth of sector s's centre line [rad]
  Eigen::Vector2f regionCentre(int ring, int s, float ox, float oy) const;  // centre of region (ring, s)
  void acceptLaterally(const GroundSegmenterParams& p, int ring, int s_begin, int s_end, float ox, float oy,
                       SlotScratch& scratch, int wedge);
  static bool agrees(const GroundSegmenterParams& p, const GroundPlane& plane, const GroundPlane& ref, float cx,
                     float cy, float spacing);

  // What fitRegion made of a region: no plane of its own (empty, too few points, no fit), its own plane
  // accepted, or its own plane rejected against its reference (acceptLaterally may accept it).
  enum class RegionState : std::uint8_t
  {
    kNoPlane,
    kAccepted,
    kRejected
  };

  // The cloud of the current segment() call.
  const std::vector<Eigen::Vector3f>* pts_ = nullptr;
  std::uint8_t* is_ground_ = nullptr;

  // Layout (setLayout): rings of every zone, outwards; a region is a sector of a ring.
  std::vector<int> ring_first_bin_;             // first region of each ring (size rings + 1)
  std::vector<int> ring_sectors_;               // sectors of each ring
  std::vector<float> ring_inner_, ring_outer_;  // radii of each ring [m]
  std::vector<float> ring_sector_scale_;        // sectors / 2 pi of each ring
  std::vector<int> ring_lut_;                   // radial bucket -> ring
  int wedges_ = 1;                              // azimuth wedges of the regions: gcd of the ring sector counts
  std::vector<SlotScratch> slot_scratch_;

  // Per call, reused between calls (cleared, never shrunk).
  std::vector<int> bin_of_;             // region of each point (-1: outside the zones)
  std::vector<int> bin_start_;          // counting sort offsets (size regions + 1)
  std::vector<BinnedPoint> binned_;     // the points sorted by region (contiguous per region)
  std::vector<GroundPlane> effective_;  // plane used to label each region
  std::vector<GroundPlane> own_;        // each region's own fitted plane (valid when state_ is not kNoPlane)
  std::vector<RegionState> state_;      // per region
  SoaPoints local_points_;              // candidates of the local plane
  LowestValues lowest_;                 // the local plane's LPR
  std::vector<int> origin_grid_;        // point counts of the origin estimate's grid
  std::vector<int> z_layers_;           // z histogram near the sensor (filled by binPoints)
  // Per chunk of a parallel pass: region counts then write cursors (chunks x regions), z layers
  // (chunks x layers); per wedge: regions fitted and rejected.
  std::vector<int> chunk_bins_, chunk_layers_;
  std::vector<int> wedge_total_, wedge_rejected_;
};

}  // namespace lidar_local_corrector
