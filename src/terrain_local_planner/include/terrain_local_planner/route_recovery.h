// When the local planner finds no way (ROS-free core): ask the global planner for another route round
// what the vehicle saw, and when none is left say NO_ROUTE, a terminal state, instead of waiting for ever
// (DESIGN.md section 10). The wrapper calls the global planner's `replan` service when update() says so
// and hands the reply to onReply(); a new global path (a new goal) ends NO_ROUTE.
//
//   no local path for replan_after_s      -> replan (again every replan_interval_s while there is none)
//   reply REPLANNED                        -> the new route is followed (the no-path clock restarts)
//   reply SAME_ROUTE max_same_route times  -> NO_ROUTE ("the global planner has no other route")
//   reply NO_ROUTE                         -> NO_ROUTE (with the planner's reason) once there has been no local
//                                             path for no_route_confirm_s; before, asked again every interval
//   reply ERROR / service unreachable      -> stay stopped, retry every replan_interval_s (diagnostics say why)
//   no global replanning configured        -> no path (BLOCKED) for no_route_after_s -> NO_ROUTE
//   new routes (REPLANNED) but no nearer the goal by progress_m for no_progress_s
//                                          -> NO_ROUTE ("no progress"): routes through gaps the vehicle turns out
//                                             not to fit are many, and following one after another never ends
//   driving, farther than check_off_route_m from the route
//                                          -> check the route every check_interval_s (`check_route`): the planner
//                                             replans only when an observed obstacle lies on it (REPLANNED); a
//                                             vehicle working its way along a barrier gets a route round it
#pragma once

#include <limits>
#include <string>

#include "terrain_local_planner/local_planner.h"

namespace terrain_local_planner
{
struct RouteRecoveryParams
{
  bool replanning = true;           ///< a global planner that replans is running (its `replan` service)
  double replan_after_s = 3.0;      ///< no local path this long: ask for another route, seconds
  double resume_ok_s = 3.0;         ///< a no-path run ends only after this long with a path: paths found now and
                                    ///< then while probing a barrier (NO_PATH, BACKING_OUT, OK, NO_PATH...) do
                                    ///< not restart its clock, seconds
  double replan_interval_s = 5.0;   ///< then at most this often while there is still none, seconds
  int max_same_route = 2;           ///< SAME_ROUTE replies in a row (no path all along) before NO_ROUTE (>= 1)
  double check_off_route_m = 4.0;   ///< farther than this from the route while driving: check it (metres, 0 = never)
  double check_interval_s = 2.0;    ///< at most this often, seconds
  double no_route_after_s = 20.0;   ///< without replanning: no local path this long (by then BLOCKED) is NO_ROUTE, s
  double no_route_confirm_s = 0.0;  ///< a NO_ROUTE reply is final only once the local planner has had no path this
                                    ///< long; before, it is asked again every replan_interval_s: the planner's
                                    ///< overlay (0.25 m cells) closes passages the local map (0.1 m) resolves
                                    ///< from nearer a few seconds later, seconds (0: the first is final; at 10 s
                                    ///< the blocked_fused rostest wandered 106 m along a closed trench)
  double no_progress_s = 180.0;     ///< new routes but no nearer the goal by progress_m for this long: NO_ROUTE,
                                    ///< seconds (0 = never; dead_end detours of 10-40 m took up to 232 s in all)
  double progress_m = 2.0;          ///< nearer the goal: this much nearer than at the last progress, metres
};

enum class ReplanReply
{
  kReplanned,    ///< a different route was published
  kSameRoute,    ///< the best route is the one already followed
  kNoRoute,      ///< no route is left (or the observed obstacles cover the goal)
  kError,        ///< the planner could not replan (no goal, no TF): nothing is known about routes
  kUnavailable,  ///< the service did not answer (planner restarted or dead)
};

/// What update() asks the wrapper to do this cycle.
enum class RouteRequest
{
  kNone,
  kReplan,  ///< call `replan`: no local path, another route wanted
  kCheck,   ///< call `check_route`: off the route while driving, is an observed obstacle on it?
};

/// The reply kind of a `replan` message ("REPLANNED: ...", "SAME_ROUTE: ...", "NO_ROUTE: ..."); kError otherwise.
ReplanReply parseReplanReply(bool success, const std::string& message);

class RouteRecovery
{
public:
  /// Throws std::invalid_argument naming the bad parameter.
  explicit RouteRecovery(const RouteRecoveryParams& params = RouteRecoveryParams());

  /// One planning cycle at `now` (seconds) with the local planner's state, the robot's distance from the
  /// global route and from its goal (metres; NaN: unknown, no progress rule): what to ask the global planner now.
  RouteRequest update(double now, PlannerState state, double off_route_m = 0.0,
                      double goal_distance_m = std::numeric_limits<double>::quiet_NaN());
  /// The reply to the request update() asked for (`check` for a kCheck: only a new route counts there).
  void onReply(double now, ReplanReply reply, const std::string& message, bool check = false);
  /// A new global path arrived: a replanned route or a new goal; ends NO_ROUTE.
  void onNewRoute();
  /// The goal moved (a new goal): progress is measured afresh.
  void onNewGoal();

  bool noRoute() const { return no_route_; }
  /// Why NO_ROUTE, or what the last replan said (for the state's reason and diagnostics).
  const std::string& reason() const { return reason_; }
  /// The local planner must forget its no-path episode (a new route, or the same one to try again).
  bool takeRestart();
  const RouteRecoveryParams& params() const { return params_; }

private:
  /// The no-progress rule at `now`: true (and NO_ROUTE) when it fires.
  bool noProgress(double now, double goal_distance_m);

  RouteRecoveryParams params_;
  bool no_path_ = false;                                              // in a cycle run without a local path
  bool ok_ = false;                                                   // the last cycle had a path
  double ok_since_ = 0.0;                                             // since when, seconds
  double no_path_since_ = 0.0;                                        // when it began, seconds
  double last_request_ = -1e18;                                       // when the last replan was requested, seconds
  double last_check_ = -1e18;                                         // when the route was last checked, seconds
  int same_route_ = 0;                                                // SAME_ROUTE replies since the last local path
  double best_goal_m_ = std::numeric_limits<double>::infinity();      // distance to the goal at the last progress, m
  double progress_since_ = std::numeric_limits<double>::quiet_NaN();  // when it last fell by progress_m, seconds
  int routes_since_progress_ = 0;                                     // REPLANNED replies since then
  bool no_route_ = false;
  bool restart_ = false;
  std::string reason_;
};

}  // namespace terrain_local_planner
