// LocalPlanner on hand-made traversability grids: inflation, exit goals, speed limit, no-path states.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "terrain_local_planner/local_planner.h"

using terrain_local_planner::CellClass;
using terrain_local_planner::LocalPlan;
using terrain_local_planner::LocalPlanner;
using terrain_local_planner::LocalPlannerParams;
using terrain_local_planner::ObstacleHull;
using terrain_local_planner::PlannerState;
using terrain_local_planner::TraversabilityGrid;

namespace
{
const float kInf = std::numeric_limits<float>::infinity();

// n x n grid of 0.1 m cells centred on (0, 0), all observed free ground of cost 0.
TraversabilityGrid openGrid(int n = 200)
{
  TraversabilityGrid g;
  g.size = n;
  g.resolution_m = 0.1;
  g.origin_x = g.origin_y = -0.05 * n;
  const std::size_t cells = static_cast<std::size_t>(n) * n;
  g.cost.assign(cells, 0.0f);
  g.cls.assign(cells, CellClass::kFree);
  g.step_m.assign(cells, 0.0f);
  g.slope_deg.assign(cells, 0.0f);
  g.roughness_m.assign(cells, 0.0f);
  g.height_m.assign(cells, 0.0f);
  return g;
}

void setCell(TraversabilityGrid& g, double x, double y, CellClass cls, float cost)
{
  int r = 0, c = 0;
  ASSERT_TRUE(g.cellOf(x, y, r, c));
  g.cls[g.index(r, c)] = cls;
  g.cost[g.index(r, c)] = cost;
}

Eigen::Vector2d centre(const TraversabilityGrid& g, int r, int c)
{
  return { g.origin_x + (c + 0.5) * g.resolution_m, g.origin_y + (r + 0.5) * g.resolution_m };
}

// Smallest distance from any path point to any lethal cell centre (brute force).
double clearance(const TraversabilityGrid& g, const std::vector<Eigen::Vector2d>& path)
{
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < g.size; ++r)
    for (int c = 0; c < g.size; ++c)
      if (g.cls[g.index(r, c)] == CellClass::kStep)
        for (const auto& p : path)
          best = std::min(best, (p - centre(g, r, c)).norm());
  return best;
}

const std::vector<Eigen::Vector2d> kStraightEast = { { -10.0, 0.0 }, { 40.0, 0.0 } };

// Stops at once where there is no way on (the approach to observe has tests of its own).
LocalPlannerParams noApproach()
{
  LocalPlannerParams p;
  p.approach_standoff_m = 0.0;
  p.narrow_measure_distance_m = 0.0;  // nor drives nearer a passage to measure it again
  return p;
}
}  // namespace

TEST(LocalPlanner, NeverCrossesALethalCellGrownByHalfTheWidth)
{
  // A wall across the way at x = 3 with a 0.5 m gap at y = 0 (narrower than the 0.67 m vehicle) and a
  // 1.0 m gap at y = 4; plus random lethal cells.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-9.5, 9.5);
  for (int trial = 0; trial < 5; ++trial)
  {
    TraversabilityGrid g = openGrid();
    for (double y = -9.95; y < 10.0; y += 0.1)
      if (std::abs(y) > 0.25 && std::abs(y - 4.0) > 0.5)
        setCell(g, 3.05, y, CellClass::kStep, kInf);
    for (int i = 0; i < 60; ++i)
    {
      const double x = u(rng), y = u(rng);
      if (std::hypot(x, y) > 1.0)
        setCell(g, x, y, CellClass::kStep, kInf);
    }
    LocalPlanner planner;
    const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
    ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
    EXPECT_GT(clearance(g, plan.path), planner.params().inflation_radius_m) << "trial " << trial;
    bool through_wide_gap = false;
    for (const auto& p : plan.path)
      through_wide_gap |= std::abs(p.x() - 3.05) < 0.06 && std::abs(p.y() - 4.0) < 0.5;
    EXPECT_TRUE(through_wide_gap) << "trial " << trial << ": the 0.5 m gap is too narrow, the 1 m one is the way";
    EXPECT_GT(plan.path.back().x(), 9.0) << "the path should reach the exit on the global path's side";
  }
}

TEST(LocalPlanner, PlansToWhereTheGlobalPathLeavesTheMap)
{
  // The global path turns north at x = 4 and leaves the map's top edge (y = 10).
  const TraversabilityGrid g = openGrid();
  const std::vector<Eigen::Vector2d> global = { { -2.0, 0.0 }, { 4.0, 0.0 }, { 4.0, 30.0 } };
  LocalPlanner planner;
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, global);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  const Eigen::Vector2d end = plan.path.back();
  EXPECT_NEAR(end.x(), 4.0, 0.11);
  EXPECT_GT(end.y(), 10.0 - planner.params().edge_margin_m - 0.2);
  // Total = the local path (8-connected on free ground: the octile distance) + the global remainder.
  const Eigen::Vector2d d = (end - plan.path.front()).cwiseAbs();
  const double octile = d.maxCoeff() + (std::sqrt(2.0) - 1.0) * d.minCoeff();
  // (The exit cost is taken at the path sample in the goal cell: up to half a cell off its centre.)
  EXPECT_NEAR(plan.cost, octile + (30.0 - end.y()), 0.051);
  EXPECT_NEAR(plan.speed_limit_mps, planner.params().max_speed_mps, 1e-9);
}

TEST(LocalPlanner, StopsWithinTheObservedFreeDistanceAndSlowsOnSlopes)
{
  TraversabilityGrid g = openGrid();
  // Unobserved (far class, finite cost) band across the way 1 m ahead; no way around it.
  for (double y = -9.95; y < 10.0; y += 0.1)
    for (double x = 1.05; x < 1.5; x += 0.1)
      setCell(g, x, y, CellClass::kUnknownFar, 5.0f);
  LocalPlannerParams p;
  LocalPlanner planner(p);
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.05, 0.05), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_NEAR(plan.free_distance_m, 0.9, 0.11);
  const double room = plan.free_distance_m - p.footprint_front_m - p.stop_margin_m;
  EXPECT_NEAR(plan.speed_limit_mps, std::min(p.max_speed_mps, std::sqrt(2.0 * p.decel_mps2 * room)), 1e-9);
  EXPECT_LT(plan.speed_limit_mps, p.max_speed_mps);

  // A 12.5 deg slope (half the limit) just ahead on open ground: speed factor 1 - 0.6 * 0.5 = 0.7.
  TraversabilityGrid slope = openGrid();
  for (float& s : slope.slope_deg)
    s = 12.5f;
  const LocalPlan on_slope = planner.plan(slope, Eigen::Vector2d(0.05, 0.05), 1.0, kStraightEast);
  ASSERT_EQ(on_slope.state, PlannerState::kOk);
  EXPECT_NEAR(on_slope.speed_limit_mps, p.max_speed_mps * (1.0 - (1.0 - p.slope_speed_factor) * 0.5), 1e-6);
}

TEST(LocalPlanner, NoPathStopsBacksOutAlongTheTrackThenReportsBlocked)
{
  LocalPlannerParams p;
  p.stop_before_backout_s = 1.0;
  p.backout_distance_m = 1.0;
  p.blocked_after_s = 6.0;
  p.approach_standoff_m = 0.0;  // stop at once (the approach has tests of its own)
  LocalPlanner planner(p);
  // Drive east 2 m on open ground: the track records it.
  const TraversabilityGrid open = openGrid();
  double t = 0.0;
  for (double x = 0.0; x <= 2.001; x += 0.1, t += 0.1)
    ASSERT_EQ(planner.plan(open, Eigen::Vector2d(x, 0.0), t, kStraightEast).state, PlannerState::kOk);
  // Now a lethal wall closes the whole width 1.5 m ahead.
  TraversabilityGrid closed = openGrid();
  for (double y = -9.95; y < 10.0; y += 0.1)
    setCell(closed, 3.55, y, CellClass::kStep, kInf);
  Eigen::Vector2d robot(2.0, 0.0);
  LocalPlan plan = planner.plan(closed, robot, t, kStraightEast);
  EXPECT_EQ(plan.state, PlannerState::kNoPath);
  EXPECT_EQ(plan.speed_limit_mps, 0.0);
  EXPECT_FALSE(plan.reason.empty());
  const double t0 = t;
  plan = planner.plan(closed, robot, t0 + 0.5, kStraightEast);
  EXPECT_EQ(plan.state, PlannerState::kNoPath) << "stands still stop_before_backout_s first";
  plan = planner.plan(closed, robot, t0 + 1.1, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kBackingOut);
  EXPECT_TRUE(plan.reverse);
  EXPECT_GT(plan.speed_limit_mps, 0.0);
  ASSERT_GE(plan.path.size(), 2u);
  EXPECT_NEAR(plan.path.back().x(), 1.0, 0.11) << "back out 1 m along the track it drove";
  EXPECT_NEAR(plan.path.back().y(), 0.0, 1e-9);
  // Follow the back-out path; at its end the planner stops again.
  double tt = t0 + 1.1;
  while (plan.state == PlannerState::kBackingOut && tt < t0 + 3.0)
  {
    robot = plan.path[std::min<std::size_t>(2, plan.path.size() - 1)];
    tt += 0.1;
    plan = planner.plan(closed, robot, tt, kStraightEast);
  }
  EXPECT_EQ(plan.state, PlannerState::kNoPath);
  EXPECT_NEAR(robot.x(), 1.0, 0.2);
  plan = planner.plan(closed, robot, t0 + 6.1, kStraightEast);
  EXPECT_EQ(plan.state, PlannerState::kBlocked);
  EXPECT_EQ(plan.speed_limit_mps, 0.0);
  EXPECT_TRUE(plan.path.empty());
  // The way opens again: OK.
  plan = planner.plan(open, robot, t0 + 7.0, kStraightEast);
  EXPECT_EQ(plan.state, PlannerState::kOk);
}

TEST(LocalPlanner, AFreePathEndingAtTheGoalDoesNotStopTheVehicleShortOfIt)
{
  // The goal 0.6 m ahead on open ground: the path ends there, but its end is no obstacle (closer than the
  // footprint's front plus the stop margin, a free-distance limit would stop the vehicle for good).
  const TraversabilityGrid g = openGrid();
  LocalPlanner planner;
  const std::vector<Eigen::Vector2d> global = { { -5.0, 0.0 }, { 0.6, 0.0 } };
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.05, 0.05), 0.0, global);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_LT(plan.free_distance_m, planner.params().footprint_front_m + planner.params().stop_margin_m);
  EXPECT_NEAR(plan.speed_limit_mps, planner.params().max_speed_mps, 1e-9);
}

TEST(LocalPlanner, AGoalInsideTheMapIsPlannedToNotTheNearestPointOfTheBandBeforeIt)
{
  const TraversabilityGrid g = openGrid();
  LocalPlanner planner;
  const std::vector<Eigen::Vector2d> global = { { -5.0, 0.0 }, { 1.5, 0.0 } };  // the goal 1.5 m ahead
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.05, 0.05), 0.0, global);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_NEAR(plan.path.back().x(), 1.5, 0.15);
  EXPECT_NEAR(plan.path.back().y(), 0.0, 0.15);
}

TEST(LocalPlanner, ThePathKeepsItsDistanceFromAHazardWhereThereIsRoom)
{
  // A hazard block just south of the straight line: with the clearance cost the path bends away from it
  // (beyond the hard inflation); without, it runs along the inflation's edge.
  TraversabilityGrid g = openGrid();
  for (double x = 2.05; x < 4.0; x += 0.1)
    for (double y = -1.45; y < -0.5; y += 0.1)
      setCell(g, x, y, CellClass::kNegative, std::numeric_limits<float>::infinity());
  const auto nearest = [&](const LocalPlan& plan) {
    double best = 1e9;
    for (const Eigen::Vector2d& p : plan.path)
      if (p.x() > 2.0 && p.x() < 4.0)
        best = std::min(best, p.y() + 0.5);  // distance north of the block's edge
    return best;
  };
  LocalPlannerParams with;
  LocalPlanner soft(with);
  const LocalPlan a = soft.plan(g, Eigen::Vector2d(0.05, 0.05), 0.0, kStraightEast);
  LocalPlannerParams without;
  without.clearance_cost = 0.0;
  LocalPlanner hard(without);
  const LocalPlan b = hard.plan(g, Eigen::Vector2d(0.05, 0.05), 0.0, kStraightEast);
  ASSERT_EQ(a.state, PlannerState::kOk);
  ASSERT_EQ(b.state, PlannerState::kOk);
  EXPECT_GE(nearest(b), with.inflation_radius_m - 0.1);
  EXPECT_GT(nearest(a), nearest(b) + 0.2);
}

TEST(LocalPlanner, ABarrierAcrossTheCorridorIsNoPathNotADriveAlongIt)
{
  // A wall across the way at x = 3 from y = -9.95 to 7; the map's top rows (y > 7.5) are free, so without
  // the corridor the way round is there, 7.5 m off the global path.
  TraversabilityGrid g = openGrid();
  for (double y = -9.95; y < 7.0; y += 0.1)
    setCell(g, 3.05, y, CellClass::kStep, kInf);
  LocalPlannerParams wide;
  wide.corridor_half_width_m = 0.0;  // off
  const LocalPlan round = LocalPlanner(wide).plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(round.state, PlannerState::kOk) << round.reason;
  double max_off = 0.0;
  for (const auto& p : round.path)
    max_off = std::max(max_off, std::abs(p.y()));
  EXPECT_GT(max_off, 7.4) << "the way round the wall's end";
  LocalPlannerParams narrow;
  narrow.corridor_half_width_m = 5.0;
  narrow.approach_standoff_m = 0.0;  // no approach first (tests of its own)
  LocalPlanner planner(narrow);
  const LocalPlan none = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  EXPECT_EQ(none.state, PlannerState::kNoPath);
  EXPECT_NE(none.reason.find("corridor_half_width_m"), std::string::npos) << none.reason;
  EXPECT_EQ(planner.plan(g, Eigen::Vector2d(0.0, 0.0), narrow.blocked_after_s + 0.1, kStraightEast).state,
            PlannerState::kBlocked);
  // The published cost map is the terrain's: the corridor limits the search only.
  int r = 0, c = 0;
  ASSERT_TRUE(g.cellOf(6.0, 8.0, r, c));
  EXPECT_TRUE(std::isfinite(planner.plannedCost()[g.index(r, c)]));
}

TEST(LocalPlanner, ThePathStaysInTheCorridorAndARobotOutsideItCanReturn)
{
  // Random lethal cells; every path point within corridor_half_width_m (+ chamfer error) of the path y = 0.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-9.5, 9.5);
  TraversabilityGrid g = openGrid();
  for (int i = 0; i < 200; ++i)
  {
    const double x = u(rng), y = u(rng);
    if (std::hypot(x, y - 6.0) > 1.0)
      setCell(g, x, y, CellClass::kStep, kInf);
  }
  LocalPlannerParams p;
  p.corridor_half_width_m = 3.0;
  const LocalPlan in = LocalPlanner(p).plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(in.state, PlannerState::kOk) << in.reason;
  for (const auto& q : in.path)
    EXPECT_LE(std::abs(q.y()), 3.0 * 1.09 + 0.1) << "path point " << q.transpose();
  // 6 m off the path (outside the 3 m corridor): the corridor widens to the robot's distance + 1 m.
  const LocalPlan back = LocalPlanner(p).plan(g, Eigen::Vector2d(0.0, 6.0), 0.0, kStraightEast);
  ASSERT_EQ(back.state, PlannerState::kOk) << back.reason;
  for (const auto& q : back.path)
    EXPECT_LE(std::abs(q.y()), 7.0 * 1.09 + 0.1);
}

TEST(LocalPlanner, BlockedResumesOnAnObservedFreeWayNotOnOneThroughTheUnknown)
{
  // Blocked by a wall across the map; then the wall's cells age out of view into the unknown (finite
  // cost): a path exists again, but only through unobserved cells 1.5 m ahead, so BLOCKED holds. When the
  // same cells are observed free, it resumes.
  TraversabilityGrid closed = openGrid();
  for (double y = -9.95; y < 10.0; y += 0.1)
    setCell(closed, 1.55, y, CellClass::kStep, kInf);
  LocalPlanner planner(noApproach());
  const double blocked_at = planner.params().blocked_after_s + 0.1;
  planner.plan(closed, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(planner.plan(closed, Eigen::Vector2d(0.0, 0.0), blocked_at, kStraightEast).state, PlannerState::kBlocked);
  TraversabilityGrid aged = openGrid();
  for (double y = -9.95; y < 10.0; y += 0.1)
    setCell(aged, 1.55, y, CellClass::kUnknownFar, 5.0f);
  const LocalPlan held = planner.plan(aged, Eigen::Vector2d(0.0, 0.0), blocked_at + 1.0, kStraightEast);
  EXPECT_EQ(held.state, PlannerState::kBlocked) << "a way through the unknown 1.5 m ahead";
  EXPECT_EQ(held.speed_limit_mps, 0.0);
  EXPECT_NE(held.reason.find("resume_free_distance_m"), std::string::npos) << held.reason;
  const LocalPlan resumed = planner.plan(openGrid(), Eigen::Vector2d(0.0, 0.0), blocked_at + 2.0, kStraightEast);
  EXPECT_EQ(resumed.state, PlannerState::kOk) << resumed.reason;
  EXPECT_GT(resumed.speed_limit_mps, 0.0);
  // Not BLOCKED: a path through unknown far cells is planned as before (the unknown costs finite).
  LocalPlanner fresh;
  EXPECT_EQ(fresh.plan(aged, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast).state, PlannerState::kOk);
}

TEST(LocalPlanner, ANewRouteEndsBlockedAndKeepsTheTrack)
{
  // BLOCKED by a wall across the map; a new global route (replanned round it) ends the episode: the next
  // plan is OK at once on the open grid even where BLOCKED would hold (through the unknown), and the
  // driven track is still there to back out along.
  TraversabilityGrid closed = openGrid();
  for (double y = -9.95; y < 10.0; y += 0.1)
    setCell(closed, 1.55, y, CellClass::kStep, kInf);
  LocalPlanner planner(noApproach());
  planner.plan(openGrid(), Eigen::Vector2d(-1.0, 0.0), 0.0, kStraightEast);  // one track point
  planner.plan(closed, Eigen::Vector2d(0.0, 0.0), 1.0, kStraightEast);
  const double blocked_at = 1.0 + planner.params().blocked_after_s + 0.1;
  ASSERT_EQ(planner.plan(closed, Eigen::Vector2d(0.0, 0.0), blocked_at, kStraightEast).state, PlannerState::kBlocked);
  const std::size_t track = planner.track().size();
  ASSERT_GT(track, 0u);
  TraversabilityGrid aged = openGrid();
  for (double y = -9.95; y < 10.0; y += 0.1)
    setCell(aged, 1.55, y, CellClass::kUnknownFar, 5.0f);
  planner.newRoute();
  EXPECT_EQ(planner.state(), PlannerState::kNoPath);
  EXPECT_EQ(planner.track().size(), track);
  EXPECT_EQ(planner.plan(aged, Eigen::Vector2d(0.0, 0.0), blocked_at + 0.1, kStraightEast).state, PlannerState::kOk);
  // And the blocked clock starts again: a new episode is NO_PATH, not BLOCKED at once.
  planner.newRoute();
  EXPECT_EQ(planner.plan(closed, Eigen::Vector2d(0.0, 0.0), blocked_at + 0.2, kStraightEast).state,
            PlannerState::kNoPath);
}

namespace
{
// A 1 m-radius lethal disc at (5, cy) in an open grid; the side of it the plan passes (+1 left, -1 right).
TraversabilityGrid discAt(double cy)
{
  TraversabilityGrid g = openGrid();
  for (double x = 3.95; x < 6.1; x += 0.1)
    for (double y = cy - 1.05; y < cy + 1.1; y += 0.1)
      if (std::hypot(x - 5.0, y - cy) <= 1.0)
        setCell(g, x, y, CellClass::kStep, kInf);
  return g;
}

int sideAt5(const LocalPlan& plan)
{
  for (const auto& p : plan.path)
    if (std::abs(p.x() - 5.0) < 0.06)
      return p.y() > 0.0 ? 1 : -1;
  return 0;
}
}  // namespace

TEST(LocalPlanner, KeepsItsSideOfAnObstacleWhenTheOtherBecomesSlightlyCheaper)
{
  // The disc a little right of the path: the plan passes left. Then (the map refined) a little left of it:
  // without hysteresis the plan swings to the right side; with keep_side_cost it stays left. A disc well to
  // the left still moves it (the right side is then clearly cheaper).
  LocalPlannerParams off;
  off.keep_side_cost = 0.0;
  for (const bool hysteresis : { false, true })
  {
    LocalPlanner planner(hysteresis ? LocalPlannerParams() : off);
    const LocalPlan first = planner.plan(discAt(-0.15), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
    ASSERT_EQ(first.state, PlannerState::kOk);
    ASSERT_EQ(sideAt5(first), 1);
    const LocalPlan second = planner.plan(discAt(0.15), Eigen::Vector2d(0.1, 0.0), 0.1, kStraightEast);
    ASSERT_EQ(second.state, PlannerState::kOk);
    EXPECT_EQ(sideAt5(second), hysteresis ? 1 : -1) << (hysteresis ? "with" : "without") << " hysteresis";
    if (hysteresis)
    {
      const LocalPlan third = planner.plan(discAt(1.2), Eigen::Vector2d(0.2, 0.0), 0.2, kStraightEast);
      EXPECT_EQ(sideAt5(third), -1);
    }
  }
}

TEST(LocalPlanner, AnUnobservedCellThePriorSaysIsLethalIsGrownLikeAHazard)
{
  // The world ends at y = 1.0: beyond it nothing is observed and the prior is lethal (kUnknownFar, +inf), the
  // ground up to it observed free; the global path runs along y = 0.9. The plan keeps the inflation from the
  // edge's cells (their centres from y = 1.05) instead of running beside them.
  TraversabilityGrid g = openGrid();
  for (int r = 0; r < g.size; ++r)
    for (int c = 0; c < g.size; ++c)
      if (centre(g, r, c).y() > 1.0)
      {
        g.cls[g.index(r, c)] = CellClass::kUnknownFar;
        g.cost[g.index(r, c)] = kInf;
      }
  const std::vector<Eigen::Vector2d> along_edge = { { -10.0, 0.9 }, { 40.0, 0.9 } };
  LocalPlanner planner(noApproach());
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, along_edge);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  const double keep = 1.05 - planner.params().inflation_radius_m;
  for (const auto& p : plan.path)
    EXPECT_LE(p.y(), keep + 1e-6) << "at " << p.transpose();
  // Unobserved cells without a lethal prior (unknown_cost) are not grown: the path may run beside them.
  for (std::size_t i = 0; i < g.cost.size(); ++i)
    if (g.cls[i] == CellClass::kUnknownFar)
      g.cost[i] = 5.0f;
  LocalPlanner beside(noApproach());
  const LocalPlan free_plan = beside.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, along_edge);
  ASSERT_EQ(free_plan.state, PlannerState::kOk) << free_plan.reason;
  double highest = -1e9;
  for (const auto& p : free_plan.path)
    highest = std::max(highest, p.y());
  EXPECT_GT(highest, keep + 0.1);
}

TEST(LocalPlanner, APassageALittleWiderThanTheVehicleIsTakenSlowlyOnlyWhenThereIsNoOtherWay)
{
  // A wall across the map at x = 3 with one 0.85 m gap at y = 0 (1.27 vehicle widths): with the full
  // inflation (0.45 m) there is no way; the narrow fallback (0.345 m) goes through it at narrow_speed_mps,
  // never nearer a lethal cell than its radius. With it off, NO_PATH. A 0.5 m gap stays closed.
  const auto wall = [](double gap) {
    TraversabilityGrid g = openGrid();
    for (double y = -9.95; y < 10.0; y += 0.1)
      if (std::abs(y) > gap / 2)
        for (double x = 2.95; x < 3.3; x += 0.1)
          setCell(g, x, y, CellClass::kStep, kInf);
    return g;
  };
  const TraversabilityGrid g = wall(0.85);
  LocalPlanner planner;
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_LE(plan.speed_limit_mps, planner.params().narrow_speed_mps + 1e-9);
  EXPECT_NE(plan.reason.find("narrow"), std::string::npos);
  for (const auto& p : plan.path)
    for (int r = 0; r < g.size; ++r)
      for (int c = 0; c < g.size; ++c)
        if (std::isinf(g.cost[g.index(r, c)]))
        {
          const double d = std::hypot(g.origin_x + (c + 0.5) * 0.1 - p.x(), g.origin_y + (r + 0.5) * 0.1 - p.y());
          ASSERT_GT(d, planner.params().narrow_inflation_radius_m - 1e-6) << "at " << p.transpose();
        }
  LocalPlannerParams off;
  off.narrow_inflation_radius_m = 0.0;
  off.approach_standoff_m = 0.0;  // no approach first (tests of its own)
  LocalPlanner strict(off);
  EXPECT_EQ(strict.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast).state, PlannerState::kNoPath);
  LocalPlanner planner2(noApproach());
  EXPECT_EQ(planner2.plan(wall(0.5), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast).state, PlannerState::kNoPath);
  // Open ground: the full inflation's plan, at full speed.
  LocalPlanner open;
  const LocalPlan free_plan = open.plan(openGrid(), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  EXPECT_TRUE(free_plan.reason.empty());
  EXPECT_GT(free_plan.speed_limit_mps, open.params().narrow_speed_mps);
}

namespace
{
// A wall of step cells across the map from x = 2.9 to 3.3 with one passage between faces at y = lo and y = hi
// (lo < 0 < hi): the cell holding each face has its returns on the face (its box), the wall's other cells none.
TraversabilityGrid wallWithFaces(double lo, double hi)
{
  TraversabilityGrid g = openGrid();
  g.obstacle_hull.assign(g.cls.size(), ObstacleHull());
  const auto sub = [&](double y, int r) { return static_cast<std::uint8_t>((y - g.origin_y - r * 0.1) / 0.1 * 256.0); };
  for (int r = 0; r < g.size; ++r)
    for (int c = 0; c < g.size; ++c)
    {
      const double y0 = g.origin_y + r * 0.1, y1 = y0 + 0.1, x = g.origin_x + (c + 0.5) * 0.1;
      if (x < 2.9 || x > 3.3 || (y0 >= lo && y1 <= hi))  // off the wall, or wholly in the passage
        continue;
      const std::size_t i = g.index(r, c);
      g.cls[i] = CellClass::kStep;
      g.cost[i] = kInf;
      for (const double face : { lo, hi })
        if (y0 < face && face < y1)
          g.obstacle_hull[i].add(0, sub(face, r)), g.obstacle_hull[i].add(255, sub(face, r));
    }
  return g;
}

// Distance from p to the wall's two blocks (the oracle: the faces drawn, not the cells).
double wallClearance(double lo, double hi, const Eigen::Vector2d& p)
{
  const double dx = std::max({ 2.9 - p.x(), 0.0, p.x() - 3.3 });
  const double dy = std::min(std::max(0.0, p.y() - lo), std::max(0.0, hi - p.y()));
  return std::hypot(dx, dy);
}
}  // namespace

namespace
{
// A wall turned phi from square to the route (x = 3.1 at y = 0; thickness t) with one passage of width w
// across it, centred on the route: every cell the wall's outline crosses is a step cell whose hull holds that
// outline's part in the cell (returns every 2 mm along it), the cells wholly inside it step cells without.
// `boxes`: each such cell's hull holds its returns' bounding box instead (what the map kept before the hulls).
struct TurnedWall
{
  double phi, w, t;
  Eigen::Vector2d centre{ 3.1, 0.0 };
  Eigen::Vector2d along() const { return { -std::sin(phi), std::cos(phi) }; }  // the wall's long axis
  Eigen::Vector2d across() const { return { std::cos(phi), std::sin(phi) }; }  // the passage's axis
  // Distance from p to the wall (the oracle: the outline drawn, not the cells).
  double clearance(const Eigen::Vector2d& p) const
  {
    const double u = along().dot(p - centre), v = across().dot(p - centre);
    const double dv = std::max(0.0, std::abs(v) - t / 2), du = std::max(0.0, w / 2 - std::abs(u));
    return std::hypot(du, dv);
  }
  bool inside(const Eigen::Vector2d& p) const { return clearance(p) == 0.0; }
  TraversabilityGrid grid(bool boxes) const
  {
    TraversabilityGrid g = openGrid();
    g.obstacle_hull.assign(g.cls.size(), ObstacleHull());
    const auto mark = [&](const Eigen::Vector2d& p) {
      const double fc = (p.x() - g.origin_x) / 0.1, fr = (p.y() - g.origin_y) / 0.1;
      const int c = static_cast<int>(std::floor(fc)), r = static_cast<int>(std::floor(fr));
      if (r < 0 || c < 0 || r >= g.size || c >= g.size)
        return;
      const std::size_t i = g.index(r, c);
      g.cls[i] = CellClass::kStep;
      g.cost[i] = kInf;
      g.obstacle_hull[i].add(static_cast<std::uint8_t>((fc - c) * 256.0), static_cast<std::uint8_t>((fr - r) * 256.0));
    };
    for (double s = -12.0; s <= 12.0; s += 0.002)  // the long faces, beyond the passage
      if (std::abs(s) >= w / 2)
        for (const double v : { -t / 2, t / 2 })
          mark(centre + s * along() + v * across());
    for (double v = -t / 2; v <= t / 2; v += 0.002)  // the passage's sides
      for (const double u : { -w / 2, w / 2 })
        mark(centre + u * along() + v * across());
    for (int r = 0; r < g.size; ++r)
      for (int c = 0; c < g.size; ++c)
      {
        const std::size_t i = g.index(r, c);
        if (g.obstacle_hull[i].empty() && inside({ g.origin_x + (c + 0.5) * 0.1, g.origin_y + (r + 0.5) * 0.1 }))
          g.cls[i] = CellClass::kStep, g.cost[i] = kInf;
        ObstacleHull& h = g.obstacle_hull[i];
        if (boxes && !h.empty())
        {
          const std::uint8_t x0 = h.x_lo(), x1 = h.x_hi(), y0 = h.y_lo(), y1 = h.y_hi();
          h.add(x0, y0), h.add(x1, y0), h.add(x0, y1), h.add(x1, y1);
        }
      }
    return g;
  }
};
}  // namespace

TEST(LocalPlanner, APassageTooNarrowFromAfarIsApproachedAndMeasuredAgainFromNearer)
{
  // Faces 0.67 m apart, off the cells' middle: the narrow search admits the cells at y = +-0.05 (half a cell
  // nearer), the middle keeps 0.335 m of the 0.345 m needed. From 5 m that is not final: the path stops
  // narrow_measure_distance_m short of it.
  LocalPlannerParams p = noApproach();
  p.narrow_measure_distance_m = 3.0;
  LocalPlanner planner(p);
  const TraversabilityGrid g = wallWithFaces(-0.30, 0.37);
  const LocalPlan far = planner.plan(g, Eigen::Vector2d(-2.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(far.state, PlannerState::kOk) << far.reason;
  EXPECT_NE(far.reason.find("approaching to measure it from nearer"), std::string::npos) << far.reason;
  EXPECT_LE(far.speed_limit_mps, p.narrow_speed_mps);
  ASSERT_GE(far.path.size(), 2u);
  EXPECT_LT(far.path.back().x(), 2.9 - p.narrow_measure_distance_m + 0.15) << "ends short of the wall";
  EXPECT_GT(far.path.back().x(), -1.0) << "and leads towards it";
  // Measured from nearer, still too narrow: refused, and remembered.
  const LocalPlan near = planner.plan(g, Eigen::Vector2d(0.5, 0.0), 1.0, kStraightEast);
  EXPECT_EQ(near.state, PlannerState::kNoPath);
  EXPECT_NE(near.reason.find("narrow passage: at"), std::string::npos) << near.reason;
  const LocalPlan again = planner.plan(g, Eigen::Vector2d(-2.0, 0.0), 2.0, kStraightEast);
  EXPECT_EQ(again.state, PlannerState::kNoPath) << "refused from nearer: no second approach: " << again.reason;
  planner.reset();
  EXPECT_EQ(planner.plan(g, Eigen::Vector2d(-2.0, 0.0), 3.0, kStraightEast).state, PlannerState::kOk);
  // Off: refused from anywhere.
  LocalPlanner at_once(noApproach());
  EXPECT_EQ(at_once.plan(g, Eigen::Vector2d(-2.0, 0.0), 0.0, kStraightEast).state, PlannerState::kNoPath);
  p.narrow_measure_distance_m = -1.0;
  EXPECT_THROW(LocalPlanner{ p }, std::invalid_argument);
}

TEST(LocalPlanner, ARefusedPassageIsClosedForTheGlobalPlanner)
{
  // The passage of APassageTooNarrowFromAfar..., refused from nearer: a disc of narrow_closure_radius_m round where
  // its path failed (in the wall's passage) is closed, until reset; nothing is closed while it is only approached.
  LocalPlannerParams p = noApproach();
  p.narrow_measure_distance_m = 3.0;
  p.narrow_closure_radius_m = 0.5;  // off by default
  LocalPlanner planner(p);
  const TraversabilityGrid g = wallWithFaces(-0.30, 0.37);
  ASSERT_EQ(planner.plan(g, Eigen::Vector2d(-2.0, 0.0), 0.0, kStraightEast).state, PlannerState::kOk);
  EXPECT_TRUE(planner.closedCells(g).empty()) << "approached, not refused";
  ASSERT_EQ(planner.plan(g, Eigen::Vector2d(0.5, 0.0), 1.0, kStraightEast).state, PlannerState::kNoPath);
  ASSERT_EQ(planner.refusedPassages().size(), 1u);
  const Eigen::Vector2d at = planner.refusedPassages().front();
  EXPECT_NEAR(at.y(), 0.0, 0.3);
  EXPECT_GT(at.x(), 2.0);
  EXPECT_LT(at.x(), 3.4) << "where the path failed: at the wall";
  const std::vector<std::size_t> closed = planner.closedCells(g);
  const double cell = M_PI * 0.5 * 0.5 / (0.1 * 0.1);
  EXPECT_NEAR(static_cast<double>(closed.size()), cell, 0.1 * cell) << "a disc of 0.5 m";
  bool across = false;  // the disc spans the passage: the cell of its middle at the wall's line is in it
  for (const std::size_t i : closed)
  {
    const int r = static_cast<int>(i) / g.size, c = static_cast<int>(i) % g.size;
    const Eigen::Vector2d q(g.origin_x + (c + 0.5) * 0.1, g.origin_y + (r + 0.5) * 0.1);
    EXPECT_LE((q - at).norm(), 0.5 + 1e-9);
    across = across || (std::abs(q.y() - 0.035) < 0.1 && q.x() > 2.9 && q.x() < 3.3);
  }
  EXPECT_TRUE(across);
  // Refused again from elsewhere near it: the same passage, one disc.
  planner.plan(g, Eigen::Vector2d(0.8, 0.1), 2.0, kStraightEast);
  EXPECT_EQ(planner.refusedPassages().size(), 1u);
  planner.reset();
  EXPECT_TRUE(planner.closedCells(g).empty());
  // Off: refused, nothing closed.
  p.narrow_closure_radius_m = 0.0;
  LocalPlanner open(p);
  open.plan(g, Eigen::Vector2d(0.5, 0.0), 0.0, kStraightEast);
  EXPECT_TRUE(open.closedCells(g).empty());
  p.narrow_closure_radius_m = -0.1;
  EXPECT_THROW(LocalPlanner{ p }, std::invalid_argument);
}

TEST(LocalPlanner, APassageInATurnedWallIsMeasuredFromItsFacesNotTheirCellsBoundingBoxes)
{
  // A passage in a wall turned 20 deg 1.5 cm wider each side than the narrow inflation needs. Its sides cross their
  // cells diagonally; each cell's bounding box reaches about 3.5 cm into the passage (l sin phi cos phi), which
  // closes it, where the hull of the returns is the face itself.
  LocalPlanner planner(noApproach());
  const double need = planner.params().narrow_inflation_radius_m;
  const TurnedWall wall{ 20.0 * M_PI / 180.0, 2.0 * (need + 0.015), 0.4 };
  const LocalPlan plan = planner.plan(wall.grid(false), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_NE(plan.reason.find("narrow"), std::string::npos) << plan.reason;
  bool through = false;
  for (const auto& p : plan.path)
  {
    EXPECT_GE(wall.clearance(p), need - 0.002) << "at " << p.transpose();
    through = through || std::abs(wall.across().dot(p - wall.centre)) < wall.t / 2;
  }
  EXPECT_TRUE(through);
  LocalPlanner by_boxes(noApproach());
  const LocalPlan boxed = by_boxes.plan(wall.grid(true), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  EXPECT_EQ(boxed.state, PlannerState::kNoPath) << boxed.reason;
}

TEST(LocalPlanner, ARobotStandingInALongPassageGoesOnThroughIt)
{
  // A passage 0.8 m wide through a wall 1.2 m thick, the robot in its middle: the full inflation (0.45 m) covers
  // every cell of it and no cell outside lies within the start's snap radius (0.5 m), so the full search has no
  // start. That is a case for the narrow search, not for "no traversable start" (narrow 883 stood still in such a
  // passage until it was declared stuck).
  LocalPlanner planner(noApproach());
  const TurnedWall wall{ 0.0, 0.8, 1.2 };
  const LocalPlan plan = planner.plan(wall.grid(false), wall.centre, 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_NE(plan.reason.find("narrow passage"), std::string::npos) << plan.reason;
  ASSERT_GE(plan.path.size(), 2u);
  EXPECT_GT(plan.path.back().x(), wall.centre.x() + wall.t / 2) << "on through the passage, east";
  for (const auto& p : plan.path)
    EXPECT_GE(wall.clearance(p), planner.params().narrow_inflation_radius_m - 0.002) << "at " << p.transpose();
  // Narrower than the narrow inflation too: no start with either, said as such.
  LocalPlanner tight(noApproach());
  const TurnedWall slot{ 0.0, 0.5, 1.2 };
  const LocalPlan none = tight.plan(slot.grid(false), slot.centre, 0.0, kStraightEast);
  EXPECT_EQ(none.state, PlannerState::kNoPath);
  EXPECT_NE(none.reason.find("no traversable start"), std::string::npos) << none.reason;
}

TEST(LocalPlanner, ANarrowPathRunsDownThePassagesMiddleMeasuredFromTheFacesReturns)
{
  // Faces 0.79 m apart at +-0.395: their cells' centres (+-0.35) say 0.70 m, closed at 0.37 m; the returns
  // say 0.79 m, and the path's points move to the middle, 0.395 m from each face.
  LocalPlannerParams at37 = noApproach();  // the faces and centres below are placed for 0.37 m
  at37.narrow_inflation_radius_m = 0.37;
  LocalPlanner planner(at37);
  const double need = planner.params().narrow_inflation_radius_m;
  const TraversabilityGrid g = wallWithFaces(-0.395, 0.395);
  const LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_NE(plan.reason.find("narrow"), std::string::npos);
  bool through = false;
  for (const auto& p : plan.path)
  {
    ASSERT_GE(wallClearance(-0.395, 0.395, p), need - 1e-6) << "at " << p.transpose();
    if (p.x() > 2.9 && p.x() < 3.3)
    {
      through = true;
      EXPECT_NEAR(p.y(), 0.0, 0.006) << "at " << p.transpose();
    }
  }
  EXPECT_TRUE(through);
  // Without the returns' boxes the cell centres close it.
  TraversabilityGrid centres = g;
  centres.obstacle_hull.clear();
  LocalPlanner by_centres(at37);
  EXPECT_EQ(by_centres.plan(centres, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast).state, PlannerState::kNoPath);
  // Faces 0.71 m apart in cells whose centres are 0.80 m apart: the centres would open it, the faces close it.
  LocalPlanner strict(at37);
  EXPECT_EQ(strict.plan(wallWithFaces(-0.305, 0.405), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast).state,
            PlannerState::kNoPath);
  // An off-centre passage, 0.80 m: through its middle at y = 0.027.
  LocalPlanner off(at37);
  const LocalPlan shifted = off.plan(wallWithFaces(-0.373, 0.427), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(shifted.state, PlannerState::kOk) << shifted.reason;
  for (const auto& p : shifted.path)
    ASSERT_GE(wallClearance(-0.373, 0.427, p), need - 1e-6) << "at " << p.transpose();
}

TEST(LocalPlanner, ANarrowPathKeepsTheFullInflationAlongAWallAndMeetsThePassageThroughItsMouth)
{
  // From beside the wall, 0.3 m before its face and 2.8 m off the passage, with no clearance cost to keep it
  // off the face: the narrow inflation holds only where hazards hem the vehicle on opposite sides (the passage
  // and its mouth) and within a vehicle length of where it stands; elsewhere along the face it keeps the full
  // inflation (its corners' sweep), so it does not slide along the face into the passage.
  LocalPlannerParams p = noApproach();
  p.clearance_cost = 0.0;
  LocalPlanner planner(p);
  const TraversabilityGrid g = wallWithFaces(-0.395, 0.395);
  const Eigen::Vector2d start(2.6, 2.8);
  const LocalPlan plan = planner.plan(g, start, 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  // (the wall's front has no boxes here: its cells' centres, 0.05 m behind the face drawn, are what counts)
  const double full = planner.params().inflation_radius_m - 0.05 - 1e-6;
  const double stand = 2.0 * planner.params().footprint_front_m + 0.1;
  for (const auto& q : plan.path)
    if (wallClearance(-0.395, 0.395, q) < full && (q - start).norm() > stand)
      EXPECT_LT(std::abs(q.y()), 0.6) << "within " << full << " m of the wall away from its passage at "
                                      << q.transpose();
}

namespace
{
// A lethal wall across the whole map at x.
TraversabilityGrid wallAcross(double x)
{
  TraversabilityGrid g = openGrid();
  for (double y = -9.95; y < 10.0; y += 0.1)
    setCell(g, x, y, CellClass::kStep, kInf);
  return g;
}

// The cells with centres from x0 to below x1, across the whole map, set to cls and cost.
void bandAcross(TraversabilityGrid& g, double x0, double x1, CellClass cls, float cost)
{
  for (double y = -9.95; y < 10.0; y += 0.1)
    for (double x = x0; x < x1; x += 0.1)
      setCell(g, x, y, cls, cost);
}
}  // namespace

TEST(LocalPlanner, ApproachDrivesSlowlyUpToTheStandoffFromWhatBlocksTheWayThenStops)
{
  const TraversabilityGrid g = wallAcross(5.05);
  LocalPlanner planner;
  const LocalPlannerParams& p = planner.params();
  LocalPlan plan = planner.plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_TRUE(plan.approach);
  EXPECT_NE(plan.reason.find("approaching to observe"), std::string::npos) << plan.reason;
  EXPECT_GT(plan.speed_limit_mps, 0.0);
  EXPECT_LE(plan.speed_limit_mps, p.approach_speed_mps);
  ASSERT_GE(plan.path.size(), 2u);
  // The farthest cell of the path 1 m (chamfer, 10 cells) from the wall's cell centres at x = 5.05.
  EXPECT_NEAR(plan.path.back().x(), 4.05, 0.051);
  EXPECT_NEAR(plan.path.back().y(), 0.0, 0.051);
  for (const auto& q : plan.path)
    EXPECT_LE(q.x(), 4.06) << "never nearer the wall than the stand-off";
  // There: no approach gets on by approach_min_advance_m, so the no-path episode begins.
  plan = planner.plan(g, Eigen::Vector2d(3.7, 0.0), 5.0, kStraightEast);
  EXPECT_EQ(plan.state, PlannerState::kNoPath);
  EXPECT_FALSE(plan.approach);
  // Backed off 2 m: still no approach within the episode (no approach / back-out loop).
  plan = planner.plan(g, Eigen::Vector2d(1.7, 0.0), 6.0, kStraightEast);
  EXPECT_NE(plan.state, PlannerState::kOk);
  // A new route ends the episode: approaching is allowed again.
  planner.newRoute();
  plan = planner.plan(g, Eigen::Vector2d(1.7, 0.0), 7.0, kStraightEast);
  EXPECT_EQ(plan.state, PlannerState::kOk);
  EXPECT_TRUE(plan.approach);
}

TEST(LocalPlanner, ApproachKeepsOffAHazardsShadowAndIsOffAtZeroStandoff)
{
  // A trench seen from afar: its far half observed (negative, 3-4 m ahead), its near rim and floor unobserved
  // (2-3 m, finite cost as far unknown is), observed free ground before it: the approach neither drives over
  // the shadow nor ends within the stand-off of it.
  TraversabilityGrid g = wallAcross(7.05);
  bandAcross(g, 2.05, 3.0, CellClass::kUnknownFar, 5.0f);
  bandAcross(g, 3.05, 4.0, CellClass::kNegative, kInf);
  const LocalPlan plan = LocalPlanner().plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_TRUE(plan.approach);
  EXPECT_NEAR(plan.path.back().x(), 1.05, 0.051) << "the stand-off from the shadow too";
  // A shadow deeper than approach_shadow_m: the cells beyond it are crossable ground again.
  LocalPlannerParams shallow;
  shallow.approach_shadow_m = 0.3;
  const LocalPlan beyond = LocalPlanner(shallow).plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(beyond.state, PlannerState::kOk) << beyond.reason;
  EXPECT_NEAR(beyond.path.back().x(), 1.75, 0.051) << "1 m before the 0.3 m shadow at 2.75-3 m";
  LocalPlannerParams off;
  off.approach_standoff_m = 0.0;
  EXPECT_EQ(LocalPlanner(off).plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast).state, PlannerState::kNoPath);
  // A real path is never an approach.
  const LocalPlan open = LocalPlanner().plan(openGrid(), Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(open.state, PlannerState::kOk);
  EXPECT_FALSE(open.approach);
}

TEST(LocalPlanner, ApproachCrossesUnobservedBandsAwayFromHazards)
{
  // Open ground seen as ring lines from afar: bands of unobserved cells (finite cost) 2-3 m and 4-5 m ahead that
  // touch no hazard, a wall at 7 m. The approach drives over them to 1 m before the wall (observed ground only
  // would have ended it at 1 m before the first band).
  TraversabilityGrid g = wallAcross(7.05);
  bandAcross(g, 2.05, 3.0, CellClass::kUnknownFar, 5.0f);
  bandAcross(g, 4.05, 5.0, CellClass::kUnknownFar, 5.0f);
  const LocalPlan plan = LocalPlanner().plan(g, Eigen::Vector2d(0.0, 0.0), 0.0, kStraightEast);
  ASSERT_EQ(plan.state, PlannerState::kOk) << plan.reason;
  EXPECT_TRUE(plan.approach);
  EXPECT_NEAR(plan.path.back().x(), 6.05, 0.051);
}

TEST(LocalPlanner, ABackOutGoesOnToGroundItCanStandOnAndSaysSoWhereThereIsNone)
{
  // Driven east from x = 0 to 3 m over ground 15 deg steep beyond x = 1 (5 deg before); then a wall 1.5 m ahead.
  const auto drive = [](LocalPlanner& planner, const TraversabilityGrid& open, double& t) {
    for (double x = 0.0; x <= 3.001; x += 0.1, t += 0.1)
      ASSERT_EQ(planner.plan(open, Eigen::Vector2d(x, 0.0), t, kStraightEast).state, PlannerState::kOk);
  };
  const auto sloped = [](TraversabilityGrid g, double level_below_x) {
    for (int r = 0; r < g.size; ++r)
      for (int c = 0; c < g.size; ++c)
        g.slope_deg[g.index(r, c)] = g.origin_x + (c + 0.5) * g.resolution_m < level_below_x ? 5.0f : 15.0f;
    return g;
  };
  for (const double limit : { 10.0, 0.0 })
  {
    LocalPlannerParams p = noApproach();
    p.max_standing_slope_deg = limit;
    LocalPlanner planner(p);
    double t = 0.0;
    drive(planner, sloped(openGrid(), 1.0), t);
    const TraversabilityGrid closed = sloped(wallAcross(4.55), 1.0);
    ASSERT_EQ(planner.plan(closed, Eigen::Vector2d(3.0, 0.0), t, kStraightEast).state, PlannerState::kNoPath);
    const LocalPlan back = planner.plan(closed, Eigen::Vector2d(3.0, 0.0), t + 1.1, kStraightEast);
    ASSERT_EQ(back.state, PlannerState::kBackingOut);
    if (limit > 0.0)
      EXPECT_NEAR(back.path.back().x(), 0.9, 0.11) << "on to the first cell of 5 deg";
    else
      EXPECT_NEAR(back.path.back().x(), 2.0, 0.11) << "backout_distance_m only";
  }
  // Steep all along the track: backed out to its end, stopped there, and the reason says why.
  LocalPlanner planner(noApproach());
  double t = 0.0;
  drive(planner, sloped(openGrid(), -100.0), t);
  const TraversabilityGrid closed = sloped(wallAcross(4.55), -100.0);
  planner.plan(closed, Eigen::Vector2d(3.0, 0.0), t, kStraightEast);
  LocalPlan back = planner.plan(closed, Eigen::Vector2d(3.0, 0.0), t + 1.1, kStraightEast);
  ASSERT_EQ(back.state, PlannerState::kBackingOut);
  EXPECT_NEAR(back.path.back().x(), 0.0, 0.11) << "the track's oldest point";
  Eigen::Vector2d robot(3.0, 0.0);
  for (double tt = t + 1.2; back.state == PlannerState::kBackingOut && tt < t + 5.0; tt += 0.1)
  {
    robot = back.path[1];  // the next track point
    back = planner.plan(closed, robot, tt, kStraightEast);
  }
  EXPECT_EQ(back.state, PlannerState::kNoPath);
  EXPECT_NEAR(robot.x(), 0.0, 0.2);
  EXPECT_NE(back.reason.find("standing on a 15 deg slope"), std::string::npos) << back.reason;
}

TEST(LocalPlanner, APathBesideAHazardAheadIsDrivenSlowly)
{
  // A 1.2 m corridor through a wall across the map (cell centres 0.6 m from its middle, where the path runs), its
  // mouth `from` m ahead of the robot; everything else observed free, so only the hazards limit the speed.
  const auto corridor = [](double from) {
    TraversabilityGrid g = openGrid();
    for (double x = from + 0.05; x < from + 1.0; x += 0.1)
      for (double y = 0.05; y < 9.4; y += 0.1)
      {
        setCell(g, x, -0.5 - y, CellClass::kStep, kInf);
        setCell(g, x, 0.6 + y, CellClass::kStep, kInf);
      }
    return g;
  };
  // The oracle: the nearest hazard cell centre to the path's points within the look-ahead, by brute force.
  const auto nearest = [](const TraversabilityGrid& g, const LocalPlan& plan, double lookahead) {
    double best = std::numeric_limits<double>::infinity(), along = 0.0;
    for (std::size_t i = 0; i < plan.path.size() && along <= lookahead; ++i)
    {
      along += i > 0 ? (plan.path[i] - plan.path[i - 1]).norm() : 0.0;
      for (int r = 0; r < g.size; ++r)
        for (int c = 0; c < g.size; ++c)
          if (g.cls[g.index(r, c)] == CellClass::kStep)
            best = std::min(best, (plan.path[i] - centre(g, r, c)).norm());
    }
    return best;
  };
  const Eigen::Vector2d robot(0.05, 0.05);
  LocalPlannerParams p;
  const TraversabilityGrid near = corridor(1.0);
  const LocalPlan slow = LocalPlanner(p).plan(near, robot, 0.0, kStraightEast);
  ASSERT_EQ(slow.state, PlannerState::kOk) << slow.reason;
  const double oracle = nearest(near, slow, p.hazard_slow_lookahead_m);
  ASSERT_LT(oracle, p.hazard_slow_radius_m);
  EXPECT_NEAR(slow.hazard_distance_m, oracle, 1e-9);
  EXPECT_NEAR(slow.speed_limit_mps, p.hazard_slow_speed_mps, 1e-9);
  EXPECT_NE(slow.reason.find("hazard_slow_radius_m"), std::string::npos) << slow.reason;

  LocalPlannerParams off = p;
  off.hazard_slow_radius_m = 0.0;
  const LocalPlan fast = LocalPlanner(off).plan(near, robot, 0.0, kStraightEast);
  ASSERT_EQ(fast.state, PlannerState::kOk);
  EXPECT_TRUE(std::isinf(fast.hazard_distance_m));
  EXPECT_NEAR(fast.speed_limit_mps, p.max_speed_mps, 1e-9);

  // The same corridor beyond the look-ahead: not slowed yet.
  const TraversabilityGrid far = corridor(3.0);
  const LocalPlan later = LocalPlanner(p).plan(far, robot, 0.0, kStraightEast);
  ASSERT_EQ(later.state, PlannerState::kOk);
  EXPECT_GT(nearest(far, later, p.hazard_slow_lookahead_m), p.hazard_slow_radius_m);
  EXPECT_TRUE(std::isinf(later.hazard_distance_m));
  EXPECT_NEAR(later.speed_limit_mps, p.max_speed_mps, 1e-9);

  LocalPlannerParams bad = p;
  bad.hazard_slow_speed_mps = 0.0;
  EXPECT_THROW(LocalPlanner{ bad }, std::invalid_argument);
}
