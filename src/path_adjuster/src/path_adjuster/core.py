"""The whole adjuster step, ROS-free: path following, watchdog, mux and output validation.

The ROS node feeds inputs with their arrival time (sim time under use_sim_time) and calls step(now).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

from nav_geometry.polyline import Polyline
from path_adjuster.control import (STOP, Command, ControllerParams, PathFollower, TrackingState,
                                   goal_speed)
from path_adjuster.mux import Mode, MuxInput, Watchdog, describe_stale, sanitize, select

log = logging.getLogger(__name__)

ODOM = "odom"
POINTS = "points"
CORRECTOR = "corrector"


@dataclass
class AdjusterParams:
    """Node-level parameters; every field in SI units."""

    controller: ControllerParams = field(default_factory=ControllerParams)
    use_corrector: bool = True     # false for the baseline: corrector topics ignored, never waited for
    require_points: bool = True    # stop when `points` is stale (the corrector cannot see)
    stale_timeout: float = 0.25    # age after which odom / points / corrector output is stale (s): 2 missed 10 Hz scans
    max_linear: float = 1.5        # output limit on |v|, also applied to the corrector's command (m/s)
    max_angular: float = 2.5       # output limit on |omega|, also applied to the corrector's command (rad/s)
    rejoin_hold_distance: float = 1.0  # after an override ends, drive straight this far before rejoining (m); 0 = off
    use_local_path: bool = False   # follow local_path (the fused method's local planner) while it is fresh
    local_path_timeout: float = 0.5    # a local path or speed limit older than this is not used (s)
    local_min_lookahead: float = 0.6   # under a speed limit the local path's look-ahead shrinks with it, to this
                                       # at least (m; 0 = fixed): at a narrow passage's 0.3 m/s the 2 m look-ahead
                                       # cut the lead-in to the passage's middle by 0.2 m and clipped its face

    def watched(self) -> List[str]:
        names = [ODOM]
        if self.require_points:
            names.append(POINTS)
        if self.use_corrector:
            names.append(CORRECTOR)
        return names


@dataclass(frozen=True)
class StepResult:
    command: Command
    mode: Mode
    state: Optional[TrackingState]     # None without a path or a pose
    problems: Tuple[str, ...]          # human-readable reasons for a STALE stop or a rejected command


class AdjusterCore:
    """Holds the latest inputs and computes one command per step(now)."""

    def __init__(self, params: AdjusterParams):
        self.params = params
        self.follower = PathFollower(params.controller)
        self.watchdog = Watchdog({name: params.stale_timeout for name in params.watched()})
        self._pose: Optional[Tuple[float, float, float]] = None
        self._override = False
        self._corrector_cmd: Optional[Command] = None
        self._corrector_cmd_time: Optional[float] = None
        self._hold_pending = False                         # an override happened; hold when it ends
        self._hold_origin: Optional[Tuple[float, float]] = None
        # The fused method: a local path (in its own frame, e.g. odom) and a speed limit, both while fresh.
        self.local_follower = PathFollower(params.controller)
        self._local_pose: Optional[Tuple[float, float, float]] = None
        self._local_time: Optional[float] = None
        self._speed_limit: Optional[Tuple[float, float]] = None   # (limit m/s, time received)

    def set_path(self, points: Sequence[Sequence[float]]) -> None:
        """A new path (m, in the frame the poses are given in); an empty path clears it."""
        if len(points) == 0:
            self.follower.clear()
            return
        self.follower.set_path(Polyline(points))

    def set_pose(self, x: float, y: float, yaw: float, now: float) -> bool:
        """The vehicle pose (m, m, rad). A non-finite pose is dropped (and odom goes stale)."""
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            log.warning("dropping a non-finite pose (%s, %s, %s)", x, y, yaw)
            return False
        self._pose = (x, y, yaw)
        self.watchdog.stamp(ODOM, now)
        return True

    def set_local_path(self, points: Sequence[Sequence[float]], now: float) -> None:
        """A local path (m, in the frame of set_local_pose); empty = none (the global path is followed)."""
        if not self.params.use_local_path:
            return
        if len(points) < 2:
            self.local_follower.clear()
            self._local_time = None
            return
        self.local_follower.set_path(Polyline(points))
        self._local_time = now

    def set_local_pose(self, x: float, y: float, yaw: float) -> None:
        """The vehicle pose in the local path's frame (m, m, rad); non-finite poses are dropped."""
        if all(math.isfinite(v) for v in (x, y, yaw)):
            self._local_pose = (x, y, yaw)

    def set_speed_limit(self, limit: float, now: float) -> None:
        """An upper bound on the forward speed (m/s, >= 0) from the local planner; NaN/negative = stop."""
        self._speed_limit = (limit if math.isfinite(limit) and limit > 0 else 0.0, now)

    def mark_points(self, now: float) -> None:
        if self.params.require_points:
            self.watchdog.stamp(POINTS, now)

    def set_override(self, override: bool, now: float) -> None:
        if self.params.use_corrector:
            self._override = bool(override)
            self.watchdog.stamp(CORRECTOR, now)

    def set_corrector_command(self, cmd: Command, now: float) -> None:
        if self.params.use_corrector:
            self._corrector_cmd = cmd
            self._corrector_cmd_time = now
            self.watchdog.stamp(CORRECTOR, now)

    def mark_corrector(self, now: float) -> None:
        """Any other corrector output (e.g. corrector/state) proves the corrector alive."""
        if self.params.use_corrector:
            self.watchdog.stamp(CORRECTOR, now)

    def step(self, now: float) -> StepResult:
        stale = self.watchdog.stale(now)
        adjuster: Optional[Command] = None
        state: Optional[TrackingState] = None
        if self.follower.path is not None and self._pose is not None:
            adjuster, state = self.follower.update(*self._pose)
            adjuster = self._follow_local_path(adjuster, state, now)
        corrector = self._fresh_corrector_command(now)
        if self._override and self.params.use_corrector and corrector is None and not stale:
            stale = [("corrector/cmd_vel", self._corrector_age(now))]
        mux_in = MuxInput(adjuster, state.goal_reached if state else False,
                          self._override and self.params.use_corrector, corrector, stale)
        cmd, mode = select(mux_in)
        cmd, mode = self._rejoin_hold(cmd, mode, state)
        problems = [describe_stale(stale)] if stale else []
        cmd, ok = sanitize(cmd, self.params.max_linear, self.params.max_angular)
        if not ok:
            problems.append(f"rejected a non-finite {mode.value} command; sent zero velocity")
        return StepResult(cmd if ok else STOP, mode, state, tuple(problems))

    def _rejoin_hold(self, cmd: Command, mode: Mode, state: Optional[TrackingState]) -> Tuple[Command, Mode]:
        """Right after an override, keep the heading the corrector left for rejoin_hold_distance metres.

        The corrector releases as soon as the obstacle leaves its corridor; turning straight back to
        the path would aim the vehicle at the obstacle it has just avoided (the look-ahead point is
        usually beyond the obstacle), so the vehicle first drives on, clear of it, then rejoins.
        """
        if mode is Mode.OVERRIDE:
            self._hold_pending, self._hold_origin = True, None
            return cmd, mode
        if mode is not Mode.ADJUST or self.params.rejoin_hold_distance <= 0 or state is None:
            return cmd, mode
        x, y, _ = self._pose
        if self._hold_pending:
            self._hold_pending, self._hold_origin = False, (x, y)
        if self._hold_origin is None:
            return cmd, mode
        if math.hypot(x - self._hold_origin[0], y - self._hold_origin[1]) >= self.params.rejoin_hold_distance:
            self._hold_origin = None
            return cmd, mode
        return Command(goal_speed(state.distance_to_goal, self.params.controller), 0.0), Mode.HOLD

    def _fresh(self, stamp: Optional[float], now: float) -> bool:
        return stamp is not None and 0.0 <= now - stamp <= self.params.local_path_timeout

    def _follow_local_path(self, cmd: Command, state: TrackingState, now: float) -> Command:
        """The fused method: steer along the local path while it is fresh (the global follower still
        tracks progress and the goal), at most at the local planner's fresh speed limit."""
        if not self.params.use_local_path or state.goal_reached:
            return cmd
        limit = self._speed_limit[0] if self._speed_limit is not None and self._fresh(self._speed_limit[1], now) \
            else None
        if self._fresh(self._local_time, now) and self._local_pose is not None:   # a fresh time implies a path
            local, local_state = self.local_follower.update(*self._local_pose, lookahead=self._local_lookahead(limit))
            if not local_state.goal_reached:   # at the local path's end (e.g. by the goal) the global path leads
                v = goal_speed(state.distance_to_goal, self.params.controller) if local.linear > 0 else 0.0
                cmd = Command(v, local.angular)
        if limit is not None:
            cmd = Command(min(cmd.linear, limit), cmd.angular)
        return cmd

    def _local_lookahead(self, limit: Optional[float]) -> Optional[float]:
        """The local path's look-ahead (m) under speed limit `limit` (m/s): in proportion to it against the
        cruise speed, at least local_min_lookahead; None (the parameter's) without a limit below cruise."""
        c, floor = self.params.controller, self.params.local_min_lookahead
        if limit is None or floor <= 0 or not limit < c.linear_speed:
            return None
        return max(floor, min(c.lookahead, c.lookahead * limit / c.linear_speed))

    def _corrector_age(self, now: float) -> Optional[float]:
        if self._corrector_cmd_time is None or now < self._corrector_cmd_time:
            return None
        return now - self._corrector_cmd_time

    def _fresh_corrector_command(self, now: float) -> Optional[Command]:
        age = self._corrector_age(now)
        if age is None or age > self.params.stale_timeout:
            return None
        return self._corrector_cmd
