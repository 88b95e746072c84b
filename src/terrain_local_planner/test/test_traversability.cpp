// Traversability: bumps, slopes, pits (with and without floor returns, remembered in the blind zone),
// unobserved cells near and far, the prior.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "synthetic_scene.h"
#include "terrain_local_planner/terrain_map.h"
#include "terrain_local_planner/traversability.h"

using terrain_local_planner::CellClass;
using terrain_local_planner::PointsView;
using terrain_local_planner::PriorGrid;
using terrain_local_planner::TerrainMap;
using terrain_local_planner::TerrainMapParams;
using terrain_local_planner::Traversability;
using terrain_local_planner::TraversabilityGrid;
using terrain_local_planner::TraversabilityParams;

namespace
{
const double kSensorHeight = 0.665;

struct Lookup
{
  const TraversabilityGrid& g;
  CellClass cls(double x, double y) const { return g.cls[index(x, y)]; }
  float cost(double x, double y) const { return g.cost[index(x, y)]; }
  std::size_t index(double x, double y) const
  {
    int r = 0, c = 0;
    EXPECT_TRUE(g.cellOf(x, y, r, c)) << x << ", " << y;
    return g.index(r, c);
  }
};

// Map filled with one sample per 5 cm over the whole window (fully observed).
void fillDense(TerrainMap& map, const scene::Terrain& terrain)
{
  const double half = 0.5 * map.size() * map.resolution() - 0.01;
  const Eigen::Vector2d o = map.robot();
  const scene::Cloud cloud = scene::sample(terrain, o.x() - half, o.x() + half, o.y() - half, o.y() + half, 0.05);
  map.update(cloud.groundView(), cloud.obstacleView(), Eigen::Vector3d(o.x(), o.y(), 50.0), 0.0);
}

TerrainMapParams smallMap()
{
  TerrainMapParams p;
  p.size_cells = 160;  // 16 m
  return p;
}

// Returns placed by hand (odom, metres), as the segmenter would label them.
struct Returns
{
  std::vector<float> ground, obstacle;
  void add(bool is_ground, double x, double y, double z)
  {
    (is_ground ? ground : obstacle).insert((is_ground ? ground : obstacle).end(), { float(x), float(y), float(z) });
  }
  // A wall's face at (x, y): returns every 5 cm from 0.05 m to top, those under 0.3 m taken for ground (its foot).
  void addFace(double x, double y, double top)
  {
    for (double z = 0.05; z <= top; z += 0.05)
      add(z < 0.3, x, y, z);
  }
  // One scan of them from (0, -2, sensor_z) into a smallMap() centred there.
  TerrainMap map(double sensor_z) const
  {
    TerrainMap m(smallMap());
    m.moveTo(0.0, -2.0);
    m.update(PointsView{ ground.data(), ground.size() / 3, 3 }, PointsView{ obstacle.data(), obstacle.size() / 3, 3 },
             Eigen::Vector3d(0.0, -2.0, sensor_z), 0.0);
    return m;
  }
};

// The vehicle drives along y = 0 from x = 0 to x_end, a scan (16 rings, the scene's ray caster, the sensor
// kSensorHeight up) every step metres and 0.1 s from stamp on.
void driveEast(TerrainMap& map, const scene::Terrain& t, double x_end, double step, double& stamp)
{
  for (double x = 0.0; x <= x_end + 1e-3; x += step, stamp += 0.1)
  {
    const Eigen::Vector3d sensor(x, 0.0, kSensorHeight);
    map.moveTo(sensor.x(), sensor.y());
    const scene::Cloud c = scene::scan(t, sensor);
    map.update(c.groundView(), c.obstacleView(), sensor, stamp);
  }
}
}  // namespace

TEST(Traversability, BumpBelowTheStepLimitIsPassableAndOneAboveIsNot)
{
  // Flat ground with a 0.05 m bump (ground to the segmenter) at x = 3 and a 0.25 m box (obstacle) at x = -3.
  scene::Terrain t;
  t.height = [](double x, double y) {
    if (scene::inBox(x, y, 2.5, 3.5, -0.5, 0.5))
      return 0.05;
    if (scene::inBox(x, y, -3.5, -2.5, -0.5, 0.5))
      return 0.25;
    return 0.0;
  };
  t.obstacle = [](double x, double y) { return scene::inBox(x, y, -3.5, -2.5, -0.5, 0.5); };
  TerrainMap map(smallMap());
  map.moveTo(0.0, 0.0);
  fillDense(map, t);
  Traversability trav;
  const Lookup at{ trav.compute(map, 0.0) };
  for (double x = 2.45; x < 3.6; x += 0.1)
    for (double y = -0.45; y < 0.5; y += 0.1)
    {
      EXPECT_EQ(at.cls(x, y), CellClass::kFree) << x << ", " << y;
      EXPECT_TRUE(std::isfinite(at.cost(x, y)));
    }
  int lethal = 0;
  for (double x = -3.45; x < -2.5; x += 0.1)
    for (double y = -0.45; y < 0.5; y += 0.1)
      lethal += at.cls(x, y) == CellClass::kStep;
  EXPECT_GE(lethal, 36) << "the box's edge cells must be steps (its flat top is not: it is never reached)";
  EXPECT_EQ(at.cls(-2.55, 0.05), CellClass::kStep) << "the box's edge";
  EXPECT_EQ(at.cls(-2.45, 0.05), CellClass::kFree) << "ground beside the box's edge: inflation keeps off it";
  EXPECT_EQ(at.cls(-1.5, 0.05), CellClass::kFree);
  // The small bump costs more than flat ground (step term), but stays finite.
  EXPECT_GT(at.cost(2.55, 0.05), at.cost(0.05, 5.05));
}

namespace
{
// A 0.6 m wall across x = 0 (0.6 m thick) with a 0.8 m passage at y = 0; the segmenter calls it obstacle.
bool passageWall(double x, double y)
{
  return scene::inBox(x, y, -0.3, 0.3, -3.0, -0.4) || scene::inBox(x, y, -0.3, 0.3, 0.4, 3.0);
}

scene::Terrain passageWallTerrain()
{
  scene::Terrain t{ [](double x, double y) { return passageWall(x, y) ? 0.6 : 0.0; } };
  t.obstacle = passageWall;
  return t;
}
}  // namespace

// Two walls 0.8 m apart (a passage 1.2 vehicle widths wide): the lethal cells are the walls' own cells, so a
// planner inflating them by half the vehicle's width still finds the passage (each wall read a cell thicker
// a side before, and passages under ~1.5 widths were refused).
TEST(Traversability, WallIsAStepOnItsOwnCellsOnly)
{
  const scene::Terrain t = passageWallTerrain();
  TerrainMap map(smallMap());
  const Eigen::Vector3d sensor(-2.5, 0.0, kSensorHeight);  // scanned from 2.5 m before it: its faces are seen
  map.moveTo(sensor.x(), sensor.y());
  const scene::Cloud cloud = scene::scan(t, sensor);
  for (int i = 0; i < 3; ++i)
    map.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.1 * i);
  Traversability trav;
  const Lookup at{ trav.compute(map, 0.0) };
  int face_steps = 0;
  for (double y = -2.55; y < 2.6; y += 0.1)  // (the plane windows round the walls' far corners are steep)
  {
    for (double x = -1.45; x < -0.4; x += 0.1)  // the ground before the wall (its face's returns fall on -0.35)
    {
      EXPECT_NE(at.cls(x, y), CellClass::kStep) << x << ", " << y;
      EXPECT_TRUE(std::isfinite(at.cost(x, y))) << x << ", " << y << " class " << int(at.cls(x, y));
    }
    face_steps +=
        passageWall(-0.25, y) && (at.cls(-0.35, y) == CellClass::kStep || at.cls(-0.25, y) == CellClass::kStep);
  }
  EXPECT_GE(face_steps, 40) << "the wall's seen face is a step";
  for (double x = -0.25; x < 0.3; x += 0.1)  // the passage: 0.8 m between the faces
    for (double y = -0.35; y < 0.4; y += 0.1)
      EXPECT_NE(at.cls(x, y), CellClass::kStep) << x << ", " << y;
}

TEST(Traversability, TheFootOfAWallsFaceTakenForGroundMakesNoPitBeforeIt)
{
  // The simulator's segmenter calls the lowest 0.1-0.3 m of a wall's face ground: those cells' "ground" stood
  // above the ground before the wall, which became a band of negative cells (narrow passages closed).
  const scene::Terrain t = passageWallTerrain();
  TerrainMap map(smallMap());
  int foot = 0;
  for (int i = 0; i < 8; ++i)  // approached from 4.5 m to 1.7 m before the wall's face
  {
    const Eigen::Vector3d sensor(-4.8 + 0.4 * i, 0.0, kSensorHeight);
    map.moveTo(sensor.x(), sensor.y());
    scene::Cloud cloud = scene::scan(t, sensor);
    foot += static_cast<int>(scene::lowObstacleAsGround(cloud, 0.3));
    map.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.1 * i);
  }
  ASSERT_GT(foot, 20) << "the scans hit the faces' feet";
  Traversability trav;
  const Lookup at{ trav.compute(map, 0.0) };
  int negative = 0;
  for (double y = -2.55; y < 2.6; y += 0.1)
    for (double x = -1.25; x < -0.4; x += 0.1)  // the 0.9 m of ground before the face
      negative += at.cls(x, y) == CellClass::kNegative;
  EXPECT_EQ(negative, 0);
  for (double x = -0.25; x < 0.3; x += 0.1)  // the passage
    EXPECT_NE(at.cls(x, 0.05), CellClass::kNegative) << x;
}

TEST(Traversability, AFacesFootTakenForGroundBesideItMakesNoPitButAHolesRimDoes)
{
  // A wall along y = 0.5 (from x = -1 to 1) over flat ground: the cells holding its face, y in [0.5, 0.6), have
  // returns to 0.6 m; the row before, y in [0.4, 0.5), caught only the face's foot (0.05-0.25 m), which the
  // segmenter calls ground: a cell a step above the floor beside it, not a hole's rim. The floor within 0.3 m
  // of it read as a hole (a passage lost a cell or two each side). A hole's rim at the same height, with no
  // face beside it, still makes the ground below it a hole: the same heights without the wall.
  const auto build = [](bool wall) {
    Returns returns;
    for (double x = -1.5; x < 1.5; x += 0.025)
      for (double y = -1.0; y < 1.2; y += 0.025)
      {
        if (y >= 0.4 && y < 0.5)
          returns.addFace(x, y, 0.25);  // the foot (or a rim at its height): returns to 0.25 m, all ground
        else if (wall && y >= 0.5 && y < 0.6)
          returns.addFace(x, y, 0.6);
        else if (y < 0.4)
          returns.add(true, x, y, -0.12 + (wall ? 0.12 : 0.0));
      }
    return returns.map(0.665);
  };
  Traversability trav;
  const TerrainMap with_wall = build(true);
  const Lookup at{ trav.compute(with_wall, 0.0) };
  for (double x = -0.55; x < 0.6; x += 0.1)
    for (double y = 0.05; y < 0.4; y += 0.1)
      EXPECT_NE(at.cls(x, y), CellClass::kNegative) << x << ", " << y;
  Traversability trav2;
  const TerrainMap rim = build(false);  // ground at -0.12 below a 0.05-0.25 m band: a drop, no face
  const Lookup hole{ trav2.compute(rim, 0.0) };
  EXPECT_EQ(hole.cls(0.05, 0.35), CellClass::kNegative);
}

TEST(Traversability, AWallsTopTakenForGroundMakesNoPitInAPassageButAHolesRimStillDoes)
{
  // A passage 0.8 m wide (x in [-0.4, 0.4)) between two walls 0.2 m thick along y over flat ground. Their cells
  // hold the top, which the segmenter takes for ground, over their face's obstacle returns
  // (narrow 760: ground 0.42-0.46 m, obstacle returns 0.05-0.50 m: less than a step above that ground); the
  // floor within 0.3 m of them read as a hole and closed the 0.77 m passage. A hole's rim at the same heights
  // (ground at 0.44 m over obstacle returns of the hole's wall below it, 0.05-0.42 m) still makes the floor
  // beside it negative.
  const auto build = [](bool rim) {
    Returns returns;
    for (double x = -1.5; x < 1.5; x += 0.025)
      for (double y = -1.0; y < 1.2; y += 0.025)
      {
        const bool edge = (x >= -0.6 && x < -0.4) || (x >= 0.4 && x < 0.6);
        if (edge)
        {
          returns.add(true, x, y, 0.44);  // the top edge, taken for ground
          for (double z = 0.05; z < (rim ? 0.42 : 0.5); z += 0.05)
            returns.add(false, x, y, z);
        }
        else if (x < -0.4 || x >= 0.4)
          returns.add(true, x, y, rim ? 0.44 : 0.0);  // behind the walls (round the hole: the ground)
        else
          returns.add(true, x, y, 0.0);
      }
    return returns.map(0.665);
  };
  Traversability trav;
  const TerrainMap passage = build(false);
  const Lookup at{ trav.compute(passage, 0.0) };
  for (double x = -0.35; x < 0.4; x += 0.1)
    for (double y = -0.25; y < 0.4; y += 0.1)
      EXPECT_NE(at.cls(x, y), CellClass::kNegative) << x << ", " << y;
  Traversability trav2;
  const TerrainMap hole = build(true);
  const Lookup rim{ trav2.compute(hole, 0.0) };
  EXPECT_EQ(rim.cls(-0.35, 0.05), CellClass::kNegative) << "the floor beside a hole's rim";
}

TEST(Traversability, AWallsTopTiltsNoFloorPlaneButABankSeenAsObstacleReturnsStillReadsSlope)
{
  // A wall 0.5 m thick along y = 0.5 over flat ground: its face cells (y in [0.5, 0.6)) hold the foot the
  // segmenter calls ground and obstacle returns to 0.7 m, its top cells only obstacle returns at 0.7 m. In the
  // plane windows (0.4 m) of the floor before it the top stood 0.7 m up: the floor up to 0.4 m from the face
  // read slope (a 0.84 m passage between two such walls lost a cell each side). A bank of 35 deg seen only as
  // obstacle returns (the segmenter's choice on steep ground) is a surface, no step between its cells: slope.
  const auto build = [](bool wall) {
    Returns returns;
    const double grade = std::tan(35.0 * scene::kPi / 180.0);
    for (double x = -1.5; x < 1.5; x += 0.025)
      for (double y = -1.0; y < 1.2; y += 0.025)
      {
        if (!wall && y >= 0.5)
          returns.add(false, x, y, grade * (y - 0.5));
        else if (y >= 0.5 && y < 0.6)
          returns.addFace(x, y, 0.7);
        else if (y >= 0.6 && y < 1.0)
          returns.add(false, x, y, 0.7);
        else if (y < 0.5)
          returns.add(true, x, y, 0.0);
      }
    return returns.map(1.5);
  };
  Traversability trav;
  const TerrainMap with_wall = build(true);
  const Lookup at{ trav.compute(with_wall, 0.0) };
  for (double x = -0.55; x < 0.6; x += 0.1)
  {
    for (double y = -0.35; y < 0.4; y += 0.1)
      EXPECT_EQ(at.cls(x, y), CellClass::kFree) << x << ", " << y;
    EXPECT_EQ(at.cls(x, 0.55), CellClass::kStep) << x;
    EXPECT_TRUE(std::isinf(at.cost(x, 0.75))) << x;  // the top: lethal still (its plane holds the face)
  }
  Traversability trav2;
  const TerrainMap bank = build(false);
  const Lookup b{ trav2.compute(bank, 0.0) };
  for (double x = -0.55; x < 0.6; x += 0.1)
    EXPECT_EQ(b.cls(x, 0.85), CellClass::kSlope) << x;
}

TEST(Traversability, SlopeBelowTheTipLimitIsPassableAboveIsNotAndIsNoStep)
{
  for (const double deg : { 15.0, 30.0 })
  {
    const double grade = std::tan(deg * scene::kPi / 180.0);
    scene::Terrain t{ [grade](double x, double y) { return grade * (0.6 * x + 0.8 * y); } };
    TerrainMap map(smallMap());
    map.moveTo(0.0, 0.0);
    fillDense(map, t);
    Traversability trav;
    const TraversabilityGrid& g = trav.compute(map, 0.0);
    const Lookup at{ g };
    const CellClass expected = deg < 25.0 ? CellClass::kFree : CellClass::kSlope;
    for (double x = -4.05; x < 4.0; x += 0.5)
      for (double y = -4.05; y < 4.0; y += 0.5)
      {
        ASSERT_EQ(at.cls(x, y), expected) << deg << " deg at " << x << ", " << y;
        EXPECT_NEAR(g.slope_deg[at.index(x, y)], deg, 0.05);
        EXPECT_LT(g.step_m[at.index(x, y)], 0.01) << "a plane is not a step";
        EXPECT_LT(g.roughness_m[at.index(x, y)], 0.005);
      }
  }
}

TEST(Traversability, PitSeenFrom8mStaysLethalInsideTheBlindZone)
{
  // Two 0.3 m deep, 3 m long pits (floors and walls non-ground to the segmenter), 8 m ahead of the start,
  // one on the way and one 4 m to its right. The vehicle approaches from 8 m to 5 m (its 16 rings sweep
  // over them): the walls, the floor and the rays that hit the far walls make the pits lethal.
  // (Returns within 2 cm of a pit are its walls: non-ground too.)
  const auto pit_ahead = [](double x, double y) { return scene::inBox(x, y, 7.98, 11.02, -1.02, 1.02); };
  const auto pit_right = [](double x, double y) { return scene::inBox(x, y, 7.98, 11.02, -6.02, -3.98); };
  const auto near_pit = [](double x, double y, double x0, double x1, double y0, double y1) {
    return scene::inBox(x, y, x0 - 0.2, x1 + 0.2, y0 - 0.2, y1 + 0.2);
  };
  scene::Terrain t;
  t.height = [](double x, double y) {
    return scene::inBox(x, y, 8.0, 11.0, -1.0, 1.0) || scene::inBox(x, y, 8.0, 11.0, -6.0, -4.0) ? -0.3 : 0.0;
  };
  t.obstacle = [=](double x, double y) { return pit_ahead(x, y) || pit_right(x, y); };
  TerrainMapParams mp;
  mp.keep_radius_m = 3.0;
  mp.max_age_s = 5.0;
  TerrainMap map(mp);
  TraversabilityParams tp;
  tp.hole_island_max_m2 = 0.0;  // the unobserved gaps beside the pits are hole islands from 8 m, not from beside
  Traversability trav(tp);
  double stamp = 0.0;
  driveEast(map, t, 3.0, 0.25, stamp);
  const double seen_until = stamp;
  const Eigen::Vector2d beside(10.5, 2.2);  // later: beside the far end of the pit ahead
  std::vector<Eigen::Vector2d> near_lethal, right_lethal;
  {
    const TraversabilityGrid& g = trav.compute(map, 0.0);
    for (int r = 0; r < g.size; ++r)
      for (int c = 0; c < g.size; ++c)
      {
        const CellClass k = g.cls[g.index(r, c)];
        if (k != CellClass::kNegative && k != CellClass::kStep)
          continue;
        const Eigen::Vector2d q(g.origin_x + (c + 0.5) * g.resolution_m, g.origin_y + (r + 0.5) * g.resolution_m);
        if (near_pit(q.x(), q.y(), 8.0, 11.0, -1.0, 1.0) && (q - beside).norm() < 2.4)
          near_lethal.push_back(q);
        if (near_pit(q.x(), q.y(), 8.0, 11.0, -6.0, -4.0))
          right_lethal.push_back(q);
      }
  }
  ASSERT_GE(near_lethal.size(), 10u) << "the pit ahead must be lethal as seen from 8-5 m";
  ASSERT_GE(right_lethal.size(), 10u) << "the pit on the right must be lethal as seen from 8-5 m";

  // The vehicle now stands beside the pit: those cells lie within the sensor's 2.5 m blind zone. It scans
  // forward (+-60 deg, so the pit on the right is out of view) for 10 s, longer than max_age_s.
  scene::Beams forward;
  forward.azimuth_min_deg = -60.0;
  forward.azimuth_max_deg = 60.0;
  forward.min_range_m = 2.5;
  const Eigen::Vector3d sensor(beside.x(), beside.y(), kSensorHeight);
  map.moveTo(beside.x(), beside.y());
  const scene::Cloud c = scene::scan(t, sensor, forward);
  for (int i = 0; i < 10; ++i)
    map.update(c.groundView(), c.obstacleView(), sensor, stamp += 1.0);
  const Lookup at{ trav.compute(map, 0.0) };
  for (const Eigen::Vector2d& q : near_lethal)
  {
    const CellClass k = at.cls(q.x(), q.y());
    EXPECT_TRUE(k == CellClass::kNegative || k == CellClass::kStep) << "forgot the pit at " << q.transpose();
    int r = 0, col = 0;
    map.cellOf(q.x(), q.y(), r, col);
    EXPECT_LE(map.cell(r, col).last_seen, seen_until) << "no fresh data may come from the blind zone in this scene";
  }
  // Far from the vehicle and out of view, the other pit aged out: unknown now.
  for (const Eigen::Vector2d& q : right_lethal)
    EXPECT_EQ(at.cls(q.x(), q.y()), CellClass::kUnknownFar) << q.transpose();
}

TEST(Traversability, UnobservedGroundNearTheRobotIsNotTraversable)
{
  // Everything observed but three holes: under the vehicle, 1 m away and 6 m away.
  const auto hole = [](double x, double y) {
    return std::hypot(x, y) < 0.3 || std::hypot(x - 1.0, y) < 0.25 || std::hypot(x - 6.0, y) < 0.25;
  };
  TerrainMap map(smallMap());
  map.moveTo(0.0, 0.0);
  std::vector<float> pts;
  for (double y = -7.95; y < 8.0; y += 0.1)
    for (double x = -7.95; x < 8.0; x += 0.1)
      if (!hole(x, y))
        pts.insert(pts.end(), { static_cast<float>(x), static_cast<float>(y), 0.0f });
  map.update(PointsView{ pts.data(), pts.size() / 3, 3 }, PointsView(), Eigen::Vector3d(0, 0, 40.0), 0.0);
  TraversabilityParams tp;
  tp.hole_island_max_m2 = 0.0;  // the holes here are enclosed islands: the unknown classes are what is tested
  Traversability trav(tp);
  {
    // At 1 m/s braking at 1 m/s^2: 0.5 m to stop; unobserved within 0.59 + 0.5 + 0.2 m is not traversable.
    const Lookup at{ trav.compute(map, 0.5) };
    EXPECT_EQ(at.cls(0.05, 0.05), CellClass::kSupported) << "under the vehicle";
    EXPECT_TRUE(std::isfinite(at.cost(0.05, 0.05)));
    EXPECT_EQ(at.cls(1.05, 0.05), CellClass::kUnknownNear);
    EXPECT_FALSE(std::isfinite(at.cost(1.05, 0.05)));
    EXPECT_EQ(at.cls(6.05, 0.05), CellClass::kUnknownFar);
    EXPECT_FLOAT_EQ(at.cost(6.05, 0.05), static_cast<float>(trav.params().unknown_cost));
    EXPECT_EQ(at.cls(3.05, 0.05), CellClass::kFree);
  }
  {
    // At rest, the hole at 1 m is beyond footprint + margin: far, and the prior's cost applies there.
    std::vector<float> prior(20 * 20, 0.7f);
    prior[10 * 20 + 16] = std::numeric_limits<float>::infinity();  // 1 m prior cell holding (6, 0): impassable
    const PriorGrid pg{ prior.data(), 20, 20, -10.0, -10.0, 1.0 };
    const Lookup at{ trav.compute(map, 0.0, &pg) };
    EXPECT_EQ(at.cls(1.05, 0.05), CellClass::kUnknownFar);
    EXPECT_FLOAT_EQ(at.cost(1.05, 0.05), 0.7f);
    EXPECT_FALSE(std::isfinite(at.cost(6.05, 0.05))) << "the prior says impassable";
    prior[10 * 20 + 11] = std::numeric_limits<float>::quiet_NaN();  // the cell holding (1, 0): no prior there
    const Lookup none{ trav.compute(map, 0.0, &pg) };
    EXPECT_FLOAT_EQ(none.cost(1.05, 0.05), static_cast<float>(trav.params().unknown_cost)) << "NaN: no prior";
  }
}

TEST(Traversability, AGentleBowlDeeperThanTheStepIsADepressionAndAPlanarSlopeIsNot)
{
  // A cosine bowl 0.25 m deep, 2 m across: its walls (at most 21 deg) pass both the slope and the
  // neighbour-drop tests, yet its middle lies 0.25 m below the ground around it (a pit to the vehicle).
  scene::Terrain bowl;
  bowl.height = [](double x, double y) {
    const double r = std::hypot(x - 4.0, y);
    return r < 1.0 ? -0.125 * (1.0 + std::cos(M_PI * r)) : 0.0;
  };
  TerrainMap map(smallMap());
  map.moveTo(0.0, 0.0);
  fillDense(map, bowl);
  Traversability trav;
  const Lookup at{ trav.compute(map, 0.0) };
  EXPECT_EQ(at.cls(4.05, 0.05), CellClass::kNegative);
  EXPECT_EQ(at.cls(2.0, 0.05), CellClass::kFree);
  TraversabilityParams off;
  off.depression_window_radius_m = 0.0;
  Traversability without(off);
  const Lookup old{ without.compute(map, 0.0) };
  EXPECT_NE(old.cls(4.05, 0.05), CellClass::kNegative) << "the neighbour test alone already sees this bowl";

  // A planar 15 deg slope: no cell is a depression.
  scene::Terrain slope;
  slope.height = [](double x, double) { return std::tan(15.0 * M_PI / 180.0) * x; };
  TerrainMap tilted(smallMap());
  tilted.moveTo(0.0, 0.0);
  fillDense(tilted, slope);
  const TraversabilityGrid& g = trav.compute(tilted, 0.0);
  int negative = 0;
  for (CellClass c : g.cls)
    negative += c == CellClass::kNegative ? 1 : 0;
  EXPECT_EQ(negative, 0);
}

TEST(Traversability, ThreadCountDoesNotChangeTheGrid)
{
  // Rough ground with a pit, a bump and a slope, scanned from one pose: every layer, 1 and 3 threads.
  scene::Terrain terrain;
  terrain.height = [](double x, double y) {
    if (scene::inBox(x, y, 4.0, 5.0, -0.5, 0.5))
      return -0.3;
    if (scene::inBox(x, y, 2.0, 2.6, 3.0, 3.6))
      return 0.25;
    return 0.05 * std::sin(1.3 * x) * std::cos(0.7 * y) + (x < -3.0 ? 0.5 * (-3.0 - x) : 0.0);
  };
  const Eigen::Vector3d sensor(0.2, 0.0, kSensorHeight);
  const scene::Cloud cloud = scene::scan(terrain, sensor);
  TerrainMap map;
  map.moveTo(0.0, 0.0);
  map.assumeGround(0.0, 0.0, 0.0, 2.0, 0.0);
  map.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.0);
  TraversabilityParams single, threaded;
  single.num_threads = 1;
  threaded.num_threads = 3;
  Traversability one(single), three(threaded);
  const TraversabilityGrid& a = one.compute(map, 0.5);
  const TraversabilityGrid& b = three.compute(map, 0.5);
  int lethal = 0;
  for (std::size_t i = 0; i < a.cost.size(); ++i)
  {
    ASSERT_EQ(a.cls[i], b.cls[i]) << "cell " << i;
    ASSERT_EQ(a.cost[i], b.cost[i]) << "cell " << i;
    ASSERT_EQ(a.step_m[i], b.step_m[i]) << "cell " << i;
    ASSERT_EQ(a.slope_deg[i], b.slope_deg[i]) << "cell " << i;
    ASSERT_EQ(a.roughness_m[i], b.roughness_m[i]) << "cell " << i;
    lethal += std::isinf(a.cost[i]) ? 1 : 0;
  }
  EXPECT_GT(lethal, 100) << "the scene should hold lethal cells";
  threaded.num_threads = 0;
  EXPECT_THROW(Traversability{ threaded }, std::invalid_argument);
}

TEST(Traversability, GroundAssumedOnTheVehiclesSlopeIsNoStepAgainstTheHillside)
{
  // A 15 deg cross slope (z rises along y). At start-up the blind zone is filled by assumeGround: flat at
  // the vehicle's height it is a step against the hillside seen round it (lethal cells round the vehicle,
  // which then has no way on); on the plane the vehicle stands on (its attitude) it is none.
  const double g = std::tan(15.0 * M_PI / 180.0);
  scene::Terrain terrain;
  terrain.height = [g](double, double y) { return g * y; };
  const Eigen::Vector3d sensor(0.2, 0.0, kSensorHeight);
  const scene::Cloud cloud = scene::scan(terrain, sensor);
  const auto lethalNear = [&](bool on_slope) {
    TerrainMap map;
    map.moveTo(0.0, 0.0);
    map.assumeGround(0.0, 0.0, 0.0, 2.5, 0.0, 0.0, on_slope ? g : 0.0);
    map.update(cloud.groundView(), cloud.obstacleView(), sensor, 0.0);
    Traversability trav;
    const TraversabilityGrid& grid = trav.compute(map, 0.5);
    int lethal = 0;
    for (double x = -3.0; x <= 3.0; x += 0.1)
      for (double y = -3.0; y <= 3.0; y += 0.1)
      {
        int r = 0, c = 0;
        if (std::hypot(x, y) <= 3.0 && grid.cellOf(x, y, r, c))
          lethal += isObservedHazard(grid.cls[grid.index(r, c)]) ? 1 : 0;
      }
    return lethal;
  };
  EXPECT_GT(lethalNear(false), 50) << "a flat disc on a 15 deg slope should read as a step";
  EXPECT_EQ(lethalNear(true), 0);
  TerrainMap map;
  EXPECT_THROW(map.assumeGround(0.0, 0.0, 0.0, 1.0, 0.0, std::nan(""), 0.0), std::invalid_argument);
}

namespace
{
// Flat ground with a round hole 0.5 m deep of diameter d at (x, 0), all ground to the segmenter (the simulator's
// takes the few centimetres of far wall seen for ground); the vehicle drives from x = 0 to 2 m towards it.
TerrainMap approachHole(double x_hole, double d)
{
  scene::Terrain t;
  t.height = [=](double x, double y) { return std::hypot(x - x_hole, y) < 0.5 * d ? -0.5 : 0.0; };
  TerrainMap map(smallMap());
  double stamp = 0.0;
  driveEast(map, t, 2.0, 0.2, stamp);
  return map;
}

std::size_t countClass(const TraversabilityGrid& g, CellClass k)
{
  std::size_t n = 0;
  for (const CellClass c : g.cls)
    n += c == k ? 1 : 0;
  return n;
}
}  // namespace

TEST(Traversability, AHoleSeenAsAnIslandOfUnobservedCellsIsANegativeObstacle)
{
  // A 0.5 m hole 4.5 m ahead of the start, seen from 4.5 to 2.5 m: nothing returns from inside it.
  const TerrainMap map = approachHole(4.5, 0.5);
  TraversabilityParams off;
  off.hole_island_max_m2 = 0.0;
  const Lookup without{ Traversability(off).compute(map, 0.0) };
  ASSERT_EQ(without.cls(4.45, 0.05), CellClass::kUnknownFar) << "the hole's inside is unobserved";
  Traversability trav;
  const Lookup at{ trav.compute(map, 0.0) };
  EXPECT_EQ(at.cls(4.45, 0.05), CellClass::kNegative);
  EXPECT_FALSE(std::isfinite(at.cost(4.45, 0.05)));
  // Nothing else of the flat ground in view became negative: only cells of the hole (within its radius + 5 cm).
  const TraversabilityGrid& g = trav.grid();
  for (int r = 0; r < g.size; ++r)
    for (int c = 0; c < g.size; ++c)
      if (g.cls[g.index(r, c)] == CellClass::kNegative)
      {
        const double x = g.origin_x + (c + 0.5) * g.resolution_m, y = g.origin_y + (r + 0.5) * g.resolution_m;
        EXPECT_LT(std::hypot(x - 4.5, y), 0.3) << "negative at " << x << ", " << y;
      }
}

TEST(Traversability, TheBandsBetweenRingLinesAreNoHoles)
{
  // Flat ground, no hole: scanned at rest and while driving, nothing is negative (the bands between the ring
  // lines reach the window's edge or each other round the vehicle).
  const TerrainMap driven = approachHole(100.0, 0.5);
  Traversability trav;
  EXPECT_EQ(countClass(trav.compute(driven, 0.0), CellClass::kNegative), 0u);
  scene::Terrain flat;
  flat.height = [](double, double) { return 0.0; };
  TerrainMap at_rest(smallMap());
  const Eigen::Vector3d sensor(0.0, 0.0, kSensorHeight);
  at_rest.moveTo(0.0, 0.0);
  const scene::Cloud c = scene::scan(flat, sensor);
  at_rest.update(c.groundView(), c.obstacleView(), sensor, 0.0);
  const TraversabilityGrid& g = trav.compute(at_rest, 0.0);
  EXPECT_EQ(countClass(g, CellClass::kNegative), 0u);
  EXPECT_GT(countClass(g, CellClass::kUnknownFar), 1000u) << "the scene has bands to be mistaken";
}
