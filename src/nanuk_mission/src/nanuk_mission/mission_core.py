"""The mission logic (ROS-free): legs, arrival, progress, ETA, and the failure rules. The node feeds it poses, the
local planner's states, the planner's routes and (in simulation, optionally) the simulator's events, and applies
the commands it returns (send leg i's goal, or finish with an outcome).

Rules (times are ROS time, s; distances in map, m):
- leg i drives to waypoint i; it is reached when the pose (TF map -> base_link) is within the waypoint's
  tolerance; then leg i + 1's goal is sent, or the mission ends REACHED after the last one;
- NO_ROUTE: the local planner's terminal state NO_ROUTE, or an empty global path (the planner could not plan
  the leg), either received more than `state_grace_s` after the leg's goal (older ones belong to the
  previous path);
- BLOCKED: the local planner in BLOCKED without a break for longer than `blocked_timeout_s` (BLOCKED alone
  is not terminal: the planner replans out of it);
- STUCK: the vehicle moved less than `stuck_distance_m` in `stuck_time_s`, or the simulator's STUCK event;
- TIPPED: tilt from vertical above `tip_over_deg` (attitude from TF), or the simulator's TIPPED_OVER event;
- TIMED_OUT: a leg longer than its `leg_timeout_s`, or the mission longer than `total_timeout_s` (0 = none);
- LOCALISATION_LOST: the newest map -> base_link transform older than `localisation_timeout_s`;
- a global path that does not end at the current waypoint (someone else sent a goal) gets the leg's goal
  again, at most `max_goal_resends` times per leg, then PREEMPTED.
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field
from typing import Deque, List, Optional, Sequence, Tuple

import numpy as np
from nav_geometry.polyline import Polyline

# Outcome codes: the same numbers as nanuk_mission/Mission.action's result constants.
REACHED, NO_ROUTE, BLOCKED, STUCK, TIPPED, TIMED_OUT, LOCALISATION_LOST, PREEMPTED, REJECTED = range(9)
OUTCOME_NAMES = ("reached", "no_route", "blocked", "stuck", "tipped", "timed_out", "localisation_lost",
                 "preempted", "rejected")
# terrain_local_planner/LocalPlannerState codes the rules read
STATE_BLOCKED, STATE_NO_ROUTE = 3, 6


@dataclass
class MissionParams:
    default_tolerance_m: float = 1.0      # arrival radius of a waypoint without its own (m)
    leg_timeout_s: float = 600.0          # per-leg limit (s); 0 = none
    total_timeout_s: float = 3600.0       # whole-mission limit (s); 0 = none
    stuck_time_s: float = 60.0            # no progress of stuck_distance_m for this long = STUCK (s)
    stuck_distance_m: float = 0.5         # (m)
    tip_over_deg: float = 45.0            # tilt from vertical that counts as tipped over (deg)
    localisation_timeout_s: float = 2.0   # newest map -> base_link older than this = LOCALISATION_LOST (s)
    blocked_timeout_s: float = 60.0       # BLOCKED for this long without a break = BLOCKED (s)
    state_grace_s: float = 2.0            # states and paths this soon after a leg's goal are not judged (s)
    route_end_tolerance_m: float = 1.5    # a global path ending farther than this (and the waypoint's tolerance)
    #                                       from the waypoint was planned to another goal (m)
    max_goal_resends: int = 3             # such foreign paths answered with the leg's goal again, per leg
    speed_window_s: float = 10.0          # the measured speed is the distance driven over this window (s)
    track_spacing_m: float = 0.25         # a track point every this many metres driven (m)
    track_period_s: float = 5.0           # and at least this often while standing (s)


@dataclass
class Command:
    kind: str                  # "goal" (send leg `leg`'s goal) or "finish"
    leg: int = -1
    outcome: int = -1
    reason: str = ""


@dataclass
class TrackPoint:
    t: float
    x: float
    y: float
    leg: int


@dataclass
class Feedback:
    leg: int
    legs: int
    leg_distance_left_m: float
    mission_distance_left_m: float
    eta_s: float
    speed_mps: float


@dataclass
class MissionCore:
    waypoints: Sequence[Tuple[float, float]]            # map (m)
    tolerances: Sequence[float]                         # per waypoint (m); <= 0 = params.default_tolerance_m
    planned_routes: Sequence[Optional[np.ndarray]]      # per leg [n, 2] from validation (None: straight line)
    params: MissionParams = field(default_factory=MissionParams)
    leg_timeout_s: Optional[float] = None               # this mission's limits (None = params')
    total_timeout_s: Optional[float] = None

    def __post_init__(self) -> None:
        n = len(self.waypoints)
        if n == 0:
            raise ValueError("a mission needs at least one waypoint")
        if len(self.tolerances) != n or len(self.planned_routes) != n:
            raise ValueError("one tolerance and one planned route per waypoint")
        self.tol = [t if t > 0 else self.params.default_tolerance_m for t in self.tolerances]
        self.leg = -1
        self.start_t = math.nan
        self.leg_start_t = math.nan
        self.arrival_times = [math.nan] * n
        self.track: List[TrackPoint] = []
        self.driven_m = 0.0
        self.result: Optional[Command] = None
        self.route: Optional[Polyline] = None          # the planner's route of the current leg
        self._planned_len = [self._length(r, i) for i, r in enumerate(self.planned_routes)]
        self._last_xy: Optional[Tuple[float, float]] = None
        self._progress_xy: Optional[Tuple[float, float]] = None
        self._progress_t = math.nan
        self._blocked_since = math.nan
        self._resends = 0
        self._odo: Deque[Tuple[float, float]] = collections.deque()   # (t, driven_m)
        self.state_name = ""

    # ---- helpers -------------------------------------------------------------------------------------------
    def _length(self, route: Optional[np.ndarray], i: int) -> float:
        if route is not None and len(route) > 1:
            return float(np.sum(np.hypot(*np.diff(np.asarray(route, float), axis=0).T)))
        a = self.waypoints[i - 1] if i > 0 else None
        return math.hypot(self.waypoints[i][0] - a[0], self.waypoints[i][1] - a[1]) if a is not None else 0.0

    @property
    def finished(self) -> bool:
        return self.result is not None

    def _finish(self, outcome: int, reason: str) -> Command:
        if self.result is None:
            self.result = Command("finish", self.leg, outcome, reason)
        return self.result

    def _send(self, t: float, leg: int) -> Command:
        self.leg = leg
        self.leg_start_t = t
        self.route = None
        self._resends = 0
        self._blocked_since = math.nan
        self._progress_t = t
        self._progress_xy = self._last_xy
        return Command("goal", leg)

    def _limit(self, own: Optional[float], default: float) -> float:
        return own if own is not None and own > 0 else default

    # ---- inputs --------------------------------------------------------------------------------------------
    def start(self, t: float, x: float, y: float) -> Command:
        self.start_t = t
        self._last_xy = (x, y)
        self.track.append(TrackPoint(t, x, y, 0))
        self._odo.append((t, 0.0))
        # an empty first leg (already there) is still one leg: arrival is judged on the next pose
        return self._send(t, 0)

    def on_pose(self, t: float, x: float, y: float, tilt_rad: float = 0.0) -> Optional[Command]:
        if self.finished or self.leg < 0:
            return None
        if self._last_xy is not None:
            step = math.hypot(x - self._last_xy[0], y - self._last_xy[1])
            self.driven_m += step
        self._last_xy = (x, y)
        last = self.track[-1]
        if math.hypot(x - last.x, y - last.y) >= self.params.track_spacing_m or t - last.t >= self.params.track_period_s:
            self.track.append(TrackPoint(t, x, y, self.leg))
        self._odo.append((t, self.driven_m))
        while len(self._odo) > 2 and self._odo[1][0] <= t - self.params.speed_window_s:
            self._odo.popleft()
        if math.degrees(tilt_rad) > self.params.tip_over_deg:
            return self._finish(TIPPED, f"tilt {math.degrees(tilt_rad):.0f} deg from vertical (limit "
                                        f"{self.params.tip_over_deg:g} deg) on leg {self.leg}")
        if self._progress_xy is None or math.hypot(x - self._progress_xy[0], y - self._progress_xy[1]) \
                >= self.params.stuck_distance_m:
            self._progress_xy, self._progress_t = (x, y), t
        wx, wy = self.waypoints[self.leg]
        if math.hypot(x - wx, y - wy) <= self.tol[self.leg]:
            self.arrival_times[self.leg] = t - self.start_t
            if self.leg + 1 == len(self.waypoints):
                self.track.append(TrackPoint(t, x, y, self.leg))
                return self._finish(REACHED, f"all {len(self.waypoints)} waypoints reached")
            return self._send(t, self.leg + 1)
        return None

    def on_state(self, t: float, state: int, state_name: str = "", reason: str = "") -> Optional[Command]:
        """The local planner's state (terrain_local_planner/LocalPlannerState), received at t."""
        if self.finished or self.leg < 0:
            return None
        self.state_name = state_name
        if state != STATE_BLOCKED:
            self._blocked_since = math.nan
        if t < self.leg_start_t + self.params.state_grace_s:
            return None
        if state == STATE_NO_ROUTE:
            return self._finish(NO_ROUTE, f"the local planner has no route on leg {self.leg}: {reason}".rstrip(": "))
        if state == STATE_BLOCKED:
            if math.isnan(self._blocked_since):
                self._blocked_since = t
            elif t - self._blocked_since > self.params.blocked_timeout_s:
                return self._finish(BLOCKED, f"blocked for {t - self._blocked_since:.0f} s on leg {self.leg} "
                                             f"(limit {self.params.blocked_timeout_s:g} s): {reason}".rstrip(": "))
        return None

    def on_route(self, t: float, points: np.ndarray) -> Optional[Command]:
        """A global path (map [n, 2]) from the planner, received at t."""
        if self.finished or self.leg < 0:
            return None
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) == 0:
            if t >= self.leg_start_t + self.params.state_grace_s:
                return self._finish(NO_ROUTE, f"the global planner published an empty path on leg {self.leg}: it "
                                              "could not plan it (its log and diagnostics say why)")
            return None
        wx, wy = self.waypoints[self.leg]
        end_off = math.hypot(pts[-1, 0] - wx, pts[-1, 1] - wy)
        if end_off > max(self.tol[self.leg], self.params.route_end_tolerance_m):
            if t < self.leg_start_t:     # planned before this leg's goal
                return None
            self._resends += 1
            if self._resends > self.params.max_goal_resends:
                return self._finish(PREEMPTED, f"another goal replaced leg {self.leg}'s {self._resends} times "
                                               f"(the global path ends {end_off:.1f} m from waypoint {self.leg})")
            return Command("goal", self.leg)
        self.route = Polyline(pts)
        return None

    def on_sim_event(self, t: float, kind: str, detail: str = "") -> Optional[Command]:
        """The simulator's events (nanuk_sim/SimEvent type), only where the node is told to listen."""
        if self.finished or self.leg < 0:
            return None
        if kind == "TIPPED_OVER":
            return self._finish(TIPPED, f"the simulator reports TIPPED_OVER on leg {self.leg} {detail}".rstrip())
        if kind == "STUCK":
            return self._finish(STUCK, f"the simulator reports STUCK on leg {self.leg} {detail}".rstrip())
        return None

    def tick(self, t: float, pose_stamp: float) -> Optional[Command]:
        """Time-driven rules; pose_stamp = stamp of the newest map -> base_link (NaN: none)."""
        if self.finished or self.leg < 0:
            return None
        p = self.params
        if math.isnan(pose_stamp) or t - pose_stamp > p.localisation_timeout_s:
            age = "none" if math.isnan(pose_stamp) else f"{t - pose_stamp:.1f} s old"
            return self._finish(LOCALISATION_LOST, f"no map -> base_link transform newer than "
                                                   f"{p.localisation_timeout_s:g} s (newest: {age}) on leg {self.leg}")
        total = self._limit(self.total_timeout_s, p.total_timeout_s)
        if total > 0 and t - self.start_t > total:
            return self._finish(TIMED_OUT, f"mission time limit {total:g} s passed on leg {self.leg}")
        leg_limit = self._limit(self.leg_timeout_s, p.leg_timeout_s)
        if leg_limit > 0 and t - self.leg_start_t > leg_limit:
            return self._finish(TIMED_OUT, f"leg {self.leg} took longer than its limit {leg_limit:g} s")
        if t - self._progress_t > p.stuck_time_s:
            return self._finish(STUCK, f"moved less than {p.stuck_distance_m:g} m in {p.stuck_time_s:g} s on "
                                       f"leg {self.leg}")
        return None

    def preempt(self, reason: str = "cancelled") -> Command:
        return self._finish(PREEMPTED, reason)

    # ---- outputs -------------------------------------------------------------------------------------------
    def speed(self) -> float:
        if len(self._odo) < 2:
            return 0.0
        (t0, d0), (t1, d1) = self._odo[0], self._odo[-1]
        return (d1 - d0) / (t1 - t0) if t1 > t0 else 0.0

    def leg_distance_left(self) -> float:
        if self._last_xy is None or self.leg < 0:
            return math.nan
        x, y = self._last_xy
        if self.route is not None:
            proj = self.route.project(x, y)
            return max(0.0, self.route.length - proj.progress) + proj.distance
        wx, wy = self.waypoints[self.leg]
        return math.hypot(wx - x, wy - y)

    def feedback(self) -> Feedback:
        leg_left = self.leg_distance_left()
        later = sum(self._planned_len[self.leg + 1:]) if self.leg >= 0 else sum(self._planned_len)
        total = leg_left + later
        v = self.speed()
        eta = total / v if v > 0.05 else -1.0
        return Feedback(self.leg, len(self.waypoints), leg_left, total, eta, v)
