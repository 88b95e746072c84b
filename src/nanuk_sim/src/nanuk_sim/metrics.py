"""Trial metrics of the evaluation protocol (DESIGN.md section 7), from ground truth only (ROS-free).

Every metric is defined once, here; scripts/evaluate and the README quote these definitions.
Inputs are the simulator's ground-truth trajectory (map frame), the terrain's heightfield and hazard
mask, and the reference (planned) path the vehicle was asked to follow.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from nanuk_sim.terrain import Terrain


@dataclass
class MetricParams:
    """How the metrics sample the trajectory and what counts as stuck, tipped or arrived."""

    vehicle_length_m: float = 1.0     # footprint length along the body x axis (m)
    vehicle_width_m: float = 0.67     # footprint width; also the reference corridor width (m)
    footprint_step_m: float = 0.1     # spacing of the footprint sample grid (m)
    sample_step_m: float = 0.25       # trajectory resampling step for slope and deviation (m of travel)
    stuck_window_s: float = 10.0      # stuck: the best distance to goal improves by less than ...
    stuck_progress_m: float = 0.5     # ... this much (m) over any window of stuck_window_s
    tip_angle_deg: float = 60.0       # body tilt (deg) counted as tipped over (the simulator's tip_over_deg)
    goal_tolerance_m: float = 1.0     # arrived: centre within this distance of the goal (m)


@dataclass
class Trajectory:
    """Ground-truth poses over time: t (s), x, y (m, map), yaw (rad); tilt (rad) of the body z axis
    from vertical when known."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    tilt: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.t, self.x, self.y, self.yaw = (np.asarray(a, dtype=np.float64) for a in (self.t, self.x, self.y, self.yaw))
        if self.tilt is not None:
            self.tilt = np.asarray(self.tilt, dtype=np.float64)
        n = len(self.t)
        if n == 0 or any(len(a) != n for a in (self.x, self.y, self.yaw)):
            raise ValueError("trajectory needs equally long, non-empty t, x, y, yaw arrays")
        if not all(np.all(np.isfinite(a)) for a in (self.t, self.x, self.y, self.yaw)):
            raise ValueError("trajectory has non-finite samples")


@dataclass
class TrialMetrics:
    """The figures of one trial. None means "not applicable" (the paper's *)."""

    reached_goal: bool
    time_to_goal_s: float | None
    success: bool
    stuck: bool
    tipped: bool
    hazards_on_route: int            # hazards in the route's corridor that the vehicle got as far as
    hazards_beyond_reach: int        # hazards in the corridor beyond where the trial ended (not counted)
    hazards_entered: int
    hazards_on_route_entered: int
    avoidance_rate: float | None
    average_slope_deg: float
    max_slope_deg: float
    deviation_mean_m: float
    deviation_max_m: float
    path_length_m: float
    reference_length_m: float
    min_clearance_m: float | None
    slope_profile: list[tuple[float, float]] = field(default_factory=list)  # (distance m, slope deg)

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        d.pop("slope_profile")
        return d


def polyline_length(path: np.ndarray) -> float:
    """Sum of segment lengths of an [n, 2] polyline (m)."""
    p = np.asarray(path, dtype=np.float64)
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T))) if len(p) > 1 else 0.0


def project_onto_polyline(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each [k, 2] point to the nearest segment of an [n, 2] polyline (m), and the arc
    length along the polyline of that nearest point (m from the first vertex)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(p) == 1:
        return np.hypot(*(pts - p[0]).T), np.zeros(len(pts))
    a, b = p[:-1], p[1:]
    ab = b - a
    seg_len = np.hypot(*ab.T)
    seg_start = np.concatenate([[0.0], np.cumsum(seg_len)[:-1]])
    len2 = np.maximum(seg_len ** 2, 1e-18)
    best = np.full(len(pts), np.inf)
    arc = np.zeros(len(pts))
    for i in range(len(a)):   # loop over segments (few), vectorised over points (many)
        u = np.clip(((pts - a[i]) @ ab[i]) / len2[i], 0.0, 1.0)
        d = np.hypot(*(pts - (a[i] + u[:, None] * ab[i])).T)
        closer = d < best
        best = np.where(closer, d, best)
        arc = np.where(closer, seg_start[i] + u * seg_len[i], arc)
    return best, arc


def distance_to_polyline(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Euclidean distance of each [k, 2] point to the nearest segment of an [n, 2] polyline (m)."""
    return project_onto_polyline(points, path)[0]


def resample_by_distance(traj: Trajectory, step_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Poses every step_m of travel (x, y, yaw, cumulative distance): standing still adds no samples."""
    seg = np.hypot(np.diff(traj.x), np.diff(traj.y))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < step_m:
        return traj.x[:1], traj.y[:1], traj.yaw[:1], s[:1]
    keep = np.concatenate([[0], np.flatnonzero(np.diff(s) > 0) + 1])   # strictly increasing s for interp
    s_k = s[keep]
    q = np.arange(0.0, s_k[-1] + 1e-9, step_m)
    yaw_u = np.unwrap(traj.yaw[keep])
    return (np.interp(q, s_k, traj.x[keep]), np.interp(q, s_k, traj.y[keep]), np.interp(q, s_k, yaw_u), q)


def footprint_points(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, p: MetricParams) -> np.ndarray:
    """Sample points of the vehicle rectangle at each pose: [n_poses, k, 2] in the map frame."""
    lx = np.arange(-p.vehicle_length_m / 2, p.vehicle_length_m / 2 + 1e-9, p.footprint_step_m)
    ly = np.arange(-p.vehicle_width_m / 2, p.vehicle_width_m / 2 + 1e-9, p.footprint_step_m)
    gx, gy = np.meshgrid(lx, ly)
    body = np.stack([gx.ravel(), gy.ravel()], axis=1)                       # [k, 2]
    c, s = np.cos(np.atleast_1d(yaw)), np.sin(np.atleast_1d(yaw))
    wx = np.atleast_1d(x)[:, None] + c[:, None] * body[:, 0] - s[:, None] * body[:, 1]
    wy = np.atleast_1d(y)[:, None] + s[:, None] * body[:, 0] + c[:, None] * body[:, 1]
    return np.stack([wx, wy], axis=2)


def hazards_on_route(terrain: Terrain, labels: np.ndarray, path: np.ndarray, half_width_m: float
                     ) -> dict[int, float]:
    """Hazard regions with a cell within half_width_m of the path (the route's corridor), each with the
    arc length (m along the path) where the corridor first meets it."""
    r, c = np.nonzero(labels)
    if len(r) == 0:
        return {}
    xs, ys = terrain.cell_centres()
    # A cell counts when any part of it is in the corridor: allow half a cell diagonal.
    d, arc = project_onto_polyline(np.stack([xs[c], ys[r]], axis=1), path)
    near = d <= half_width_m + terrain.resolution * math.sqrt(0.5)
    first: dict[int, float] = {}
    for lab, s in zip(labels[r[near], c[near]].tolist(), arc[near].tolist()):
        first[lab] = min(s, first.get(lab, math.inf))
    return first


def hazards_entered(terrain: Terrain, labels: np.ndarray, fp: np.ndarray) -> set[int]:
    """Labels of the hazard regions that any footprint sample point touched."""
    pts = fp.reshape(-1, 2)
    r, c, inside = terrain.to_cell(pts[:, 0], pts[:, 1])
    hit = labels[r[inside], c[inside]]
    return set(np.unique(hit[hit > 0]).tolist())


def footprint_slope_deg(terrain: Terrain, fp: np.ndarray) -> np.ndarray:
    """Inclination (deg) of the least-squares plane through the terrain under each footprint [n, k, 2]."""
    n, k, _ = fp.shape
    z = terrain.height_at(fp[..., 0].ravel(), fp[..., 1].ravel()).reshape(n, k)
    # Centre each footprint so the plane fit is well conditioned: z - mean = a*dx + b*dy.
    dx = fp[..., 0] - fp[..., 0].mean(axis=1, keepdims=True)
    dy = fp[..., 1] - fp[..., 1].mean(axis=1, keepdims=True)
    dz = z - z.mean(axis=1, keepdims=True)
    sxx, syy, sxy = (dx * dx).sum(1), (dy * dy).sum(1), (dx * dy).sum(1)
    sxz, syz = (dx * dz).sum(1), (dy * dz).sum(1)
    det = np.maximum(sxx * syy - sxy * sxy, 1e-12)
    a = (syy * sxz - sxy * syz) / det
    b = (sxx * syz - sxy * sxz) / det
    return np.degrees(np.arctan(np.hypot(a, b)))


def min_clearance_m(terrain: Terrain, fp: np.ndarray) -> float | None:
    """Smallest distance (m) from any footprint sample point to the nearest hazard cell's edge
    (0 when the footprint touched a hazard); None when the terrain has no hazard."""
    if not terrain.hazard.any():
        return None
    edt = ndimage.distance_transform_edt(~terrain.hazard) * terrain.resolution   # to hazard cell centres
    pts = fp.reshape(-1, 2)
    r, c, inside = terrain.to_cell(pts[:, 0], pts[:, 1])
    if not inside.any():
        return None
    d = edt[r[inside], c[inside]] - terrain.resolution / 2   # centre -> edge of the hazard cell
    return float(max(0.0, d.min()))


def is_stuck(traj: Trajectory, goal: tuple[float, float], p: MetricParams) -> bool:
    """Stuck: over some window of stuck_window_s, the best distance to goal so far improved by less
    than stuck_progress_m, while the goal was not yet reached."""
    dist = np.hypot(traj.x - goal[0], traj.y - goal[1])
    best = np.minimum.accumulate(dist)
    arrived = best <= p.goal_tolerance_m
    end = np.flatnonzero(arrived)[0] if arrived.any() else len(best) - 1
    t, best = traj.t[: end + 1], best[: end + 1]
    if t[-1] - t[0] < p.stuck_window_s:
        return False
    later = np.searchsorted(t, t + p.stuck_window_s)   # first sample a full window after each sample
    valid = later < len(t)
    if not arrived.any():   # the last window runs to the end of the trial
        valid[np.searchsorted(t, t[-1] - p.stuck_window_s, side="right") - 1] = True
        later = np.minimum(later, len(t) - 1)
    return bool(np.any(best[np.flatnonzero(valid)] - best[later[valid]] < p.stuck_progress_m))


def evaluate_trial(terrain: Terrain, traj: Trajectory, reference: np.ndarray, goal: tuple[float, float],
                   time_limit_s: float, p: MetricParams | None = None,
                   events: list[dict] | None = None) -> TrialMetrics:
    """All metrics of one trial (DESIGN.md section 7). `events` are the simulator's own ground-truth
    events ({"t": s, "type": GOAL_REACHED|STUCK|TIPPED_OVER|...}); each counts besides what the
    trajectory shows (the simulator checks the goal at its own rate, between trajectory samples)."""
    p = p or MetricParams()
    reference = np.asarray(reference, dtype=np.float64).reshape(-1, 2)
    labels, _ = terrain.hazard_labels()
    route = hazards_on_route(terrain, labels, reference, p.vehicle_width_m / 2)
    # A hazard on the route counts once the vehicle's front got that far along the route: hazards beyond
    # the point where a trial ended (stuck, tipped, time out) were never met, so they were not avoided.
    progress = project_onto_polyline(np.stack([traj.x, traj.y], axis=1), reference)[1].max()
    on_route = {lab for lab, s in route.items() if progress + p.vehicle_length_m / 2 >= s}

    fp_all = footprint_points(traj.x, traj.y, traj.yaw, p)
    entered = hazards_entered(terrain, labels, fp_all)

    first_event = {}
    for e in events or []:
        first_event.setdefault(e["type"], float(e["t"]))
    dist_goal = np.hypot(traj.x - goal[0], traj.y - goal[1])
    arrived_idx = np.flatnonzero(dist_goal <= p.goal_tolerance_m)
    arrivals = [traj.t[arrived_idx[0]]] if arrived_idx.size else []
    arrivals += [first_event["GOAL_REACHED"]] if "GOAL_REACHED" in first_event else []
    t_arrival = min(arrivals) - traj.t[0] if arrivals else None
    reached = t_arrival is not None and t_arrival <= time_limit_s
    ttg = float(t_arrival) if reached else None

    sx, sy, syaw, s = resample_by_distance(traj, p.sample_step_m)
    slopes = footprint_slope_deg(terrain, footprint_points(sx, sy, syaw, p))
    dev = distance_to_polyline(np.stack([sx, sy], axis=1), reference)

    tipped = "TIPPED_OVER" in first_event or (
        traj.tilt is not None and bool(np.any(np.degrees(traj.tilt) > p.tip_angle_deg)))
    stuck = not reached and ("STUCK" in first_event or is_stuck(traj, goal, p))
    on_route_entered = len(on_route & entered)
    return TrialMetrics(
        reached_goal=bool(reached),
        time_to_goal_s=ttg,
        success=bool(reached and not entered and not tipped and not stuck),
        stuck=stuck,
        tipped=tipped,
        hazards_on_route=len(on_route),
        hazards_beyond_reach=len(route) - len(on_route),
        hazards_entered=len(entered),
        hazards_on_route_entered=on_route_entered,
        avoidance_rate=(1.0 - on_route_entered / len(on_route)) if on_route else None,
        average_slope_deg=float(np.mean(slopes)),
        max_slope_deg=float(np.max(slopes)),
        deviation_mean_m=float(np.mean(dev)),
        deviation_max_m=float(np.max(dev)),
        path_length_m=float(np.sum(np.hypot(np.diff(traj.x), np.diff(traj.y)))),
        reference_length_m=polyline_length(reference),
        min_clearance_m=min_clearance_m(terrain, fp_all),
        slope_profile=list(zip(s.tolist(), slopes.tolist())),
    )
