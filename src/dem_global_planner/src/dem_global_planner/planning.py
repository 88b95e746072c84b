"""Planning on a cost-map bundle with the C++ A* binding (dem_global_planner.astar)."""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from .bundle import Bundle
from .errors import NoPathError, PlanError


@dataclass
class Point:
    """A user-given point: frame 'wgs84' (a = lat, b = lon, degrees) or 'map' (a = x, b = y, metres)."""

    frame: str
    a: float
    b: float

    def describe(self) -> str:
        return f"lat {self.a:.6f}, lon {self.b:.6f}" if self.frame == "wgs84" else f"map x {self.a:.2f} m, y {self.b:.2f} m"


def parse_point(text: str) -> Point:
    """'LAT,LON' (degrees, WGS84) or 'map:X,Y' (metres in the map frame)."""
    frame, body = ("map", text[4:]) if text.lower().startswith("map:") else ("wgs84", text)
    parts = body.split(",")
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"expected LAT,LON (degrees) or map:X,Y (metres), got {text!r}") from None
    if not (np.isfinite(a) and np.isfinite(b)):
        raise ValueError(f"coordinates must be finite, got {text!r}")
    if frame == "wgs84" and not (-90.0 <= a <= 90.0 and -180.0 <= b <= 180.0):
        raise ValueError(f"LAT,LON {text!r} out of range; for map metres write map:X,Y")
    return Point(frame, a, b)


@dataclass
class PlanResult:
    path_rc: np.ndarray  # int [n, 2] (row, col), start..goal
    path_xy: np.ndarray  # float [n, 2] map metres (cell centres)
    lat: np.ndarray  # degrees
    lon: np.ndarray  # degrees
    elevation_m: np.ndarray  # metres, per path cell
    length_m: float  # sum of step lengths
    total_cost: float  # sum of step costs (metres-equivalent) from the A*
    expansions: int
    time_s: float  # wall time of the A* call
    cost_weight: float  # k of the step cost
    # With straighten=True: path_rc/path_xy/lat/lon/elevation_m are the straightened path's vertices (cells of
    # the A* path joined by straight segments), length_m and total_cost its own; the A*'s 8-connected path and
    # figures are kept below. Without: the grid_* fields repeat the A*'s and straighten_time_s is 0.
    straightened: bool = False
    grid_path_rc: Optional[np.ndarray] = None  # int [m, 2] (row, col): the 8-connected A* path
    grid_length_m: float = 0.0  # its length, metres
    grid_cost: float = 0.0  # its cost (the 8-connected optimum), metres-equivalent
    straighten_time_s: float = 0.0  # wall time of the post-pass, seconds


def to_map(bundle: Bundle, point: Point) -> Tuple[float, float]:
    if point.frame == "map":
        return point.a, point.b
    x, y = bundle.wgs84_to_map(point.a, point.b)
    return float(x), float(y)


# k of the step cost, dimensionless: AStarParams::cost_weight (astar.h) and the node's ~cost_weight
# (test/test_dem_parameters.py keeps the three equal).
DEFAULT_COST_WEIGHT = 1.0

# Straighten the A* path by the any-angle post-pass (path_straightening.h) unless told otherwise. The library
# and plan_path default to the A*'s own 8-connected path (what least-cost-path oracles and the per-cell CSV
# describe); the ROS node's ~path_straightening defaults to on (README_node.md).
DEFAULT_STRAIGHTEN = False

# Added to the [0,1] cost of cells interpolated over DEM voids (band `filled`): one whole cost range, so a
# path crosses invented terrain only where the way around costs more than the worst measured cell would.
DEFAULT_FILLED_COST_PENALTY = 1.0


def effective_cost(bundle: Bundle, filled_cost_penalty: float = DEFAULT_FILLED_COST_PENALTY,
                   filled_traversable: bool = True) -> np.ndarray:
    """The cost the A* searches: the bundle's cost, plus the penalty on filled cells (NaN when they are
    not traversable). float32, C-contiguous."""
    if not (np.isfinite(filled_cost_penalty) and filled_cost_penalty >= 0.0):
        raise PlanError(f"filled cost penalty must be a finite number >= 0 (cost units), got {filled_cost_penalty}")
    cost = np.array(bundle.cost, dtype=np.float32, order="C")
    cost[bundle.filled] = cost[bundle.filled] + np.float32(filled_cost_penalty) if filled_traversable else np.nan
    return cost


def _cell_of(bundle: Bundle, cost: np.ndarray, name: str, point: Point, snap: bool) -> Tuple[int, int]:
    x, y = to_map(bundle, point)
    row, col = (int(v) for v in bundle.map_to_pixel(x, y))
    b = bundle.bounds
    if not bundle.in_bounds(row, col):
        raise PlanError(f"{name} ({point.describe()}; map x {x:.1f} m, y {y:.1f} m) is outside the map "
                        f"x [{b['xmin']:g}, {b['xmax']:g}] m, y [{b['ymin']:g}, {b['ymax']:g}] m")
    if not snap and not np.isfinite(cost[row, col]):
        why = "filled over a DEM void" if bundle.filled[row, col] else \
            f"outside the {bundle.meta['radius_m']:g} m circle or too steep"
        raise PlanError(f"{name} ({point.describe()}; map x {x:.1f} m, y {y:.1f} m) is on a cell that is "
                        f"not traversable ({why}); use --snap to move it to the nearest traversable cell")
    return row, col


def _astar():
    try:
        from . import astar
    except ImportError as exc:
        raise PlanError(f"the A* binding dem_global_planner.astar is not available ({exc}); build the "
                        "workspace (catkin_make) and source devel/setup.bash") from None
    return astar


def path_length_m(path_rc: np.ndarray, resolution_m: float) -> float:
    if len(path_rc) < 2:
        return 0.0
    d = np.diff(path_rc.astype(float), axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum() * resolution_m)


def crossed_cells(vertices_rc: np.ndarray) -> np.ndarray:
    """The cells (row, col) the straight segments between consecutive vertices cross, in order, each once
    per segment (the shared vertex cells once): int [n, 2]."""
    astar = _astar()
    if len(vertices_rc) < 2:
        return np.asarray(vertices_rc, dtype=np.int64).reshape(-1, 2)
    parts = [np.asarray(astar.segment_cells(tuple(a), tuple(b)))[(1 if i else 0):]
             for i, (a, b) in enumerate(zip(vertices_rc[:-1], vertices_rc[1:]))]
    return np.concatenate(parts).astype(np.int64)


def plan_on_bundle(bundle: Bundle, start: Point, goal: Point, cost_weight: float = DEFAULT_COST_WEIGHT,
                   snap: bool = False, filled_cost_penalty: float = DEFAULT_FILLED_COST_PENALTY,
                   filled_traversable: bool = True, straighten: bool = DEFAULT_STRAIGHTEN) -> PlanResult:
    """Plan with the C++ A*; raises PlanError on bad start/goal, NoPathError when none exists.

    Cells filled over DEM voids cost filled_cost_penalty (cost units) more, or are not traversable when
    filled_traversable is False. straighten: replace runs of the 8-connected path by straight segments
    (path_straightening.h: each costed exactly over the cells it crosses, never through or touching an
    untraversable cell, never costlier than the run it replaces); the result then holds the vertices.
    """
    if not (np.isfinite(cost_weight) and cost_weight >= 0.0):
        raise PlanError(f"cost weight k must be >= 0, got {cost_weight}")
    cost = effective_cost(bundle, filled_cost_penalty, filled_traversable)
    s = _cell_of(bundle, cost, "start", start, snap)
    g = _cell_of(bundle, cost, "goal", goal, snap)
    astar = _astar()
    t0 = time.perf_counter()
    try:
        res = astar.plan_detailed(cost, s, g, resolution_m=bundle.resolution_m, cost_weight=cost_weight,
                                  snap=snap)
    except ValueError as exc:
        raise PlanError(str(exc)) from None
    elapsed = time.perf_counter() - t0
    if not res.found:
        raise NoPathError(f"no traversable path from cell {tuple(res.start)} to {tuple(res.goal)}: {res.reason}")
    grid_path = np.asarray(res.path, dtype=int).reshape(-1, 2)
    grid_length = path_length_m(grid_path, bundle.resolution_m)
    path, total, length, straighten_s = grid_path, float(res.total_cost), grid_length, 0.0
    if straighten:
        t0 = time.perf_counter()
        try:
            st = astar.straighten(cost, grid_path, resolution_m=bundle.resolution_m, cost_weight=cost_weight)
        except ValueError as exc:
            raise PlanError(str(exc)) from None
        straighten_s = time.perf_counter() - t0
        path, total, length = np.asarray(st.path, dtype=int).reshape(-1, 2), float(st.total_cost), st.length_m
    x, y = bundle.pixel_to_map(path[:, 0], path[:, 1])
    lat, lon = bundle.map_to_wgs84(x, y)
    return PlanResult(path, np.column_stack([x, y]), np.asarray(lat), np.asarray(lon),
                      bundle.elevation_m[path[:, 0], path[:, 1]].astype(float),
                      length, total, int(res.expansions), elapsed, cost_weight,
                      straightened=straighten, grid_path_rc=grid_path, grid_length_m=grid_length,
                      grid_cost=float(res.total_cost), straighten_time_s=straighten_s)
