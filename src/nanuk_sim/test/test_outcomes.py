"""The one definition of outcomes (nanuk_sim.outcomes): the exact footprint against two independent
oracles (polygon clipping, GDAL's all-touched rasteriser), the stuck rule, events."""
from __future__ import annotations

import math

import numpy as np
import pytest
from affine import Affine
from rasterio import features

from nanuk_sim.outcomes import (HAZARD_ENTERED, StuckRule, densify_poses, footprint_cells, outcome_from_events,
                                stuck_check)
from nanuk_sim.terrain import Terrain

RES = 0.1


def grid(rows: int = 60, cols: int = 60) -> Terrain:
    """x from 0 to 6 m, y from 0 to 6 m at 0.1 m."""
    return Terrain(height=np.zeros((rows, cols), np.float32), hazard=np.zeros((rows, cols), bool),
                   resolution=RES, x_west=0.0, y_north=rows * RES)


def rectangle(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    """Corners [4, 2], counter-clockwise."""
    c, s = math.cos(yaw), math.sin(yaw)
    body = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length / 2, width / 2]
    return np.stack([x + c * body[:, 0] - s * body[:, 1], y + s * body[:, 0] + c * body[:, 1]], axis=1)


def clip_area(poly: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> float:
    """Area of a convex polygon clipped to the box [x0, x1] x [y0, y1] (Sutherland-Hodgman, shoelace)."""
    pts = [tuple(p) for p in poly]
    for axis, bound, keep_above in ((0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)):
        inside = (lambda p: p[axis] >= bound) if keep_above else (lambda p: p[axis] <= bound)
        out = []
        for i, cur in enumerate(pts):
            prev = pts[i - 1]
            if inside(cur) != inside(prev):
                t = (bound - prev[axis]) / (cur[axis] - prev[axis])
                out.append(tuple(prev[k] + t * (cur[k] - prev[k]) for k in range(2)))
            if inside(cur):
                out.append(cur)
        pts = out
        if not pts:
            return 0.0
    a = np.asarray(pts)
    return 0.5 * abs(float(np.dot(a[:, 0], np.roll(a[:, 1], -1)) - np.dot(a[:, 1], np.roll(a[:, 0], -1))))


def overlap_cells(t: Terrain, poly: np.ndarray) -> tuple[set, set]:
    """Cells the polygon overlaps with area > 1e-9 m², and cells with a sliver in (0, 1e-9] (undecidable
    in floating point: left out of comparisons)."""
    clear, sliver = set(), set()
    for r in range(t.rows):
        for c in range(t.cols):
            x0 = t.x_west + c * t.resolution
            y1 = t.y_north - r * t.resolution
            a = clip_area(poly, x0, x0 + t.resolution, y1 - t.resolution, y1)
            if a > 1e-9:
                clear.add((r, c))
            elif a > 0:
                sliver.add((r, c))
    return clear, sliver


def cells_of(t: Terrain, x, y, yaw, length, width) -> set:
    _, r, c = footprint_cells(t, x, y, yaw, length, width)
    return set(zip(r.tolist(), c.tolist()))


def test_footprint_cells_match_polygon_clipping_for_random_poses():
    t = grid()
    rng = np.random.default_rng(7)
    for _ in range(25):
        x, y = rng.uniform(1.5, 4.5, 2)
        yaw = rng.uniform(-math.pi, math.pi)
        length, width = rng.uniform(0.3, 1.5), rng.uniform(0.2, 1.0)
        clear, sliver = overlap_cells(t, rectangle(x, y, yaw, length, width))
        got = cells_of(t, x, y, yaw, length, width)
        assert clear <= got, f"missed cells {sorted(clear - got)} at pose {(x, y, yaw)}"
        assert got - clear <= sliver, f"extra cells {sorted(got - clear - sliver)} at pose {(x, y, yaw)}"


def test_footprint_cells_against_gdal_all_touched():
    """GDAL's all-touched rasteriser also counts cells the outline only touches along an edge: it may have
    more cells than ours, never fewer, and every extra one has zero overlap area."""
    t = grid()
    transform = Affine(RES, 0, t.x_west, 0, -RES, t.y_north)
    rng = np.random.default_rng(11)
    for _ in range(25):
        x, y, yaw = *rng.uniform(1.5, 4.5, 2), rng.uniform(-math.pi, math.pi)
        poly = rectangle(x, y, yaw, 0.98, 0.669)
        ring = [tuple(p) for p in poly] + [tuple(poly[0])]
        mask = features.rasterize([({"type": "Polygon", "coordinates": [ring]}, 1)], out_shape=t.hazard.shape,
                                  transform=transform, all_touched=True)
        gdal = set(zip(*(a.tolist() for a in np.nonzero(mask))))
        got = cells_of(t, x, y, yaw, 0.98, 0.669)
        assert got <= gdal
        _, sliver = overlap_cells(t, poly)
        for r, c in gdal - got:
            x0, y1 = t.x_west + c * RES, t.y_north - r * RES
            assert (r, c) in sliver or clip_area(poly, x0, x0 + RES, y1 - RES, y1) == 0.0


def test_axis_aligned_footprint_is_the_whole_rectangle_and_no_more():
    t = grid()
    got = cells_of(t, 3.0, 3.0, 0.0, 1.0, 0.67)   # x 2.5..3.5 (10 cells), y 2.665..3.335 (8 rows: 2.6..3.4)
    assert len(got) == 80
    cols = {c for _, c in got}
    rows = {r for r, _ in got}
    assert cols == set(range(25, 35)) and rows == set(range(26, 34))   # row 26 = y 3.3..3.4 (north edge 3.335)
    # An edge exactly on a cell boundary does not take in the next cell (zero overlap).
    assert len(cells_of(t, 3.0, 3.0, 0.0, 1.0, 0.6)) == 60


def test_footprint_cells_per_pose_and_outside_the_grid():
    t = grid()
    i, r, c = footprint_cells(t, [3.0, 0.12], [3.0, 0.12], [0.0, 0.0], 1.0, 0.6)
    assert np.count_nonzero(i == 0) == 60
    # At (0.12, 0.12) only x 0..0.62 and y 0..0.42 is on the grid: 7 x 5 cells; none out of range.
    assert np.count_nonzero(i == 1) == 35 and r.max() < t.rows and c.min() >= 0


def test_densify_bounds_the_motion_of_every_footprint_point():
    x, y, yaw = densify_poses([0.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2], 0.05, 0.6)
    corner = np.hypot(0.5, 0.3)
    step = np.hypot(np.diff(x), np.diff(y)) + np.abs(np.diff(yaw)) * corner
    assert step.max() <= 0.05 + 1e-12
    assert (x[0], x[-1], yaw[-1]) == pytest.approx((0.0, 1.0, math.pi / 2))


def test_stuck_rule():
    rule = StuckRule(time_s=5.0, distance_m=0.2, yaw_rad=0.35, moving_cmd_mps=0.05)
    anchor = (0.0, 0.0, 0.0, 0.0)
    anchor, stuck = stuck_check(anchor, 4.9, 0.1, 0.0, 0.0, 0.5, 0.0, rule)
    assert not stuck and anchor[0] == 0.0
    anchor, stuck = stuck_check(anchor, 5.0, 0.1, 0.0, 0.0, 0.5, 0.0, rule)
    assert stuck
    # Moving more than 0.2 m resets the anchor; so does not being commanded to move.
    assert stuck_check(anchor, 6.0, 0.35, 0.0, 0.0, 0.5, 0.0, rule) == ((6.0, 0.35, 0.0, 0.0), False)
    assert stuck_check(anchor, 6.0, 0.1, 0.0, 0.0, 0.0, 0.0, rule)[1] is False
    # Turning on the spot is progress.
    assert stuck_check(anchor, 6.0, 0.1, 0.0, 0.4, 0.0, 0.8, rule)[1] is False


def test_outcome_from_events():
    ev = [{"t": 12.0, "type": "STUCK", "detail": ""}, {"t": 3.0, "type": HAZARD_ENTERED, "detail": "hazard 4"},
          {"t": 9.0, "type": "HAZARD_ENTERED", "detail": "hazard 2"}, {"t": 14.0, "type": "STUCK", "detail": ""},
          {"t": 2.0, "type": "RESET", "detail": "terrain pits seed 1"}]
    o = outcome_from_events(ev, t0=2.0)
    assert o.stuck_time_s == 10.0 and o.goal_time_s is None and o.tipped_time_s is None
    assert o.hazards_entered == {2, 4}
