// TerrainMap: fusion of clouds from several poses, the rolling window, memory near the robot, ageing,
// and the ray upper bound, against analytic scenes (synthetic_scene.h).
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "synthetic_scene.h"
#include "terrain_local_planner/terrain_map.h"

using terrain_local_planner::CellState;
using terrain_local_planner::ObstacleHull;
using terrain_local_planner::PointsView;
using terrain_local_planner::TerrainMap;
using terrain_local_planner::TerrainMapParams;

namespace
{
const double kSensorHeight = 0.665;  // nanuk: lidar 0.5 m above base_link, axle 0.165 m above ground

// Window cell centre (odom).
Eigen::Vector2d centre(const TerrainMap& map, int row, int col)
{
  return { map.originX() + (col + 0.5) * map.resolution(), map.originY() + (row + 0.5) * map.resolution() };
}

// The state of the cell holding odom (x, y), or an empty state when outside the window.
CellState at(const TerrainMap& map, double x, double y)
{
  int row = 0, col = 0;
  return map.cellOf(x, y, row, col) ? map.cell(row, col) : CellState();
}
}  // namespace

TEST(TerrainMap, TwoCloudsFromTwoPosesFuseIntoOneConsistentSurface)
{
  // A tilted plane; the second pose is 4 m away and the map window moves with the robot.
  scene::Terrain plane{ [](double x, double y) { return 0.1 * x - 0.05 * y + 0.2; } };
  const Eigen::Vector2d a(0.0, 0.0), b(4.0, 1.5);
  const auto sensorAt = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector3d(p.x(), p.y(), plane.height(p.x(), p.y()) + kSensorHeight);
  };
  const scene::Cloud cloud_a = scene::scan(plane, sensorAt(a)), cloud_b = scene::scan(plane, sensorAt(b));

  TerrainMap fused, only_a, only_b;
  fused.moveTo(a.x(), a.y());
  fused.update(cloud_a.groundView(), cloud_a.obstacleView(), sensorAt(a), 0.0);
  fused.moveTo(b.x(), b.y());
  fused.update(cloud_b.groundView(), cloud_b.obstacleView(), sensorAt(b), 0.1);
  only_a.moveTo(a.x(), a.y());
  only_a.update(cloud_a.groundView(), cloud_a.obstacleView(), sensorAt(a), 0.0);
  only_b.moveTo(b.x(), b.y());
  only_b.update(cloud_b.groundView(), cloud_b.obstacleView(), sensorAt(b), 0.1);

  int both = 0, observed = 0;
  for (int r = 0; r < fused.size(); ++r)
    for (int c = 0; c < fused.size(); ++c)
    {
      const CellState s = fused.cell(r, c);
      const Eigen::Vector2d p = centre(fused, r, c);
      const CellState sa = at(only_a, p.x(), p.y()), sb = at(only_b, p.x(), p.y());
      // Cells of the fused map hold exactly the returns of both clouds (none lost or doubled by the shift).
      ASSERT_EQ(s.ground_count, sa.ground_count + sb.ground_count) << "cell at " << p.transpose();
      if (s.ground_count == 0)
        continue;
      ++observed;
      both += sa.ground_count > 0 && sb.ground_count > 0;
      // One surface: the mean is the plane within its rise across half a cell.
      EXPECT_NEAR(s.ground, plane.height(p.x(), p.y()), 0.009) << "cell at " << p.transpose();
    }
  EXPECT_GT(observed, 2000);
  EXPECT_GT(both, 100) << "the two clouds should overlap";
}

TEST(TerrainMap, ShiftKeepsTheCellsThatStayInsideAndClearsTheOthers)
{
  TerrainMapParams p;
  p.size_cells = 40;
  p.max_age_s = 0.0;  // no ageing here
  TerrainMap map(p);
  map.moveTo(0.0, 0.0);
  // One ground point per cell, its height encoding its global position.
  const auto code = [](double x, double y) {
    return static_cast<float>(std::floor(x * 10) * 0.001 + std::floor(y * 10) * 0.1);
  };
  std::vector<float> pts;
  for (int r = 0; r < map.size(); ++r)
    for (int c = 0; c < map.size(); ++c)
    {
      const Eigen::Vector2d q = centre(map, r, c);
      pts.insert(pts.end(), { static_cast<float>(q.x()), static_cast<float>(q.y()), code(q.x(), q.y()) });
    }
  map.update(PointsView{ pts.data(), pts.size() / 3, 3 }, PointsView(), Eigen::Vector3d(0, 0, 100), 0.0);
  const double x0 = map.originX(), y0 = map.originY(), side = map.size() * map.resolution();

  for (const Eigen::Vector2d& move :
       { Eigen::Vector2d(1.73, -0.81), Eigen::Vector2d(-2.4, 0.35), Eigen::Vector2d(0.9, 2.2) })
  {
    const Eigen::Vector2d robot = map.robot() + move;
    map.moveTo(robot.x(), robot.y());
    int kept = 0;
    for (int r = 0; r < map.size(); ++r)
      for (int c = 0; c < map.size(); ++c)
      {
        const Eigen::Vector2d q = centre(map, r, c);
        const CellState s = map.cell(r, c);
        const bool filled_originally = q.x() > x0 && q.x() < x0 + side && q.y() > y0 && q.y() < y0 + side;
        // Cells seen at the start stay, as long as they never left the window; the others are empty.
        if (s.count > 0)
        {
          ASSERT_TRUE(filled_originally) << "stale data at " << q.transpose();
          ASSERT_FLOAT_EQ(s.ground, code(q.x(), q.y())) << "cell at " << q.transpose() << " holds another cell's data";
          ++kept;
        }
      }
    EXPECT_GT(kept, 0);
  }
  // Back where it started: exactly the cells inside every window on the way survived.
  map.moveTo(0.0, 0.0);
  const double robots_x[] = { 0.0, 1.73, -0.67, 0.23 }, robots_y[] = { 0.0, -0.81, -0.46, 1.74 };
  int kept = 0;
  for (int r = 0; r < map.size(); ++r)
    for (int c = 0; c < map.size(); ++c)
    {
      const Eigen::Vector2d q = centre(map, r, c);
      bool survived = true;
      for (int i = 0; i < 4; ++i)  // window i: [floor(x_i / res) * res - 2 m, + 4 m) in each axis
      {
        const double wx = std::floor(robots_x[i] * 10.0 + 1e-9) * 0.1 - 2.0,
                     wy = std::floor(robots_y[i] * 10.0 + 1e-9) * 0.1 - 2.0;
        survived = survived && q.x() > wx && q.x() < wx + 4.0 && q.y() > wy && q.y() < wy + 4.0;
      }
      const bool has = map.cell(r, c).count > 0;
      ASSERT_EQ(has, survived) << "cell at " << q.transpose();
      kept += has;
    }
  EXPECT_EQ(kept, 16 * 14);  // x in [-0.3, 1.3), y in [-0.3, 1.1)

  map.moveTo(100.0, 0.0);  // a jump beyond the window clears everything
  for (int r = 0; r < map.size(); ++r)
    for (int c = 0; c < map.size(); ++c)
      ASSERT_EQ(map.cell(r, c).count, 0u);
}

TEST(TerrainMap, NearCellsAreKeptFarCellsAgeOut)
{
  TerrainMapParams p;
  p.keep_radius_m = 3.0;
  p.max_age_s = 5.0;
  TerrainMap map(p);
  map.moveTo(0.0, 0.0);
  const std::vector<float> pts = { 1.0f, 0.5f, 0.0f, -2.0f, 1.5f, 0.0f, 6.0f, 0.0f, 0.0f, 0.0f, -9.0f, 0.0f };
  map.update(PointsView{ pts.data(), 4, 3 }, PointsView(), Eigen::Vector3d(0, 0, kSensorHeight), 0.0);
  map.update(PointsView(), PointsView(), Eigen::Vector3d(0, 0, kSensorHeight), 4.9);  // not old enough yet
  EXPECT_EQ(at(map, 6.0, 0.0).count, 1u);
  map.update(PointsView(), PointsView(), Eigen::Vector3d(0, 0, kSensorHeight), 5.2);
  EXPECT_EQ(at(map, 1.0, 0.5).count, 1u) << "within keep_radius_m: kept";
  EXPECT_EQ(at(map, -2.0, 1.5).count, 1u) << "within keep_radius_m: kept";
  EXPECT_EQ(at(map, 6.0, 0.0).count, 0u) << "far and older than max_age_s: cleared";
  EXPECT_EQ(at(map, 0.0, -9.0).count, 0u) << "far and older than max_age_s: cleared";
  // The robot moves away: the kept cell is now far, and ages out on the next update.
  map.moveTo(5.0, 0.0);
  map.update(PointsView(), PointsView(), Eigen::Vector3d(5, 0, kSensorHeight), 5.3);
  EXPECT_EQ(at(map, 1.0, 0.5).count, 0u);
}

TEST(TerrainMap, RayUpperBoundFindsAPitWhoseFloorReturnsNothing)
{
  // A 2 m long, 0.5 m deep pit 4 m ahead; its floor absorbs every beam (no return), its walls do not.
  scene::Terrain terrain;
  terrain.height = [](double x, double y) { return scene::inBox(x, y, 4.0, 6.0, -1.5, 1.5) ? -0.5 : 0.0; };
  terrain.absorbs = [](double x, double y) { return scene::inBox(x, y, 4.0, 5.999, -1.5, 1.5); };
  terrain.obstacle = [](double x, double y) { return scene::inBox(x, y, 4.0, 6.0, -1.5, 1.5); };  // pit walls
  const Eigen::Vector3d sensor(0, 0, kSensorHeight);
  scene::Beams beams;
  beams.azimuth_step_deg = 0.2;
  const scene::Cloud cloud = scene::scan(terrain, sensor, beams);
  TerrainMap map;
  map.moveTo(0.0, 0.0);
  const auto stats = map.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.0);
  EXPECT_GT(stats.rays_walked, 1000u);

  // Cells inside the pit near its far wall: no return at all, but the rays that hit the wall passed
  // below the rim level over them.
  int bounded = 0;
  for (double x = 5.55; x < 5.95; x += 0.1)
    for (double y = -0.3; y <= 0.3; y += 0.1)
    {
      const CellState s = at(map, x, y);
      EXPECT_EQ(s.count, 0u) << "the pit floor returned a point at " << x << ", " << y;
      bounded += s.upper_bound < -0.2f;
    }
  EXPECT_GT(bounded, 15) << "the pit near its far wall should be bounded below -0.2 m by the rays";

  // An upper bound is never below the surface the rays passed over (beyond the noise margin).
  int checked = 0;
  for (int r = 0; r < map.size(); ++r)
    for (int c = 0; c < map.size(); ++c)
    {
      const CellState s = map.cell(r, c);
      if (!std::isfinite(s.upper_bound))
        continue;
      const Eigen::Vector2d q = centre(map, r, c);
      double lowest = std::numeric_limits<double>::infinity();
      for (double dx = -0.05; dx <= 0.05; dx += 0.025)
        for (double dy = -0.05; dy <= 0.05; dy += 0.025)
          lowest = std::min(lowest, terrain.height(q.x() + dx, q.y() + dy));
      ASSERT_GE(s.upper_bound, lowest - 1e-4) << "cell at " << q.transpose();
      ++checked;
    }
  EXPECT_GT(checked, 5000);
}

// Stale ground (stale_ground_margin_m): what odometry drift on a hillside leaves in the map, one rule each.
namespace
{
// n ground returns at (x, y, z), as one update's ground cloud.
std::vector<float> groundAt(double x, double y, double z, int n)
{
  std::vector<float> pts;
  for (int i = 0; i < n; ++i)
    pts.insert(pts.end(), { static_cast<float>(x), static_cast<float>(y), static_cast<float>(z) });
  return pts;
}

// An empty map centred on the sensor's foot, with stale_ground_margin_m = margin and every ray walked.
TerrainMap staleMap(double margin)
{
  TerrainMapParams p;
  p.stale_ground_margin_m = margin;
  p.ray_decimation = 1;
  TerrainMap map(p);
  map.moveTo(0.0, 0.0);
  return map;
}

// One update of ground returns only, from the sensor above the origin.
void addGround(TerrainMap& map, const std::vector<float>& ground, double stamp)
{
  const std::vector<float> none;
  map.update({ ground.data(), ground.size() / 3, 3 }, { none.data(), 0, 3 }, Eigen::Vector3d(0.0, 0.0, kSensorHeight),
             stamp);
}
}  // namespace

TEST(TerrainMap, ARayBelowTheRememberedGroundForgetsIt)
{
  for (const double margin : { TerrainMapParams().stale_ground_margin_m, 0.0 })
  {
    TerrainMap map = staleMap(margin);
    addGround(map, groundAt(4.05, 0.05, 0.5, 10), 0.0);
    ASSERT_EQ(at(map, 4.05, 0.05).ground_count, 10u);
    // A later return 8 m out on the ground at 0: its ray passes 0.33 m high over the cell remembered at 0.5.
    addGround(map, groundAt(8.05, 0.05, 0.0, 1), 1.0);
    if (margin > 0.0)
      EXPECT_EQ(at(map, 4.05, 0.05).ground_count, 0u) << "the ray passed 0.17 m under the remembered ground";
    else
      EXPECT_EQ(at(map, 4.05, 0.05).ground_count, 10u) << "with the rule off the ground is kept";
  }
}

TEST(TerrainMap, AGroundReturnOfANewUpdateFarFromTheMeanRestartsIt)
{
  for (const double margin : { TerrainMapParams().stale_ground_margin_m, 0.0 })
  {
    TerrainMap map = staleMap(margin);
    addGround(map, groundAt(2.05, 0.05, 0.0, 10), 0.0);
    addGround(map, groundAt(2.05, 0.05, 0.03, 1), 0.1);  // within the margin: averaged
    EXPECT_NEAR(at(map, 2.05, 0.05).ground, 0.03 / 11, 1e-5);
    addGround(map, groundAt(2.05, 0.05, 0.2, 1), 0.2);  // 0.2 m off the mean
    const CellState s = at(map, 2.05, 0.05);
    if (margin > 0.0)
    {
      EXPECT_NEAR(s.ground, 0.2, 1e-5) << "the mean starts again from the new update";
      EXPECT_EQ(s.ground_count, 1u);
      EXPECT_EQ(s.count, 1u);
    }
    else
      EXPECT_NEAR(s.ground, (0.03 + 0.2) / 12, 1e-5);
  }
}

TEST(TerrainMap, EachUpdatesRaysReplaceTheBoundsEarlierUpdatesLeft)
{
  for (const double margin : { TerrainMapParams().stale_ground_margin_m, 0.0 })
  {
    TerrainMap map = staleMap(margin);
    addGround(map, groundAt(6.05, 0.05, -0.3, 1), 0.0);  // over (5.05, 0.05) at about -0.13
    const float first = at(map, 5.05, 0.05).upper_bound;
    addGround(map, groundAt(6.05, 0.05, 0.0, 1), 1.0);  // the same ray ends 0.3 m higher
    const float second = at(map, 5.05, 0.05).upper_bound;
    ASSERT_TRUE(std::isfinite(first));
    if (margin > 0.0)
      EXPECT_GT(second, first + 0.2f) << "the newer update's ray sets the bound";
    else
      EXPECT_FLOAT_EQ(second, first) << "the all-time minimum";
  }
}

TEST(TerrainMap, NoReturnBeamsBoundTheCellsTheyCross)
{
  TerrainMap map;
  map.moveTo(0.0, 0.0);
  // One beam going down at 10 degrees along +x from 0.665 m: it crosses z = 0 at 3.77 m. Beyond that,
  // with no return, the ground must be lower than the beam.
  const double el = -10.0 * scene::kPi / 180.0;
  const std::vector<float> dirs = { static_cast<float>(std::cos(el)), 0.0f, static_cast<float>(std::sin(el)) };
  map.update(PointsView(), PointsView(), Eigen::Vector3d(0, 0, kSensorHeight), 0.0, PointsView{ dirs.data(), 1, 3 });
  const double slope = std::tan(-el);
  for (double x : { 1.05, 3.05, 5.05, 10.05 })
  {
    const float ub = at(map, x, 0.05).upper_bound;
    const double ray_at_cell_entry = kSensorHeight - slope * (x - 0.05);
    EXPECT_NEAR(ub, ray_at_cell_entry + map.params().ray_margin_m, 1e-4) << "x = " << x;
  }
  EXPECT_FALSE(std::isfinite(at(map, 1.05, 1.05).upper_bound)) << "a cell the beam did not cross";
}

namespace
{
// Flat ground with pits (0.15 and 0.5 m deep) and a bump: a height field, as the gap walk assumes.
scene::Terrain pitsAndBump()
{
  scene::Terrain t;
  t.height = [](double x, double y) {
    if (scene::inBox(x, y, 4.0, 5.0, -0.5, 0.5))
      return -0.15;
    if (scene::inBox(x, y, -7.0, -4.0, 1.0, 3.0))
      return -0.5;
    if (scene::inBox(x, y, 2.0, 2.6, 3.0, 3.6))
      return 0.25;
    return 0.0;
  };
  t.obstacle = [](double x, double y) {
    return scene::inBox(x, y, 4.0, 5.0, -0.5, 0.5) || scene::inBox(x, y, -7.0, -4.0, 1.0, 3.0) ||
           scene::inBox(x, y, 2.0, 2.6, 3.0, 3.6);
  };
  return t;
}
}  // namespace

TEST(TerrainMap, GapWalkBoundsAHeightFieldAsLowAsEveryRayWalkedWhole)
{
  // The reference walks every ray over its whole part; the default walks each ray of an azimuth bin
  // only beyond where the bin's nearer rays ended. On a height field the lowest ray over a cell is the
  // one that returned next beyond it, so the bounds that find pits must agree.
  const scene::Terrain terrain = pitsAndBump();
  const Eigen::Vector3d sensor(0.2, 0.0, kSensorHeight);
  const scene::Cloud cloud = scene::scan(terrain, sensor);
  TerrainMapParams whole;
  whole.ray_azimuth_bins = 0;
  TerrainMap reference(whole), gap;
  reference.moveTo(0.0, 0.0);
  gap.moveTo(0.0, 0.0);
  const auto ref_stats = reference.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.0);
  const auto gap_stats = gap.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.0);
  EXPECT_LT(gap_stats.cells_visited * 2, ref_stats.cells_visited) << "the gap walk should visit far fewer cells";

  int low = 0;
  for (int r = 0; r < gap.size(); ++r)
    for (int c = 0; c < gap.size(); ++c)
    {
      const float ref_ub = reference.cell(r, c).upper_bound, gap_ub = gap.cell(r, c).upper_bound;
      if (std::isfinite(gap_ub))
      {
        ASSERT_GE(gap_ub, ref_ub - 1e-4f)
            << "the gap walk bounds no cell lower than the rays do (" << r << ", " << c << ")";
      }
      if (!(ref_ub < -0.02f))
        continue;  // only the bounds that say "lower than the ground around": pit cells
      ++low;
      EXPECT_NEAR(gap_ub, ref_ub, 0.01f) << "a pit cell's bound (" << r << ", " << c << ")";
    }
  EXPECT_GT(low, 20) << "the pits should hold cells bounded below the ground";
}

TEST(TerrainMap, ThreadCountDoesNotChangeTheMap)
{
  const scene::Terrain terrain = pitsAndBump();
  TerrainMapParams single, threaded;
  single.num_threads = 1;
  threaded.num_threads = 3;
  TerrainMap one(single), three(threaded);
  std::size_t rays_one = 0, rays_three = 0;
  for (int k = 0; k < 3; ++k)  // three poses: the window moves between the clouds
  {
    const Eigen::Vector3d sensor(0.2 + 1.5 * k, 0.3 * k, kSensorHeight);
    const scene::Cloud cloud = scene::scan(terrain, sensor);
    for (TerrainMap* map : { &one, &three })
    {
      map->moveTo(sensor.x() - 0.2, sensor.y());
      const auto stats = map->update(cloud.groundView(), cloud.obstacleView(), sensor, 0.1 * k);
      (map == &one ? rays_one : rays_three) += stats.rays_walked;
    }
  }
  EXPECT_EQ(rays_one, rays_three) << "a ray split between bands counts once";
  for (int r = 0; r < one.size(); ++r)
    for (int c = 0; c < one.size(); ++c)
    {
      const CellState a = one.cell(r, c), b = three.cell(r, c);
      ASSERT_EQ(a.count, b.count) << r << ", " << c;
      ASSERT_EQ(a.ground_count, b.ground_count) << r << ", " << c;
      ASSERT_EQ(a.last_seen, b.last_seen) << r << ", " << c;
      if (a.ground_count > 0)
      {
        ASSERT_EQ(a.ground, b.ground) << r << ", " << c;
      }
      if (std::isfinite(a.upper_bound) || std::isfinite(b.upper_bound))
      {
        ASSERT_NEAR(a.upper_bound, b.upper_bound, 1e-5f) << r << ", " << c;
      }
    }
}

TEST(TerrainMap, RejectsBadParameters)
{
  TerrainMapParams p;
  p.size_cells = 301;
  EXPECT_THROW(TerrainMap{ p }, std::invalid_argument);
  p = TerrainMapParams();
  p.resolution_m = 0.0;
  EXPECT_THROW(TerrainMap{ p }, std::invalid_argument);
  p = TerrainMapParams();
  p.num_threads = 0;
  EXPECT_THROW(TerrainMap{ p }, std::invalid_argument);
  p = TerrainMapParams();
  p.ray_azimuth_bins = -1;
  EXPECT_THROW(TerrainMap{ p }, std::invalid_argument);
}

TEST(TerrainMap, GroundPlaneRoundTheBlindZoneIsTheHillsidesPlane)
{
  // An analytic plane z = 0.3 + tan(12 deg) y - 0.05 x scanned from 0.665 m above it: the fitted plane round
  // the blind zone (2.5-5 m) is that plane; an empty map or too few cells give none.
  const double gy = std::tan(12.0 * M_PI / 180.0), gx = -0.05;
  scene::Terrain terrain;
  terrain.height = [&](double x, double y) { return 0.3 + gx * x + gy * y; };
  const Eigen::Vector3d sensor(0.0, 0.0, 0.3 + 0.665);
  const scene::Cloud cloud = scene::scan(terrain, sensor);
  TerrainMap map;
  map.moveTo(0.0, 0.0);
  EXPECT_FALSE(map.groundPlane(0.0, 0.0, 2.5, 5.0, 10).has_value());
  map.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.0);
  const auto plane = map.groundPlane(0.0, 0.0, 2.5, 5.0, 200);
  ASSERT_TRUE(plane.has_value());
  EXPECT_NEAR(plane->x(), 0.3, 0.02);
  EXPECT_NEAR(plane->y(), gx, 0.005);
  EXPECT_NEAR(plane->z(), gy, 0.005);
  EXPECT_FALSE(map.groundPlane(0.0, 0.0, 2.5, 5.0, 1000000).has_value());
  EXPECT_FALSE(map.groundPlane(0.0, 0.0, 5.0, 2.5, 10).has_value());
}

// ---- forgetting what has gone (issue 22) -------------------------------------------------------------
namespace
{
// A box 0.6 x 0.6 m, 1.7 m high (a walker) standing with its south-west corner at (x0, y0), as the segmenter
// sees it: hits on it are obstacle returns.
scene::Terrain walkerAt(double x0, double y0, bool present = true)
{
  scene::Terrain t{
    [=](double x, double y) { return present && scene::inBox(x, y, x0, x0 + 0.6, y0, y0 + 0.6) ? 1.7 : 0.0; },
    [=](double x, double y) { return present && scene::inBox(x, y, x0 - 0.02, x0 + 0.62, y0 - 0.02, y0 + 0.62); }
  };
  return t;
}

// Range noise (metres, 1 sigma) on every point of a cloud, along its ray from the sensor: what the simulator adds.
void addRangeNoise(scene::Cloud& cloud, const Eigen::Vector3d& sensor, double sigma, unsigned seed)
{
  std::srand(seed);
  const auto gauss = [] {
    double s = 0.0;  // Irwin-Hall: 12 uniforms, mean 6, variance 1
    for (int k = 0; k < 12; ++k)
      s += std::rand() / static_cast<double>(RAND_MAX);
    return s - 6.0;
  };
  for (std::vector<float>* pts : { &cloud.ground, &cloud.obstacle })
    for (std::size_t i = 0; i + 2 < pts->size(); i += 3)
    {
      Eigen::Vector3d p((*pts)[i], (*pts)[i + 1], (*pts)[i + 2]);
      const Eigen::Vector3d d = (p - sensor).normalized();
      p += d * sigma * gauss();
      for (int k = 0; k < 3; ++k)
        (*pts)[i + k] = static_cast<float>(p[k]);
    }
}

// Cells of the map with obstacle returns inside [x0, x1] x [y0, y1] (whose highest lies above `above`, metres).
int obstacleCells(const TerrainMap& map, double x0, double x1, double y0, double y1,
                  double above = -std::numeric_limits<double>::infinity())
{
  int n = 0;
  for (int r = 0; r < map.size(); ++r)
    for (int c = 0; c < map.size(); ++c)
    {
      const Eigen::Vector2d p = centre(map, r, c);
      const CellState s = map.cell(r, c);
      n += scene::inBox(p.x(), p.y(), x0, x1, y0, y1) && s.count > s.ground_count && s.obstacle_max_z > above;
    }
  return n;
}

scene::Beams shortBeams()
{
  scene::Beams b;
  b.max_range_m = 20.0;  // the scenes lie within 12 m: shorter marching
  return b;
}
}  // namespace

TEST(TerrainMap, AWalkerThatMovesAwayIsClearedWithinClearAfterScansAndNotBefore)
{
  TerrainMapParams p;
  p.clear_after_scans = 3;
  TerrainMap map(p);
  const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
  map.moveTo(0.0, 0.0);
  double stamp = 0.0;
  const auto scanOnce = [&](const scene::Terrain& t, unsigned seed) {
    scene::Cloud cloud = scene::scan(t, sensor, shortBeams());
    addRangeNoise(cloud, sensor, 0.02, seed);
    map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp += 0.1);
  };
  for (unsigned k = 0; k < 3; ++k)
    scanOnce(walkerAt(5.0, -0.3), k);  // standing 5 m ahead
  const int seen = obstacleCells(map, 4.8, 5.8, -0.5, 0.5);
  ASSERT_GE(seen, 5) << "the walker's face should be in the map";
  // It walks away to the side: the ground behind where it stood is now in view.
  const scene::Terrain gone = walkerAt(5.0, 3.0);
  for (int k = 1; k < p.clear_after_scans; ++k)
  {
    scanOnce(gone, 10 + k);
    EXPECT_GT(obstacleCells(map, 4.8, 5.8, -0.5, 0.5), seen / 2) << "cleared before clear_after_scans, at scan " << k;
  }
  scanOnce(gone, 20);
  EXPECT_EQ(obstacleCells(map, 4.8, 5.8, -0.5, 0.5), 0)
      << "a ghost of the walker is left after " << p.clear_after_scans << " scans seeing the ground through it";
  EXPECT_GE(obstacleCells(map, 4.8, 5.8, 2.8, 3.8), 3) << "the walker where it is now is in the map";
  // Where it stood is where something moved (what the planner's wrapper waits for), lately and only there.
  EXPECT_GE(map.clearedNear(5.3, 0.0, 1.0, stamp - 0.05), 5u);
  EXPECT_EQ(map.clearedNear(5.3, 0.0, 1.0, stamp + 0.05), 0u) << "nothing was cleared after the last update";
  EXPECT_EQ(map.clearedNear(5.3, -4.0, 1.0, stamp - 10.0), 0u);
  EXPECT_EQ(map.clearedNear(5.3, 3.3, 0.4, stamp - 10.0), 0u) << "where the walker is now was never cleared";

  // The same with clearing off: the ghost stays (the test's scene does contradict the cells).
  p.clear_after_scans = 0;
  TerrainMap keeps(p);
  keeps.moveTo(0.0, 0.0);
  scene::Cloud there = scene::scan(walkerAt(5.0, -0.3), sensor, shortBeams());
  keeps.update(there.groundView(), there.obstacleView(), sensor, 0.1);
  scene::Cloud after = scene::scan(gone, sensor, shortBeams());
  for (int k = 0; k < 5; ++k)
    keeps.update(after.groundView(), after.obstacleView(), sensor, 0.2 + 0.1 * k);
  EXPECT_GE(obstacleCells(keeps, 4.8, 5.8, -0.5, 0.5), 5);
}

TEST(TerrainMap, APitAndABoxOutOfViewAreKept)
{
  // A pit 0.8 m deep, 1.5 m long, 4-5.5 m ahead: its floor and walls are obstacle returns (the segmenter
  // keeps pit floors out of the ground); rays into it end on them, rays beyond it end on the far ground.
  const double pit_x0 = 4.0, pit_x1 = 5.5;
  scene::Terrain pit{ [=](double x, double y) { return scene::inBox(x, y, pit_x0, pit_x1, -1.0, 1.0) ? -0.8 : 0.0; },
                      [=](double x, double y) {
                        return scene::inBox(x, y, pit_x0 - 0.02, pit_x1 + 0.02, -1.02, 1.02);
                      } };
  TerrainMapParams p;
  // Twice: the floor as obstacle returns, then as ground returns (a segmenter that takes a wide floor for
  // ground), its walls (the 0.2 m next to the rim) obstacle returns either way.
  scene::Terrain floor_ground = pit;
  floor_ground.obstacle = [=](double x, double y) {
    return scene::inBox(x, y, pit_x0 - 0.02, pit_x1 + 0.02, -1.02, 1.02) &&
           !scene::inBox(x, y, pit_x0 + 0.2, pit_x1 - 0.2, -0.8, 0.8);
  };
  for (const scene::Terrain* terrain : { &pit, &floor_ground })
  {
    TerrainMap map(p);
    map.moveTo(0.0, 0.0);
    double stamp = 0.0;
    // The vehicle drives up to 2 m short of the pit, 20 scans, and the pit stays in the map the whole way.
    int first = -1;
    for (int k = 0; k < 20; ++k)
    {
      const Eigen::Vector3d sensor(0.1 * k, 0.05 * std::sin(k), kSensorHeight);
      map.moveTo(sensor.x(), sensor.y());
      scene::Cloud cloud = scene::scan(*terrain, sensor, shortBeams());
      addRangeNoise(cloud, sensor, 0.02, 100 + k);
      const auto stats = map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp += 0.1);
      const int now = obstacleCells(map, pit_x0, pit_x1, -1.0, 1.0);
      if (first < 0)
        first = now;
      EXPECT_GE(now, first) << "pit cells were forgotten at scan " << k << " (" << stats.cells_cleared << " cleared)";
    }
    EXPECT_GT(first, 10);
  }

  // A box seen once, then gone while the sensor looks the other way: nothing contradicts it, it stays.
  TerrainMap away(p);
  const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
  away.moveTo(0.0, 0.0);
  scene::Cloud there = scene::scan(walkerAt(5.0, -0.3), sensor, shortBeams());
  away.update(there.groundView(), there.obstacleView(), sensor, 0.1);
  const int seen = obstacleCells(away, 4.8, 5.8, -0.5, 0.5);
  ASSERT_GE(seen, 5);
  scene::Beams behind = shortBeams();
  behind.azimuth_min_deg = 90.0;  // looking backwards only
  behind.azimuth_max_deg = 270.0;
  scene::Cloud back = scene::scan(walkerAt(5.0, 3.0, false), sensor, behind);
  for (int k = 0; k < 10; ++k)
    away.update(back.groundView(), back.obstacleView(), sensor, 0.2 + 0.1 * k);
  EXPECT_EQ(obstacleCells(away, 4.8, 5.8, -0.5, 0.5), seen);
}

TEST(TerrainMap, AStaticWallIsNeverClearedOnADriveBy)
{
  // A wall 0.4 m thick, 1.0 m high, 6 m long, 3 m to the left of a straight drive of 8 m: seen head-on,
  // obliquely and from behind, with range noise; every cell of it that ever had obstacle returns keeps them.
  const auto wallCells = [](double x, double y) { return scene::inBox(x, y, 2.0, 8.0, 3.0, 3.4); };
  scene::Terrain wall{ [=](double x, double y) { return wallCells(x, y) ? 1.0 : 0.0; },
                       [=](double x, double y) { return scene::inBox(x, y, 1.98, 8.02, 2.98, 3.42); } };
  TerrainMapParams p;
  p.max_age_s = 0.0;  // nothing ages out: only rays could clear
  TerrainMap map(p);
  double stamp = 0.0;
  int most = 0;
  for (int k = 0; k < 40; ++k)
  {
    const Eigen::Vector3d sensor(-2.0 + 0.25 * k, 0.0, kSensorHeight);
    map.moveTo(sensor.x(), sensor.y());
    scene::Cloud cloud = scene::scan(wall, sensor, shortBeams());
    addRangeNoise(cloud, sensor, 0.02, 200 + k);
    map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp += 0.1);
    const int now = obstacleCells(map, 2.0, 8.0, 3.0, 3.4);
    EXPECT_GE(now, most) << "wall cells were cleared at scan " << k;
    most = std::max(most, now);
  }
  EXPECT_GT(most, 60) << "the wall's face and top should be in the map";
}

namespace
{
// Hand-placed returns seen from (0, 0, 0.7): rows of ground at y = each of `rows` from 0.55 to 3.85 m, plus
// `obstacle`, in one update; then clear_after_scans updates of `later_ground` and `later_obstacle` (what the
// later scans see: the rays to later_ground's returns pass through the cells before them).
PointsView view(const std::vector<float>& v)
{
  return PointsView{ v.data(), v.size() / 3, 3 };
}

void seeThenScan(TerrainMap& map, std::initializer_list<float> rows, const std::vector<float>& obstacle,
                 const std::vector<float>& later_ground, const std::vector<float>& later_obstacle)
{
  const Eigen::Vector3d sensor(0.0, 0.0, 0.7);
  map.moveTo(0.0, 0.0);
  std::vector<float> ground;
  for (const float y : rows)
    for (float x = 0.55f; x < 3.9f; x += 0.1f)
      ground.insert(ground.end(), { x, y, 0.0f });
  map.update(view(ground), view(obstacle), sensor, 0.0);
  for (int k = 1; k <= map.params().clear_after_scans; ++k)
    map.update(view(later_ground), view(later_obstacle), sensor, 0.1 * k);
}
}  // namespace

TEST(TerrainMap, ARayEndingOnAWallsFootTakenForGroundClearsNothingInFrontOfIt)
{
  // The segmenter calls the lowest returns of a wall's face ground. In the simulator the face slopes across
  // the cell before it and odometry drift moves it by centimetres, so that cell holds face returns too; rays
  // ending on the feet passed through them and cleared them (a dead end's walls read as moving bodies: half
  // speed). Row y = 0.05: the wall's cell (4.0-4.1) holds obstacle returns 0.3-0.9 m up and the feet, 0.25 m
  // up, as ground; the rays to the feet must not clear the face returns 0.1-0.6 m up in the cell before
  // (3.9-4.0). Row y = -0.95, the same rays end on bare ground: there they clear (a body that left).
  TerrainMap map;
  const std::vector<float> wall{ 4.05f, 0.05f, 0.3f, 4.05f, 0.05f, 0.9f };
  std::vector<float> first{ 3.95f, 0.05f, 0.1f, 3.95f, 0.05f, 0.6f, 3.95f, -0.95f, 0.1f, 3.95f, -0.95f, 0.6f };
  first.insert(first.end(), wall.begin(), wall.end());
  // Later scans: the wall's returns and its feet again; the face returns before it not (out of this scan).
  seeThenScan(map, { 0.05f, -0.95f }, first, { 4.05f, 0.05f, 0.25f, 4.05f, -0.95f, 0.0f }, wall);
  const CellState before_wall = at(map, 3.95, 0.05), before_bare = at(map, 3.95, -0.95);
  EXPECT_GT(before_wall.count, before_wall.ground_count) << "the face's returns before the wall were cleared";
  EXPECT_EQ(before_bare.count, before_bare.ground_count) << "rays to bare ground did not clear what stood there";
}

TEST(TerrainMap, ClearedCellsNextToObstacleReturnsAreNoMotionWithApart)
{
  // Two cells cleared by rays to the ground beyond them: one 0.2 m from obstacle returns that are hit again
  // in every scan (a wall that odometry drift moved by a cell), one with nothing near (a body that left).
  TerrainMap map;
  const std::vector<float> wall{ 3.95f, -0.75f, 0.1f, 3.95f, -0.75f, 0.6f };
  std::vector<float> first{ 3.95f, -0.95f, 0.1f, 3.95f, -0.95f, 0.6f, 3.95f, 1.05f, 0.1f, 3.95f, 1.05f, 0.6f };
  first.insert(first.end(), wall.begin(), wall.end());
  seeThenScan(map, { -0.95f, 1.05f }, first, { 4.05f, -0.95f, 0.0f, 4.05f, 1.05f, 0.0f }, wall);
  EXPECT_EQ(map.clearedNear(0.0, 0.0, 6.0, 0.05), 2u);
  EXPECT_EQ(map.clearedNear(0.0, 0.0, 6.0, 0.05, 0.3), 1u) << "the cell next to the wall's returns counted";
  EXPECT_EQ(map.clearedNear(0.0, 0.0, 6.0, 0.05, 0.1), 2u) << "0.2 m apart is beyond apart_m 0.1";
}

TEST(TerrainMap, ClearedPitFloorReturnsAreNoMotionWithMinRise)
{
  // A pit's floor 0.4-0.9 m down, its returns labelled obstacle in one scan and ground in the next (the
  // segmenter flickers on a wide ditch's floor): rays ending on the floor clear the cells they cross. Nothing
  // stood there: with min_rise_m 0.3 they are no motion; a body 1.1 m high that left is.
  TerrainMap map;
  const std::vector<float> floor_and_body{ 3.95f, -0.95f, -0.9f, 3.95f, -0.95f, -0.4f,   // the floor
                                           3.95f, 1.05f,  0.1f,  3.95f, 1.05f,  1.1f };  // a body
  // Later: the floor as ground beyond the floor cell; the ground beyond the body.
  seeThenScan(map, { -0.95f, 1.05f }, floor_and_body, { 4.05f, -0.95f, -0.6f, 4.05f, 1.05f, 0.0f }, {});
  EXPECT_EQ(map.clearedNear(0.0, 0.0, 6.0, 0.05), 2u) << "both should be cleared";
  EXPECT_EQ(map.clearedNear(0.0, 0.0, 6.0, 0.05, 0.0, 0.3), 1u) << "the pit floor counted as motion";
}

TEST(TerrainMap, WalkersFurtherAwayAreClearedToo)
{
  // Seen from 7-11 m the lowest rings hit the ground in front of a walker: its returns start well above the
  // ground (the cell's lowest return 0.2-0.5 m up), and the rays that pass where it stood skim the ground
  // below them (the pit guard of rays through the returns' span would reject them).
  for (double x : { 7.0, 9.0, 11.0 })
  {
    TerrainMapParams p;
    TerrainMap map(p);
    const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
    map.moveTo(0.0, 0.0);
    double stamp = 0.0;
    for (unsigned k = 0; k < 3; ++k)
    {
      scene::Cloud cloud = scene::scan(walkerAt(x, -0.3), sensor, shortBeams());
      addRangeNoise(cloud, sensor, 0.02, 300 + k);
      map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp += 0.1);
    }
    ASSERT_GE(obstacleCells(map, x - 0.2, x + 0.8, -0.5, 0.5), 3) << x;
    for (unsigned k = 0; k < static_cast<unsigned>(p.clear_after_scans); ++k)
    {
      scene::Cloud cloud = scene::scan(walkerAt(x, 3.0), sensor, shortBeams());
      addRangeNoise(cloud, sensor, 0.02, 400 + k);
      map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp += 0.1);
    }
    // Above 0.1 m (Traversability's max_step_m: what could be lethal) nothing is left. At 11 m one cell keeps a
    // return 0.09 m up that the ray passing there grazes at its own height: what the top of a low bump looks like.
    EXPECT_EQ(obstacleCells(map, x - 0.2, x + 0.8, -0.5, 0.5, 0.1), 0) << "a ghost left of the walker at " << x << " m";
    EXPECT_LE(obstacleCells(map, x - 0.2, x + 0.8, -0.5, 0.5), 1) << x;
  }
}

namespace
{
// Flat ground scanned from the sensor, with `extra` obstacle returns added to the first update only.
void scanFlat(TerrainMap& map, const Eigen::Vector3d& sensor, double stamp, const std::vector<float>& extra,
              unsigned seed)
{
  scene::Terrain flat{ [](double, double) { return 0.0; } };
  scene::Cloud cloud = scene::scan(flat, sensor, shortBeams());
  addRangeNoise(cloud, sensor, 0.02, seed);
  cloud.obstacle.insert(cloud.obstacle.end(), extra.begin(), extra.end());
  map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp);
}
}  // namespace

TEST(TerrainMap, ReturnsHighAboveTheGroundAreClearedUpToClearStand)
{
  // A moving walker leaves cells holding only returns of its upper body (the rings below hit it in other
  // cells): 0.6-1.1 m up at 6 m. Rays that skim the ground under them clear them with the default
  // clear_stand_m (2 m); with 0.5 m they are an overhang the rays pass under, and stay.
  std::vector<float> body;
  for (double z = 0.6; z <= 1.1; z += 0.1)
    body.insert(body.end(), { 6.05f, 0.05f, static_cast<float>(z) });
  const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
  for (double stand : { 2.0, 0.5 })
  {
    TerrainMapParams p;
    p.clear_stand_m = stand;
    TerrainMap map(p);
    map.moveTo(0.0, 0.0);
    scanFlat(map, sensor, 0.1, body, 1);
    ASSERT_EQ(obstacleCells(map, 6.0, 6.1, 0.0, 0.1), 1);
    for (int k = 0; k < p.clear_after_scans; ++k)
      scanFlat(map, sensor, 0.2 + 0.1 * k, {}, 2 + k);
    EXPECT_EQ(obstacleCells(map, 6.0, 6.1, 0.0, 0.1), stand > 1.1 ? 0 : 1) << "clear_stand_m " << stand;
  }
}

TEST(TerrainMap, AClearedWalkerLeavesNoGroundAtItsFeet)
{
  // The segmenter takes a body's lowest centimetres for ground: a walker's feet are ground returns 0.1 m up,
  // which would stay a step above the ground around once its other returns are cleared.
  TerrainMapParams p;
  TerrainMap map(p);
  const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
  map.moveTo(0.0, 0.0);
  double stamp = 0.0;
  const auto scanOnce = [&](const scene::Terrain& t, unsigned seed) {
    scene::Cloud cloud = scene::scan(t, sensor, shortBeams());
    addRangeNoise(cloud, sensor, 0.02, seed);
    std::vector<float> body;  // the body's returns below 0.12 m go to the ground
    for (std::size_t i = 0; i + 2 < cloud.obstacle.size(); i += 3)
    {
      std::vector<float>& to = cloud.obstacle[i + 2] < 0.12f ? cloud.ground : body;
      to.insert(to.end(), cloud.obstacle.begin() + static_cast<long>(i),
                cloud.obstacle.begin() + static_cast<long>(i) + 3);
    }
    cloud.obstacle.swap(body);
    map.update(cloud.groundView(), cloud.obstacleView(), sensor, stamp += 0.1);
  };
  // Close enough (3.5 m) that the lowest rings hit its feet.
  for (unsigned k = 0; k < 3; ++k)
    scanOnce(walkerAt(3.5, -0.3), 500 + k);
  int feet = 0;
  for (double x : { 3.45, 3.55 })
    for (double y = -0.25; y < 0.3; y += 0.1)
      feet += at(map, x, y).ground_count > 0 && at(map, x, y).ground > 0.05f;
  ASSERT_GE(feet, 2) << "the scene should put the walker's feet into the ground returns";
  for (int k = 0; k < p.clear_after_scans; ++k)
    scanOnce(walkerAt(3.5, 3.0), 600 + k);
  EXPECT_EQ(obstacleCells(map, 3.3, 4.3, -0.5, 0.5), 0);
  for (double x : { 3.45, 3.55 })
    for (double y = -0.25; y < 0.3; y += 0.1)
    {
      const CellState s = at(map, x, y);
      EXPECT_TRUE(s.ground_count == 0 || std::abs(s.ground) < 0.05f)
          << "feet left at " << x << ", " << y << ": " << s.ground;
    }
}

TEST(TerrainMap, AnObstacleCellHoldsWhereInItItsReturnsLieAndForgetsItWithThem)
{
  // A vertical face at x = 2.537 m: the cell holding it knows its x to a 256th of the cell, not half a cell;
  // ground cells hold no box, and the box stays with its cell when the window moves.
  std::vector<float> face, ground;
  for (double y = -0.5; y <= 0.5; y += 0.013)
    for (double z = 0.05; z <= 0.5; z += 0.05)
      face.insert(face.end(), { 2.537f, static_cast<float>(y), static_cast<float>(z) });
  for (double x = 1.0; x < 2.5; x += 0.02)
    ground.insert(ground.end(), { static_cast<float>(x), 0.0f, 0.0f });
  TerrainMap map;
  map.moveTo(0.0, 0.0);
  const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
  map.update(PointsView{ ground.data(), ground.size() / 3, 3 }, PointsView{ face.data(), face.size() / 3, 3 }, sensor,
             0.0);
  const auto check = [&](const char* when) {
    int row = 0, col = 0;
    ASSERT_TRUE(map.cellOf(2.537, 0.21, row, col));
    const ObstacleHull b = map.cell(row, col).obstacle_hull;
    ASSERT_FALSE(b.empty()) << when;
    const double res = map.resolution(), x0 = map.originX() + col * res;
    EXPECT_LE(x0 + b.x_lo() * res / 256.0, 2.537 + 1e-6) << when;
    EXPECT_GE(x0 + (b.x_hi() + 1) * res / 256.0, 2.537 - 1e-6) << when;
    EXPECT_LE(b.x_hi() - b.x_lo(), 1) << when;
    EXPECT_LT(b.y_lo(), 40) << when;  // returns every 1.3 cm along y: the box spans the cell's y
    EXPECT_GT(b.y_hi(), 215) << when;
    EXPECT_TRUE(at(map, 1.55, 0.0).obstacle_hull.empty()) << when;
  };
  check("after the update");
  map.moveTo(1.03, 0.47);
  check("after the window moved");
  map.moveTo(60.0, 0.0);  // the cell leaves the window, its returns and their box with it
  map.moveTo(0.0, 0.0);
  EXPECT_TRUE(at(map, 2.537, 0.21).obstacle_hull.empty());
}

TEST(TerrainMap, AFaceAcrossACellAtAnAngleIsHeldAlongTheFaceNotByItsBoundingBox)
{
  // A face turned 25 deg from the y axis: the support points of a cell's hull are returns on it (within a 256th
  // of the cell), and reach its ends; the bounding box of the same returns has a corner 3-4 cm off the face.
  const double phi = 25.0 * M_PI / 180.0;
  const Eigen::Vector2d p0(2.5, 0.0), dir(std::sin(phi), std::cos(phi)), normal(std::cos(phi), -std::sin(phi));
  std::vector<float> face;
  for (double s = -0.5; s <= 0.5; s += 0.004)
    for (double z = 0.05; z <= 0.5; z += 0.05)
    {
      const Eigen::Vector2d q = p0 + s * dir;
      face.insert(face.end(), { static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(z) });
    }
  const std::vector<float> none;
  TerrainMap map;
  map.moveTo(0.0, 0.0);
  map.update(PointsView{ none.data(), 0, 3 }, PointsView{ face.data(), face.size() / 3, 3 },
             Eigen::Vector3d(0.0, 0.0, kSensorHeight), 0.0);
  const Eigen::Vector2d mid = p0 + 0.21 * dir;
  int row = 0, col = 0;
  ASSERT_TRUE(map.cellOf(mid.x(), mid.y(), row, col));
  const ObstacleHull h = map.cell(row, col).obstacle_hull;
  ASSERT_FALSE(h.empty());
  const double res = map.resolution(), k = res / 256.0, x0 = map.originX() + col * res, y0 = map.originY() + row * res;
  const auto metres = [&](std::uint8_t fx, std::uint8_t fy) {
    return Eigen::Vector2d(x0 + (fx + 0.5) * k, y0 + (fy + 0.5) * k);
  };
  double lo = 1e9, hi = -1e9;
  for (std::size_t j = 0; j < 8; ++j)
  {
    const Eigen::Vector2d v = metres(h.x[j], h.y[j]);
    EXPECT_LT(std::abs(normal.dot(v - p0)), 0.001) << "support point " << j;
    lo = std::min(lo, dir.dot(v - p0)), hi = std::max(hi, dir.dot(v - p0));
  }
  EXPECT_GT(hi - lo, res / std::cos(phi) - 0.01) << "the hull spans the face's part in the cell";
  double box_off = 0.0;
  for (const auto& corner : { metres(h.x_lo(), h.y_lo()), metres(h.x_hi(), h.y_hi()), metres(h.x_lo(), h.y_hi()),
                              metres(h.x_hi(), h.y_lo()) })
    box_off = std::max(box_off, std::abs(normal.dot(corner - p0)));
  EXPECT_GT(box_off, 0.03) << "the bounding box stands off the face";
}

TEST(TerrainMap, WithBoxEpochsAFacesBoxHoldsOnlyItsLastTwoEpochsOfReturns)
{
  // A face seen at x = 2.537 m, then (odometry drifted 3 cm, or a range-noise extreme) at 2.567 m: the box of
  // all returns spans both; with epochs of 1 s, once two epochs with returns have passed since the first
  // sighting only the later face is in it.
  const auto faceAt = [](float x) {
    std::vector<float> face;
    for (double y = 0.21; y <= 0.29; y += 0.01)
      for (double z = 0.05; z <= 0.5; z += 0.05)
        face.insert(face.end(), { x, static_cast<float>(y), static_cast<float>(z) });
    return face;
  };
  const auto boxAfter = [&](double epoch_s) {
    TerrainMapParams p;
    p.box_epoch_s = epoch_s;
    TerrainMap map(p);
    map.moveTo(0.0, 0.0);
    const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
    const std::vector<float> none, early = faceAt(2.537f), late = faceAt(2.567f);
    const auto scan = [&](const std::vector<float>& f, double stamp) {
      map.update(PointsView{ none.data(), 0, 3 }, PointsView{ f.data(), f.size() / 3, 3 }, sensor, stamp);
    };
    scan(early, 0.0);
    scan(late, 1.2);  // epoch 1: the box is epochs 0 and 1
    EXPECT_FALSE(at(map, 2.54, 0.25).obstacle_hull.empty());
    scan(late, 2.3);  // epoch 2: epochs 1 and 2
    return at(map, 2.54, 0.25).obstacle_hull;
  };
  const double k = TerrainMapParams().resolution_m / 256.0;  // metres per box unit
  const ObstacleHull all = boxAfter(0.0), recent = boxAfter(1.0);
  EXPECT_NEAR((all.x_hi() - all.x_lo()) * k, 0.03, 0.002) << "every return since the cell was first seen";
  EXPECT_LE(recent.x_hi() - recent.x_lo(), 1) << "the early face is two epochs old";
  EXPECT_EQ(recent.x_hi(), all.x_hi());
  EXPECT_THROW(
      [] {
        TerrainMapParams p;
        p.box_epoch_s = -1.0;
        TerrainMap m(p);
      }(),
      std::invalid_argument);
}
