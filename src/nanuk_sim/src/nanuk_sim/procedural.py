"""Seeded procedural terrains (ROS-free): the kinds flat, pits, slopes, rugged, mixed and the terrain
families side_slope, trench, holes, steps, narrow, dead_end (issue 19; each family's parameters are the
commented dataclass of the same name below, in CourseParams), and `dynamic` (issue 22: moving bodies on
hazard-free ground; CourseParams.movers adds them to any kind).

The course runs along +x from the start (0, 0) to the goal (course_length_m, 0). Several hazards are put
ON that straight line (the baseline must meet them) and the generator checks that a vehicle-wide way
around remains (free space from start to goal after growing hazards by half the vehicle width).

Ground truth: heights are built as base surface + step layer - pit depth + bump height, and the mask is
  pit depth >= depth_m  |  bump height >= height_m  |  slope of the base surface > slope_deg
  |  ledge: the step layer changes by >= StepsParams.climb_limit_m within one cell (3 x 3 window)
so the mask matches the heights by construction (tests check it against the heights alone). Only the
`steps` family has a step layer; the other kinds' terrains are what they were before the families.
"""
from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np
from nanuk_description.dimensions import vehicle_footprint_m
from nav_geometry.polyline import arc_lengths
from scipy import ndimage

from . import movers as movers_mod
from .movers import MoverParams
from .terrain import HazardThresholds, Terrain, slope_deg

LOG = logging.getLogger(__name__)

# New kinds go at the END: a kind's seed stream is SeedSequence([seed, KINDS.index(kind)]), so the terrains of
# the kinds before them stay bit-identical.
KINDS = ("flat", "pits", "slopes", "rugged", "mixed", "side_slope", "trench", "holes", "steps", "narrow", "dead_end",
         "dynamic")
FAMILIES = KINDS[5:11]   # the terrain families of issue 19 (parameters: the dataclasses below)
# `dynamic` (issue 22): gently rolling, lightly rough ground with no static hazard, and moving bodies across the
# route (movers.py: walkers, a parked vehicle that leaves, a sliding gate; CourseParams.mover).
# Fine roughness is clipped to this share of the pit depth threshold, so rough ground never looks like
# a pit by itself (and a pit cell's depth below its surroundings is off by at most this much).
ROUGHNESS_CLIP_SHARE = 0.4
VEHICLE_WIDTH_M = vehicle_footprint_m()[1]   # the vehicle's footprint width, from its URDF (m)


# ---- terrain families: parameters ---------------------------------------------------------------
# Every (low, high) pair is a range drawn uniformly per seed (per feature where it is a feature's size).
# width_m is the least terrain width of the family (m, y from -width/2 to +width/2); the terrain is as wide
# as the larger of it and CourseParams.width_m (dead_end widens it further, per seed, to hold its detour).


@dataclass
class SideSlopeParams:
    """`side_slope`: the course lies on a hillside whose fall line runs across the route, so the vehicle
    drives with a cross tilt (roll) the whole way, over tens of metres; pits (CourseParams.pit_depth_m,
    pit_size_m) and bumps (taller than height_m) on the slope, some on the line, and traversable small bumps.
    The hillside itself is not a hazard: its slope stays below HazardThresholds.slope_deg."""

    cross_slope_deg: tuple[float, float] = (8.0, 20.0)   # tilt across the route, i.e. roll on the line (deg)
    along_slope_deg: float = 3.0        # the hillside also climbs or falls along the route by up to this (deg)
    undulation_m: float = 0.08          # slow undulation of the hillside, +- metres (~5 m correlation)
    on_line_hazards: int = 3            # pits / bumps centred on the start-goal line
    hazard_density: float = 0.4         # further pits / bumps per 100 m^2
    pit_share: float = 0.6              # share of pits among the hazards (the rest: bumps)
    small_bumps_per_100m2: float = 3.0  # traversable bumps per 100 m^2 (Gaussian, sigma 0.6-1.0 m) ...
    small_bump_m: tuple[float, float] = (0.02, 0.06)   # ... this high (m): at most ~3.5 deg more slope
    width_m: float = 24.0               # least terrain width (m)


@dataclass
class TrenchParams:
    """`trench`: long narrow ditches with steep walls (box section) at any angle to the route, on fine rough
    ground. Every ditch has a way round at one end at least: with probability closed_end_share an on-line
    ditch has one end closed by a wall (wall_height_m) from that end straight to the terrain's edge (across
    the route), so the only way round is its other end; the others are open at both ends."""

    ditch_width_m: tuple[float, float] = (0.8, 2.0)    # ditch width (m)
    length_m: tuple[float, float] = (5.0, 15.0)        # ditch length (m)
    depth_m: tuple[float, float] = (0.4, 1.0)          # ditch depth (m)
    angle_deg: tuple[float, float] = (15.0, 165.0)     # angle of an on-line ditch's axis to the route (deg)
    on_line: int = 3                    # ditches crossing the start-goal line
    extra_per_100m2: float = 0.08       # further ditches (any angle, both ends open) per 100 m^2
    closed_end_share: float = 0.5       # share of on-line ditches with one end closed
    wall_height_m: float = 0.6          # height of a closing wall (m; a positive obstacle)
    wall_thickness_m: float = 0.4       # thickness of a closing wall (m)
    apart_m: float = 2.0                # a ditch keeps this far from other hazards (m): the way round its ends stays
    roughness_m: float = 0.015          # std of the fine ground roughness (m)
    width_m: float = 24.0               # least terrain width (m)


@dataclass
class HolesParams:
    """`holes`: round holes smaller than the vehicle's length (bowls with steep walls, like the pits), alone
    and in groups whose gaps are sometimes narrower than the vehicle, on fine rough ground."""

    diameter_m: tuple[float, float] = (0.4, 1.0)   # rim diameter (m); the masked part (depth >= depth_m) is ~0.9x
    depth_m: tuple[float, float] = (0.3, 0.8)      # hole depth (m)
    group_size: tuple[int, int] = (2, 5)           # holes per group (count, both ends included)
    group_gap_m: tuple[float, float] = (0.3, 1.2)  # rim-to-rim gap between neighbours in a group (m)
    on_line: int = 4                    # holes / groups on the line: the 1st alone, the 2nd a group, then either
    group_share: float = 0.5            # share of groups among the others
    extra_per_100m2: float = 0.4        # further holes / groups per 100 m^2
    apart_m: float = 0.5                # holes / groups keep this far from other hazards (m): no merged holes
    roughness_m: float = 0.015          # std of the fine ground roughness (m)
    width_m: float = 24.0               # least terrain width (m)


@dataclass
class StepsParams:
    """`steps`: curbs (raised strips), platforms (raised blocks: a step up, then down) and basins (sunken
    blocks: a step down, then up) with vertical edges, on gently inclined ground. Each rise is climbable
    (climbable_m) or not (unclimbable_m); the two ranges lie either side of climb_limit_m, the ledge rule of
    the mask: a cell is a hazard when the step layer changes by >= climb_limit_m within one cell (both
    cells at the edge of an unclimbable step). The mask has no direction: a ledge the wheels cannot climb is
    a hazard from above too (driving down it may be possible, but it cannot be undone, and a route across
    it is one way), and a climbable one is free both ways. Measured in this simulator (0.1 m grid, head-on
    at 0.3 and 0.8 m/s): the vehicle climbs a 0.12 m vertical step and not a 0.13 m one; it drives down
    0.3 m."""

    climbable_m: tuple[float, float] = (0.05, 0.10)    # rise of a step the wheels climb (m)
    unclimbable_m: tuple[float, float] = (0.15, 0.30)  # rise of a step they do not (m)
    climb_limit_m: float = 0.12         # ledge rule: a rise of at least this within one cell is a hazard (m)
    unclimbable_share: float = 0.5      # share of unclimbable steps (the first two on the line: one of each)
    curb_length_m: tuple[float, float] = (4.0, 15.0)   # curb length (m)
    curb_width_m: tuple[float, float] = (0.2, 0.5)     # curb top width (m)
    block_side_m: tuple[float, float] = (2.0, 6.0)     # sides of platforms and basins (m)
    shape_weights: tuple[float, float, float] = (0.5, 0.3, 0.2)   # odds of curb, platform, basin
    on_line: int = 4                    # steps crossing the start-goal line
    extra_per_100m2: float = 0.15       # further steps per 100 m^2
    spacing_m: float = 1.5              # steps keep this far apart (m), so rises never add up
    incline_deg: float = 2.0            # the ground tilts by up to this, no roughness (deg)
    width_m: float = 24.0               # least terrain width (m)


@dataclass
class NarrowParams:
    """`narrow`: walls across the route, each cut by one or two passages 1.1-1.6 vehicle widths wide between
    the feet of their faces (the free cells along the wall span one cell more: stamp_wall). A full-span wall
    crosses the whole terrain: its passages are the only way on; the others stop end_gap_m short of one edge,
    leaving a long way round (one of few ways).
    Free space is checked with the bare half width here (no way_clearance_m: the passages are narrower)."""

    gap_vehicle_widths: tuple[float, float] = (1.1, 1.6)   # passage width in vehicle widths (footprint width)
    barrier_spacing_m: float = 16.0     # one wall per this much course (at least one) (m)
    barrier_angle_deg: float = 25.0     # a wall turns up to this far from square to the route (deg)
    passages: tuple[int, int] = (1, 2)  # passages per wall (count)
    passage_offset_m: float = 3.0       # a wall's first passage is centred within this of the line (m)
    full_span_share: float = 0.6        # share of full-span walls (the first one always is)
    end_gap_m: tuple[float, float] = (2.0, 5.0)        # the others end this far from an edge (m)
    wall_height_m: tuple[float, float] = (0.5, 1.0)    # wall height (m)
    wall_thickness_m: tuple[float, float] = (0.3, 0.6)  # wall thickness (m)
    roughness_m: float = 0.01           # std of the fine ground roughness (m)
    width_m: float = 24.0               # least terrain width (m)


@dataclass
class DeadEndParams:
    """`dead_end`: a barrier (wall, ditch or steep bank) across the straight start-goal line, from one edge
    of the terrain to an open end placed so that the shortest way round is 10-40 m longer than the straight
    line, and beyond the local planner's search corridor (so only a new global route gets round); and
    cul-de-sacs: U-shaped walls open towards the start, on the line, that must be left the way they were
    entered. The terrain is widened per seed to hold the open end and side_margin_m beyond it."""

    barrier_kinds: tuple[str, ...] = ("wall", "ditch", "bank")   # drawn per seed
    detour_m: tuple[float, float] = (10.0, 40.0)   # extra length of the way round over the straight line (m)
    detour_margin_m: float = 2.5        # the target extra is drawn this far inside detour_m (grid effects) (m)
    barrier_at: tuple[float, float] = (0.4, 0.6)   # the barrier crosses the line at this share of the course
    barrier_angle_deg: float = 20.0     # the barrier turns up to this far from square to the route (deg)
    corridor_half_width_m: float = 10.0  # local planner's search corridor each side of the global path (m)
    side_margin_m: float = 6.0          # free ground between the open end's way round and the edge (m)
    wall_height_m: tuple[float, float] = (0.8, 1.5)     # wall barrier (m)
    wall_thickness_m: tuple[float, float] = (0.3, 0.6)  # (m)
    ditch_width_m: tuple[float, float] = (1.5, 3.0)     # ditch barrier (m)
    ditch_depth_m: tuple[float, float] = (0.6, 1.2)     # (m)
    bank_height_m: tuple[float, float] = (0.8, 1.5)     # steep bank (embankment) barrier (m)
    bank_side_deg: tuple[float, float] = (32.0, 45.0)   # its side slopes (deg, above slope_deg)
    bank_top_m: tuple[float, float] = (0.5, 2.0)        # its top width (m)
    cul_de_sacs: tuple[int, int] = (1, 2)               # U shapes per terrain (count)
    pocket_width_m: tuple[float, float] = (2.5, 5.0)    # inside width of a U (m)
    pocket_depth_m: tuple[float, float] = (3.0, 8.0)    # inside depth of a U, mouth to back wall (m)
    pocket_wall_m: float = 0.4          # wall thickness of a U (m)
    pocket_height_m: tuple[float, float] = (0.6, 1.0)   # wall height of a U (m)
    opening_jitter_deg: float = 15.0    # the U's opening points at the start to within this (deg)
    pocket_apart_m: float = 2.0         # a U keeps this far from other hazards (m)
    roughness_m: float = 0.01           # std of the fine ground roughness (m)
    width_m: float = 24.0               # least terrain width (m)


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
    side_slope: SideSlopeParams = field(default_factory=SideSlopeParams)   # the families' parameters
    trench: TrenchParams = field(default_factory=TrenchParams)
    holes: HolesParams = field(default_factory=HolesParams)
    steps: StepsParams = field(default_factory=StepsParams)
    narrow: NarrowParams = field(default_factory=NarrowParams)
    dead_end: DeadEndParams = field(default_factory=DeadEndParams)
    movers: str = "auto"               # moving bodies: auto = only kind `dynamic` has them | on = every kind | off = none
    mover: MoverParams = field(default_factory=MoverParams)   # their mix, sizes, speeds and times (movers.py)


def generate(kind: str, seed: int, params: CourseParams | None = None) -> Terrain:
    """Make a terrain of `kind` (one of KINDS) reproducibly from `seed`."""
    if kind not in KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; choose one of {', '.join(KINDS)}")
    p = params or CourseParams()
    if p.course_length_m <= 2 * p.clear_radius_m:
        raise ValueError(f"course_length_m {p.course_length_m} must exceed twice clear_radius_m {p.clear_radius_m}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), KINDS.index(kind)]))
    if p.movers not in movers_mod.MODES:
        raise ValueError(f"CourseParams.movers must be one of {', '.join(movers_mod.MODES)}, got {p.movers!r}")
    if kind in FAMILIES:
        t = _generate_family(kind, int(seed), rng, p)
    else:
        t = _generate_kind(kind, int(seed), rng, p)
    if p.movers == "on" or (p.movers == "auto" and kind == "dynamic"):
        # their own stream: the terrain's heights are the same with and without them
        mrng = np.random.default_rng(np.random.SeedSequence([int(seed), KINDS.index(kind), 22]))
        t.info["movers"] = movers_mod.generate(mrng, t.start[:2], t.goal, p.mover)
    return t


def _generate_kind(kind: str, seed: int, rng: np.random.Generator, p: CourseParams) -> Terrain:
    """The kinds flat, pits, slopes, rugged, mixed and dynamic (the ground only: generate adds the movers)."""
    g = _Grid.for_course(p)
    line = np.array([[0.0, 0.0], [p.course_length_m, 0.0]])
    base = np.zeros(g.shape)
    depth = np.zeros(g.shape)
    bump = np.zeros(g.shape)
    specs: list[dict] = []
    if kind in ("slopes", "mixed"):
        base += _gradual_inclines(g, rng, steep=(kind == "slopes"))
    if kind == "dynamic":
        base += 0.5 * _gradual_inclines(g, rng, steep=False) + _roughness(
            g, rng, amp_m=0.015, undulation_m=0.1, clip_m=ROUGHNESS_CLIP_SHARE * p.thresholds.depth_m)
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
                thresholds: HazardThresholds, step: np.ndarray | None = None,
                climb_limit_m: float | None = None) -> np.ndarray:
    """Ground-truth mask from the layers (see module docstring); `step` (the steps family's layer) adds
    the ledge rule with climb_limit_m."""
    smooth_m = thresholds.slope_smooth_m
    sm = ndimage.gaussian_filter(base, smooth_m / res, mode="nearest") if smooth_m > 0 else base
    mask = ((depth >= thresholds.depth_m) | (bump >= thresholds.height_m)
            | (slope_deg(sm, res) > thresholds.slope_deg))
    if step is not None:
        if climb_limit_m is None or not climb_limit_m > 0:
            raise ValueError(f"a step layer needs a positive climb_limit_m (m), got {climb_limit_m}")
        mask |= ledge_rise(step) >= climb_limit_m
    return mask


def ledge_rise(step: np.ndarray) -> np.ndarray:
    """Largest change of a layer within one cell of each cell (3 x 3 window max - min, metres)."""
    return ndimage.grey_dilation(step, size=3, mode="nearest") - ndimage.grey_erosion(step, size=3, mode="nearest")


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
    def for_course(cls, p: CourseParams, width_m: float | None = None) -> "_Grid":
        """The course's grid, p.width_m wide (or width_m) and centred on the line y = 0."""
        rows = int(np.ceil((p.width_m if width_m is None else width_m) / p.resolution_m))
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
    if not hazard.any():
        return True
    # Growing by a disk of rad cells (offsets with dx^2 + dy^2 <= rad^2), done as a distance transform: the
    # same cells as binary_dilation with that disk, several times faster on big grids.
    grown = ndimage.distance_transform_edt(~hazard) <= rad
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


# ---- terrain families: generators ---------------------------------------------------------------
WayCheck = Callable[[np.ndarray], bool]


@dataclass
class _Layers:
    """The layers a family terrain is built from (metres, the grid's shape); height = base + step - depth + bump."""

    base: np.ndarray
    depth: np.ndarray
    bump: np.ndarray
    step: np.ndarray
    # The slope term of the mask for the current base (None: not computed, or the base changed since).
    # Whoever changes `base` outside _try_feature must reset it to None.
    steep_cache: np.ndarray | None = None
    mask_cache: np.ndarray | None = None   # the mask of the layers as they are (None: not computed / stale)

    @classmethod
    def zeros(cls, shape: tuple[int, int]) -> "_Layers":
        return cls(np.zeros(shape), np.zeros(shape), np.zeros(shape), np.zeros(shape))

    def copy(self) -> "_Layers":
        """A copy of the layers (without the slope cache)."""
        return _Layers(self.base.copy(), self.depth.copy(), self.bump.copy(), self.step.copy())

    def height(self) -> np.ndarray:
        return self.base + self.step - self.depth + self.bump

    def mask(self, res: float, p: CourseParams) -> np.ndarray:
        """hazard_mask of the layers (the ledge rule only when there are steps)."""
        has_steps = bool(np.any(self.step))
        return hazard_mask(self.base, self.depth, self.bump, res, p.thresholds,
                           self.step if has_steps else None, p.steps.climb_limit_m if has_steps else None)

    def mask_same_base(self, res: float, p: CourseParams, steep: np.ndarray) -> np.ndarray:
        """The mask when the base surface is unchanged since `steep` (its slope term) was computed: the same
        cells as mask(), without smoothing the base again."""
        thr = p.thresholds
        m = (self.depth >= thr.depth_m) | (self.bump >= thr.height_m) | steep
        if np.any(self.step):
            m |= ledge_rise(self.step) >= p.steps.climb_limit_m
        return m

    def steep(self, res: float, p: CourseParams) -> np.ndarray:
        """The slope term of the mask (the base surface steeper than slope_deg)."""
        flat = np.zeros_like(self.base)
        return hazard_mask(self.base, flat, flat, res, p.thresholds)


def _check_range(name: str, r: tuple[float, float], low: float = 0.0, strict: bool = True) -> None:
    lo, hi = r
    if not (lo <= hi) or (lo <= low if strict else lo < low):
        raise ValueError(f"{name} must be a range (low, high) with {'' if strict else '='}{low} "
                         f"{'<' if strict else '<='} low <= high, got {r}")


def _check_family(kind: str, p: CourseParams) -> None:
    """Clear errors for parameters a family cannot build a terrain from."""
    vw = p.vehicle_width_m
    if kind == "side_slope":
        f = p.side_slope
        _check_range("side_slope.cross_slope_deg", f.cross_slope_deg)
        if np.degrees(np.arctan(np.hypot(np.tan(np.radians(f.cross_slope_deg[1])),
                                         np.tan(np.radians(f.along_slope_deg))))) >= p.thresholds.slope_deg - 1.0:
            raise ValueError(f"side_slope: cross_slope_deg {f.cross_slope_deg} with along_slope_deg "
                             f"{f.along_slope_deg} reaches the hazard slope {p.thresholds.slope_deg} deg; keep the "
                             "hillside at least 1 deg below it (it is meant to be drivable)")
    elif kind == "trench":
        f = p.trench
        for n in ("ditch_width_m", "length_m", "depth_m"):
            _check_range(f"trench.{n}", getattr(f, n))
        if f.depth_m[0] < p.thresholds.depth_m:
            raise ValueError(f"trench.depth_m {f.depth_m} starts below the pit threshold {p.thresholds.depth_m} m")
    elif kind == "holes":
        f = p.holes
        _check_range("holes.diameter_m", f.diameter_m)
        _check_range("holes.depth_m", f.depth_m)
        _check_range("holes.group_gap_m", f.group_gap_m)
        if f.depth_m[0] < p.thresholds.depth_m:
            raise ValueError(f"holes.depth_m {f.depth_m} starts below the pit threshold {p.thresholds.depth_m} m")
        if not 2 <= f.group_size[0] <= f.group_size[1]:
            raise ValueError(f"holes.group_size must be (low, high) counts with 2 <= low <= high, got {f.group_size}")
    elif kind == "steps":
        f = p.steps
        _check_range("steps.climbable_m", f.climbable_m)
        _check_range("steps.unclimbable_m", f.unclimbable_m)
        if not f.climbable_m[1] < f.climb_limit_m <= f.unclimbable_m[0]:
            raise ValueError(f"steps: climbable_m {f.climbable_m} must lie below climb_limit_m {f.climb_limit_m} m "
                             f"and unclimbable_m {f.unclimbable_m} at or above it (the mask's ledge rule)")
        if f.unclimbable_m[1] >= p.thresholds.height_m + 0.2:
            raise ValueError(f"steps.unclimbable_m {f.unclimbable_m}: a rise of {p.thresholds.height_m + 0.2:.2f} m "
                             "or more is a wall, not a step (walls are bumps, in `narrow` and `dead_end`)")
    elif kind == "narrow":
        f = p.narrow
        _check_range("narrow.gap_vehicle_widths", f.gap_vehicle_widths)
        if f.gap_vehicle_widths[0] <= 1.0:
            raise ValueError(f"narrow.gap_vehicle_widths {f.gap_vehicle_widths}: a passage must be wider than the "
                             f"vehicle ({vw:.3f} m), so above 1.0")
        if f.gap_vehicle_widths[1] * vw - f.gap_vehicle_widths[0] * vw < 2 * p.resolution_m:
            raise ValueError(f"narrow.gap_vehicle_widths {f.gap_vehicle_widths} is narrower than two cells of "
                             f"{p.resolution_m} m: the grid cannot draw it")
    elif kind == "dead_end":
        f = p.dead_end
        _check_range("dead_end.detour_m", f.detour_m)
        if f.detour_m[1] - f.detour_m[0] <= 2 * f.detour_margin_m:
            raise ValueError(f"dead_end.detour_m {f.detour_m} is narrower than twice detour_margin_m {f.detour_margin_m}")
        bad = set(f.barrier_kinds) - {"wall", "ditch", "bank"}
        if bad or not f.barrier_kinds:
            raise ValueError(f"dead_end.barrier_kinds must be some of wall, ditch, bank, got {f.barrier_kinds}")
        _check_range("dead_end.barrier_at", f.barrier_at)
        if f.barrier_at[1] >= 1.0:
            raise ValueError(f"dead_end.barrier_at {f.barrier_at} must lie inside (0, 1): a share of the course")
        if f.bank_side_deg[0] <= p.thresholds.slope_deg:
            raise ValueError(f"dead_end.bank_side_deg {f.bank_side_deg} must be steeper than slope_deg "
                             f"{p.thresholds.slope_deg}: the bank is a barrier")


def _generate_family(kind: str, seed: int, rng: np.random.Generator, p: CourseParams) -> Terrain:
    _check_family(kind, p)
    start = np.array([0.0, 0.0])
    goal = np.array([p.course_length_m, 0.0])
    g, layers, specs, extra = _FAMILY_MAKERS[kind](rng, p, start, goal)
    hazard = layers.mask(g.res, p)
    if not (_ends_clear(hazard, g, p, start, goal) and _family_way_check(kind, g, p, start, goal)(hazard)):
        raise RuntimeError(f"{kind} seed={seed}: the generated terrain lost its way from start to goal "
                           "(a generator bug; please report the seed)")
    t = Terrain(layers.height().astype(np.float32), hazard, p.resolution_m, g.x_west, g.y_north,
                start=(0.0, 0.0, 0.0), goal=(p.course_length_m, 0.0), source=f"{kind} seed={seed}",
                info={"kind": kind, "seed": seed, "params": asdict(p), "hazards": specs, **extra})
    LOG.debug("generated %s: %d hazard specs, %.1f%% hazard cells, %dx%d cells", t.source, len(specs),
              100 * hazard.mean(), t.rows, t.cols)
    return t


def way_exists_with_clearance(hazard: np.ndarray, g: _Grid, half_width_m: float, start, goal) -> bool:
    """True if the vehicle's centre can go from start to goal keeping half_width_m from every hazard cell's
    edge (Euclidean distance transform; no extra clearance): the check of passages narrower than
    way_around_exists allows."""
    clear = ndimage.distance_transform_edt(~hazard) * g.res - g.res / 2
    labels, _ = ndimage.label(clear >= half_width_m, structure=np.ones((3, 3), dtype=bool))
    a, b = labels[g.cell(*start)], labels[g.cell(*goal)]
    return bool(a != 0 and a == b)


def _family_way_check(kind: str, g: _Grid, p: CourseParams, start, goal) -> WayCheck:
    if kind == "narrow":
        return lambda m: way_exists_with_clearance(m, g, p.vehicle_width_m / 2, start, goal)
    return lambda m: way_around_exists(m, g, p, start, goal)


def _ends_clear(hazard: np.ndarray, g: _Grid, p: CourseParams, start, goal) -> bool:
    """No hazard cell within clear_radius_m of the start or the goal."""
    for c in (start, goal):
        rs, cs, gx, gy = g.window(float(c[0]), float(c[1]), p.clear_radius_m)
        near = np.hypot(gx - c[0], gy - c[1]) <= p.clear_radius_m
        if hazard[rs, cs][near].any():
            return False
    return True


def _local(g: _Grid, cx: float, cy: float, theta: float, half_u: float, half_v: float):
    """Window round a rectangle centred at (cx, cy) with its u axis at angle theta: slices and u, v (m)."""
    rs, cs, gx, gy = g.window(cx, cy, float(np.hypot(half_u, half_v)) + 2 * g.res)
    dx, dy = gx - cx, gy - cy
    return rs, cs, dx * np.cos(theta) + dy * np.sin(theta), -dx * np.sin(theta) + dy * np.cos(theta)


def stamp_wall(g: _Grid, bump: np.ndarray, spec: dict) -> None:
    """A wall (positive obstacle with vertical sides): the cells whose centres lie in the rectangle, less
    its gaps. A gap of width w is at least w wide between the feet of its faces: the simulated surface runs
    between cell centres (a heightfield), so a face slopes from the last wall cell's centre to the first free
    cell's centre, and the free cells span a cell more than the way between the faces."""
    cx, cy, th, hl, t, h = (spec[k] for k in ("x", "y", "theta", "half_length", "thickness", "height"))
    rs, cs, u, v = _local(g, cx, cy, th, hl, t / 2)
    inside = (np.abs(u) <= hl) & (np.abs(v) <= t / 2)
    half_cell = g.res * (abs(np.cos(th)) + abs(np.sin(th))) / 2
    for gu, w in spec.get("gaps", []):
        inside &= ~(np.abs(u - gu) < w / 2 + half_cell + g.res / 2)
    bump[rs, cs] = np.maximum(bump[rs, cs], h * inside)


def stamp_ditch(g: _Grid, depth: np.ndarray, spec: dict) -> None:
    """A box ditch (trench) with near-vertical walls: full depth one cell inside its outline, the mask
    (depth >= depth_m) never outside it."""
    cx, cy, th, hl, hw, d = (spec[k] for k in ("x", "y", "theta", "half_length", "half_width", "depth"))
    rs, cs, u, v = _local(g, cx, cy, th, hl, hw)
    prof = np.clip(np.minimum(hl - np.abs(u), hw - np.abs(v)) / g.res, 0, 1)   # masked part inside the outline
    depth[rs, cs] = np.maximum(depth[rs, cs], d * prof)


def stamp_bank(g: _Grid, base: np.ndarray, spec: dict) -> None:
    """A steep bank (embankment): a ridge of trapezoid section, sides and ends at `side` rad."""
    cx, cy, th, hl, top, h, side = (spec[k] for k in ("x", "y", "theta", "half_length", "top", "height", "side"))
    run = h / np.tan(side)
    rs, cs, u, v = _local(g, cx, cy, th, hl + run, top / 2 + run)
    z = np.minimum(np.minimum(top / 2 + run - np.abs(v), hl + run - np.abs(u)) * np.tan(side), h)
    base[rs, cs] += np.clip(z, 0, None)


def stamp_step(g: _Grid, step: np.ndarray, spec: dict) -> None:
    """A curb or platform (raised) or basin (sunken) with vertical edges, into the step layer."""
    cx, cy, th, hl, hw, rise = (spec[k] for k in ("x", "y", "theta", "half_length", "half_width", "rise"))
    rs, cs, u, v = _local(g, cx, cy, th, hl, hw)
    inside = (np.abs(u) <= hl) & (np.abs(v) <= hw)
    step[rs, cs] += np.where(inside, -rise if spec["shape"] == "basin" else rise, 0.0)


def _stamp(g: _Grid, spec: dict, L: _Layers) -> None:
    kind = spec["type"]
    if "parts" in spec:
        for part in spec["parts"]:
            _stamp(g, part, L)
    elif kind in ("pit", "hole"):
        stamp_pit(g, L.depth, spec)
    elif kind == "bump":
        stamp_bump(g, L.bump, spec)
    elif kind == "wall":
        stamp_wall(g, L.bump, spec)
    elif kind in ("trench", "ditch"):
        stamp_ditch(g, L.depth, spec)
    elif kind == "bank":
        stamp_bank(g, L.base, spec)
    elif kind == "step":
        stamp_step(g, L.step, spec)
    else:
        raise ValueError(f"unknown feature type {kind!r}")


def _try_feature(g: _Grid, p: CourseParams, spec: dict, specs: list[dict], L: _Layers, start, goal,
                 way: WayCheck, apart_m: float = 0.0) -> bool:
    """Add a feature unless it puts a hazard near the start or goal, comes within apart_m of a hazard
    already there, or closes the way; True if added."""
    trial = L.copy()
    _stamp(g, spec, trial)
    if _changes_base(spec):
        m = trial.mask(g.res, p)
    else:
        if L.steep_cache is None:
            L.steep_cache = L.steep(g.res, p)
        m = trial.mask_same_base(g.res, p, L.steep_cache)
    if L.mask_cache is None:
        L.mask_cache = L.mask(g.res, p)
    if (_ends_clear(m, g, p, start, goal) and (apart_m <= 0 or _apart(m & ~L.mask_cache, L.mask_cache, apart_m / g.res))
            and way(m)):
        L.base[...], L.depth[...], L.bump[...], L.step[...] = trial.base, trial.depth, trial.bump, trial.step
        if _changes_base(spec):
            L.steep_cache = None
        L.mask_cache = m
        specs.append(spec)
        return True
    LOG.debug("dropped %s at (%.1f, %.1f): near the start/goal or another hazard, or it would close the way",
              spec["type"], spec["x"], spec["y"])
    return False


def _apart(new: np.ndarray, old: np.ndarray, cells: float) -> bool:
    """True if no cell of `old` lies within `cells` (Euclidean, cell units) of a cell of `new`."""
    rs, cs = np.nonzero(new)
    if len(rs) == 0:
        return True
    k = int(np.ceil(cells)) + 1
    r0, r1 = max(0, rs.min() - k), min(new.shape[0], rs.max() + k + 1)
    c0, c1 = max(0, cs.min() - k), min(new.shape[1], cs.max() + k + 1)
    near = ndimage.distance_transform_edt(~new[r0:r1, c0:c1]) <= cells
    return not (near & old[r0:r1, c0:c1]).any()


def _inside(g: _Grid, x: float, y: float, margin_m: float) -> bool:
    """True if (x, y) lies on the grid, margin_m from its edges at least."""
    return (g.x_west + margin_m <= x <= g.x_west + g.cols * g.res - margin_m
            and g.y_north - g.rows * g.res + margin_m <= y <= g.y_north - margin_m)


def _changes_base(spec: dict) -> bool:
    return spec["type"] == "bank" or any(_changes_base(q) for q in spec.get("parts", []))


def _line_slots(rng: np.random.Generator, p: CourseParams, n: int) -> list[float]:
    """x of n features on the line, one per equal share of the course between the clear zones."""
    edges = np.linspace(p.clear_radius_m + 1.0, p.course_length_m - p.clear_radius_m - 1.0, n + 1)
    return [float(rng.uniform(edges[i] + 0.25 * (edges[i + 1] - edges[i]), edges[i + 1] - 0.25 * (edges[i + 1] - edges[i])))
            for i in range(n)]


def _random_point(rng: np.random.Generator, g: _Grid, p: CourseParams, start, goal) -> tuple[float, float] | None:
    x, y = float(rng.uniform(g.x[0], g.x[-1])), float(rng.uniform(g.y[-1], g.y[0]))
    if min(np.hypot(x - start[0], y - start[1]), np.hypot(x - goal[0], y - goal[1])) < p.clear_radius_m + 2.0:
        return None
    return x, y


def _place_family(g: _Grid, rng: np.random.Generator, p: CourseParams, L: _Layers, start, goal, way: WayCheck,
                  on_line: list[Callable[[float, float], dict | None]], extra: int,
                  maker: Callable[[float, float], dict | None],
                  tries: int = 6, apart_m: float = 0.0) -> list[dict]:
    """Features on the line (makers called with a slot's x, y; a maker is tried again with fresh draws when
    its feature is dropped or it declines, returning None) then `extra` at random points; each apart_m from
    the hazards before it."""
    specs: list[dict] = []
    for make, x in zip(on_line, _line_slots(rng, p, len(on_line))):
        for _ in range(tries):
            spec = make(x, float(rng.uniform(-0.3, 0.3)))
            if spec is None:   # the maker declined (e.g. the feature would run off the terrain)
                continue
            spec["on_line"] = True
            if _try_feature(g, p, spec, specs, L, start, goal, way, apart_m):
                break
        else:
            LOG.debug("nothing fitted on the line at x=%.1f", x)
    for _ in range(extra):
        pt = _random_point(rng, g, p, start, goal)
        if pt is None:
            continue
        spec = maker(*pt)
        if spec is None:
            continue
        spec["on_line"] = False
        _try_feature(g, p, spec, specs, L, start, goal, way, apart_m)
    return specs


def _fine_ground(g: _Grid, rng: np.random.Generator, p: CourseParams, std_m: float) -> np.ndarray:
    """Fine rough ground (std_m, ~0.3 m correlation, clipped to +-ROUGHNESS_CLIP_SHARE * depth_m like
    `rugged`) over a slow +-2 std_m undulation (~3 m correlation, drawn on a 1 m grid and interpolated)."""
    if std_m <= 0:
        return np.zeros(g.shape)
    clip_m = ROUGHNESS_CLIP_SHARE * p.thresholds.depth_m
    fine = ndimage.gaussian_filter(rng.standard_normal(g.shape), 0.3 / g.res, mode="wrap")
    fine = np.clip(fine * (std_m / max(fine.std(), 1e-12)), -clip_m, clip_m)
    k = max(1, int(round(1.0 / g.res)))
    coarse = ndimage.gaussian_filter(rng.standard_normal((g.rows // k + 2, g.cols // k + 2)), 3.0 / (k * g.res),
                                     mode="wrap")
    slow = ndimage.zoom(coarse, k, order=1)[: g.rows, : g.cols]
    slow *= 2 * std_m / max(np.abs(slow).max(), 1e-12)
    return fine + slow


def _extra_count(density_per_100m2: float, g: _Grid) -> int:
    return int(round(density_per_100m2 * g.area / 100.0))


# side_slope ----------------------------------------------------------------------------------------
def _make_side_slope(rng: np.random.Generator, p: CourseParams, start, goal):
    f = p.side_slope
    g = _Grid.for_course(p, max(p.width_m, f.width_m))
    L = _Layers.zeros(g.shape)
    cross = float(rng.uniform(*f.cross_slope_deg)) * float(rng.choice([-1.0, 1.0]))   # + = uphill to the left
    along = float(rng.uniform(-f.along_slope_deg, f.along_slope_deg))
    plane = np.tan(np.radians(along)) * g.x[None, :] + np.tan(np.radians(cross)) * g.y[:, None]
    k = max(1, int(round(1.0 / g.res)))   # drawn on a 1 m grid and interpolated (smooth: ~5 m correlation)
    slow = ndimage.gaussian_filter(rng.standard_normal((g.rows // k + 2, g.cols // k + 2)), 5.0 / (k * g.res),
                                   mode="wrap")
    slow = ndimage.zoom(slow, k, order=1)[: g.rows, : g.cols]
    slow *= f.undulation_m / max(np.abs(slow).max(), 1e-12)
    L.base += plane + slow

    def hazard(x: float, y: float) -> dict:
        if rng.random() < f.pit_share:
            return _pit(g, rng, p, x, y, "bowl" if rng.random() < 0.5 else None)
        return dict(type="bump", x=x, y=y, sigma=float(rng.uniform(0.3, 0.6)),
                    height=float(rng.uniform(1.3, 2.0) * p.thresholds.height_m))

    way = _family_way_check("side_slope", g, p, start, goal)
    specs = _place_family(g, rng, p, L, start, goal, way, [hazard] * f.on_line_hazards,
                          _extra_count(f.hazard_density, g), hazard)
    # traversable bumps, broad and low: on the hillside they must not make it steeper than slope_deg
    for _ in range(int(f.small_bumps_per_100m2 * g.area / 100)):
        stamp_bump(g, L.bump, dict(x=float(rng.uniform(g.x[0], g.x[-1])), y=float(rng.uniform(g.y[-1], g.y[0])),
                                   sigma=float(rng.uniform(0.6, 1.0)), height=float(rng.uniform(*f.small_bump_m))))
    return g, L, specs, {"cross_slope_deg": cross, "along_slope_deg": along}


# trench --------------------------------------------------------------------------------------------
def _ditch(g: _Grid, rng: np.random.Generator, f: TrenchParams, x: float, y: float, theta: float) -> dict | None:
    """A ditch spec, or None when it would run off the terrain (its ends 1 m inside the edges at least)."""
    spec = dict(type="trench", x=x, y=y, theta=theta, half_length=float(rng.uniform(*f.length_m)) / 2,
                half_width=float(rng.uniform(*f.ditch_width_m)) / 2, depth=float(rng.uniform(*f.depth_m)),
                open_ends=[True, True])
    for sgn in (-1.0, 1.0):
        if not _inside(g, x + sgn * spec["half_length"] * np.cos(theta), y + sgn * spec["half_length"] * np.sin(theta),
                       1.0 + spec["half_width"]):
            return None
    return spec


def _make_trench(rng: np.random.Generator, p: CourseParams, start, goal):
    f = p.trench
    g = _Grid.for_course(p, max(p.width_m, f.width_m))
    L = _Layers.zeros(g.shape)
    L.base += _fine_ground(g, rng, p, f.roughness_m)
    y_edge = g.y_north + 1.0

    def on_line(x: float, y: float) -> dict | None:
        spec = _ditch(g, rng, f, x, y, np.radians(rng.uniform(*f.angle_deg)))
        if spec is not None and rng.random() < f.closed_end_share:
            end = int(rng.integers(2))                   # 0: the end at -u, 1: the end at +u
            sgn = 1.0 if end else -1.0
            ex = spec["x"] + sgn * spec["half_length"] * np.cos(spec["theta"])
            ey = spec["y"] + sgn * spec["half_length"] * np.sin(spec["theta"])
            side = 1.0 if ey >= spec["y"] else -1.0      # the wall runs from the end to the nearer edge beyond it
            far = side * y_edge
            closed_end = [float(ex), float(ey)]
            ey -= side * min(2 * g.res, spec["half_width"])   # ... starting inside the ditch: no seam between them
            wall = dict(type="wall", x=float(ex), y=float((ey + far) / 2), theta=np.pi / 2,
                        half_length=float(abs(far - ey) / 2), thickness=f.wall_thickness_m, height=f.wall_height_m)
            ditch = dict(spec)
            spec = dict(type="trench", x=spec["x"], y=spec["y"], theta=spec["theta"],
                        half_length=spec["half_length"], half_width=spec["half_width"], depth=spec["depth"],
                        open_ends=[end == 1, end == 0], closed_end=closed_end, parts=[ditch, wall])
        return spec

    def extra(x: float, y: float) -> dict | None:
        return _ditch(g, rng, f, x, y, float(rng.uniform(0, np.pi)))

    way = _family_way_check("trench", g, p, start, goal)
    specs = _place_family(g, rng, p, L, start, goal, way, [on_line] * f.on_line, _extra_count(f.extra_per_100m2, g),
                          extra, apart_m=f.apart_m)
    return g, L, specs, {}


# holes ---------------------------------------------------------------------------------------------
def _hole(rng: np.random.Generator, f: HolesParams, x: float, y: float, diameter: float | None = None) -> dict:
    d = float(rng.uniform(*f.diameter_m)) if diameter is None else diameter
    return dict(type="hole", shape="bowl", x=x, y=y, theta=0.0, a=d / 2, b=d / 2, diameter=d,
                depth=float(rng.uniform(*f.depth_m)))


def _hole_group(g: _Grid, rng: np.random.Generator, f: HolesParams, x: float, y: float) -> dict:
    n = int(rng.integers(f.group_size[0], f.group_size[1] + 1))
    holes = [_hole(rng, f, x, y)]
    for _ in range(40 * n):
        if len(holes) == n:
            break
        base = holes[int(rng.integers(len(holes)))]
        d = float(rng.uniform(*f.diameter_m))
        r = base["diameter"] / 2 + d / 2 + float(rng.uniform(*f.group_gap_m))
        ang = float(rng.uniform(0, 2 * np.pi))
        cx, cy = base["x"] + r * np.cos(ang), base["y"] + r * np.sin(ang)
        if _inside(g, cx, cy, 1.0) and all(np.hypot(cx - h["x"], cy - h["y"]) >= h["diameter"] / 2 + d / 2
                                            + f.group_gap_m[0] - 1e-9 for h in holes):
            holes.append(_hole(rng, f, float(cx), float(cy), d))
    return dict(type="hole_group", x=x, y=y, count=len(holes), parts=holes)


def _make_holes(rng: np.random.Generator, p: CourseParams, start, goal):
    f = p.holes
    g = _Grid.for_course(p, max(p.width_m, f.width_m))
    L = _Layers.zeros(g.shape)
    L.base += _fine_ground(g, rng, p, f.roughness_m)

    def either(x: float, y: float) -> dict | None:
        if not _inside(g, x, y, 1.0):
            return None
        return _hole_group(g, rng, f, x, y) if rng.random() < f.group_share else _hole(rng, f, x, y)

    makers = ([lambda x, y: _hole(rng, f, x, y), lambda x, y: _hole_group(g, rng, f, x, y)]
              + [either] * max(0, f.on_line - 2))[:f.on_line]
    way = _family_way_check("holes", g, p, start, goal)
    specs = _place_family(g, rng, p, L, start, goal, way, makers, _extra_count(f.extra_per_100m2, g), either,
                          apart_m=f.apart_m)
    return g, L, specs, {}


# steps ---------------------------------------------------------------------------------------------
def _make_steps(rng: np.random.Generator, p: CourseParams, start, goal):
    f = p.steps
    g = _Grid.for_course(p, max(p.width_m, f.width_m))
    L = _Layers.zeros(g.shape)
    tilt = np.radians(rng.uniform(0, f.incline_deg))
    az = rng.uniform(-np.pi, np.pi)
    L.base += np.tan(tilt) * (np.cos(az) * g.x[None, :] + np.sin(az) * g.y[:, None])
    occupied = np.zeros(g.shape, dtype=bool)   # cells within spacing_m of a step already placed
    grow = int(np.ceil(f.spacing_m / g.res))
    shapes = ("curb", "platform", "basin")
    weights = np.asarray(f.shape_weights, dtype=float) / np.sum(f.shape_weights)

    def step(x: float, y: float, climbable: bool | None = None, on_line: bool = False) -> dict:
        shape = str(rng.choice(shapes, p=weights))
        if climbable is None:
            climbable = rng.random() >= f.unclimbable_share
        rise = float(rng.uniform(*(f.climbable_m if climbable else f.unclimbable_m)))
        if shape == "curb":   # across the route when on the line: the long axis 45-135 deg to it
            theta = float(np.radians(rng.uniform(45, 135))) if on_line else float(rng.uniform(0, np.pi))
            hl, hw = float(rng.uniform(*f.curb_length_m)) / 2, float(rng.uniform(*f.curb_width_m)) / 2
        else:
            theta = float(rng.uniform(0, np.pi))
            hl, hw = (float(rng.uniform(*f.block_side_m)) / 2 for _ in range(2))
        return dict(type="step", shape=shape, x=x, y=y, theta=theta, half_length=hl, half_width=hw, rise=rise,
                    climbable=bool(climbable))

    def add(spec: dict) -> bool:
        mine = np.zeros(g.shape)
        stamp_step(g, mine, spec)
        cells = mine != 0
        if (cells & occupied).any():
            return False
        if _try_feature(g, p, spec, specs, L, start, goal, way):
            rs, cs = np.nonzero(cells)
            r0, r1, c0, c1 = max(0, rs.min() - grow), rs.max() + grow + 1, max(0, cs.min() - grow), cs.max() + grow + 1
            occupied[r0:r1, c0:c1] |= ndimage.binary_dilation(cells[r0:r1, c0:c1], iterations=grow)
            return True
        return False

    specs: list[dict] = []
    way = _family_way_check("steps", g, p, start, goal)
    for i, x in enumerate(_line_slots(rng, p, f.on_line)):
        climbable = True if i == 0 else False if i == 1 else None
        for _ in range(8):
            spec = step(x, float(rng.uniform(-0.3, 0.3)), climbable, on_line=True)
            spec["on_line"] = True
            if add(spec):
                break
    for _ in range(_extra_count(f.extra_per_100m2, g)):
        pt = _random_point(rng, g, p, start, goal)
        if pt is not None:
            spec = step(*pt)
            spec["on_line"] = False
            add(spec)
    return g, L, specs, {}


# narrow --------------------------------------------------------------------------------------------
def _make_narrow(rng: np.random.Generator, p: CourseParams, start, goal):
    f = p.narrow
    vw = p.vehicle_width_m
    g = _Grid.for_course(p, max(p.width_m, f.width_m))
    L = _Layers.zeros(g.shape)
    L.base += _fine_ground(g, rng, p, f.roughness_m)
    span = p.course_length_m - 2 * p.clear_radius_m - 4.0
    n = max(1, int(round(span / f.barrier_spacing_m)))
    way = _family_way_check("narrow", g, p, start, goal)
    specs: list[dict] = []
    y_edge = g.y_north + 1.0
    for i, x in enumerate(_line_slots(rng, p, n)):
        for _ in range(8):
            phi = float(np.radians(rng.uniform(-f.barrier_angle_deg, f.barrier_angle_deg)))
            theta = np.pi / 2 + phi                          # the wall's long axis, near square to the route
            thick = float(rng.uniform(*f.wall_thickness_m))
            full = i == 0 or rng.random() < f.full_span_share
            half = y_edge / np.cos(phi) + thick              # from edge to edge, along the wall
            cu, hl = 0.0, half
            if not full:                                     # stop end_gap_m short of one edge
                gap_end = float(rng.uniform(*f.end_gap_m)) / np.cos(phi)
                sgn = float(rng.choice([-1.0, 1.0]))
                lo, hi = (-half, half - (thick + gap_end)) if sgn > 0 else (-half + thick + gap_end, half)
                cu, hl = (lo + hi) / 2, (hi - lo) / 2
            half_cell = g.res * (abs(np.cos(theta)) + abs(np.sin(theta))) / 2
            widths = [float(rng.uniform(f.gap_vehicle_widths[0] * vw,
                                        f.gap_vehicle_widths[1] * vw - 2 * half_cell - g.res / 2))
                      for _ in range(int(rng.integers(f.passages[0], f.passages[1] + 1)))]
            # along the wall (u, from the wall's centre at the line): the first passage near the line
            us = [float(rng.uniform(-f.passage_offset_m, f.passage_offset_m))]
            if len(widths) > 1:   # a second passage anywhere along the wall, 3 m from the first at least
                us.append(float(rng.uniform(max(-(y_edge - 3.0), cu - hl + 1.5), min(y_edge - 3.0, cu + hl - 1.5))))
                if abs(us[1] - us[0]) < 3.0:
                    us, widths = us[:1], widths[:1]
            spec = dict(type="wall", x=float(x + cu * np.cos(theta)), y=float(cu * np.sin(theta)), theta=float(theta),
                        half_length=float(hl), thickness=thick, height=float(rng.uniform(*f.wall_height_m)),
                        gaps=[(float(u - cu), w) for u, w in zip(us, widths)], full_span=bool(full),
                        passages=[dict(x=float(x + u * np.cos(theta)), y=float(u * np.sin(theta)), width=w)
                                  for u, w in zip(us, widths)], on_line=True)
            if _try_feature(g, p, spec, specs, L, start, goal, way):
                break
    return g, L, specs, {}


# dead_end ------------------------------------------------------------------------------------------
def _detour_extra(P: np.ndarray, d: np.ndarray, s: float, start: np.ndarray, goal: np.ndarray) -> float:
    """Extra length (m) of start -> P + s d -> goal over the straight start -> goal."""
    e = P + s * d
    return float(np.hypot(*(e - start)) + np.hypot(*(goal - e)) - np.hypot(*(goal - start)))


def _make_dead_end(rng: np.random.Generator, p: CourseParams, start, goal):
    f = p.dead_end
    Lc = p.course_length_m
    kind = str(rng.choice(list(f.barrier_kinds)))
    xb = float(rng.uniform(*f.barrier_at)) * Lc
    phi = float(np.radians(rng.uniform(-f.barrier_angle_deg, f.barrier_angle_deg)))
    theta = np.pi / 2 + phi
    d = np.array([np.cos(theta), np.sin(theta)])             # along the barrier (towards +y when phi = 0)
    P = np.array([xb, 0.0])
    if kind == "wall":
        body = dict(thickness=float(rng.uniform(*f.wall_thickness_m)), height=float(rng.uniform(*f.wall_height_m)))
        half_t = body["thickness"] / 2
    elif kind == "ditch":
        body = dict(half_width=float(rng.uniform(*f.ditch_width_m)) / 2, depth=float(rng.uniform(*f.ditch_depth_m)))
        half_t = body["half_width"]
    else:
        h, side = float(rng.uniform(*f.bank_height_m)), float(np.radians(rng.uniform(*f.bank_side_deg)))
        body = dict(top=float(rng.uniform(*f.bank_top_m)), height=h, side=side)
        half_t = body["top"] / 2 + h / np.tan(side)
    clearance = p.vehicle_width_m / 2 + p.way_clearance_m + 0.5 * p.resolution_m
    target = float(rng.uniform(f.detour_m[0] + f.detour_margin_m, f.detour_m[1] - f.detour_margin_m))
    sgn = float(rng.choice([-1.0, 1.0]))                     # the open end's side of the line (+ = left)
    # the way round passes the open end at `clearance` beyond it: find the end's distance b along the barrier
    lo, hi = 0.0, 10 * Lc + 200.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if _detour_extra(P, sgn * d, mid + clearance + half_t, start, goal) < target else (lo, mid)
    b = hi
    b = max(b, (f.corridor_half_width_m + clearance + half_t + 1.0) / np.cos(phi))   # beyond the search corridor
    end = P + sgn * b * d
    width = max(p.width_m, f.width_m, 2 * (abs(end[1]) + clearance + half_t + f.side_margin_m))
    width = float(np.ceil(width / 2.0) * 2.0)
    g = _Grid.for_course(p, width)
    L = _Layers.zeros(g.shape)
    L.base += _fine_ground(g, rng, p, f.roughness_m)
    far = (g.y_north + 2.0 + half_t) / np.cos(phi)           # the closed end: beyond the terrain's edge
    s0, s1 = sorted((sgn * b, -sgn * far))
    c = P + (s0 + s1) / 2 * d
    hl = (s1 - s0) / 2
    barrier = dict(type=kind, x=float(c[0]), y=float(c[1]),
                   theta=float(theta), half_length=float(hl), **body, barrier=True, on_line=True,
                   open_end=[float(end[0]), float(end[1])], open_side="left" if sgn > 0 else "right",
                   detour_target_m=target, detour_estimate_m=_detour_extra(P, sgn * d, b + clearance + half_t, start, goal))
    _stamp(g, barrier, L)
    L.steep_cache = L.mask_cache = None
    specs = [barrier]
    way = _family_way_check("dead_end", g, p, start, goal)
    if not way(L.mask(g.res, p)):
        raise RuntimeError(f"dead_end: the barrier ({kind}, open end {end.round(1).tolist()}) closed the way; "
                           "a generator bug")
    # cul-de-sacs: on the line before the barrier, then after it
    x_bar_min = xb - (abs(np.tan(phi)) * 4.0 + half_t + 3.0)   # room before the barrier near the line
    x_bar_max = xb + (abs(np.tan(phi)) * 4.0 + half_t + 3.0)
    slots = [(p.clear_radius_m + 1.5, x_bar_min), (x_bar_max, Lc - p.clear_radius_m - 1.5)]
    n = int(rng.integers(f.cul_de_sacs[0], f.cul_de_sacs[1] + 1))
    for x0, x1 in slots[:n]:
        t = f.pocket_wall_m
        room = x1 - x0 - t
        if room < f.pocket_depth_m[0]:
            LOG.debug("dead_end: no room for a cul-de-sac in x %.1f..%.1f", x0, x1)
            continue
        depth_in = float(rng.uniform(f.pocket_depth_m[0], min(f.pocket_depth_m[1], room)))
        w_in = float(rng.uniform(*f.pocket_width_m))
        mouth_x = float(rng.uniform(x0, x1 - t - depth_in))
        centre = np.array([mouth_x + depth_in / 2, float(rng.uniform(-0.3, 0.3))])
        to_start = np.arctan2(start[1] - centre[1], start[0] - centre[0])
        axis = float(to_start + np.radians(rng.uniform(-f.opening_jitter_deg, f.opening_jitter_deg)))
        spec = _cul_de_sac(centre, axis, w_in, depth_in, t, float(rng.uniform(*f.pocket_height_m)))
        _try_feature(g, p, spec, specs, L, start, goal, way, f.pocket_apart_m)
    return g, L, specs, {"barrier": kind, "detour_target_m": target, "width_m": width}


def _cul_de_sac(centre: np.ndarray, axis: float, w_in: float, depth_in: float, t: float, h: float) -> dict:
    """A U of three walls round a pocket centred at `centre`; `axis` (rad) points out of its mouth."""
    a = np.array([np.cos(axis), np.sin(axis)])     # out of the mouth
    n = np.array([-a[1], a[0]])                    # across
    back = centre - a * (depth_in / 2 + t / 2)
    parts = [dict(type="wall", x=float(back[0]), y=float(back[1]), theta=float(axis + np.pi / 2),
                  half_length=w_in / 2 + t, thickness=t, height=h)]
    for side in (-1.0, 1.0):
        arm = centre + n * side * (w_in / 2 + t / 2) - a * (t / 2)
        parts.append(dict(type="wall", x=float(arm[0]), y=float(arm[1]), theta=float(axis),
                          half_length=depth_in / 2 + t / 2, thickness=t, height=h))
    return dict(type="cul_de_sac", x=float(centre[0]), y=float(centre[1]), opening_rad=axis, inner_width=w_in,
                inner_depth=depth_in, wall=t, height=h, on_line=True, parts=parts)


_FAMILY_MAKERS = {"side_slope": _make_side_slope, "trench": _make_trench, "holes": _make_holes,
                  "steps": _make_steps, "narrow": _make_narrow, "dead_end": _make_dead_end}
