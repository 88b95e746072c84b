"""The simulated vehicle is as wide as its outline: it drives through a gap in a wall a few centimetres wider
than its tyres' outer faces (0.669 m) and not through one narrower. Headless pybullet, no ROS.

With the wheels' former collision spheres (radius 0.165 m at y = +-0.2775 m) the vehicle was 0.885 m wide at
axle height and stopped at the wider gap too; this test fails on that shape."""
import numpy as np
import pytest

from nanuk_description.dimensions import vehicle_dimensions
from nanuk_sim.terrain import Terrain
from nanuk_sim.world import SimParams, Simulation

RES = 0.05          # m per cell: a wall's face slopes over one cell, 1 cm of it below the axle
WALL_X = (5.0, 5.3)  # m, the wall's extent along the route
WALL_H = 0.8         # m


def wall_with_gap(gap_m: float) -> Terrain:
    """Flat ground 14 m x 6 m with a wall across x in WALL_X; its floor vertices span |y| <= gap_m / 2."""
    xs = -2.0 + RES * np.arange(int(14.0 / RES))
    ys = 3.0 - RES * np.arange(int(6.0 / RES))
    x, y = np.meshgrid(xs, ys)
    wall = (x >= WALL_X[0]) & (x <= WALL_X[1]) & (np.abs(y) > gap_m / 2 + 1e-6)
    height = np.where(wall, WALL_H, 0.0)
    return Terrain(height=height, hazard=wall, resolution=RES, x_west=xs[0] - RES / 2, y_north=ys[0] + RES / 2,
                   start=(0.0, 0.0, 0.0), goal=(11.0, 0.0), source=f"wall with a {gap_m} m gap")


def drive_straight(gap_m: float, seconds: float = 24.0) -> float:
    """x (m) the vehicle reaches driving straight at 0.5 m/s towards the gap."""
    sim = Simulation(SimParams())
    try:
        sim.load(wall_with_gap(gap_m), (0.0, 0.0, 0.0), (11.0, 0.0))
        every = int(round(0.1 / sim.dt))
        for i in range(int(round(seconds / sim.dt))):
            if i % every == 0:
                sim.set_command(0.5, 0.0)
            sim.step()
        return float(sim.pose()[0][0])
    finally:
        sim.close()


def test_the_collision_outline_is_the_footprint():
    d = vehicle_dimensions()
    assert d.collision_width_m == pytest.approx(d.width_m, abs=2e-3)


@pytest.mark.parametrize("margin_m, passes", [(0.08, True), (-0.05, False)])
def test_a_gap_a_little_wider_than_the_outline_is_driven_through(margin_m, passes):
    width = vehicle_dimensions().width_m
    x = drive_straight(width + margin_m)
    if passes:
        assert x > WALL_X[1] + 2.0, f"stopped at x {x:.2f} m before a gap {margin_m} m wider than the {width} m outline"
    else:
        assert x < WALL_X[0], f"drove to x {x:.2f} m through a gap narrower than the {width} m outline"
