"""Validation of a mission's waypoints before driving (ROS-free): on the global planner's cost grid.

The grid is the planner's `global_costmap` (nav_msgs/OccupancyGrid in the ROS map convention, README_node.md of
dem_global_planner): 0-99 cost, 100 lethal (not traversable), -1 unknown (outside the DEM region, or a map's
unknown cells). A waypoint is refused when it is outside the grid, on an unknown cell, or on a lethal cell; a leg
is refused when the planner's A* core (the same C++ core, dem_global_planner.astar) finds no route on that grid.
Nothing is published: the planner's `make_plan` would publish every plan on `global_path`, which the path
follower drives at once.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

LOG = logging.getLogger(__name__)

LETHAL = 100
UNKNOWN = -1


@dataclass
class Grid:
    """An axis-aligned occupancy grid: data[row, col], row 0 at origin_y (south), col 0 at origin_x."""

    data: np.ndarray        # int8 / int16 [rows, cols]: 0-99 cost, 100 lethal, -1 unknown
    resolution_m: float
    origin_x: float
    origin_y: float

    def cell(self, x: float, y: float) -> Tuple[int, int]:
        return (int(math.floor((y - self.origin_y) / self.resolution_m)),
                int(math.floor((x - self.origin_x) / self.resolution_m)))

    def inside(self, rc: Tuple[int, int]) -> bool:
        return 0 <= rc[0] < self.data.shape[0] and 0 <= rc[1] < self.data.shape[1]

    def centre(self, rc: Tuple[int, int]) -> Tuple[float, float]:
        return (self.origin_x + (rc[1] + 0.5) * self.resolution_m,
                self.origin_y + (rc[0] + 0.5) * self.resolution_m)

    def bounds_text(self) -> str:
        r, c = self.data.shape
        return (f"x [{self.origin_x:.1f}, {self.origin_x + c * self.resolution_m:.1f}], "
                f"y [{self.origin_y:.1f}, {self.origin_y + r * self.resolution_m:.1f}] m")

    def cost(self) -> np.ndarray:
        """float32 cost in [0, 1] for the A* core, +inf where not traversable (lethal, unknown)."""
        d = self.data.astype(np.int16)
        c = np.where((d >= 0) & (d < LETHAL), d.astype(np.float32) / 99.0, np.float32(np.inf))
        return np.ascontiguousarray(c, dtype=np.float32)


def cell_problem(grid: Grid, x: float, y: float) -> Optional[str]:
    """Why (x, y) cannot be a waypoint, or None when its cell is traversable."""
    rc = grid.cell(x, y)
    if not grid.inside(rc):
        return f"outside the map ({grid.bounds_text()})"
    v = int(grid.data[rc])
    if v == UNKNOWN:
        return f"on an unknown cell {rc} (outside the DEM region or the map's known area)"
    if v >= LETHAL:
        return f"on an untraversable cell {rc} (lethal: too steep, a void, or an obstacle)"
    return None


@dataclass
class Validation:
    ok: bool
    problems: List[Tuple[int, str]]          # (waypoint index, why)
    leg_routes: List[Optional[np.ndarray]]   # per leg: [n, 2] map polyline of the A* route (None if refused)

    def reason(self) -> str:
        return "\n".join(f"waypoint {i}: {why}" for i, why in self.problems)


def plan_on_grid(grid: Grid, cost: np.ndarray, start_xy, goal_xy, cost_weight: float = 1.0) -> Optional[np.ndarray]:
    """The A* route (map [n, 2] cell centres) between two traversable points, or None when unreachable."""
    from dem_global_planner import astar

    s, g = grid.cell(*start_xy), grid.cell(*goal_xy)
    path, total = astar.plan(cost, s, g, resolution_m=grid.resolution_m, cost_weight=cost_weight)
    if not np.isfinite(total) or len(path) == 0:
        return None
    xy = np.array([grid.centre((int(r), int(c))) for r, c in path], dtype=float)
    xy[0], xy[-1] = start_xy, goal_xy
    return xy


def validate(grid: Grid, start_xy: Tuple[float, float], waypoints_xy: Sequence[Tuple[float, float]],
             cost_weight: float = 1.0) -> Validation:
    """Every waypoint's cell, then every leg's reachability (start -> w0 -> w1 ...); all problems at once.

    A waypoint after a refused one is checked from the last good point before it, so each is judged."""
    problems: List[Tuple[int, str]] = []
    bad = set()
    for i, (x, y) in enumerate(waypoints_xy):
        why = cell_problem(grid, x, y)
        if why:
            problems.append((i, f"({x:.2f}, {y:.2f}) m is {why}"))
            bad.add(i)
    start_problem = cell_problem(grid, *start_xy)
    cost = grid.cost()
    routes: List[Optional[np.ndarray]] = []
    # each leg is checked from the last good point before it (the vehicle, or the last waypoint that passed)
    prev, prev_i, prev_ok = start_xy, -1, start_problem is None
    for i, xy in enumerate(waypoints_xy):
        route = None
        if i not in bad and prev_ok:
            route = plan_on_grid(grid, cost, prev, xy, cost_weight)
            if route is None:
                src = "the vehicle's position" if prev_i < 0 else f"waypoint {prev_i}"
                problems.append((i, f"({xy[0]:.2f}, {xy[1]:.2f}) m is unreachable from {src} on the planner's map"))
                bad.add(i)
        routes.append(route if prev_i == i - 1 else None)   # a route from an earlier waypoint is not leg i's
        if i not in bad:
            prev, prev_i = xy, i
    if start_problem:
        problems.insert(0, (-1, f"the vehicle's position ({start_xy[0]:.2f}, {start_xy[1]:.2f}) m is "
                                f"{start_problem}: no leg can be checked from it"))
    problems.sort(key=lambda p: p[0])
    return Validation(not problems, problems, routes)
