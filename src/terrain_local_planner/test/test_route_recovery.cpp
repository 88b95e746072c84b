// Tests of RouteRecovery (include/terrain_local_planner/route_recovery.h): when the local planner asks the
// global planner for another route, and when it declares NO_ROUTE instead of waiting for ever.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "terrain_local_planner/route_recovery.h"

using terrain_local_planner::parseReplanReply;
using terrain_local_planner::PlannerState;
using terrain_local_planner::ReplanReply;
using terrain_local_planner::RouteRecovery;
using terrain_local_planner::RouteRecoveryParams;

namespace
{
// Runs 10 Hz cycles from t0 to t1 with `state`; returns the times at which a replan was requested.
std::vector<double> run(RouteRecovery& r, double t0, double t1, PlannerState state)
{
  std::vector<double> asked;
  for (double t = t0; t < t1 - 1e-9; t += 0.1)
    if (r.update(t, state) == terrain_local_planner::RouteRequest::kReplan)
      asked.push_back(t);
  return asked;
}
}  // namespace

TEST(RouteRecovery, RejectsBadParameters)
{
  RouteRecoveryParams p;
  p.replan_interval_s = 0.0;
  EXPECT_THROW(RouteRecovery{ p }, std::invalid_argument);
  p = RouteRecoveryParams();
  p.max_same_route = 0;
  EXPECT_THROW(RouteRecovery{ p }, std::invalid_argument);
  p = RouteRecoveryParams();
  p.replan_after_s = -1.0;
  EXPECT_THROW(RouteRecovery{ p }, std::invalid_argument);
  p = RouteRecoveryParams();
  p.no_progress_s = -1.0;
  EXPECT_THROW(RouteRecovery{ p }, std::invalid_argument);
  p = RouteRecoveryParams();
  p.progress_m = 0.0;
  EXPECT_THROW(RouteRecovery{ p }, std::invalid_argument);
}

TEST(RouteRecovery, ParsesTheReplies)
{
  EXPECT_EQ(parseReplanReply(true, "REPLANNED: path of 12 poses"), ReplanReply::kReplanned);
  EXPECT_EQ(parseReplanReply(true, "SAME_ROUTE: path of 12 poses"), ReplanReply::kSameRoute);
  EXPECT_EQ(parseReplanReply(false, "NO_ROUTE: no route round 40 cells"), ReplanReply::kNoRoute);
  EXPECT_EQ(parseReplanReply(false, "ERROR: no goal"), ReplanReply::kError);
  EXPECT_EQ(parseReplanReply(false, "SAME_ROUTE: but failed"), ReplanReply::kError);
}

TEST(RouteRecovery, AsksAfterReplanAfterThenEveryInterval)
{
  RouteRecoveryParams p;
  p.replan_after_s = 3.0;
  p.replan_interval_s = 5.0;
  RouteRecovery r(p);
  EXPECT_TRUE(run(r, 0.0, 10.0, PlannerState::kOk).empty());
  // No path from t = 10: asked at 13, then (errors: nothing changes) at 18 and 23.
  const auto asked = run(r, 10.0, 10.0 + 14.0, PlannerState::kNoPath);
  ASSERT_EQ(asked.size(), 3u);
  EXPECT_NEAR(asked[0], 13.0, 0.11);  // 10 Hz cycles
  EXPECT_NEAR(asked[1], 18.0, 0.11);  // 10 Hz cycles
  EXPECT_NEAR(asked[2], 23.0, 0.11);  // 10 Hz cycles
  EXPECT_FALSE(r.noRoute());
  // A path again for longer than resume_ok_s: the clock restarts.
  run(r, 24.0, 28.0, PlannerState::kOk);
  EXPECT_TRUE(run(r, 28.0, 30.9, PlannerState::kNoPath).empty());
}

TEST(RouteRecovery, ReplannedRestartsAndNoRouteIsTerminalUntilANewRoute)
{
  RouteRecoveryParams p;
  p.no_route_confirm_s = 0.0;  // the first NO_ROUTE is final (the confirmation has a test of its own)
  RouteRecovery r(p);
  const auto asked = run(r, 0.0, 3.05, PlannerState::kNoPath);
  ASSERT_EQ(asked.size(), 1u);
  r.onReply(asked[0], ReplanReply::kReplanned, "REPLANNED: 40 m");
  EXPECT_TRUE(r.takeRestart());
  EXPECT_FALSE(r.takeRestart());
  EXPECT_FALSE(r.noRoute());
  r.onNewRoute();  // the replanned path arrives
  EXPECT_TRUE(r.takeRestart());
  // Blocked again on the new route; this time there is none.
  const auto again = run(r, 4.0, 12.0, PlannerState::kBlocked);
  ASSERT_FALSE(again.empty());
  r.onReply(again[0], ReplanReply::kNoRoute, "NO_ROUTE: no route round 300 cells");
  EXPECT_TRUE(r.noRoute());
  EXPECT_EQ(r.reason(), "NO_ROUTE: no route round 300 cells");
  EXPECT_TRUE(run(r, 12.0, 60.0, PlannerState::kBlocked).empty());  // never asks again, stays NO_ROUTE
  EXPECT_TRUE(r.noRoute());
  r.onNewRoute();  // a new goal
  EXPECT_FALSE(r.noRoute());
}

TEST(RouteRecovery, TheSameRouteTwiceIsNoRoute)
{
  RouteRecoveryParams p;
  p.max_same_route = 2;
  RouteRecovery r(p);
  auto asked = run(r, 0.0, 3.05, PlannerState::kNoPath);
  ASSERT_EQ(asked.size(), 1u);
  r.onReply(asked[0], ReplanReply::kSameRoute, "SAME_ROUTE: 40 m");
  EXPECT_FALSE(r.noRoute());
  EXPECT_TRUE(r.takeRestart());  // tried again: the local planner's episode restarts
  asked = run(r, 3.1, 20.0, PlannerState::kNoPath);
  ASSERT_FALSE(asked.empty());
  r.onReply(asked[0], ReplanReply::kSameRoute, "SAME_ROUTE: 40 m");
  EXPECT_TRUE(r.noRoute());
  EXPECT_NE(r.reason().find("no other route"), std::string::npos);
}

TEST(RouteRecovery, AnUnansweredServiceKeepsRetryingAndNeverDeclaresNoRoute)
{
  RouteRecovery r;
  const auto asked = run(r, 0.0, 120.0, PlannerState::kBlocked);
  EXPECT_GE(asked.size(), 20u);
  for (double t : asked)
    r.onReply(t, ReplanReply::kUnavailable, "does not answer");
  EXPECT_FALSE(r.noRoute());
  EXPECT_FALSE(r.takeRestart());
}

TEST(RouteRecovery, WithoutReplanningBlockedBecomesNoRouteAfterTheTimeout)
{
  RouteRecoveryParams p;
  p.replanning = false;
  p.no_route_after_s = 15.0;
  RouteRecovery r(p);
  EXPECT_TRUE(run(r, 0.0, 10.0, PlannerState::kNoPath).empty());  // not BLOCKED yet: no decision
  EXPECT_FALSE(r.noRoute());
  EXPECT_TRUE(run(r, 10.0, 14.9, PlannerState::kBlocked).empty());
  EXPECT_FALSE(r.noRoute());
  run(r, 14.9, 15.2, PlannerState::kBlocked);
  EXPECT_TRUE(r.noRoute());
  EXPECT_NE(r.reason().find("no global planner"), std::string::npos);
}

TEST(RouteRecovery, OffTheRouteWhileDrivingItChecksTheRouteAndOnlyANewOneCounts)
{
  using terrain_local_planner::RouteRequest;
  RouteRecoveryParams p;
  p.check_off_route_m = 4.0;
  p.check_interval_s = 2.0;
  RouteRecovery r(p);
  EXPECT_EQ(r.update(0.0, PlannerState::kOk, 1.0), RouteRequest::kNone);
  EXPECT_EQ(r.update(0.1, PlannerState::kOk, 5.0), RouteRequest::kCheck);
  EXPECT_EQ(r.update(0.2, PlannerState::kOk, 5.0), RouteRequest::kNone);  // within check_interval_s
  EXPECT_EQ(r.update(2.2, PlannerState::kOk, 5.0), RouteRequest::kCheck);
  r.onReply(2.2, ReplanReply::kNoRoute, "NO_ROUTE: ...", true);  // a check never ends the mission
  r.onReply(2.2, ReplanReply::kSameRoute, "SAME_ROUTE: clear", true);
  EXPECT_FALSE(r.noRoute());
  EXPECT_FALSE(r.takeRestart());
  r.onReply(2.2, ReplanReply::kReplanned, "REPLANNED: round the barrier", true);
  EXPECT_TRUE(r.takeRestart());
  RouteRecoveryParams straight = p;
  straight.replanning = false;
  RouteRecovery s(straight);
  EXPECT_EQ(s.update(0.0, PlannerState::kOk, 9.0), RouteRequest::kNone);  // nobody to ask
}

TEST(RouteRecovery, PathsFoundNowAndThenWhileProbingDoNotRestartTheClock)
{
  // NO_PATH 1.5 s, OK 0.5 s, NO_PATH 1.5 s, ...: a vehicle probing a barrier. It still asks after 3 s.
  RouteRecovery r;
  std::vector<double> asked;
  for (double t = 0.0; t < 6.0; t += 0.1)
  {
    const bool ok = std::fmod(t, 2.0) >= 1.5;
    if (r.update(t, ok ? PlannerState::kOk : PlannerState::kNoPath) == terrain_local_planner::RouteRequest::kReplan)
      asked.push_back(t);
  }
  ASSERT_FALSE(asked.empty());
  EXPECT_LT(asked[0], 4.1);
}

TEST(RouteRecovery, ANoRouteReplyIsFinalOnlyOnceThereHasBeenNoLocalPathForNoRouteConfirm)
{
  RouteRecoveryParams p;
  p.no_route_confirm_s = 10.0;  // replan after 3 s, every 5 s (the defaults), confirm 10 s
  RouteRecovery r(p);
  std::vector<double> asked = run(r, 0.0, 3.05, PlannerState::kNoPath);
  ASSERT_EQ(asked.size(), 1u);
  r.onReply(asked[0], ReplanReply::kNoRoute, "NO_ROUTE: no route round 300 cells");
  EXPECT_FALSE(r.noRoute()) << "3 s without a local path: asked again";
  EXPECT_EQ(r.reason(), "NO_ROUTE: no route round 300 cells");
  asked = run(r, 3.1, 8.15, PlannerState::kNoPath);
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_NEAR(asked[0], 8.0, 0.11);
  r.onReply(asked[0], ReplanReply::kNoRoute, "NO_ROUTE: again");
  EXPECT_FALSE(r.noRoute());
  // The local planner finds its way through meanwhile: the run ends, nothing was given up.
  EXPECT_TRUE(run(r, 8.1, 12.0, PlannerState::kOk).empty());
  EXPECT_FALSE(r.noRoute());
  // A new run without a path: NO_ROUTE at the first reply 10 s into it.
  asked = run(r, 12.0, 25.15, PlannerState::kBlocked);
  ASSERT_GE(asked.size(), 3u);
  r.onReply(asked[0], ReplanReply::kNoRoute, "NO_ROUTE: 1");
  r.onReply(asked[1], ReplanReply::kNoRoute, "NO_ROUTE: 2");
  EXPECT_FALSE(r.noRoute()) << asked[1];
  r.onReply(asked[2], ReplanReply::kNoRoute, "NO_ROUTE: 3");
  EXPECT_GE(asked[2] - 12.0, 10.0);
  EXPECT_TRUE(r.noRoute());
  EXPECT_EQ(r.reason(), "NO_ROUTE: 3");
}

TEST(RouteRecovery, NewRoutesWithoutProgressEndInNoRouteAndProgressResetsTheClock)
{
  RouteRecoveryParams p;
  p.no_progress_s = 60.0;
  p.progress_m = 2.0;
  RouteRecovery r(p);
  // Driving to a wall 20 m from the goal: progress all along.
  for (double t = 0.0; t < 20.0; t += 0.1)
    r.update(t, PlannerState::kOk, 0.0, 40.0 - t);
  // Then new routes, one every 10 s, along the wall: no nearer than 20 m (1.9 m nearer does not count).
  double t = 20.0;
  for (; t < 79.0; t += 0.1)
  {
    r.update(t, PlannerState::kOk, 0.0, 18.1 + 0.05 * std::fmod(t, 10.0));
    if (std::fmod(t, 10.0) < 0.1)
      r.onReply(t, ReplanReply::kReplanned, "REPLANNED: along the wall");
  }
  EXPECT_FALSE(r.noRoute()) << "59 s without progress, under no_progress_s";
  for (; t < 81.0; t += 0.1)
    r.update(t, PlannerState::kOk, 0.0, 18.5);
  EXPECT_TRUE(r.noRoute());
  EXPECT_NE(r.reason().find("no progress"), std::string::npos) << r.reason();
  EXPECT_EQ(r.update(81.0, PlannerState::kOk, 0.0, 18.5), terrain_local_planner::RouteRequest::kNone);

  // Progress (2 m nearer) restarts the clock; a new goal forgets the best distance.
  RouteRecovery q(p);
  q.update(0.0, PlannerState::kOk, 0.0, 20.0);
  q.onReply(1.0, ReplanReply::kReplanned, "REPLANNED");
  q.update(50.0, PlannerState::kOk, 0.0, 17.9);  // nearer by 2.1 m
  q.onReply(51.0, ReplanReply::kReplanned, "REPLANNED");
  q.update(100.0, PlannerState::kOk, 0.0, 17.9);
  EXPECT_FALSE(q.noRoute()) << "50 s since the last progress";
  q.onNewGoal();
  q.update(105.0, PlannerState::kOk, 0.0, 60.0);  // the new goal is farther: the best distance starts again
  q.onReply(106.0, ReplanReply::kReplanned, "REPLANNED");
  q.update(160.0, PlannerState::kOk, 0.0, 57.0);
  EXPECT_FALSE(q.noRoute()) << "3 m nearer the new goal is progress";

  // Without new routes (waiting for a walker, one long detour) no time without progress is NO_ROUTE.
  RouteRecovery w(p);
  for (double s = 0.0; s < 200.0; s += 0.1)
    w.update(s, PlannerState::kOk, 0.0, 30.0);
  EXPECT_FALSE(w.noRoute());
}
