"""The simulator's own hazard events use the one footprint definition (outcomes.py): a vehicle standing
5 cm into a hazard on either side raises HAZARD_ENTERED, 5 cm clear of it does not (real pybullet)."""
from __future__ import annotations

import numpy as np
import pytest
from nanuk_description.dimensions import vehicle_footprint_m
from nav_geometry.angles import yaw_of_quaternion

from nanuk_sim.outcomes import hazards_touched
from nanuk_sim.terrain import Terrain
from nanuk_sim.world import HAZARD_ENTERED, SimParams, Simulation

NEAR = 0.3   # |y| (m) of the hazard's edge nearest the vehicle: a cell boundary


def terrain_with_side_hazard(side: float) -> Terrain:
    """Flat, x -5..15 m, y -5..5 m at 0.1 m; a hazard at x 4.5..5.5, y 0.3..0.8 (side 1) or -0.8..-0.3 (-1)."""
    t = Terrain(height=np.zeros((100, 200), np.float32), hazard=np.zeros((100, 200), bool), resolution=0.1,
                x_west=-5.0, y_north=5.0)
    xs, ys = t.cell_centres()
    cols = (xs > 4.5) & (xs < 5.5)
    t.hazard[np.ix_((side * ys > NEAR) & (side * ys < NEAR + 0.5), cols)] = True
    return t


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("overlap", [0.05, -0.05])
def test_hazard_entered_for_a_5_cm_overlap_on_either_side(side, overlap):
    t = terrain_with_side_hazard(side)
    y = side * (NEAR - vehicle_footprint_m()[1] / 2 + overlap)
    sim = Simulation(SimParams())
    try:
        sim.load(t, (5.0, y, 0.0), (14.0, 0.0))
        for _ in range(int(0.5 / sim.dt)):   # settle at rest: several event checks
            sim.step()
        entered = [e for e in sim.take_events() if e.type == HAZARD_ENTERED]
        pos, quat = sim.pose()
        assert abs(pos[1] - y) < 0.01, "the vehicle drifted while settling; the test's 5 cm margin needs it still"
        assert bool(entered) == (overlap > 0), f"side {side:+.0f}, overlap {overlap} m: events {entered}"
        # The simulator's hazards now are exactly the offline rule's at its pose.
        labels, _ = t.hazard_labels()
        length, width = vehicle_footprint_m()
        assert sim.hazards_under() == hazards_touched(t, labels, pos[0], pos[1], yaw_of_quaternion(*quat), length, width)
    finally:
        sim.close()
