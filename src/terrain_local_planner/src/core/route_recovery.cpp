#include "terrain_local_planner/route_recovery.h"

#include <cmath>
#include <stdexcept>

namespace terrain_local_planner
{
namespace
{
bool startsWith(const std::string& s, const char* prefix)
{
  return s.rfind(prefix, 0) == 0;
}

void require(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument("RouteRecoveryParams: " + what);
}
}  // namespace

ReplanReply parseReplanReply(bool success, const std::string& message)
{
  if (startsWith(message, "NO_ROUTE"))
    return ReplanReply::kNoRoute;
  if (success && startsWith(message, "SAME_ROUTE"))
    return ReplanReply::kSameRoute;
  if (success)
    return ReplanReply::kReplanned;
  return ReplanReply::kError;
}

RouteRecovery::RouteRecovery(const RouteRecoveryParams& p) : params_(p)
{
  require(std::isfinite(p.replan_after_s) && p.replan_after_s >= 0.0, "replan_after_s must be >= 0 (seconds)");
  require(std::isfinite(p.replan_interval_s) && p.replan_interval_s > 0.0, "replan_interval_s must be > 0 (seconds)");
  require(p.max_same_route >= 1, "max_same_route must be >= 1");
  require(std::isfinite(p.no_route_after_s) && p.no_route_after_s >= 0.0, "no_route_after_s must be >= 0 (seconds)");
  require(std::isfinite(p.resume_ok_s) && p.resume_ok_s >= 0.0, "resume_ok_s must be >= 0 (seconds)");
  require(std::isfinite(p.no_route_confirm_s) && p.no_route_confirm_s >= 0.0,
          "no_route_confirm_s must be >= 0 (seconds)");
  require(p.check_off_route_m >= 0.0, "check_off_route_m must be >= 0 (metres, 0 = never)");
  require(std::isfinite(p.check_interval_s) && p.check_interval_s > 0.0, "check_interval_s must be > 0 (seconds)");
  require(std::isfinite(p.no_progress_s) && p.no_progress_s >= 0.0, "no_progress_s must be >= 0 (seconds, 0 = never)");
  require(std::isfinite(p.progress_m) && p.progress_m > 0.0, "progress_m must be > 0 (metres)");
}

bool RouteRecovery::noProgress(double now, double goal_distance_m)
{
  if (!std::isfinite(goal_distance_m))
    return false;
  if (std::isnan(progress_since_) || goal_distance_m < best_goal_m_ - params_.progress_m)
  {
    best_goal_m_ = goal_distance_m;
    progress_since_ = now;
    routes_since_progress_ = 0;
    return false;
  }
  if (params_.no_progress_s <= 0.0 || routes_since_progress_ == 0 || now - progress_since_ < params_.no_progress_s)
    return false;
  no_route_ = true;
  reason_ = "no progress: " + std::to_string(routes_since_progress_) + " new routes in " +
            std::to_string(static_cast<int>(now - progress_since_)) + " s and the vehicle no nearer the goal than " +
            std::to_string(static_cast<int>(std::round(best_goal_m_))) + " m (no_progress_s)";
  return true;
}

RouteRequest RouteRecovery::update(double now, PlannerState state, double off_route_m, double goal_distance_m)
{
  if (no_route_ || noProgress(now, goal_distance_m))
    return RouteRequest::kNone;
  if (state == PlannerState::kOk)
  {
    if (!ok_)
      ok_since_ = now;
    ok_ = true;
    if (now - ok_since_ >= params_.resume_ok_s)
    {
      no_path_ = false;
      same_route_ = 0;
    }
    const bool check = params_.replanning && params_.check_off_route_m > 0.0 &&
                       off_route_m > params_.check_off_route_m && now - last_check_ >= params_.check_interval_s;
    if (check)
      last_check_ = now;
    return check ? RouteRequest::kCheck : RouteRequest::kNone;
  }
  ok_ = false;
  if (!no_path_)
  {
    no_path_ = true;
    no_path_since_ = now;
  }
  const double waited = now - no_path_since_;
  if (!params_.replanning)
  {
    if (state == PlannerState::kBlocked && waited >= params_.no_route_after_s)
    {
      no_route_ = true;
      reason_ = "no way on for " + std::to_string(static_cast<int>(waited)) +
                " s and no global planner to replan (the path is a straight line or replan_service is empty)";
    }
    return RouteRequest::kNone;
  }
  if (waited < params_.replan_after_s || now - last_request_ < params_.replan_interval_s)
    return RouteRequest::kNone;
  last_request_ = now;
  return RouteRequest::kReplan;
}

void RouteRecovery::onReply(double now, ReplanReply reply, const std::string& message, bool check)
{
  if (check)
  {
    // The local planner has a path: only a new route changes anything (NO_ROUTE is its call, not a check's).
    if (reply == ReplanReply::kReplanned)
    {
      restart_ = true;
      ++routes_since_progress_;
    }
    return;
  }
  reason_ = message;
  switch (reply)
  {
    case ReplanReply::kReplanned:
      restart_ = true;  // the new path arrives on global_path; meanwhile the old episode is over
      no_path_since_ = now;
      ++routes_since_progress_;
      break;
    case ReplanReply::kSameRoute:
      if (++same_route_ >= params_.max_same_route)
      {
        no_route_ = true;
        reason_ = "the global planner has no other route (" + std::to_string(same_route_) +
                  " replans gave the route already followed): " + message;
      }
      else
      {
        restart_ = true;  // try the same route again with a fresh episode (stop, back out, replan)
        no_path_since_ = now;
      }
      break;
    case ReplanReply::kNoRoute:
      no_route_ = now - no_path_since_ >= params_.no_route_confirm_s;
      break;
    case ReplanReply::kError:
    case ReplanReply::kUnavailable:
      break;  // stopped; retried after replan_interval_s
  }
}

void RouteRecovery::onNewRoute()
{
  if (no_route_)
  {
    no_route_ = false;
    same_route_ = 0;
    reason_.clear();
  }
  no_path_ = ok_ = false;
  restart_ = true;
}

void RouteRecovery::onNewGoal()
{
  best_goal_m_ = std::numeric_limits<double>::infinity();
  progress_since_ = std::numeric_limits<double>::quiet_NaN();
  routes_since_progress_ = 0;
}

bool RouteRecovery::takeRestart()
{
  const bool r = restart_;
  restart_ = false;
  return r;
}

}  // namespace terrain_local_planner
