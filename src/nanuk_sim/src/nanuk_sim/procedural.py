"""Seeded procedural terrains: flat, pits, slopes, rugged, mixed (ROS-free).

The course runs along +x from the start (0, 0) to the goal (course_length_m, 0). Several hazards are put
ON that straight line (the baseline must meet them) and the generator checks that a vehicle-wide way
around remains (free space from start to goal after growing hazards by half the vehicle width).

Ground truth: heights are built as base surface - pit depth + bump height, and the mask is
  pit depth >= depth_m  |  bump height >= height_m  |  slope of the base surface > slope_deg
so the mask matches the heights by construction (tests check it against the heights alone).
"""
from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field

import numpy as np
from nanuk_description.dimensions import vehicle_footprint_m
from nav_geometry.polyline import arc_lengths
from scipy import ndimage

from .terrain import HazardThresholds, Terrain, slope_deg

LOG = logging.getLogger(__name__)

KINDS = ("flat", "pits", "slopes", "rugged", "mixed")
# Fine roughness is clipped to this share of the pit depth threshold, so rough ground never looks like
# a pit by itself (and a pit cell's depth below its surroundings is off by at most this much).
ROUGHNESS_CLIP_SHARE = 0.4
VEHICLE_WIDTH_M = vehicle_footprint_m()[1]   # the vehicle's footprint width, from its URDF (m)


@dataclass
class CourseParams:
    """Course geometry and hazard placement shared by the generators."""

    course_length_m: float = 40.0      # start (0,0) to goal (course_length_m, 0), metres along +x
    width_m: float = 24.0              # lateral extent of the terrain (y from -width/2 to +width/2), metres
    margin_m: float = 6.0              # terrain behind the start and beyond the goal, metres
    resolution_m: float = 0.1          # heightfield cell size, metres
    hazard_density: float = 0.5        # hazards per 100 m^2 of terrain beside the ones on the line
    on_line_hazards: int = 3           # hazards centred on the start-goal line (the baseline meets them)
    clear_radius_m: float = 3.5        # no hazard within this distance (m) of the start and of the goal
    pit_depth_m: tuple[float, float] = (0.3, 1.0)   # pit depth range, metres (negative obstacles)
    pit_size_m: tuple[float, float] = (1.2, 3.5)    # pit extent (full length of its long axis), metres
    vehicle_width_m: float = VEHICLE_WIDTH_M   # way-around check: hazards grown by half this plus clearance (m)
    way_clearance_m: float = 0.15      # extra clearance (m) each side in the way-around check
    thresholds: HazardThresholds = field(default_factory=HazardThresholds)


def generate(kind: str, seed: int, params: CourseParams | None = None) -> Terrain:
    """Make a terrain of `kind` (one of KINDS) reproducibly from `seed`."""
    if kind not in KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; choose one of {', '.join(KINDS)}")
    p = params or CourseParams()
    if p.course_length_m <= 2 * p.clear_radius_m:
        raise ValueError(f"course_length_m {p.course_length_m} must exceed twice clear_radius_m {p.clear_radius_m}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), KINDS.index(kind)]))
    g = _Grid.for_course(p)
    line = np.array([[0.0, 0.0], [p.course_length_m, 0.0]])
    base = np.zeros(g.shape)
    depth = np.zeros(g.shape)
    bump = np.zeros(g.shape)
    specs: list[dict] = []
    if kind in ("slopes", "mixed"):
        base += _gradual_inclines(g, rng, steep=(kind == "slopes"))
    if kind in ("rugged", "mixed"):
        base += _roughness(g, rng, amp_m=0.04 if kind == "rugged" else 0.025, undulation_m=0.25,
                           clip_m=ROUGHNESS_CLIP_SHARE * p.thresholds.depth_m)
    if kind == "slopes":
        specs += _place(g, rng, p, base, depth, bump, on_line=p.on_line_hazards, maker=_mound_or_bump, line=line)
    elif kind in ("pits", "rugged"):
        specs += _place(g, rng, p, base, depth, bump, on_line=p.on_line_hazards, maker=_pit, line=line)
    elif kind == "mixed":
        specs += _place(g, rng, p, base, depth, bump, on_line=p.on_line_hazards, maker=_any_hazard, line=line)
    if kind == "slopes":
        bump += _small_bumps(g, rng, count=int(g.area / 25), max_h=0.6 * p.thresholds.height_m)
    height = base - depth + bump
    hazard = hazard_mask(base, depth, bump, p.resolution_m, p.thresholds)
    t = Terrain(height.astype(np.float32), hazard, p.resolution_m, g.x_west, g.y_north,
                start=(0.0, 0.0, 0.0), goal=(p.course_length_m, 0.0), source=f"{kind} seed={seed}",
                info={"kind": kind, "seed": int(seed), "params": asdict(p), "hazards": specs})
    LOG.debug("generated %s: %d hazard specs, %.1f%% hazard cells", t.source, len(specs), 100 * hazard.mean())
    return t


def hazard_mask(base: np.ndarray, depth: np.ndarray, bump: np.ndarray, res: float,
                thresholds: HazardThresholds) -> np.ndarray:
    """Ground-truth mask from the layers (see module docstring)."""
    smooth_m = thresholds.slope_smooth_m
    sm = ndimage.gaussian_filter(base, smooth_m / res, mode="nearest") if smooth_m > 0 else base
    return ((depth >= thresholds.depth_m) | (bump >= thresholds.height_m)
            | (slope_deg(sm, res) > thresholds.slope_deg))


class _Grid:
    """Cell-centre coordinates of a terrain grid (row 0 north)."""

    def __init__(self, x_west: float, y_north: float, rows: int, cols: int, res: float) -> None:
        self.res, self.rows, self.cols = res, rows, cols
        self.x_west, self.y_north = x_west, y_north
        self.x = x_west + (np.arange(cols) + 0.5) * res
        self.y = y_north - (np.arange(rows) + 0.5) * res
        self.shape = (rows, cols)
        self.area = rows * cols * res * res

    @classmethod
    def for_course(cls, p: CourseParams) -> "_Grid":
        rows = int(np.ceil(p.width_m / p.resolution_m))
        cols = int(np.ceil((p.course_length_m + 2 * p.margin_m) / p.resolution_m))
        return cls(-p.margin_m, rows * p.resolution_m / 2, rows, cols, p.resolution_m)

    def cell(self, x: float, y: float) -> tuple[int, int]:
        return (min(self.rows - 1, max(0, int((self.y_north - y) / self.res))),
                min(self.cols - 1, max(0, int((x - self.x_west) / self.res))))

    def window(self, cx: float, cy: float, radius: float) -> tuple[slice, slice, np.ndarray, np.ndarray]:
        """Row/col slices around (cx, cy) and the local x, y grids (m) of that window."""
        c0 = max(0, int((cx - radius - self.x_west) / self.res))
        c1 = min(self.cols, int((cx + radius - self.x_west) / self.res) + 2)
        r0 = max(0, int((self.y_north - cy - radius) / self.res))
        r1 = min(self.rows, int((self.y_north - cy + radius) / self.res) + 2)
        gx, gy = np.meshgrid(self.x[c0:c1], self.y[r0:r1])
        return slice(r0, r1), slice(c0, c1), gx, gy


def stamp_pit(g: _Grid, depth: np.ndarray, spec: dict) -> None:
    """Carve one pit into the depth layer (max with what is there). Shapes:
    bowl (ellipse, steep walls, rounded bottom), box (rectangular ditch), blob (irregular outline),
    ramp (asymmetric: a gentle ramp down to a steep wall, so its height distribution is skewed)."""
    cx, cy, th, a, b, d = (spec[k] for k in ("x", "y", "theta", "a", "b", "depth"))
    rs, cs, gx, gy = g.window(cx, cy, 1.5 * max(a, b))
    u = (gx - cx) * np.cos(th) + (gy - cy) * np.sin(th)
    v = -(gx - cx) * np.sin(th) + (gy - cy) * np.cos(th)
    wall = 0.12   # share of the radius taken by the wall: steep sides
    kind = spec["shape"]
    if kind == "box":
        rho = np.maximum(np.abs(u) / a, np.abs(v) / b)
        prof = np.clip((1 - rho) / wall, 0, 1)
    elif kind == "blob":
        phi = np.arctan2(v / b, u / a)
        k = np.asarray(spec["lobes"])
        ph = np.asarray(spec["phases"])
        r_out = 1.0 + 0.22 * np.sin(k[None, None, :] * phi[..., None] + ph[None, None, :]).sum(-1) / len(k)
        rho = np.hypot(u / a, v / b) / r_out
        prof = np.clip((1 - rho) / wall, 0, 1) * (1 - 0.3 * np.clip(rho, 0, 1) ** 2)
    elif kind == "ramp":
        rho = np.hypot(u / a, v / b)
        ramp = np.clip((u / a + 1) / 2, 0, 1)          # 0 at the gentle end, 1 at the steep wall
        # Peak of ramp^1.5 * wall term is at u/a = 1 - wall; scale it so the pit reaches its full depth.
        prof = np.clip((1 - rho) / wall, 0, 1) * ramp ** 1.5 / ((2 - wall) / 2) ** 1.5
    else:  # bowl
        rho = np.hypot(u / a, v / b)
        prof = np.clip((1 - rho) / wall, 0, 1) * (1 - 0.35 * np.clip(rho, 0, 1) ** 2)
    depth[rs, cs] = np.maximum(depth[rs, cs], d * prof)


def stamp_mound(g: _Grid, base: np.ndarray, spec: dict) -> None:
    """A steep-sided mound (extreme incline): truncated cone of height h and side slope alpha."""
    cx, cy, r, h, alpha = (spec[k] for k in ("x", "y", "radius", "height", "alpha"))
    rs, cs, gx, gy = g.window(cx, cy, r + 0.5)
    rr = np.hypot(gx - cx, gy - cy)
    base[rs, cs] += np.clip((r - rr) * np.tan(alpha), 0, h)


def stamp_bump(g: _Grid, bump: np.ndarray, spec: dict) -> None:
    """A Gaussian bump (positive obstacle when taller than the height threshold)."""
    cx, cy, s, h = (spec[k] for k in ("x", "y", "sigma", "height"))
    rs, cs, gx, gy = g.window(cx, cy, 3 * s)
    bump[rs, cs] = np.maximum(bump[rs, cs], h * np.exp(-((gx - cx) ** 2 + (gy - cy) ** 2) / (2 * s * s)))


def _pit(g: _Grid, rng: np.random.Generator, p: CourseParams, cx: float, cy: float, force: str | None) -> dict:
    size = rng.uniform(*p.pit_size_m)
    shape = force or str(rng.choice(["bowl", "box", "blob", "ramp"]))
    spec = dict(type="pit", shape=shape, x=cx, y=cy, theta=float(rng.uniform(-np.pi, np.pi)),
                a=size / 2, b=size / 2 * rng.uniform(0.5, 1.0), depth=float(rng.uniform(*p.pit_depth_m)))
    if shape == "ramp":
        spec["theta"] = float(rng.choice([0.0, np.pi]) + rng.uniform(-0.4, 0.4))   # ramp along the course
        spec["a"] = max(spec["a"], 1.2)
    if shape == "blob":
        spec["lobes"] = [int(k) for k in rng.integers(2, 6, size=3)]
        spec["phases"] = [float(x) for x in rng.uniform(0, 2 * np.pi, size=3)]
    return spec


def _mound_or_bump(g: _Grid, rng: np.random.Generator, p: CourseParams, cx: float, cy: float,
                   force: str | None) -> dict:
    if rng.random() < 0.6:
        return dict(type="mound", x=cx, y=cy, radius=float(rng.uniform(1.2, 2.2)),
                    height=float(rng.uniform(0.8, 1.6)), alpha=float(np.radians(rng.uniform(35, 50))))
    return dict(type="bump", x=cx, y=cy, sigma=float(rng.uniform(0.3, 0.6)),
                height=float(rng.uniform(1.3, 2.0) * p.thresholds.height_m))


def _any_hazard(g: _Grid, rng: np.random.Generator, p: CourseParams, cx: float, cy: float,
                force: str | None) -> dict:
    if force or rng.random() < 0.65:
        return _pit(g, rng, p, cx, cy, force)
    return _mound_or_bump(g, rng, p, cx, cy, None)


def _apply(g: _Grid, spec: dict, base: np.ndarray, depth: np.ndarray, bump: np.ndarray) -> None:
    {"pit": lambda: stamp_pit(g, depth, spec), "mound": lambda: stamp_mound(g, base, spec),
     "bump": lambda: stamp_bump(g, bump, spec)}[spec["type"]]()


def place_hazards(g: _Grid, rng: np.random.Generator, p: CourseParams, base: np.ndarray, depth: np.ndarray,
                  bump: np.ndarray, on_line: int, maker, line: np.ndarray) -> list[dict]:
    """Hazards on the reference polyline `line` ([n, 2] map metres, start to goal) first, one of them an
    asymmetric ramp pit when pits are made, then random ones at `hazard_density`; any hazard that would
    close the vehicle-wide way around from start to goal is dropped."""
    specs: list[dict] = []
    seg = np.diff(line, axis=0)
    along = arc_lengths(line)
    total = along[-1]
    start, goal = line[0], line[-1]
    edges = np.linspace(p.clear_radius_m + 1.0, total - p.clear_radius_m - 1.0, on_line + 1)
    ramp_at = int(rng.integers(on_line)) if on_line else -1
    for i in range(on_line):
        w = edges[i + 1] - edges[i]
        s_i = float(rng.uniform(edges[i] + 0.25 * w, edges[i + 1] - 0.25 * w))
        k = min(int(np.searchsorted(along, s_i, side="right")) - 1, len(seg) - 1)
        heading = float(np.arctan2(seg[k, 1], seg[k, 0]))
        pt = line[k] + seg[k] * (s_i - along[k]) / max(along[k + 1] - along[k], 1e-9)
        off = float(rng.uniform(-0.3, 0.3))
        cx, cy = pt[0] - off * np.sin(heading), pt[1] + off * np.cos(heading)
        spec = maker(g, rng, p, float(cx), float(cy), "ramp" if i == ramp_at else None)
        if spec.get("shape") == "ramp":
            spec["theta"] = heading + spec["theta"]   # ramp axis along the path, either way
        spec["on_line"] = True
        _try_add(g, p, spec, specs, base, depth, bump, start, goal)
    n_extra = int(round(p.hazard_density * g.area / 100.0))
    for _ in range(n_extra):
        cx = float(rng.uniform(g.x[0], g.x[-1]))
        cy = float(rng.uniform(g.y[-1], g.y[0]))
        if min(np.hypot(cx - start[0], cy - start[1]), np.hypot(cx - goal[0], cy - goal[1])) < p.clear_radius_m + 2.0:
            continue
        spec = maker(g, rng, p, cx, cy, None)
        spec["on_line"] = False
        _try_add(g, p, spec, specs, base, depth, bump, start, goal)
    return specs


_place = place_hazards


def _try_add(g: _Grid, p: CourseParams, spec: dict, specs: list[dict], base: np.ndarray, depth: np.ndarray,
             bump: np.ndarray, start: np.ndarray, goal: np.ndarray) -> None:
    nb, nd, nu = base.copy(), depth.copy(), bump.copy()
    _apply(g, spec, nb, nd, nu)
    if way_around_exists(hazard_mask(nb, nd, nu, g.res, p.thresholds), g, p, start, goal):
        base[...], depth[...], bump[...] = nb, nd, nu
        specs.append(spec)
    else:
        LOG.debug("dropped %s at (%.1f, %.1f): it would close the way around", spec["type"], spec["x"], spec["y"])


def way_around_exists(hazard: np.ndarray, g: _Grid, p: CourseParams, start, goal) -> bool:
    """True if start and goal are joined by free space once hazards are grown by the vehicle half-width."""
    rad = int(np.ceil((p.vehicle_width_m / 2 + p.way_clearance_m) / g.res))
    yy, xx = np.mgrid[-rad:rad + 1, -rad:rad + 1]
    grown = ndimage.binary_dilation(hazard, structure=(xx ** 2 + yy ** 2) <= rad * rad)
    labels, _ = ndimage.label(~grown)
    a, b = labels[g.cell(*start)], labels[g.cell(*goal)]
    return bool(a != 0 and a == b)


def _gradual_inclines(g: _Grid, rng: np.random.Generator, steep: bool) -> np.ndarray:
    """Gentle terrain: a climb and descent along the course (3-8 deg) and a cross tilt (0-4 deg)."""
    up = np.radians(rng.uniform(3, 8))
    L = g.x[-1] - g.x[0]
    xa, xb = g.x[0] + rng.uniform(0.2, 0.35) * L, g.x[0] + rng.uniform(0.55, 0.75) * L
    prof = np.clip(g.x - xa, 0, None) * np.tan(up) - np.clip(g.x - xb, 0, None) * np.tan(up) * rng.uniform(0.5, 1.5)
    prof = ndimage.gaussian_filter1d(prof, 2.0 / g.res, mode="nearest")
    tilt = np.tan(np.radians(rng.uniform(0, 4 if steep else 2))) * g.y
    return prof[None, :] + tilt[:, None]


def _roughness(g: _Grid, rng: np.random.Generator, amp_m: float, undulation_m: float, clip_m: float) -> np.ndarray:
    """Rough ground: fine noise (std amp_m, ~0.3 m correlation, clipped to +-clip_m) over a slow
    undulation (+-undulation_m, ~3 m correlation)."""
    fine = ndimage.gaussian_filter(rng.standard_normal(g.shape), 0.3 / g.res, mode="wrap")
    fine = np.clip(fine * (amp_m / max(fine.std(), 1e-12)), -clip_m, clip_m)
    slow = ndimage.gaussian_filter(rng.standard_normal(g.shape), 3.0 / g.res, mode="wrap")
    slow *= undulation_m / max(np.abs(slow).max(), 1e-12)
    return fine + slow


def _small_bumps(g: _Grid, rng: np.random.Generator, count: int, max_h: float) -> np.ndarray:
    """Traversable bumps (below the hazard height threshold)."""
    out = np.zeros(g.shape)
    for _ in range(count):
        stamp_bump(g, out, dict(x=float(rng.uniform(g.x[0], g.x[-1])), y=float(rng.uniform(g.y[-1], g.y[0])),
                                sigma=float(rng.uniform(0.2, 0.5)), height=float(rng.uniform(0.03, max_h))))
    return out
