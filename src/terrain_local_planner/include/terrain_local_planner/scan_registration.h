// Scan-to-map registration: the horizontal shift that lays a scan's obstacle returns on the TerrainMap's
// (correlative matching over a grid of shifts, translation only: the gyro keeps the heading to a fraction of a
// degree, while wheel odometry misses the sideways skid of a skid-steer turn, 0.2 m in 12 s in a narrow
// passage, and smears every wall it sees into a thicker one until a passage the vehicle fits reads closed).
//
// The map is kept in a corrected odom frame: corrected = odom + offset(). Each scan's obstacle returns (already
// corrected by offset()) are matched against the map's obstacle cells before the scan is added: the score of a
// shift is the sum over the returns of the occupancy at the shifted point, bilinear on a grid of half cells (1
// where a cell's obstacle returns lie, from its ObstacleHull, then blurred by [1 2 1] / 4 each way), searched
// coarse to fine. Ties (a lone straight wall is free along itself)
// go to the smallest shift. A fraction `gain` of the best shift is applied per scan, its rate capped at
// max_rate_mps (what odometry drifts at: a body moving alone in view drags the map by at most that).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "terrain_local_planner/terrain_map.h"

namespace terrain_local_planner
{
struct ScanRegistrationParams
{
  bool enabled = true;            ///< false: offset() stays zero (the map trusts odometry)
  double search_m = 0.12;         ///< largest shift tried per scan, per axis, metres (> 0)
  double step_m = 0.01;           ///< finest step of the shifts tried, metres (> 0, <= search_m)
  double radius_m = 10.0;         ///< obstacle returns within this of the robot are matched, metres (> 0)
  double min_height_m = 0.15;     ///< only returns (and mapped obstacle cells) this far above the lowest ground of the
                                  ///< 3 x 3 cells round them are matched: ground the segmenter took for obstacle
                                  ///< (a ring round the vehicle that moves with it) and pit floors are no
                                  ///< structure to match, metres (>= 0)
  double moved_memory_s = 3.0;    ///< what a moving body leaves: cells the map cleared this recently (TerrainMap::
  double moved_apart_m = 0.3;     ///< movedFrom, with these two) ... ; their returns and the map's cells within
  double moved_min_rise_m = 0.3;  ///< moved_radius_m of them are not matched: a walker alone in view would drag
  double moved_radius_m = 1.0;    ///< the map along its trail (seconds, metres; moved_memory_s 0: off)
  int max_points = 1500;          ///< at most this many returns matched per scan (evenly decimated), >= 1
  int min_points = 40;            ///< fewer returns within a cell of a mapped obstacle: no match this scan, >= 1
  double min_improvement = 0.02;  ///< the best shift's score must beat no shift's by this fraction (noise), >= 0
  int min_sectors_apart = 2;      ///< the best shift must improve the score in two of 8 azimuth sectors round the
                                  ///< robot (45 deg each, with min_points / 4 supported returns) this many sectors
                                  ///< apart, and worsen it in none by more than min_improvement: what drifts is the
                                  ///< vehicle, so all structure in view agrees; a gate sliding along itself in one
                                  ///< or two neighbouring sectors does not, 0 .. 4 (0: one improving sector does)
  double gain = 0.6;              ///< fraction of the best shift applied per scan (low-pass on noise), (0, 1]
  double max_rate_mps = 0.2;      ///< the offset moves at most this fast per axis, m/s (> 0)
};

/// What the last match found.
struct RegistrationStats
{
  std::size_t points = 0;     ///< returns matched (within radius_m, on the map, decimated)
  std::size_t supported = 0;  ///< of those, within a cell of a mapped obstacle cell with no shift
  int sectors_better = 0;     ///< azimuth sectors the best shift improves
  int sectors_worse = 0;      ///< azimuth sectors it worsens
  int sectors_apart = 0;      ///< the widest distance between two improving sectors (sectors, 0 .. 4)
  double score_zero = 0.0;    ///< score with no shift (returns' occupancy summed)
  double score_best = 0.0;    ///< score of the best shift
  Eigen::Vector2d best = Eigen::Vector2d::Zero();     ///< the best shift, metres
  Eigen::Vector2d applied = Eigen::Vector2d::Zero();  ///< what was added to offset(), metres
  bool matched = false;  ///< enough support and a clear improvement: applied is the gain's share
};

class ScanRegistration
{
public:
  /// Throws std::invalid_argument naming the bad parameter.
  explicit ScanRegistration(const ScanRegistrationParams& params = ScanRegistrationParams());

  /// Matches the obstacle returns (corrected odom: odom + offset()) against `map` (before they are added to
  /// it), robot at `robot` (corrected odom), scan stamp in seconds; adds the applied shift to offset() and
  /// returns it (metres). The caller shifts this scan's points by it before TerrainMap::update.
  Eigen::Vector2d update(const TerrainMap& map, const PointsView& obstacle, const Eigen::Vector2d& robot, double stamp);

  /// corrected = odom + offset(), metres.
  const Eigen::Vector2d& offset() const { return offset_; }
  const RegistrationStats& stats() const { return stats_; }
  const ScanRegistrationParams& params() const { return params_; }
  /// Forgets the offset (the map was cleared).
  void reset();

private:
  // Fills fine_ from the map's obstacle cells in the square of radius_m + search_m round the robot.
  void readOccupancy(const TerrainMap& map, const Eigen::Vector2d& robot, double stamp);
  // Marks moved_ round the cells a moving body left (map window offset row0, col0 of the patch).
  void markMoved(const TerrainMap& map, int row0, int col0, double stamp);
  // A return within radius_m of the robot, min_height_m above the known ground round it.
  bool matchable(const Eigen::Vector3f& p, const Eigen::Vector2d& robot) const;
  // The returns to match, in fine cells from the patch's corner.
  void samplePoints(const PointsView& obstacle, const Eigen::Vector2d& robot);
  // Sum of the returns' occupancy at the shift (fine cells); per azimuth sector in `sectors` when given.
  double score(const Eigen::Vector2d& shift_cells, double* sectors = nullptr) const;
  // Whether the sectors agree on the best shift (min_sectors_apart).
  bool sectorsAgree(const Eigen::Vector2d& best_cells);
  double occupancyAt(double col, double row) const;  // bilinear over fine cell centres, 0 outside
  // The best shift on the grid centre +- span (cells) with `steps` steps each side; ties to the smaller shift.
  Eigen::Vector2d search(const Eigen::Vector2d& centre, double step, int steps, double& best_score) const;

  ScanRegistrationParams params_;
  Eigen::Vector2d offset_ = Eigen::Vector2d::Zero();
  double last_stamp_ = 0.0;
  bool have_stamp_ = false;
  RegistrationStats stats_;
  // The lowest ground mean of the 3 x 3 cells round patch cell (r, c) (+inf: none known).
  float groundAround(int r, int c) const;

  // Marks the fine cells of patch cell (r, c) its obstacle returns cover; then the blur of the fine grid.
  void markFine(int r, int c, const ObstacleHull& box);
  void blurFine();

  std::vector<float> fine_;  // fine_n_ x fine_n_ (half cells), row-major: obstacle returns rising min_height_m,
  std::vector<float> blur_;  // blurred (blur_: the pass between)
  int fine_n_ = 0;
  std::vector<float> ground_;         // patch_ x patch_: the cell's ground mean (+inf: no ground return)
  std::vector<unsigned char> moved_;  // patch_ x patch_: within moved_radius_m of a moving body's trail
  int patch_ = 0;
  double patch_x0_ = 0.0, patch_y0_ = 0.0, res_ = 0.1;  // patch's lower-left corner (corrected odom), cell side
  std::vector<Eigen::Vector2f> points_;                 // returns in fine cells (x = col, y = row), reserved
  std::vector<unsigned char> sector_;                   // each return's azimuth sector round the robot (0..7)
};

}  // namespace terrain_local_planner
