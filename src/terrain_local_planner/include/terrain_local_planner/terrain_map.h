// Robot-centred rolling terrain grid in the odom frame (ROS-free core of the `fused` method).
//
// The grid is a square of size_cells x size_cells cells of resolution_m. A cell's global index is
// (floor(x / res), floor(y / res)); it is stored at (index mod size_cells) in each axis, so moving the
// window (moveTo) only clears the rows and columns that leave it: nothing is copied (a circular buffer).
//
// Per cell: mean ground height, lowest and highest obstacle return (the segmenter's non-ground points:
// bumps, walls, and pit floors it keeps out of the ground), return counts, last-seen time, and an upper
// bound on the terrain height from the rays that passed over the cell (a beam's line of sight proves the
// ground below it is lower). Cells within keep_radius_m of the robot are kept while inside the map; the
// others age out after max_age_s without being seen.
//
// Forgetting what has gone (issue 22): a ray that ends on a ground return and passes through a cell's
// obstacle returns contradicts them: the obstacle is no longer there. "Through" = below their highest
// return (by clear_margin_m), and either above their lowest (by clear_margin_m) and not ending lower than it
// (by clear_margin_m: a ray into a pit past its walls), or at or under their lowest when it lies within
// clear_stand_m above the ground the ray ended on (an obstacle that stood on that ground: the ray skims the
// ground where it stood; a walker seen from 9 m has its lowest return 0.2 m up). A cell contradicted in
// clear_after_scans updates with no obstacle return of its own in between loses its obstacle returns, and
// its ground returns of earlier updates (measured while the body stood there: the segmenter takes a walker's
// feet for ground); its ray bound stays. What a ray cannot pass through is never cleared: a static wall or
// box (rays end on its face, and it is hit again in every scan that sees it), a pit or hole (rays that end on
// ground beyond it pass above it; rays into it end on its floor, lower than its walls' returns, or on obstacle
// returns, which clear nothing), the top of a low bump (rays grazing it pass above its top less clear_margin_m),
// and anything out of view (no ray). A ray ending on ground in a cell whose earlier obstacle returns rise more
// than clear_margin_m above it ended at an obstacle's foot (the segmenter labels a wall's lowest face returns
// ground) and clears nothing: it would clear the wall's face in front of it. An overhang is kept only when it
// starts higher than clear_stand_m above the ground. At 10 scans per second a cell seen free is cleared within
// clear_after_scans / 10 s.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace terrain_local_planner
{
/// Points (or directions) read in place: x, y, z float32 at data[i * stride + 0..2].
struct PointsView
{
  const float* data = nullptr;  ///< first point's x
  std::size_t count = 0;        ///< number of points
  std::size_t stride = 3;       ///< floats from one point to the next (>= 3)

  Eigen::Vector3f at(std::size_t i) const
  {
    const float* p = data + i * stride;
    return { p[0], p[1], p[2] };
  }
};

/// Most threads one TerrainMap::update or Traversability::compute runs on.
constexpr int kMaxThreads = 16;

struct TerrainMapParams
{
  double resolution_m = 0.1;    ///< cell side, metres (> 0)
  int size_cells = 300;         ///< cells per side of the square map, cells (even, >= 4): 30 m at 0.1 m
  double keep_radius_m = 3.0;   ///< cells this close to the robot never age out (sensor blind zone and the
                                ///< vehicle footprint; the simulated VLP-16 sees ground from 2.5 m), metres
  double max_age_s = 30.0;      ///< other cells not seen for this long are cleared, seconds (<= 0: never)
  int max_ground_weight = 200;  ///< the ground mean weighs new points at least 1 / this, points (>= 1):
                                ///< a running mean that still follows a changed surface
  double ray_margin_m = 0.03;   ///< added to a ray's height before it lowers an upper bound (range noise), metres
  double stale_ground_margin_m = 0.08;  ///< a ray passing this far below a cell's ground mean (not seen in the same
                                        ///< update) proves it outdated: the cell's ground is forgotten; and a ground
                                        ///< return this far above its upper bound clears the bound. Odometry drift on
  ///< a slope shifts old heights under new rays (false pits); a ground return of a
  ///< new update this far from the mean restarts it, and each update's rays replace
  ///< the bound earlier updates left, metres (<= 0: off: all-time minimum)
  double ray_end_skip_m = 0.1;            ///< the last part of a ray before its return lowers no bound (the return's
                                          ///< own cell, grazing rays), metres (horizontal)
  double ray_walk_height_m = 0.5;         ///< a ray is walked only where it is at most this far above its return
                                          ///< (higher it bounds nothing a vehicle cares about: pits that matter are
                                          ///< shallower than this below their rim; keeps the walk short), metres
  double max_ray_length_m = 40.0;         ///< no-return beams are walked this far from the sensor, metres
  double max_point_above_sensor_m = 0.5;  ///< returns higher than this above the sensor are ignored
                                          ///< (overhangs the vehicle passes under), metres
  int ray_decimation = 1;                 ///< walk the ray of every n-th return only (points are all binned), >= 1
  int ray_azimuth_bins = 2048;            ///< rays are grouped into this many azimuth bins around the sensor, and
                                          ///< each is walked only beyond where the bin's nearer rays ended (the
                                          ///< nearer, steeper ray bounds those cells lower); 0 = every ray walks
                                          ///< its whole part (the reference). Bins about as wide as a cell at
                                          ///< the map's corner: 2048 for 300 x 0.1 m, >= 0
  int num_threads = 2;                    ///< threads of one update, the caller's included (bands of rows;
                                          ///< the map is the same for any count), 1 .. kMaxThreads
  int clear_after_scans = 3;              ///< a cell's obstacle returns are cleared after rays ending on ground passed
                                          ///< through them in this many updates without a new obstacle return in the
                                          ///< cell, updates (scans; 0 = never: a map that only ages out), 0 .. 255
  double clear_margin_m = 0.1;            ///< such a ray passes at least this far above the cell's lowest and below its
                                          ///< highest obstacle return, metres (range noise, grazing rays; >= 0)
  double clear_stand_m = 2.0;  ///< obstacle returns whose lowest lies within this above the ground a ray ended on
                               ///< stood on it: a ray skimming that ground passes through them; higher, only a ray
                               ///< above their lowest does (an overhang, kept), metres (>= 0). A moving walker leaves
                               ///< cells holding only returns of its upper body (0.5-1.3 m up: the rings below hit
                               ///< it elsewhere); 2 m covers every return the map keeps (max_point_above_sensor_m),
                               ///< so an overhang lower than that is forgotten once rays pass under it in
                               ///< clear_after_scans scans without hitting it (the simulated world has none)
  double box_epoch_s = 1.0;    ///< a cell's ObstacleHull is that of its obstacle returns of its last two epochs of this
                               ///< length with returns (the current one and the one before), not of all time: the
                               ///< face a passage is measured from then carries only seconds' worth of residual
                               ///< drift and of the range noise's extremes, seconds (0: every return since the
                               ///< cell was last cleared; >= 0)
};

/// What update() did, for diagnostics and benchmarks.
struct UpdateStats
{
  std::size_t points_binned = 0;   ///< returns added to cells
  std::size_t points_outside = 0;  ///< returns outside the map, too high or not finite (skipped)
  std::size_t rays_walked = 0;     ///< rays walked over the grid: returns in the map below the sensor with a part
                                   ///< left to walk (after decimation and the gap walk), and no-return beams
  std::size_t cells_visited = 0;   ///< cells the rays crossed
  std::size_t cells_expired = 0;   ///< cells cleared by age
  std::size_t cells_cleared = 0;   ///< cells whose obstacle returns were cleared by rays through them
};

/// Where in its cell a cell's obstacle returns lie: for each of the 8 directions k * 45 deg (k = 0: +x,
/// counter-clockwise) the return farthest along it (its support point), in 256ths of the cell side from the
/// cell's lower-left corner. In the order of k these run counter-clockwise round the returns' convex hull, and
/// the polygon through them is that hull to within a few millimetres (every vertex is a return): a wall's face
/// across the cell at any angle is a thin sliver along the face. The axis-aligned bounding box this replaced
/// stood l sin(phi) cos(phi) off a face at phi to the axes (4 cm across a 0.1 m cell at 25 deg: narrow 13 lost
/// 8 cm of a 0.82 m passage in a wall turned 20 deg), what a passage a few centimetres wider than the vehicle
/// cannot spare.
struct ObstacleHull
{
  std::array<std::uint8_t, 8> x{}, y{};  ///< support point of direction k (valid unless empty())
  bool any = false;                      ///< a return was added
  bool empty() const { return !any; }
  void add(std::uint8_t fx, std::uint8_t fy)
  {
    if (!any)
    {
      x.fill(fx), y.fill(fy), any = true;
      return;
    }
    for (std::size_t k = 0; k < 8; ++k)
      if (along(k, fx, fy) > along(k, x[k], y[k]))
        x[k] = fx, y[k] = fy;
  }
  /// Direction k as (dx, dy) in {-1, 0, 1}: (1, 0), (1, 1), (0, 1), (-1, 1), ... (not normalised: only compared)
  static constexpr std::array<int, 8> kDx{ 1, 1, 0, -1, -1, -1, 0, 1 }, kDy{ 0, 1, 1, 1, 0, -1, -1, -1 };
  static int along(std::size_t k, std::uint8_t fx, std::uint8_t fy) { return kDx[k] * fx + kDy[k] * fy; }
  // The axis-aligned extremes (what a bounding box held), in 256ths of the cell.
  std::uint8_t x_lo() const { return x[4]; }
  std::uint8_t x_hi() const { return x[0]; }
  std::uint8_t y_lo() const { return y[6]; }
  std::uint8_t y_hi() const { return y[2]; }
};

/// One cell's state (a copy), as the tests and the binding read it.
struct CellState
{
  float ground = 0.0f;              ///< mean height of the ground returns, metres (valid when ground_count > 0)
  float obstacle_min_z = 0.0f;      ///< lowest obstacle return, metres (valid when count > ground_count)
  float obstacle_max_z = 0.0f;      ///< highest obstacle return, metres (valid when count > ground_count)
  float upper_bound = 0.0f;         ///< rays passed above the cell at this height, metres (+inf: no ray)
  std::uint32_t ground_count = 0;   ///< ground returns
  std::uint32_t count = 0;          ///< all returns (ground + obstacle)
  double last_seen = 0.0;           ///< stamp of the last return or ray, seconds (-inf: never)
  std::uint8_t contradictions = 0;  ///< updates whose rays passed through its obstacle returns since its last one
  ObstacleHull obstacle_hull;       ///< where in the cell its obstacle returns lie
};

class TerrainMap
{
public:
  /// Throws std::invalid_argument naming the bad parameter.
  explicit TerrainMap(const TerrainMapParams& params = TerrainMapParams());

  /// Moves the window so the cell holding (x, y) (odom, metres) is its centre cell (size/2, size/2).
  /// The rows and columns that leave are cleared; all other cells keep their data. Also sets the robot
  /// position that keep_radius_m is measured from.
  void moveTo(double x, double y);

  /// Adds one cloud (odom frame): ground and obstacle returns, the sensor origin they were measured from,
  /// the cloud's stamp (seconds), and optionally unit directions (odom) of beams that returned nothing
  /// (walked to max_ray_length_m). Then ages out far cells against `stamp`. Points outside the map are
  /// skipped. No allocation with one thread.
  UpdateStats update(const PointsView& ground, const PointsView& obstacle, const Eigen::Vector3d& sensor_origin,
                     double stamp, const PointsView& no_return_directions = PointsView());

  /// Start-up: the sensor never sees the ground within its blind zone, so a vehicle that has not moved
  /// yet knows nothing around itself. This records ground on the plane through height z (odom, metres) at
  /// (x, y) with gradient (dz_dx, dz_dy) (the plane the vehicle stands on: flat by default, its attitude on a
  /// slope, where a flat disc would be a step against the hillside seen around it) in every cell within
  /// radius_m of (x, y) that holds no return (one ground sample each, stamped `stamp`), i.e. the caller
  /// asserts the vehicle stands on drivable ground there. Call it once when the vehicle starts; returns
  /// the number of cells filled.
  std::size_t assumeGround(double x, double y, double z, double radius_m, double stamp, double dz_dx = 0.0,
                           double dz_dy = 0.0);

  /// The ground plane round (x, y): least squares z = z0 + dz_dx (x' - x) + dz_dy (y' - y) over the cell
  /// centres with ground returns between r_in_m and r_out_m of (x, y), as (z0, dz_dx, dz_dy); nullopt with
  /// fewer than min_cells of them (or a degenerate fit). What assumeGround takes at start-up: the hillside
  /// the sensor sees round its blind zone, whatever the vehicle's attitude while it settles.
  std::optional<Eigen::Vector3d> groundPlane(double x, double y, double r_in_m, double r_out_m,
                                             std::size_t min_cells) const;

  /// Clears every cell.
  void clear();

  /// Cells within radius_m of (x, y) (odom, metres) whose obstacle returns rays cleared at or after `since`
  /// (seconds), with no cell holding obstacle returns now within apart_m (metres; 0: any), and whose cleared
  /// returns rose at least min_rise_m above the ground the clearing ray ended on (metres; -inf: any): where
  /// something standing has moved (a walker's trail, a car that left), not a static body that odometry drift
  /// moved by a cell, nor a pit floor whose returns the segmenter labels now ground, now not. What the
  /// planner's wrapper slows down and waits for (moving bodies ahead).
  std::size_t clearedNear(double x, double y, double radius_m, double since, double apart_m = 0.0,
                          double min_rise_m = -std::numeric_limits<double>::infinity()) const;

  /// Whether window cell (row, col) is one clearedNear counts: obstacle returns cleared by rays at or after
  /// `since` (seconds), rising min_rise_m above the clearing ray's end, no obstacle returns now within apart_m.
  bool movedFrom(int row, int col, double since, double apart_m, double min_rise_m) const;

  /// Changes the forgetting thresholds (TerrainMapParams::clear_after_scans, clear_margin_m) of a running map
  /// (dynamic_reconfigure); throws std::invalid_argument naming a bad value, the map keeping its old ones.
  void setClearing(int clear_after_scans, double clear_margin_m);

  const TerrainMapParams& params() const { return params_; }
  int size() const { return n_; }
  double resolution() const { return params_.resolution_m; }
  /// Global index of the window's first column (x) and row (y): cell (row, col) of the window is global
  /// (origin_row + row, origin_col + col); its lower-left corner is at (origin_col * res, origin_row * res).
  long long originCol() const { return origin_col_; }
  long long originRow() const { return origin_row_; }
  double originX() const { return static_cast<double>(origin_col_) * params_.resolution_m; }
  double originY() const { return static_cast<double>(origin_row_) * params_.resolution_m; }
  Eigen::Vector2d robot() const { return robot_; }

  /// Window cell (row = y offset, col = x offset from the origin), 0 <= row, col < size().
  CellState cell(int row, int col) const;
  /// Window cell holding odom point (x, y); false when it lies outside the window.
  bool cellOf(double x, double y, int& row, int& col) const
  {
    // Offsets from the window's first cell, in cells; truncation is floor for the non-negative ones kept.
    const double c = x * inv_res_ - static_cast<double>(origin_col_);
    const double r = y * inv_res_ - static_cast<double>(origin_row_);
    if (!(c >= 0.0 && c < n_ && r >= 0.0 && r < n_))  // also false for NaN
      return false;
    row = static_cast<int>(r);
    col = static_cast<int>(c);
    return true;
  }

  /// Storage index of window cell (row, col) in the layers below (row-major storage of size()^2).
  std::size_t storageIndex(int row, int col) const
  {
    const int sr = row + storage_row0_, sc = col + storage_col0_;  // no modulo: both offsets are < size()
    return static_cast<std::size_t>(sr < n_ ? sr : sr - n_) * n_ + static_cast<std::size_t>(sc < n_ ? sc : sc - n_);
  }
  /// Storage column of window column 0 (window column c is storage column (this + c) mod size()), and
  /// likewise for rows: what a reader needs to unwrap the layers in two contiguous runs per row.
  int storageColOffset() const { return storage_col0_; }
  int storageRowOffset() const { return storage_row0_; }
  // Layers in storage order (size()^2 each).
  const std::vector<float>& groundLayer() const { return ground_; }
  const std::vector<float>& obstacleMinZLayer() const { return min_z_; }
  const std::vector<float>& obstacleMaxZLayer() const { return max_z_; }
  const std::vector<float>& upperBoundLayer() const { return upper_bound_; }
  const std::vector<std::uint32_t>& groundCountLayer() const { return ground_count_; }
  const std::vector<std::uint32_t>& countLayer() const { return count_; }
  const std::vector<double>& lastSeenLayer() const { return last_seen_; }
  const std::vector<ObstacleHull>& obstacleHullLayer() const { return obstacle_hull_; }

private:
  int wrap(long long global) const
  {
    const long long m = global % n_;
    return static_cast<int>(m < 0 ? m + n_ : m);
  }
  void clearStorage(std::size_t i);
  void clearStorageColumn(int storage_col);
  void clearStorageRow(int storage_row);
  void addReturn(std::size_t i, float z, bool ground, double stamp, std::uint8_t fx = 0, std::uint8_t fy = 0);
  // A ray ending on ground at height end_z passed over cell i at heights [lo, hi] (metres): counts against
  // its obstacle returns when it passed through where they were (see the class comment).
  void contradict(std::size_t i, float lo, float hi, float end_z, double stamp, UpdateStats& stats);
  // The two ways a ray at heights from lo over a cell, ending on ground at end_z, passes through obstacle
  // returns whose lowest is `bottom` (metres): through their span, or under them where they stood on that ground.
  bool throughSpan(float lo, float bottom, float end_z) const;
  bool underStanding(float lo, float bottom, float end_z) const;
  struct RaySegment
  {
    Eigen::Vector3f end = Eigen::Vector3f::Zero();  // the return (odom)
    float t_begin = 0.0f, t_end = 0.0f;             // the part walked: horizontal distance from the sensor, metres
    int bin = 0;                                    // azimuth bin
    bool ground_end = false;                        // the return is a ground point: the ray may clear obstacles
    float dir_y = 0.0f;          // y of the ray's horizontal unit direction (its rows from its t range)
    int row_lo = 0, row_hi = 0;  // window rows the part spans, with a row of slack either side
  };
  // Where no-return beam k is walked to (max_ray_length_m from the sensor); NaN for a level or rising
  // beam (it bounds nothing below the sensor) or a zero direction.
  Eigen::Vector3d noReturnEnd(const PointsView& directions, std::size_t k, const Eigen::Vector3d& sensor_origin) const;
  // planRays' output, per chunk of points.
  struct BandPoint
  {
    std::uint32_t storage;  // storage index of the return's cell
    float z;                // its height, metres (odom)
    std::uint8_t fx, fy;    // where in the cell, 256ths of its side from its lower-left corner
  };
  // One chunk of points, on one thread: its returns per band of rows (in point order) and its rays.
  // Buffers sized for the worst case, never shrunk; cache-line aligned: chunks fill side by side on
  // different cores.
  struct alignas(64) PointChunk
  {
    std::array<std::vector<BandPoint>, kMaxThreads> band;  // band[b][0, count[b]): the returns in band b
    std::array<std::size_t, kMaxThreads> count{};
    std::array<std::size_t, kMaxThreads> ground{};  // how many of those are ground returns (they come first)
    std::size_t outside = 0;                        // returns not in the map
    std::vector<RaySegment> rays;                   // [0, ray_count)
    std::size_t ray_count = 0;
    std::vector<int> bin_count;  // rays per azimuth bin
  };
  // One pass over a cloud's points (ground, then obstacle), in chunks on the threads: each return in the
  // map (not above the sensor + max_point_above_sensor_m, finite) into its chunk's list for the band of
  // rows that holds its cell, and the ray of each return in the map below the sensor into rays_, sorted
  // by azimuth bin, with the part of it to walk (the gap walk: trimBin).
  void planRays(const PointsView& ground, const PointsView& obstacle, const Eigen::Vector3d& sensor_origin);
  // planRays for the points [begin, end) (over both clouds) into one chunk.
  void locatePoints(const PointsView& ground, const PointsView& obstacle, const Eigen::Vector3d& sensor_origin,
                    std::size_t begin, std::size_t end, int bands, PointChunk& chunk);
  // One thread's part of the ray sort: the chunks' rays of its ranges of azimuth bins into rays_ (in
  // point order within a bin), then trimBin on each of those bins. Returns the rays with a part left.
  std::size_t sortRays(int thread, const Eigen::Vector3d& sensor_origin);
  // The rays of bin b: with the gap walk, each keeps only the part beyond the bin's nearer rays; then the
  // window rows of each part (a ray with nothing left spans none). Returns the rays with a part left.
  std::size_t trimBin(int b, const Eigen::Vector3d& sensor_origin);
  // Whether a ray ending on a ground return ended at an obstacle's foot (it clears nothing): its end cell holds
  // earlier obstacle returns more than clear_margin_m above the return.
  bool endsAtAnObstaclesFoot(const RaySegment& ray) const;
  // Whether a window cell within radius_m (metres) of window cell (row, col) holds obstacle returns.
  bool obstacleWithin(int row, int col, double radius_m) const;
  struct RowBand
  {
    int begin, end;  // window rows [begin, end): the cells one thread of update() writes
    int index;       // which of update()'s bands
  };
  // update() for the cells of one band of rows.
  void updateBand(const Eigen::Vector3d& sensor_origin, double stamp, const PointsView& no_return_directions,
                  const RowBand& band, UpdateStats& stats);
  // Lowers the upper bounds of the band's cells under the segment from `from` to `to` (odom) over the
  // part t in [t_begin, t_end] of its horizontal length (metres).
  void forgetStaleGround(std::size_t i, float ray_low);  // a ray below the remembered ground: forget it
  void walkRay(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double t_begin, double t_end, double stamp,
               const RowBand& band, UpdateStats& stats, bool clears = false);
  void expire(double stamp, const RowBand& band, UpdateStats& stats);

  TerrainMapParams params_;
  int n_ = 0;
  double inv_res_ = 1.0;
  long long origin_col_ = 0, origin_row_ = 0;  // global index of window cell (0, 0)
  int storage_col0_ = 0, storage_row0_ = 0;    // its storage column and row (wrap of the above)
  bool placed_ = false;                        // moveTo called at least once
  Eigen::Vector2d robot_ = Eigen::Vector2d::Zero();
  std::vector<float> ground_, min_z_, max_z_, upper_bound_;  // ground mean, obstacle min / max, ray bound
  std::vector<ObstacleHull> obstacle_hull_;                  // where in the cell its obstacle returns lie
  std::vector<ObstacleHull> hull_now_;                       // of them, those of the current epoch (box_epoch_s)
  std::vector<std::int64_t> box_epoch_;                      // that epoch (box_epoch_s; INT64_MIN: none yet)
  std::int64_t epoch_now_ = 0;                               // the epoch of the update running
  std::vector<std::uint32_t> ground_count_, count_;
  std::vector<double> last_seen_;
  std::vector<std::uint8_t> contradictions_;    // updates that contradicted the cell's obstacle returns
  std::vector<std::uint32_t> hit_seq_;          // update_seq_ of the cell's last obstacle return
  std::vector<std::uint32_t> ground_seq_;       // update_seq_ of the cell's last ground return
  std::vector<std::uint32_t> ub_seq_;           // update_seq_ of the rays that set its upper bound
  std::vector<std::uint32_t> miss_seq_;         // update_seq_ of its last contradiction
  std::vector<double> cleared_at_;              // stamp its obstacle returns were last cleared by rays (-inf: never)
  std::vector<float> cleared_rise_;             // how far those returns rose above the clearing ray's end, metres
  std::uint32_t update_seq_ = 0;                // update() calls so far (wraps)
  std::array<PointChunk, kMaxThreads> chunks_;  // planRays' output, buffers reused
  int point_chunks_ = 0;                        // chunks of the last planRays
  std::vector<int> band_of_row_;                // update()'s band of each window row (set at construction)
  std::vector<RaySegment> rays_;                // by azimuth bin
  std::vector<int> bin_begin_;                  // rays_ of bin b: [bin_begin_[b], bin_begin_[b + 1])
  std::vector<int> bin_cursor_;                 // where the next ray of bin b goes, during the sort
  std::vector<int> bin_owner_;                  // the thread that sorts bin b (set at construction)
  int sort_threads_ = 1, bin_ranges_ = 1;       // threads of the sort, and the interleaved ranges of bins they own
  std::size_t live_rays_ = 0;                   // rays with a part to walk
};

}  // namespace terrain_local_planner
