// ScanRegistration against scenes whose odometry error is known: clouds cast from the true pose (synthetic_scene.h)
// and placed with a drifted one, so the shift that undoes the drift is the oracle.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "synthetic_scene.h"
#include "terrain_local_planner/scan_registration.h"

using namespace terrain_local_planner;

namespace
{
constexpr double kSensorHeight = 0.5;
constexpr double kScanPeriod = 0.1;

scene::Beams beams()
{
  scene::Beams b;
  b.azimuth_step_deg = 1.0;
  b.max_range_m = 15.0;
  return b;
}

// Boxes 1 m high (obstacle returns) on flat ground at z = 0.
scene::Terrain boxes(std::function<bool(double, double)> inside)
{
  return { [inside](double x, double y) { return inside(x, y) ? 1.0 : 0.0; }, inside };
}

// A vehicle driving along +x from x0 at 0.5 m/s; each scan is cast from the true pose and placed with
// odometry that is `drift(k)` off; the registration runs on the drifted cloud (odom) as the wrapper does.
struct Drive
{
  scene::Terrain terrain;
  TerrainMap map;
  ScanRegistration reg;
  double x0 = 0.0, y = 0.0;
  int k = 0;

  Drive(scene::Terrain t, const ScanRegistrationParams& p = ScanRegistrationParams()) : terrain(std::move(t)), reg(p) {}

  // One scan with odometry error `drift` (odom = world + drift); returns the step the registration applied.
  Eigen::Vector2d step(const Eigen::Vector2d& drift, const std::function<void(scene::Cloud&)>& edit = nullptr)
  {
    const Eigen::Vector3d truth(x0 + 0.05 * k, y, kSensorHeight);
    scene::Cloud cloud = scene::scan(terrain, truth, beams());
    if (edit)
      edit(cloud);
    const double stamp = kScanPeriod * k++;
    const Eigen::Vector2d before = reg.offset();
    const Eigen::Vector2d shift = drift + before;  // odom + offset: the map's frame
    move(cloud.obstacle, shift);
    const Eigen::Vector2d robot = truth.head<2>() + shift;
    const Eigen::Vector2d applied = reg.update(map, cloud.obstacleView(), robot, stamp);
    move(cloud.obstacle, applied);
    move(cloud.ground, drift + reg.offset());
    const Eigen::Vector2d placed = truth.head<2>() + drift + reg.offset();
    map.moveTo(placed.x(), placed.y());
    map.update(cloud.groundView(), cloud.obstacleView(), Eigen::Vector3d(placed.x(), placed.y(), kSensorHeight), stamp);
    return applied;
  }

  static void move(std::vector<float>& xyz, const Eigen::Vector2d& d)
  {
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3)
    {
      xyz[i] += static_cast<float>(d.x());
      xyz[i + 1] += static_cast<float>(d.y());
    }
  }
};

// A passage between two rows of boxes 1.2 m long with gaps of 0.8 m (structure in x and y), and a box across
// its end.
bool passage(double x, double y)
{
  const bool row = (y > 1.0 && y < 1.6) || (y < -1.2 && y > -1.8);
  const bool gap = std::fmod(std::fabs(x) + 10.0, 2.0) < 0.8;
  return (row && !gap && x > -6.0 && x < 12.0) || scene::inBox(x, y, 9.0, 9.6, -0.8, 0.6);
}
}  // namespace

TEST(ScanRegistration, KeepsUpWithAGrowingDriftOfOdometryInBothAxes)
{
  // Odometry drifting 5 mm per scan (0.05 m/s, faster than a skid-steer's unseen skid in a narrow turn) for
  // 40 scans: 0.2 m x and -0.16 m y by the end. Registered, what is left of it stays within a few centimetres.
  Drive drive(boxes(passage));
  for (int i = 0; i < 5; ++i)
    drive.step(Eigen::Vector2d::Zero());  // the map from true poses
  Eigen::Vector2d drift = Eigen::Vector2d::Zero(), worst = Eigen::Vector2d::Zero();
  for (int i = 0; i < 40; ++i)
  {
    drift += Eigen::Vector2d(0.005, -0.004);
    drive.step(drift);
    worst = worst.cwiseMax((drift + drive.reg.offset()).cwiseAbs());
  }
  EXPECT_LT(worst.x(), 0.05) << "left of the drift (unregistered: 0.2 m)";
  EXPECT_LT(worst.y(), 0.05) << "(unregistered: 0.16 m)";
  EXPECT_NEAR(drive.reg.offset().x(), -drift.x(), 0.04);
  EXPECT_NEAR(drive.reg.offset().y(), -drift.y(), 0.04);
}

TEST(ScanRegistration, LeavesTrueOdometryAlone)
{
  Drive drive(boxes(passage));
  for (int i = 0; i < 35; ++i)
    drive.step(Eigen::Vector2d::Zero());
  EXPECT_LT(drive.reg.offset().norm(), 0.015);
}

TEST(ScanRegistration, ALongWallCorrectsAcrossItselfOnlyAndNeverSlidesAlongIt)
{
  // A wall along x far longer than the matched radius: a shift along it changes nothing, and the
  // registration must not invent one (odometry drifts across the wall only).
  Drive drive(boxes([](double, double y) { return y > 1.5 && y < 2.0; }));
  for (int i = 0; i < 5; ++i)
    drive.step(Eigen::Vector2d::Zero());
  Eigen::Vector2d drift = Eigen::Vector2d::Zero();
  for (int i = 0; i < 40; ++i)
  {
    drift += Eigen::Vector2d(0.0, 0.004);  // odometry true along the wall
    drive.step(drift);
  }
  EXPECT_NEAR(drive.reg.offset().y(), -drift.y(), 0.03);
  EXPECT_LT(std::fabs(drive.reg.offset().x()), 0.02) << "along the wall nothing is observable: no shift";
}

TEST(ScanRegistration, NoStructureNoShift)
{
  Drive drive(scene::Terrain{ [](double, double) { return 0.0; } });
  for (int i = 0; i < 20; ++i)
    drive.step(Eigen::Vector2d(0.05 * i / 20.0, 0.0));
  EXPECT_EQ(drive.reg.offset().norm(), 0.0);
  EXPECT_FALSE(drive.reg.stats().matched);
}

TEST(ScanRegistration, GroundTakenForObstacleIsNotMatched)
{
  // Flat ground whose returns in a ring round the vehicle are labelled obstacle (a segmenter's miss): the
  // ring moves with the vehicle, and matching it would shift the map back along the track.
  Drive drive(scene::Terrain{ [](double, double) { return 0.0; } });
  const auto ring = [&](scene::Cloud& c) {
    std::vector<float> kept;
    for (std::size_t i = 0; i + 2 < c.ground.size(); i += 3)
      (std::hypot(c.ground[i] - (0.05 * drive.k), c.ground[i + 1]) < 4.0 ? c.obstacle : kept)
          .insert((std::hypot(c.ground[i] - (0.05 * drive.k), c.ground[i + 1]) < 4.0 ? c.obstacle : kept).end(),
                  c.ground.begin() + i, c.ground.begin() + i + 3);
    c.ground.swap(kept);
  };
  for (int i = 0; i < 30; ++i)
    drive.step(Eigen::Vector2d::Zero(), ring);
  EXPECT_EQ(drive.reg.offset().norm(), 0.0);
  EXPECT_EQ(drive.reg.stats().points, 0u) << "returns at ground height are no structure";
}

TEST(ScanRegistration, ABodyMovingAloneInOneSectorDoesNotDragTheMap)
{
  // A box 5 m ahead-left (in one azimuth sector) sliding sideways at 0.5 m/s, on flat ground: the best shift
  // follows it, but no other sector agrees.
  double box_y = 1.5;
  Drive drive(scene::Terrain{ [](double, double) { return 0.0; } });
  const auto withBox = [&](scene::Cloud& c) {
    drive.terrain = boxes([&](double x, double y) { return scene::inBox(x, y, 5.0, 5.6, box_y, box_y + 0.6); });
    c = scene::scan(drive.terrain, Eigen::Vector3d(0.05 * drive.k, 0.0, kSensorHeight), beams());
  };
  for (int i = 0; i < 30; ++i, box_y += 0.05)
    drive.step(Eigen::Vector2d::Zero(), withBox);
  EXPECT_LT(drive.reg.offset().norm(), 0.02);
}

namespace
{
// Two walkers 0.5 m across, ahead-left and ahead-right (sectors three apart), walking the same way as the
// vehicle at 1 m/s on flat ground: every sector with structure agrees on their motion, so the sector rule lets
// it through; what tells them apart from drift is the trail the map cleared behind them.
double dragByTwoWalkers(const ScanRegistrationParams& p)
{
  double walked = 0.0;
  Drive drive(scene::Terrain{ [](double, double) { return 0.0; } }, p);
  const auto walkers = [&](scene::Cloud& c) {
    const double x = 1.0 + walked;
    drive.terrain = boxes([x](double px, double py) {
      return scene::inBox(px, py, x, x + 0.5, 4.0, 4.5) || scene::inBox(px, py, x, x + 0.5, -4.5, -4.0);
    });
    c = scene::scan(drive.terrain, Eigen::Vector3d(0.05 * drive.k, 0.0, kSensorHeight), beams());
  };
  for (int i = 0; i < 40; ++i, walked += 0.1)
    drive.step(Eigen::Vector2d::Zero(), walkers);
  return drive.reg.offset().norm();
}
}  // namespace

TEST(ScanRegistration, TheTrailTheMapClearedBehindWalkersHalvesTheirDrag)
{
  ScanRegistrationParams p;
  p.min_points = 8;  // the sparse beams see few returns of a walker with known ground round them
  const double with_mask = dragByTwoWalkers(p);
  ScanRegistrationParams off = p;
  off.moved_memory_s = 0.0;
  const double without_mask = dragByTwoWalkers(off);
  EXPECT_GT(without_mask, 0.25) << "the scene must drag an unmasked registration (else it tests nothing)";
  // What is left (0.12 m of 0.32 m when written) comes before the first cells behind them are seen free.
  EXPECT_LT(with_mask, 0.5 * without_mask);
}

TEST(ScanRegistration, TheShiftMovesNoFasterThanItsRateCap)
{
  ScanRegistrationParams p;
  p.gain = 1.0;
  p.max_rate_mps = 0.1;  // 0.01 m per scan at 10 Hz
  Drive drive(boxes(passage), p);
  for (int i = 0; i < 5; ++i)
    drive.step(Eigen::Vector2d::Zero());
  const Eigen::Vector2d applied = drive.step(Eigen::Vector2d(0.0, 0.04));  // a jump across the passage
  EXPECT_LE(drive.reg.stats().best.y(), -0.015) << "the jump is seen";
  EXPECT_NEAR(applied.y(), -0.1 * kScanPeriod, 1e-9) << "the step towards it, capped";
}

TEST(ScanRegistration, DisabledKeepsOdometry)
{
  ScanRegistrationParams p;
  p.enabled = false;
  Drive drive(boxes(passage), p);
  for (int i = 0; i < 5; ++i)
    drive.step(Eigen::Vector2d::Zero());
  for (int i = 0; i < 10; ++i)
    drive.step(Eigen::Vector2d(0.06, -0.05));
  EXPECT_EQ(drive.reg.offset().norm(), 0.0);
}

TEST(ScanRegistration, RejectsBadParameters)
{
  const auto bad = [](const std::function<void(ScanRegistrationParams&)>& set, const std::string& name) {
    ScanRegistrationParams p;
    set(p);
    try
    {
      ScanRegistration r(p);
      ADD_FAILURE() << name << " accepted";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  bad([](auto& p) { p.search_m = 0.0; }, "search_m");
  bad([](auto& p) { p.step_m = 0.5; }, "step_m");
  bad([](auto& p) { p.radius_m = -1.0; }, "radius_m");
  bad([](auto& p) { p.min_height_m = NAN; }, "min_height_m");
  bad([](auto& p) { p.max_points = 0; }, "max_points");
  bad([](auto& p) { p.min_sectors_apart = 5; }, "min_sectors_apart");
  bad([](auto& p) { p.gain = 1.5; }, "gain");
  bad([](auto& p) { p.max_rate_mps = 0.0; }, "max_rate_mps");
  bad([](auto& p) { p.moved_radius_m = -0.1; }, "moved_radius_m");
}
