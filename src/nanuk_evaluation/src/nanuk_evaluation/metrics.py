"""Trial metrics of the evaluation protocol (docs/evaluation.md), from ground truth only (ROS-free).

Every metric is defined here, and every outcome (footprint, hazard entry, stuck, tipped, goal) in
nanuk_sim.outcomes, which the simulator uses too; scripts/evaluate and the README quote these definitions.
Inputs are the simulator's ground-truth trajectory (map frame) and events, the terrain's heightfield and
hazard mask, and the reference (planned) path the vehicle was asked to follow.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from nanuk_description.dimensions import vehicle_footprint_m
from nav_geometry.polyline import Polyline
from scipy import ndimage
from scipy.spatial import cKDTree

from nanuk_sim.outcomes import densify_poses, hazards_touched, outcome_from_events
from nanuk_sim.terrain import Terrain

METRICS_VERSION = 2   # 1: sampled footprint, own stuck rule, on-route avoidance; 2: this file
_LENGTH_M, _WIDTH_M = vehicle_footprint_m()   # the vehicle's, from nanuk_description/urdf/nanuk.urdf


@dataclass
class MetricParams:
    """How the metrics sample the trajectory. Goal, stuck and tipped are the simulator's events
    (outcomes.py, thresholds in config/sim.yaml): the metrics have no second rule for them."""

    vehicle_length_m: float = _LENGTH_M   # footprint length along the body x axis, from the URDF (m)
    vehicle_width_m: float = _WIDTH_M     # footprint width, from the URDF; also the route corridor's width (m)
    slope_grid_step_m: float = 0.1        # spacing of the terrain samples of the slope plane fit (m)
    sample_step_m: float = 0.25           # trajectory resampling step for slope and deviation (m of travel)
    sweep_step_m: float = 0.025           # poses are interpolated so no footprint point moves more than
                                          # this between two hazard checks (m)
    max_first_pose_s: float = 0.5         # a recording whose first pose is later (sim s) missed the start of
                                          # the drive: not scored, the trial is an error to rerun
    ghost_grace_s: float = 1.0            # a lethal local_map cell a moving body covered is a ghost this long
                                          # (sim s) after the last body left it (issue 22)
    ghost_margin_m: float = 0.75          # a body "covers" the cells within this of its box (m): the planner's
                                          # inflation (0.45) plus 0.3 of range noise and cell rounding
    edge_margin_m: float = 1.0            # lethal cells this close to the terrain's edge are the world's edge (the
                                          # simulator's prior_map/edge_margin_m), never ghosts (m)
    ghost_probe_height_m: float = 0.3     # a cell is in view when the LiDAR sees this high over its ground: its
                                          # lowest rings pass 0.2-0.4 m over the ground 9-14 m out (m)
    ghost_view_range_m: float = 15.0      # ... within this of the sensor (the local map's half side) and (m)
    ghost_blind_m: float = 2.5            # ... beyond this (the simulated VLP-16 sees the ground from 2.5 m) (m)
    lidar_mount_m: tuple[float, float] = (0.2, 0.665)  # LiDAR ahead of the body centre, above the ground (m)
    lost_radius_m: float = 8.0            # standing still with a moving body this close counts as time lost (m)
    standing_mps: float = 0.1             # "standing": ground-truth speed below this (m/s)
    swing_range_m: float = 10.0           # a side swing counts within this of a hazard's nearest cell (m; issue 19)
    swing_margin_m: float = 0.5           # a side is taken this far left or right of the hazard's centre (m): the
                                          # vehicle's half width and the smallest hole's radius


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

    reached_goal: bool               # the simulator's GOAL_REACHED within the time limit
    time_to_goal_s: float | None     # sim s from the first recorded pose to GOAL_REACHED (None: not reached)
    time_limit_s: float              # the trial's limit (s): non-arrivals count as this in censored summaries
    success: bool                    # reached, and no hazard entered, not tipped, not stuck, no collision
    stuck: bool                      # the simulator's STUCK before the goal
    tipped: bool                     # the simulator's TIPPED_OVER before the goal
    end: str                         # goal | tipped | stuck | no_route | missed_goal | time_limit: how it ended
    hazards_met: int                 # hazards on the route the vehicle got as far as, plus any it entered
    hazards_entered: int             # hazards the footprint entered (anywhere)
    hazards_on_route: int            # hazards in the route's corridor that the vehicle got as far as
    hazards_beyond_reach: int        # hazards in the corridor beyond where the trial ended (not met)
    hazards_on_route_entered: int
    hazards_entered_off_route: int   # entered hazards outside the route's corridor (a swerve into them)
    hazards_entered_events: int      # hazards the simulator's HAZARD_ENTERED events name (part of entered)
    avoidance_rate: float | None     # 1 - entered / met (None when nothing was met)
    average_slope_deg: float
    max_slope_deg: float
    deviation_mean_m: float
    deviation_max_m: float
    path_length_m: float
    reference_length_m: float
    route_covered_m: float           # how far along the reference the vehicle got (m of the route)
    route_covered_share: float       # route_covered_m / reference_length_m, 1 on arrival: slope and deviation
                                     # are measured over this part of the route
    min_clearance_m: float | None
    max_tilt_deg: float | None       # largest recorded body tilt from vertical (deg)
    collisions: int = 0              # the simulator's COLLISION events (contacts with moving bodies): fail the trial
    ghost_cells: int | None = None   # most lethal local_map cells at once that moving bodies left > ghost_grace_s
                                     # before (None: no movers or no local_map recorded)
    time_lost_s: float | None = None  # sim s standing (< standing_mps) after the first motion, before the end, with
                                      # a moving body within lost_radius_m (None: no movers)
    side_swings: int | None = None   # hazards met the vehicle changed sides of within swing_range_m before them
    metrics_version: int = METRICS_VERSION
    slope_profile: list[tuple[float, float]] = field(default_factory=list)  # (distance m, slope deg)

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        d.pop("slope_profile")
        return d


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
    """Sample points of the vehicle rectangle at each pose, edges included and symmetric about the
    centre (the terrain samples of the slope fit): [n_poses, k, 2] in the map frame."""
    def axis(extent: float) -> np.ndarray:
        return np.linspace(-extent / 2, extent / 2, max(2, int(math.ceil(extent / p.slope_grid_step_m)) + 1))
    gx, gy = np.meshgrid(axis(p.vehicle_length_m), axis(p.vehicle_width_m))
    body = np.stack([gx.ravel(), gy.ravel()], axis=1)                       # [k, 2]
    c, s = np.cos(np.atleast_1d(yaw)), np.sin(np.atleast_1d(yaw))
    wx = np.atleast_1d(x)[:, None] + c[:, None] * body[:, 0] - s[:, None] * body[:, 1]
    wy = np.atleast_1d(y)[:, None] + s[:, None] * body[:, 0] + c[:, None] * body[:, 1]
    return np.stack([wx, wy], axis=2)


def _hazard_cells(terrain: Terrain, labels: np.ndarray, line: np.ndarray, dist_m: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Rows, columns of the hazard cells: all of them, or in a tiled world (nanuk_sim.tiles) those of the
    tiles within dist_m of the polyline `line` [n, 2] (m)."""
    if getattr(terrain, "tiled", False):
        return terrain.hazard_cells_near(terrain.tiles_near(line, dist_m))
    return np.nonzero(labels)


def hazards_on_route(terrain: Terrain, labels: np.ndarray, path: Polyline, half_width_m: float
                     ) -> dict[int, float]:
    """Hazard regions with a cell within half_width_m of the path (the route's corridor), each with the
    arc length (m along the path) where the corridor first meets it. A tiled world (nanuk_sim.tiles): the
    same per tile, over the tiles the corridor touches."""
    r, c = _hazard_cells(terrain, labels, path.points, half_width_m + terrain.resolution)
    if len(r) == 0:
        return {}
    xs, ys = terrain.cell_centres()
    # A cell counts when any part of it is in the corridor: allow half a cell diagonal.
    d, arc = path.project_points(np.stack([xs[c], ys[r]], axis=1))
    near = d <= half_width_m + terrain.resolution * math.sqrt(0.5)
    first: dict[int, float] = {}
    for lab, s in zip(labels[r[near], c[near]].tolist(), arc[near].tolist()):
        first[lab] = min(s, first.get(lab, math.inf))
    return first


def hazards_entered(terrain: Terrain, labels: np.ndarray, traj: Trajectory, p: MetricParams) -> set[int]:
    """Labels of the hazard regions the footprint overlapped at any pose of the trajectory, poses
    interpolated so that it sweeps the ground in steps of at most sweep_step_m (outcomes.footprint_cells,
    the simulator's own rule)."""
    reach = math.hypot(p.vehicle_length_m, p.vehicle_width_m) / 2
    x, y, yaw = densify_poses(traj.x, traj.y, traj.yaw, p.sweep_step_m, reach)
    return hazards_touched(terrain, labels, x, y, yaw, p.vehicle_length_m, p.vehicle_width_m)


def side_swings(terrain: Terrain, labels: np.ndarray, route: Polyline, traj: Trajectory, hazards: set[int],
                p: MetricParams) -> int:
    """Hazards of `hazards` the vehicle changed sides of while approaching them (issue 19: "the local plan
    keeps its side"). Side: the body centre's offset left or right of the hazard's centre across the route's
    direction there; taken when at least swing_margin_m, over the poses within swing_range_m of the hazard's
    nearest cell and not yet past its centre along the route. A swing is a taken side followed by the other."""
    if not hazards:
        return 0
    pts = np.stack([traj.x, traj.y], axis=1)
    r, c = _hazard_cells(terrain, labels, pts, p.swing_range_m)
    xs, ys = terrain.cell_centres()
    cells, lab = np.stack([xs[c], ys[r]], axis=1), np.asarray(labels[r, c])
    swung = 0
    for h in sorted(hazards):
        mine = cells[lab == h]
        if not len(mine):
            continue
        centre = mine.mean(axis=0)
        tx, ty = route.project(*centre).tangent
        rel = pts - centre
        dist = cKDTree(mine).query(pts, distance_upper_bound=p.swing_range_m)[0]
        approach = (dist <= p.swing_range_m) & (rel @ np.array([tx, ty]) <= 0.0)
        side = tx * rel[approach, 1] - ty * rel[approach, 0]     # > 0: the vehicle is left of the hazard
        taken = np.sign(side[np.abs(side) >= p.swing_margin_m])
        swung += int(np.any(taken[1:] != taken[:-1]))
    return swung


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
    """Smallest distance (m) from any footprint sample point (the edge-inclusive grid of
    footprint_points) to the nearest hazard cell's edge, so within about half a sample step of the
    rectangle's true clearance; None when the terrain has no hazard. Entered trials are 0 (evaluate_trial).
    A tiled world: the hazard cells of the tiles the footprints touch and of their neighbours (a clearance
    beyond one tile, 25.6 m by default, is not searched further; None when there are none)."""
    if getattr(terrain, "tiled", False):
        return _min_clearance_tiled(terrain, fp)
    if not terrain.hazard.any():
        return None
    edt = ndimage.distance_transform_edt(~terrain.hazard) * terrain.resolution   # to hazard cell centres
    pts = fp.reshape(-1, 2)
    r, c, inside = terrain.to_cell(pts[:, 0], pts[:, 1])
    if not inside.any():
        return None
    d = edt[r[inside], c[inside]] - terrain.resolution / 2   # centre -> edge of the hazard cell
    return float(max(0.0, d.min()))


def _min_clearance_tiled(terrain, fp: np.ndarray) -> float | None:
    from scipy.spatial import cKDTree
    pts = fp.reshape(-1, 2)
    r, c, inside = terrain.to_cell(pts[:, 0], pts[:, 1])
    r, c = r[inside], c[inside]
    if not len(r):
        return None
    n = terrain.n
    keys = {(int(i) + di, int(j) + dj) for i, j in set(zip((r // n).tolist(), (c // n).tolist()))
            for di in (-1, 0, 1) for dj in (-1, 0, 1)}
    hr, hc = terrain.hazard_cells_near({k for k in keys if 0 <= k[0] < terrain.tile_rows
                                        and 0 <= k[1] < terrain.tile_cols})
    if not len(hr):
        return None
    d, _ = cKDTree(np.stack([hr, hc], axis=1).astype(np.float64)).query(np.stack([r, c], axis=1).astype(np.float64))
    return float(d.min() * terrain.resolution - terrain.resolution / 2)   # centre -> edge of the hazard cell


def _box_cells(terrain: Terrain, x: float, y: float, yaw: float, sx: float, sy: float, grow: float):
    """Rows, columns of the terrain cells whose centres lie within the box (x, y, yaw, size sx, sy m) grown by grow."""
    reach = math.hypot(sx, sy) / 2 + grow
    xs, ys = terrain.cell_centres()
    c0, c1 = np.searchsorted(xs, [x - reach, x + reach])
    r0, r1 = np.searchsorted(-ys, [-(y + reach), -(y - reach)])
    if c1 <= c0 or r1 <= r0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    gx, gy = np.meshgrid(xs[c0:c1] - x, ys[r0:r1] - y)
    c, s = math.cos(yaw), math.sin(yaw)
    inside = (np.abs(c * gx + s * gy) <= sx / 2 + grow) & (np.abs(-s * gx + c * gy) <= sy / 2 + grow)
    r, cc = np.nonzero(inside)
    return r + r0, cc + c0


def _bodies_at(movers: np.ndarray, t: float) -> np.ndarray:
    """Each moving body's last row (t, id, x, y, yaw, size x, size y) at or before t."""
    rows = movers[movers[:, 0] <= t]
    if len(rows) == 0:
        return rows
    _, last = np.unique(rows[::-1, 1], return_index=True)     # the first of each id in reversed order
    return rows[::-1][last]


def cells_in_view(terrain: Terrain, traj: Trajectory, movers: np.ndarray, t: float, xy: np.ndarray,
                  p: MetricParams) -> np.ndarray:
    """Which of the points xy (map x, y; [n, 2]) the LiDAR sees at time t: the segment from the sensor (the
    ground-truth pose, lidar_mount_m) to ghost_probe_height_m over the point's ground is above the terrain
    and outside every moving body's box, ghost_blind_m to ghost_view_range_m away. What "seen free" means
    for a ghost cell: a ray that low over it would have hit what the map still holds there."""
    j = int(np.clip(np.searchsorted(traj.t, t), 0, len(traj.t) - 1))
    yaw = traj.yaw[j]
    sx, sy = traj.x[j] + p.lidar_mount_m[0] * math.cos(yaw), traj.y[j] + p.lidar_mount_m[0] * math.sin(yaw)
    sz = float(terrain.height_at(traj.x[j], traj.y[j])[0]) + p.lidar_mount_m[1]
    d = np.hypot(xy[:, 0] - sx, xy[:, 1] - sy)
    seen = (d >= p.ghost_blind_m) & (d <= p.ghost_view_range_m)
    if not seen.any():
        return seen
    k = np.flatnonzero(seen)
    tz = terrain.height_at(xy[k, 0], xy[k, 1]) + p.ghost_probe_height_m
    steps = max(2, int(math.ceil(p.ghost_view_range_m / terrain.resolution)))
    f = np.linspace(0.0, 1.0, steps)[1:-1]                       # along each segment, ends excluded
    px = sx + (xy[k, 0:1] - sx) * f
    py = sy + (xy[k, 1:2] - sy) * f
    pz = sz + (tz[:, None] - sz) * f
    r, c, _ = terrain.to_cell(px, py)                            # the cell under each sample (fast: no interpolation)
    blocked = (terrain.height[r, c] >= pz).any(axis=1)
    for _, _, bx, by, byaw, bsx, bsy in _bodies_at(movers, t):
        c, s_ = math.cos(byaw), math.sin(byaw)
        u, v = c * (px - bx) + s_ * (py - by), -s_ * (px - bx) + c * (py - by)
        blocked |= ((np.abs(u) <= bsx / 2) & (np.abs(v) <= bsy / 2)).any(axis=1)
    seen[k] = ~blocked
    return seen


@dataclass
class GhostSample:
    """The local_map sample with the most ghost cells (worst_ghosts): when, the cells, and for each the moving
    body that covered it last and how long before."""
    t: float = math.nan
    xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))   # map x, y of the ghost cells (m)
    body: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))   # movers id that covered each last
    since_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # sim s from then to t


def worst_ghosts(terrain: Terrain, movers: np.ndarray, lethal: list[tuple[float, np.ndarray]],
                 p: MetricParams, traj: Trajectory | None = None) -> GhostSample:
    """The local_map sample with the most ghost cells: lethal cells (map x, y) that some moving body covered (its
    box grown by ghost_margin_m, movers rows t, id, x, y, yaw, size x, size y) and that no body has covered
    for ghost_grace_s, away (ghost_margin_m) from every static hazard and from the terrain's edge. With the
    trajectory, only those seen free again for ghost_grace_s (cells_in_view at the sample and ghost_grace_s
    and half of it before): what a map cannot clear out of view is no ghost (the issue's target). The first
    such sample of the most; an empty one when there is none."""
    last = np.full(terrain.hazard.shape, -np.inf)
    last_body = np.full(terrain.hazard.shape, -1, np.int64)
    near_static = ndimage.distance_transform_edt(~terrain.hazard) * terrain.resolution <= p.ghost_margin_m \
        if terrain.hazard.any() else np.zeros(terrain.hazard.shape, bool)
    # the world's edge is something too: the stack's prior marks it lethal (sim/prior_map, 1 m), inflated
    edge = max(1, int(math.ceil((p.edge_margin_m + p.ghost_margin_m) / terrain.resolution)))
    near_static[:edge, :] = near_static[-edge:, :] = True
    near_static[:, :edge] = near_static[:, -edge:] = True
    movers = movers[np.argsort(movers[:, 0], kind="stable")] if len(movers) else movers
    k, worst = 0, GhostSample()
    for t, xy in sorted(lethal, key=lambda s: s[0]):
        while k < len(movers) and movers[k, 0] <= t:
            _, body, x, y, yaw, sx, sy = movers[k]
            r, c = _box_cells(terrain, x, y, yaw, sx, sy, p.ghost_margin_m)
            last[r, c] = movers[k, 0]
            last_body[r, c] = int(body)
            k += 1
        if len(xy) == 0:
            continue
        r, c, inside = terrain.to_cell(xy[:, 0], xy[:, 1])
        ghost = inside & (last[r, c] > -np.inf) & (last[r, c] < t - p.ghost_grace_s) & ~near_static[r, c]
        g = np.flatnonzero(ghost)
        if traj is not None and len(g):
            for back in (0.0, p.ghost_grace_s / 2, p.ghost_grace_s):
                g = g[cells_in_view(terrain, traj, movers, t - back, xy[g], p)]
        if len(g) > len(worst.xy):
            worst = GhostSample(t=float(t), xy=np.asarray(xy[g], np.float64), body=last_body[r[g], c[g]],
                                since_s=t - last[r[g], c[g]])
    return worst


def ghost_cells(terrain: Terrain, movers: np.ndarray, lethal: list[tuple[float, np.ndarray]],
                p: MetricParams, traj: Trajectory | None = None) -> int:
    """Most ghost cells in one local_map sample (worst_ghosts)."""
    return len(worst_ghosts(terrain, movers, lethal, p, traj).xy)


def time_lost_s(traj: Trajectory, movers: np.ndarray, end_t: float, p: MetricParams) -> float:
    """Sim s the vehicle stood (speed < standing_mps) after it first moved and before end_t with a moving body
    (movers rows t, id, x, y, ...) within lost_radius_m."""
    if len(traj.t) < 2 or len(movers) == 0:
        return 0.0
    dt = np.diff(traj.t)
    speed = np.hypot(np.diff(traj.x), np.diff(traj.y)) / np.maximum(dt, 1e-9)
    moving = np.flatnonzero(speed >= p.standing_mps)
    if len(moving) == 0:
        return 0.0
    t_mid = 0.5 * (traj.t[1:] + traj.t[:-1])
    standing = (speed < p.standing_mps) & (np.arange(len(dt)) > moving[0]) & (t_mid <= end_t)
    near = np.zeros(len(dt), bool)
    for mid in np.unique(movers[:, 1]):
        m = movers[movers[:, 1] == mid]
        m = m[np.argsort(m[:, 0])]
        mx, my = np.interp(t_mid, m[:, 0], m[:, 2]), np.interp(t_mid, m[:, 0], m[:, 3])
        vx, vy = np.interp(t_mid, traj.t, traj.x), np.interp(t_mid, traj.t, traj.y)
        near |= np.hypot(mx - vx, my - vy) <= p.lost_radius_m
    return float(dt[standing & near].sum())


def evaluate_trial(terrain: Terrain, traj: Trajectory, reference: np.ndarray, events: list[dict],
                   time_limit_s: float, p: MetricParams | None = None, end_reason: str = "",
                   movers: np.ndarray | None = None, lethal: list[tuple[float, np.ndarray]] | None = None
                   ) -> TrialMetrics:
    """All metrics of one trial (docs/evaluation.md). `events` are the simulator's ground-truth events
    ({"t": s, "type": GOAL_REACHED|STUCK|TIPPED_OVER|HAZARD_ENTERED|..., "detail": ...}): goal, stuck and
    tipped are theirs alone; hazards entered = the events' plus those the recorded trajectory's footprint
    overlapped (the same rule, on denser poses than the simulator's 20 Hz checks). `end_reason` is the
    recorder's: NO_ROUTE (the stack declared that no route is left) makes an unfinished trial's end no_route,
    GOAL_DECLARED (the stack stopped at its own estimate of the goal, beyond the goal tolerance) missed_goal.
    `movers` (rows t, id, x, y, yaw, size x, size y: the simulator's sim/movers) and `lethal` ((t, map x y of the
    lethal local_map cells) samples) give ghost_cells and time_lost_s; a COLLISION event fails the trial."""
    p = p or MetricParams()
    route_line = Polyline(np.asarray(reference, dtype=np.float64).reshape(-1, 2))
    labels, _ = terrain.hazard_labels()
    route = hazards_on_route(terrain, labels, route_line, p.vehicle_width_m / 2)
    # A hazard on the route counts once the vehicle's front got that far along the route: hazards beyond
    # the point where a trial ended (stuck, tipped, time out) were never met, so they were not avoided.
    progress = float(route_line.project_points(np.stack([traj.x, traj.y], axis=1))[1].max())
    on_route = {lab for lab, s in route.items() if progress + p.vehicle_length_m / 2 >= s}

    o = outcome_from_events(events, float(traj.t[0]))
    entered = hazards_entered(terrain, labels, traj, p) | o.hazards_entered
    met = on_route | entered
    reached = o.goal_time_s is not None and o.goal_time_s <= time_limit_s
    tipped = o.tipped_time_s is not None and (not reached or o.tipped_time_s <= o.goal_time_s)
    stuck = o.stuck_time_s is not None and not reached

    sx, sy, syaw, s = resample_by_distance(traj, p.sample_step_m)
    slopes = footprint_slope_deg(terrain, footprint_points(sx, sy, syaw, p))
    dev = route_line.distances(np.stack([sx, sy], axis=1))
    ref_len = route_line.length
    clearance = 0.0 if entered else min_clearance_m(terrain, footprint_points(traj.x, traj.y, traj.yaw, p))
    return TrialMetrics(
        reached_goal=bool(reached),
        time_to_goal_s=float(o.goal_time_s) if reached else None,
        time_limit_s=float(time_limit_s),
        success=bool(reached and not entered and not tipped and not stuck and o.collisions == 0),
        stuck=bool(stuck),
        tipped=bool(tipped),
        end=("goal" if reached else "tipped" if tipped else "stuck" if stuck
             else "no_route" if end_reason == "NO_ROUTE" else "missed_goal" if end_reason == "GOAL_DECLARED"
             else "time_limit"),
        hazards_met=len(met),
        hazards_entered=len(entered),
        hazards_on_route=len(on_route),
        hazards_beyond_reach=len(route) - len(on_route),
        hazards_on_route_entered=len(on_route & entered),
        hazards_entered_off_route=len(entered - set(route)),
        hazards_entered_events=len(o.hazards_entered),
        avoidance_rate=(1.0 - len(entered) / len(met)) if met else None,
        average_slope_deg=float(np.mean(slopes)),
        max_slope_deg=float(np.max(slopes)),
        deviation_mean_m=float(np.mean(dev)),
        deviation_max_m=float(np.max(dev)),
        path_length_m=float(np.sum(np.hypot(np.diff(traj.x), np.diff(traj.y)))),
        reference_length_m=ref_len,
        route_covered_m=min(progress, ref_len),
        # an arrival covered the route (it stops within the goal tolerance, short of the path's end)
        route_covered_share=1.0 if reached or ref_len <= 0 else min(1.0, progress / ref_len),
        min_clearance_m=clearance,
        max_tilt_deg=float(np.degrees(traj.tilt.max())) if traj.tilt is not None else None,
        slope_profile=list(zip(s.tolist(), slopes.tolist())),
        collisions=int(o.collisions),
        ghost_cells=(ghost_cells(terrain, movers, lethal, p, traj) if movers is not None and len(movers) and lethal
                     else None),
        time_lost_s=(time_lost_s(traj, movers, float(traj.t[0]) + (o.goal_time_s if reached else math.inf), p)
                     if movers is not None and len(movers) else None),
        side_swings=side_swings(terrain, labels, route_line, traj, met, p),
    )


LOC_ERROR_KEYS = ("loc_error_m_median", "loc_error_m_p95", "loc_error_m_max", "loc_error_samples")


def localisation_error(loc: np.ndarray) -> dict:
    """Map-frame localisation error of a trial (issue 20): `loc` rows are (t s, true x, y, localised x, y m),
    the stack's map->base_link from TF against ground_truth/odom at the same stamp, as trial_recorder samples
    them (every --loc-sample-s of sim time). Median, 95th percentile and maximum of the horizontal distance (m),
    and the sample count; None for each figure when nothing was sampled (no map->base_link in TF)."""
    loc = np.asarray(loc, dtype=np.float64).reshape(-1, 5)
    if len(loc) == 0:
        return {**dict.fromkeys(LOC_ERROR_KEYS[:3], None), "loc_error_samples": 0}
    err = np.hypot(loc[:, 3] - loc[:, 1], loc[:, 4] - loc[:, 2])
    return {"loc_error_m_median": float(np.median(err)), "loc_error_m_p95": float(np.percentile(err, 95)),
            "loc_error_m_max": float(err.max()), "loc_error_samples": int(len(err))}


def mover_inputs(rec) -> dict:
    """evaluate_trial's `movers` and `lethal` from a recording (trial_recorder's .npz, or any mapping of its
    arrays); empty when it has none (recorded before issue 22, or no moving bodies)."""
    if "movers" not in rec or len(rec["movers"]) == 0:
        return {}
    n = np.asarray(rec["lethal_n"], dtype=np.int64)
    xy = np.asarray(rec["lethal_xy"], dtype=np.float64).reshape(-1, 2)
    ends = np.cumsum(n)
    lethal = [(float(t), xy[e - k:e]) for t, k, e in zip(np.asarray(rec["lethal_t"]), n, ends)]
    return {"movers": np.asarray(rec["movers"], dtype=np.float64).reshape(-1, 7), "lethal": lethal}
