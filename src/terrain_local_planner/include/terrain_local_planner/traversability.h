// Traversability of a TerrainMap (ROS-free core of the `fused` method): per cell, over vehicle-sized
// windows, step height, slope and roughness of a least-squares plane, negative obstacles, and the
// handling of cells never observed. Output: a cost grid in the map window's order (row = y, col = x,
// from the window origin), +inf = lethal, and a class per cell saying why.
//
// Heights per cell: g = mean ground height (or, without ground returns, the lowest obstacle return: the
// segmenter keeps pit floors and bump sides out of its ground), top = max(g, highest obstacle return),
// floor = min(g, lowest obstacle return, ray upper bound).
//  - plane: least squares z = z0 + a dx + b dy over the cells with g in the plane window (window sums
//    kept a row at a time, window_sums.h: O(1) per cell); slope = atan(|(a, b)|); roughness = RMS residual.
//  - step = the cell's top - min(g) over the step window, minus the plane's own rise from the cell to the
//    window's edge ((|a| + |b|) * half side, |a|, |b| capped at tan(max_tip_deg)) so that a slope is not a
//    step. Only the higher side of an edge is a step: the ground beside a wall is not (inflation keeps off).
//  - negative obstacle: floor more than max_step_m below a neighbour's ground mean (ground returns only:
//    the top of a box is no reference, nor the ground of a cell whose obstacle returns rise a step above it:
//    the foot of a wall's face, which the segmenter calls ground) within negative_window, allowing
//    tan(max_tip_deg) per metre beyond the first cell (an admissible slope is not a drop).
//  - lethal: step > max_step_m, slope > max_tip_deg, negative obstacle. Else cost
//    slope_weight * slope / max_tip + step_weight * step / max_step + roughness_weight * roughness / roughness_scale.
//  - unobserved cells (no return): under the vehicle footprint the vehicle stands on them (kSupported);
//    within footprint_radius_m + stopping distance + unknown_margin_m not traversable (kUnknownNear, +inf); farther away the
//    prior's cost (the DEM cost map sampled at the cell, non-finite = lethal) when a prior is given, else
//    unknown_cost (kUnknownFar).
#pragma once

#include <cstdint>
#include <vector>

#include "terrain_local_planner/terrain_map.h"
#include "terrain_local_planner/window_sums.h"

namespace terrain_local_planner
{
struct TraversabilityParams
{
  // Vehicle limits (nanuk: src/nanuk_description/urdf/nanuk.urdf, nanuk_description.dimensions).
  double max_step_m = 0.10;          ///< highest step the wheels climb, metres (wheel radius 0.165 m; the sim's
                                     ///< bumps are 0.25 m, pits 0.15 m deep)
  double max_tip_deg = 25.0;         ///< steepest slope driven, degrees (the sim's slope hazard; the static
                                     ///< tip-over angle atan(track / 2 / CoG height) ~ 47 deg is the physical bound)
  double footprint_radius_m = 0.59;  ///< radius of the circle around the robot the vehicle covers, metres
                                     ///< (chassis 0.98 x 0.67 m with the wheels: half diagonal 0.59)
  double unknown_margin_m = 0.2;     ///< unobserved cells within footprint + stopping distance + this are
                                     ///< not traversable, metres (at rest the ring still holds whole cells)
  // Windows (half sides of squares centred on the cell; rounded to whole cells).
  double plane_window_radius_m = 0.4;       ///< plane fit window half side, metres (vehicle-sized: 0.9 m square)
  double step_window_radius_m = 0.1;        ///< step window half side, metres (one wheel contact: 0.3 m square)
  double negative_window_radius_m = 0.3;    ///< neighbours a negative obstacle is compared with, metres
  double depression_window_radius_m = 1.0;  ///< a cell more than max_step_m below the least-squares plane of
                                            ///< the heights in this window (half side, metres; about the
                                            ///< vehicle's length) is a negative obstacle: a pit whose walls
                                            ///< are too gentle for the neighbour test; 0 = off
  double depression_ground_share = 0.5;     ///< where ground returns are at least this share of the depression
                                            ///< window's observed cells, its plane is fitted on them alone
                                            ///< (obstacle tops, a wall, a bump, lift it and make the ground
                                            ///< round them a depression); else on every height (a pit's
                                            ///< floor fills its window), 0 .. 1 (> 1: always every height)
  int min_plane_cells = 6;                  ///< fewer ground cells in the window: no plane (slope 0), cells (>= 3)
  // Holes seen from afar: a hole narrower than the vehicle returns nothing from inside (its far wall reads a few
  // centimetres low, well under max_step_m) and is an island of unobserved cells in observed ground, where the
  // bands between the LiDAR's ring lines reach the window's edge or each other and the ground under the vehicle
  // is kSupported. Such an island is a negative obstacle.
  double hole_island_max_m2 = 1.0;   ///< enclosed unobserved islands up to this area are holes, m^2 (0 = off)
  int hole_island_min_cells = 6;     ///< ... of at least this many cells (stray unobserved cells are not), cells
  double hole_island_range_m = 6.0;  ///< ... with a cell within this of the robot (coverage is dense there), metres
  double hole_island_drop_m = 0.04;  ///< ... whose rim (the observed cells round it) has a cell this far below its
                                     ///< median, the slope taken out (the far wall, seen through the hole), metres
  // Costs (dimensionless, added; the A* step cost is length * (1 + k * C)).
  double slope_weight = 1.0;        ///< cost at slope = max_tip_deg
  double step_weight = 1.0;         ///< cost at step = max_step_m
  double roughness_weight = 1.0;    ///< cost at roughness = roughness_scale_m
  double roughness_scale_m = 0.05;  ///< roughness (RMS residual) that costs roughness_weight, metres (> 0)
  double unknown_cost = 5.0;        ///< cost of an unobserved far cell without a prior (high, finite)
  double supported_cost = 1.0;      ///< cost of an unobserved cell under the vehicle footprint
  double prior_weight = 1.0;        ///< multiplies the prior's cost, dimensionless (>= 0)
  int num_threads = 2;              ///< threads of one compute, the caller's included (bands of rows; the grid
                                    ///< is the same for any count), 1 .. kMaxThreads
};

/// A plane around a cell: its height there (metres; NaN: too few cells) and its gradient (metres per cell).
struct LocalPlane
{
  float height = 0.0f;
  float grad_x = 0.0f;  ///< along columns (x)
  float grad_y = 0.0f;  ///< along rows (y)
};

/// Why a cell costs what it costs.
enum class CellClass : std::uint8_t
{
  kFree = 0,         ///< observed, finite cost
  kStep = 1,         ///< lethal: step > max_step_m
  kSlope = 2,        ///< lethal: slope > max_tip_deg
  kNegative = 3,     ///< lethal: floor or upper bound more than max_step_m below a neighbour's ground, or a
                     ///< hole island (hole_island_max_m2)
  kUnknownNear = 4,  ///< not traversable: unobserved within the footprint + stopping distance
  kUnknownFar = 5,   ///< unobserved, far: prior cost or unknown_cost (non-finite prior: lethal)
  kSupported = 6,    ///< unobserved under the vehicle footprint: supported_cost
};

/// True for the classes that are hazards seen in the data (what the planner inflates).
inline bool isObservedHazard(CellClass c)
{
  return c == CellClass::kStep || c == CellClass::kSlope || c == CellClass::kNegative;
}

/// A prior cost grid in odom (e.g. the DEM cost map resampled by the caller): row-major float32, row =
/// y, col = x, cell (0, 0) with its lower-left corner at (origin_x, origin_y). Not owned, not copied.
struct PriorGrid
{
  const float* data = nullptr;  ///< rows * cols costs (dimensionless, >= 0; +inf = impassable; NaN = no prior)
  int rows = 0;                 ///< cells along y
  int cols = 0;                 ///< cells along x
  double origin_x = 0.0;        ///< lower-left corner x, metres (odom)
  double origin_y = 0.0;        ///< lower-left corner y, metres (odom)
  double resolution_m = 1.0;    ///< cell side, metres (> 0)

  /// Cost at (x, y) (nearest cell) into `cost`; false outside the grid or on a NaN cell (no prior there: the
  /// caller then uses unknown_cost).
  bool sample(double x, double y, float& cost) const;
};

/// The result of one compute(): grids of size x size in the map window's order (row = y, col = x).
struct TraversabilityGrid
{
  int size = 0;               ///< cells per side
  double resolution_m = 0.1;  ///< cell side, metres
  double origin_x = 0.0;      ///< lower-left corner of cell (0, 0), metres (odom)
  double origin_y = 0.0;
  std::vector<float> cost;                  ///< dimensionless, >= 0; +inf = not traversable
  std::vector<CellClass> cls;               ///< why
  std::vector<float> step_m;                ///< step height, metres (0 where unobserved)
  std::vector<float> slope_deg;             ///< plane slope, degrees (0 where no plane)
  std::vector<float> roughness_m;           ///< RMS plane residual, metres
  std::vector<float> height_m;              ///< g (ground or lowest obstacle return), NaN where unobserved
  std::vector<ObstacleHull> obstacle_hull;  ///< where in the cell its obstacle returns lie, on step cells whose
                                            ///< returns are a face (over its ground or alone) and on negative cells
                                            ///< holding a face over their ground (a wall's foot): the planner's
                                            ///< inflation measures from them; empty elsewhere

  std::size_t index(int row, int col) const { return static_cast<std::size_t>(row) * size + col; }
  /// Cell holding odom (x, y); false outside.
  bool cellOf(double x, double y, int& row, int& col) const;
};

class Traversability
{
public:
  /// Throws std::invalid_argument naming the bad parameter.
  explicit Traversability(const TraversabilityParams& params = TraversabilityParams());

  /// Computes the grid for the map's current window. stopping_distance_m (>= 0, metres): how far the
  /// vehicle needs to stop from its current speed (v^2 / 2a); unobserved cells within footprint_radius_m
  /// + this + unknown_margin_m of the map's robot position are not traversable. prior may be null. The returned reference
  /// stays valid until the next call (buffers are reused).
  const TraversabilityGrid& compute(const TerrainMap& map, double stopping_distance_m,
                                    const PriorGrid* prior = nullptr);

  const TraversabilityParams& params() const { return params_; }
  const TraversabilityGrid& grid() const { return out_; }

private:
  // Each pass but resetWindowSums runs over a band of rows [begin, end) per thread.
  void unwrap(const TerrainMap& map, int begin, int end);    // map layers -> window-ordered g, top, floor
  void resetWindowSums(int threads);                         // the plane fits' window sums over g and floor_in_
  void fitPlanes(int begin, int end, int thread);            // slope, roughness, gradients per cell
  void windowInputs(int begin, int end);                     // the filters' inputs: NaN -> -inf / +inf
  void windowExtremes(int begin, int end);                   // step-window min(g), negative-window max(g)
  void fitDepressionPlanes(int begin, int end, int thread);  // the depression window's planes, one per block of cells
  void classify(const TerrainMap& map, double stopping_distance_m, const PriorGrid* prior, int begin, int end);
  float depressionPlane(int row, int col) const;  // height of the depression window's plane at a cell
  bool isNegative(int row, int col) const;
  void faceReferences(int begin, int end);      // ref_: gnd_ less the face-lifted ground cells beside a wall's face;
                                                // floor_in_, face_step_ (and its row pass into tmp_face_)
  void keepFaceHulls(int begin, int end);       // obstacle_hull: kept on the cells whose hazard is their returns
  void markHoleIslands(const TerrainMap& map);  // enclosed unobserved islands -> kNegative (one thread, whole grid)

  TraversabilityParams params_;
  double tan_tip_ = 0.0;
  int plane_r_ = 0, step_r_ = 0, neg_r_ = 0, dep_r_ = 0;  // window half sides, cells (dep_r_ 0: off)
  float z_ref_ = 0.0f;                                    // height the window sums are relative to, metres
  int n_ = 0;
  std::vector<float> g_, gnd_, top_, floor_;       // window order; NaN = none (floor: +inf = none); gnd_: ground
                                                   // returns only (the reference a negative obstacle is below)
  std::vector<float> low_;                         // lowest return (ground mean or obstacle), +inf = none
  std::vector<float> ref_;                         // gnd_ but NaN where face returns taken for ground lift a cell
                                                   // a step above the ground beside it (no rim of a hole)
  std::vector<std::uint8_t> face_;                 // obstacle returns rise a step above the cell's own ground (1)
                                                   // or stand without ground (2); 0 otherwise
  std::vector<WindowSums> plane_sums_, dep_sums_;  // per thread: the plane and depression windows' sums
  std::vector<WindowSums> dep_gnd_sums_;           // per thread: the depression window's, ground returns only
  std::vector<WindowSums> floor_sums_;             // per thread: the plane window's over floor_in_
  std::vector<float> floor_in_;                    // g_ of the floor only: NaN on faces and the ground they lifted
  std::vector<float> face_step_, tmp_face_;        // 1 on a face standing a step above a neighbour's lowest return
  std::vector<float> near_face_;                   // face_step_'s maximum over the plane window: a floor cell's plane
                                                   // is fitted on the floor only there (floor_sums_)
  std::vector<float> grad_x_, grad_y_;             // plane gradients dz/dx, dz/dy (0 without a plane)
  std::vector<double> tan_slope_;                  // fitPlanes' row of tan(slope), one row per thread
  static constexpr int kBlock = 2;                 // cells per side of a block sharing a depression plane
  int dep_blocks_ = 0;                             // blocks per side: ceil(n_ / kBlock)
  std::vector<LocalPlane> dep_planes_;             // per block, row-major
  std::vector<float> tmp_g_, tmp_gnd_;             // separable window filters: after the row pass
  std::vector<float> min_g_, max_g_;               // and after the column pass
  std::vector<float> g_in_, gnd_in_;               // their inputs, -inf / +inf for none
  std::vector<float> neg_offsets_;                 // allowance per negative-window offset, metres
  std::vector<std::uint8_t> island_seen_;          // markHoleIslands: cell visited (reused)
  std::vector<int> island_cells_, island_queue_;   // its current island and search queue (reused)
  std::vector<Eigen::Vector3d> island_rim_;        // the island's rim: column, row, ground height (reused)
  std::vector<double> rim_gx_, rim_gy_, rim_buf_;  // its cells' plane gradients; rimDrop's buffer (reused)
  TraversabilityGrid out_;
};

}  // namespace terrain_local_planner
