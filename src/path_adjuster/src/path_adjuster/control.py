"""Cross-track path-following controller (paper section III.C, eq. 13-14) with a look-ahead heading term.

The paper's law, against a path instead of y = 0:
    omega_corr = k_p * atan(e_y)                  (eq. 13), zero while |e_y| < dead_band
    omega      = clamp(omega_corr, -omega_max, omega_max)   (eq. 14)
Alone, eq. 13 at constant speed is an undamped oscillator (y'' = -v k_p atan(y) for a straight path):
the vehicle crosses the path again and again. We add a heading term toward a look-ahead point at arc
length s + L on the path:
    omega = clamp(k_p * atan(e_y) + k_heading * wrap(bearing(look-ahead) - yaw), +-omega_max)
Linearised on a straight path (e_y = -y, heading error ~ -y/L - psi) this gives
    y'' + k_heading y' + v (k_p + k_heading / L) y = 0,
a damped second-order system: with the defaults (v 0.8 m/s, k_p 0.8, k_heading 1.5 /s, L 2 m)
omega_n = 1.1 rad/s and damping ratio 0.67, so the vehicle converges without overshooting much.
The dead band applies to the eq. 13 term only; the heading term keeps the vehicle aligned inside it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

from nav_geometry.angles import wrap_angle
from nav_geometry.polyline import Polyline, Projection


@dataclass
class ControllerParams:
    """Path-following parameters; every field in SI units."""

    linear_speed: float = 0.8          # cruise forward speed v (m/s)
    k_p: float = 0.8                   # cross-track gain k_p of eq. 13 (rad/s per rad of atan(e_y))
    omega_max: float = 0.8             # clamp of eq. 14 on the adjuster's angular velocity (rad/s)
    dead_band: float = 0.05            # |e_y| below which eq. 13 applies no correction (m)
    k_heading: float = 1.5             # gain on the heading error toward the look-ahead point (1/s)
    lookahead: float = 2.0             # arc length from the projection to the look-ahead point L (m)
    # Keep it below the task's goal radius minus the localisation error: the vehicle stops where its pose
    # estimate is this close. In the simulator, 1 m success radius - up to ~0.7 m GNSS-corrected pose error.
    goal_tolerance: float = 0.25       # distance to the path's last point that counts as reached (m)
    goal_pass_tolerance: float = 0.5   # driven past the path's end (the goal behind, along the last segment)
                                       # this close to it also counts: no circling a goal passed beside (m)
    slow_down_radius: float = 3.0      # distance to the goal inside which the speed ramps down (m)
    min_speed_fraction: float = 0.2    # lowest share of linear_speed kept while ramping down (0..1)
    turn_in_place_angle: float = 1.2   # heading error above which v = 0 and the vehicle only turns (rad)
    window_behind: float = 5.0         # projection search window behind the last progress (m)
    window_ahead: float = 20.0         # projection search window ahead of the last progress (m)
    reacquire_distance: float = 8.0    # windowed nearest point farther than this: search all (m)

    def validate(self) -> None:
        """Raise ValueError naming the first parameter out of range."""
        positive = ("linear_speed", "omega_max", "lookahead", "goal_tolerance", "goal_pass_tolerance", "slow_down_radius",
                    "turn_in_place_angle", "reacquire_distance")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"path_adjuster parameter {name} must be > 0, got {value}")
        for name in ("k_p", "k_heading", "dead_band", "window_behind", "window_ahead"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"path_adjuster parameter {name} must be >= 0, got {value}")
        if not 0.0 <= self.min_speed_fraction <= 1.0:
            raise ValueError("path_adjuster parameter min_speed_fraction must be in [0, 1], "
                             f"got {self.min_speed_fraction}")


@dataclass(frozen=True)
class Command:
    """A velocity command in base_link (REP-103: positive angular = left turn)."""

    linear: float = 0.0    # forward speed (m/s)
    angular: float = 0.0   # yaw rate (rad/s)

    def is_finite(self) -> bool:
        return math.isfinite(self.linear) and math.isfinite(self.angular)


STOP = Command(0.0, 0.0)


@dataclass(frozen=True)
class TrackingState:
    """Every number behind one controller step."""

    cross_track: float        # signed e_y, positive = path to the left (m)
    progress: float           # arc length of the projection from the path start (m)
    path_length: float        # total arc length of the path (m)
    distance_to_goal: float   # straight-line distance to the path's last point (m)
    heading_error: float      # bearing of the look-ahead point minus yaw (rad)
    omega_cross: float        # eq. 13 term after the dead band (rad/s)
    omega_heading: float      # look-ahead heading term (rad/s)
    goal_reached: bool


def cross_track_omega(e_y: float, k_p: float, dead_band: float) -> float:
    """Eq. 13 with the dead band: k_p * atan(e_y), zero while |e_y| < dead_band (rad/s)."""
    if abs(e_y) < dead_band:
        return 0.0
    return k_p * math.atan(e_y)


def clamp(value: float, limit: float) -> float:
    """Eq. 14: max(-limit, min(limit, value))."""
    return max(-limit, min(limit, value))


def goal_speed(distance_to_goal: float, params: ControllerParams) -> float:
    """Cruise speed, ramped down linearly inside slow_down_radius, never below the minimum share (m/s)."""
    share = min(1.0, distance_to_goal / params.slow_down_radius)
    return params.linear_speed * max(params.min_speed_fraction, share)


def passed_end(path: Polyline, x: float, y: float) -> bool:
    """True once (x, y) lies beyond the path's last point, along the direction of its last segment."""
    (ax, ay), (bx, by) = path.points[-2] if path.segment_count else path.points[-1], path.points[-1]
    return (x - bx) * (bx - ax) + (y - by) * (by - ay) > 0.0


class PathFollower:
    """Follows one Polyline; keeps the last progress to window the projection search and latches the goal."""

    def __init__(self, params: ControllerParams):
        params.validate()
        self.params = params
        self._path: Optional[Polyline] = None
        self._progress: Optional[float] = None
        self._goal_reached = False

    @property
    def path(self) -> Optional[Polyline]:
        return self._path

    def set_path(self, path: Optional[Polyline]) -> None:
        """A new path resets the progress and the goal latch."""
        self._path = path
        self._progress = None
        self._goal_reached = False

    def clear(self) -> None:
        """Forget the path (the vehicle stops in IDLE)."""
        self.set_path(None)

    def project(self, x: float, y: float) -> Projection:
        path = self._require_path()
        if self._progress is None:
            return path.project(x, y)
        proj = path.project(x, y, self._progress - self.params.window_behind,
                            self._progress + self.params.window_ahead)
        if proj.distance > self.params.reacquire_distance:
            proj = path.project(x, y)
        return proj

    def update(self, x: float, y: float, yaw: float,
               lookahead: Optional[float] = None) -> Tuple[Command, TrackingState]:
        """One control step from the pose (m, m, rad) in the path's frame; `lookahead` (m) instead of the
        parameter's for this step."""
        path = self._require_path()
        p = self.params
        proj = self.project(x, y)
        self._progress = proj.progress
        gx, gy = path.end
        d_goal = math.hypot(gx - x, gy - y)
        near_end = proj.progress >= path.length - p.goal_pass_tolerance   # not at the start of a closed path
        if d_goal < p.goal_tolerance or (d_goal < p.goal_pass_tolerance and near_end and passed_end(path, x, y)):
            self._goal_reached = True
        lx, ly = path.point_at(proj.progress + (p.lookahead if lookahead is None else lookahead))
        heading_error = wrap_angle(math.atan2(ly - y, lx - x) - yaw) if (lx, ly) != (x, y) else 0.0
        w_cross = cross_track_omega(proj.cross_track, p.k_p, p.dead_band)
        w_heading = p.k_heading * heading_error
        state = TrackingState(proj.cross_track, proj.progress, path.length, d_goal, heading_error,
                              w_cross, w_heading, self._goal_reached)
        if self._goal_reached:
            return STOP, state
        omega = clamp(w_cross + w_heading, p.omega_max)
        v = 0.0 if abs(heading_error) > p.turn_in_place_angle else goal_speed(d_goal, p)
        return Command(v, omega), state

    def _require_path(self) -> Polyline:
        if self._path is None:
            raise RuntimeError("PathFollower has no path yet: call set_path() first")
        return self._path
