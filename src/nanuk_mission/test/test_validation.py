"""Waypoint validation on a cost grid: outside, unknown, lethal, unreachable (the planner's A* core)."""
from __future__ import annotations

import numpy as np
import pytest

from nanuk_mission.validation import Grid, cell_problem, validate


def grid():
    """20 x 20 m at 0.5 m, origin (-5, -10); a wall at x in [5, 5.5) from y = -10 to 10 closes the east part,
    a lethal block round (2, 5), unknown cells west of x = -4."""
    d = np.zeros((40, 40), dtype=np.int8)
    d[:, 20] = 100               # x in [5, 5.5)
    d[28:32, 12:16] = 100        # x [1, 3), y [4, 6)
    d[:, :2] = -1                # x < -4
    d[5, 5] = 50
    return Grid(d, 0.5, -5.0, -10.0)


def test_cell_problems():
    g = grid()
    assert cell_problem(g, 0.0, 0.0) is None
    assert "outside the map (x [-5.0, 15.0], y [-10.0, 10.0] m)" in cell_problem(g, 20.0, 0.0)
    assert "unknown cell" in cell_problem(g, -4.8, 0.0)
    assert "untraversable cell (29, 14)" in cell_problem(g, 2.0, 4.6)
    assert np.isinf(g.cost()[0, 20]) and np.isinf(g.cost()[0, 0]) and g.cost()[5, 5] == pytest.approx(50 / 99)


def test_every_bad_waypoint_is_named_at_once():
    g = grid()
    v = validate(g, (0.0, 0.0), [(3.0, 0.0), (20.0, 0.0), (2.0, 5.0), (10.0, 0.0), (-2.0, -5.0)])
    assert not v.ok
    why = dict(v.problems)
    assert sorted(why) == [1, 2, 3]
    assert "outside the map" in why[1] and "untraversable" in why[2]
    # 1 and 2 are refused: 3 is checked from the last good point, waypoint 0; 4 from 0 too, and passes
    assert why[3] == "(10.00, 0.00) m is unreachable from waypoint 0 on the planner's map"
    assert "waypoint 1: (20.00, 0.00) m is outside the map" in v.reason()


def test_unreachable_leg_is_named():
    v = validate(grid(), (0.0, 0.0), [(3.0, 0.0), (10.0, 0.0)])
    assert [i for i, _ in v.problems] == [1]
    assert v.problems[0][1] == "(10.00, 0.00) m is unreachable from waypoint 0 on the planner's map"


def test_good_mission_has_routes_round_obstacles():
    v = validate(grid(), (0.0, 0.0), [(2.0, 8.0), (-3.0, -8.0)])
    assert v.ok and v.problems == []
    r0 = v.leg_routes[0]
    assert tuple(r0[0]) == (0.0, 0.0) and tuple(r0[-1]) == (2.0, 8.0)
    g = grid()
    for x, y in r0[1:-1]:                      # never through the lethal block
        assert cell_problem(g, x, y) is None
    assert np.sum(np.hypot(*np.diff(r0, axis=0).T)) > 8.2   # round the block, longer than the straight 8.25 - eps


def test_vehicle_on_a_bad_cell():
    v = validate(grid(), (20.0, 0.0), [(0.0, 0.0)])
    assert not v.ok and v.problems[0][0] == -1 and "the vehicle's position" in v.problems[0][1]
