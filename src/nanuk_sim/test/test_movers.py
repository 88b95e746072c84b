"""Moving bodies (issue 22): the LiDAR's analytic box casts against Bullet's own ray test on the same boxes
(an independent oracle), the movers seen in a real scan and solid for the vehicle, COLLISION events naming
the body, polite walkers, the gate's and the parked vehicle's timetable, reproducibility per seed, the
kind `dynamic`, the movers option on other kinds and on terrain files (real pybullet, real GeoTIFF)."""
from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from nanuk_sim import movers, procedural
from nanuk_sim.geotiff import read_terrain_tif, write_terrain_tif
from nanuk_sim.lidar import cast_boxes
from nanuk_sim.movers import GATE, PARKED, WALKER, Mover, MoverParams, boxes_overlap, specs_for
from nanuk_sim.terrain import Terrain
from nanuk_sim.world import COLLISION, SimParams, Simulation


def flat(length: float = 30.0, width: float = 16.0) -> Terrain:
    rows, cols = int(width / 0.1), int(length / 0.1)
    t = Terrain(np.zeros((rows, cols), np.float32), np.zeros((rows, cols), bool), 0.1, x_west=-5.0,
                y_north=width / 2, start=(0.0, 0.0, 0.0), goal=(length - 10.0, 0.0))
    return t


def bullet_boxes(boxes):
    """The same boxes in a pybullet client, cast with rayTestBatch (the oracle)."""
    client = pb.connect(pb.DIRECT)
    for centre, yaw, half in boxes:
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half), physicsClientId=client)
        pb.createMultiBody(0, shape, basePosition=list(centre), baseOrientation=[0, 0, math.sin(yaw / 2),
                                                                                math.cos(yaw / 2)],
                           physicsClientId=client)
    return client


def test_box_casts_match_bullets_ray_test():
    rng = np.random.default_rng(0)
    boxes = [(np.array([rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(0.2, 1.0)]), rng.uniform(-3, 3),
              np.array([rng.uniform(0.1, 2.5), rng.uniform(0.1, 2.5), rng.uniform(0.3, 1.0)])) for _ in range(6)]
    origin = np.array([0.3, -0.2, 0.7])
    dirs = rng.normal(size=(8000, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    t_max = 30.0
    dist, normal = cast_boxes(origin, dirs, 0.0, t_max, boxes)
    client = bullet_boxes(boxes)
    try:
        res = pb.rayTestBatch([origin.tolist()] * len(dirs), (origin + dirs * t_max).tolist(), physicsClientId=client)
    finally:
        pb.disconnect(client)
    hit = np.array([r[0] >= 0 for r in res])
    frac = np.array([r[2] for r in res])
    n_b = np.array([r[4] for r in res])
    assert hit.sum() > 500, "the test's boxes should catch many rays"
    # Bullet pads boxes with a collision margin (~0.04 m): compare where both agree there is a hit, and
    # demand agreement on hit / miss except for rays grazing an edge within that margin.
    both = hit & np.isfinite(dist)
    assert np.mean(hit == np.isfinite(dist)) > 0.99
    assert np.median(np.abs(frac[both] * t_max - dist[both])) < 0.01
    assert np.mean(np.abs(frac[both] * t_max - dist[both]) < 0.06) > 0.99
    assert np.mean(np.einsum("ij,ij->i", normal[both], n_b[both]) > 0.99) > 0.97
    assert np.allclose(np.linalg.norm(normal[both], axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", normal[both], dirs[both]) < 0)   # faces towards the sensor


def test_box_overlap_rule():
    assert boxes_overlap((0, 0), 0.0, (1, 1), (1.9, 0), 0.0, (1, 1))
    assert not boxes_overlap((0, 0), 0.0, (1, 1), (2.1, 0), 0.0, (1, 1))
    assert boxes_overlap((0, 0), 0.0, (1, 1), (2.1, 0), 0.0, (1, 1), grow=0.2)
    # rotated by 45 deg: the corner reaches sqrt(2)
    assert boxes_overlap((0, 0), math.pi / 4, (1, 1), (2.3, 0), 0.0, (1, 1))
    assert not boxes_overlap((0, 0), math.pi / 4, (1, 1), (2.5, 0), 0.0, (1, 1))


def run(sim: Simulation, seconds: float, v: float = 0.0) -> list:
    events = []
    for _ in range(int(seconds / sim.dt)):
        if v:
            sim.set_command(v, 0.0)
        sim.step()
        events += sim.take_events()
    return events


def points_in_box(sim: Simulation, pts_lidar: np.ndarray, box, grow: float = 0.05) -> int:
    pos, _ = sim.pose()
    origin, R = sim.lidar.sensor_pose(pos, sim.vehicle.rotation())
    world = pts_lidar @ R.T + origin
    centre, yaw, half = box
    rel = world - centre
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], rel[:, 2]], axis=1)
    return int(np.all(np.abs(local) <= half + grow, axis=1).sum())


def test_walker_is_seen_crosses_and_yields_to_a_standing_vehicle():
    """A walker crossing 4 m ahead at 1 m/s: the LiDAR returns points on it (none where it was), it passes;
    a walker whose path runs through the standing vehicle stops short of it and turns back (no contact)."""
    t = flat()
    walker = dict(kind=WALKER, name="walker 0", size=[0.5, 0.5, 1.7], a=[4.0, -5.0], b=[4.0, 5.0], speed=1.0,
                  u0=3.0, dir0=1, turn_s=2.0, yield_m=0.3)
    sim = Simulation(SimParams())
    try:
        sim.load(t, (0.0, 0.0, 0.0), (20.0, 0.0), movers=[walker])
        run(sim, 2.0)   # settle; the walker is now at y = 0 (u = 5)
        box = sim.mover_boxes()[0]
        assert abs(box[0][1]) < 0.1 and abs(box[0][2] - 0.83) < 0.05
        pts, _, _ = sim.scan()
        assert points_in_box(sim, pts, box) > 50
        run(sim, 3.0)   # gone to y = 3
        box_then = box
        pts, _, _ = sim.scan()
        assert points_in_box(sim, pts, box_then) == 0
        assert points_in_box(sim, pts, sim.mover_boxes()[0]) > 10
        # through the vehicle: stops short, turns back, never touches it
        walker_in = dict(walker, a=[0.0, -6.0], b=[0.0, 6.0], u0=2.0)
        sim.load(t, (0.0, 0.0, 0.0), (20.0, 0.0), movers=[walker_in])
        events = run(sim, 12.0)
        assert not [e for e in events if e.type == COLLISION]
        assert sim.movers[0].y < 0.0, "the walker should have turned back on the vehicle's side it came from"
    finally:
        sim.close()


def test_driving_into_a_parked_box_is_a_collision_naming_it_and_the_box_is_solid():
    t = flat()
    parked = dict(kind=PARKED, name="parked 0", size=[4.5, 1.9, 1.6], keys=[[0.0, 5.0, 0.0, math.pi / 2],
                                                                          [100.0, 5.0, 0.0, math.pi / 2]])
    sim = Simulation(SimParams())
    try:
        sim.load(t, (0.0, 0.0, 0.0), (20.0, 0.0), movers=[parked])
        events = run(sim, 12.0, v=0.8)
        hits = [e for e in events if e.type == COLLISION]
        assert len(hits) == 1 and hits[0].detail == "mover 0 parked 0"
        pos, _ = sim.pose()
        assert pos[0] < 5.0 - 0.95 + 0.2, f"the vehicle drove through the box (x = {pos[0]:.2f} m)"
    finally:
        sim.close()


def test_gate_closes_and_opens_and_the_parked_vehicle_leaves():
    p = MoverParams(walkers=0, parked=1, gates=1)
    specs = movers.generate(np.random.default_rng(5), (0.0, 0.0), (40.0, 0.0), p)
    gate = Mover(0, next(s for s in specs if s["kind"] == GATE))
    car = Mover(1, next(s for s in specs if s["kind"] == PARKED))
    free = lambda *a: False  # noqa: E731 - no vehicle in the way
    k = gate.keys
    on_route = []
    for step in range(int(max(k[-1, 0], car.keys[-1, 0]) / 0.1) + 20):
        gate.step(0.1, free)
        car.step(0.1, free)
        on_route.append((gate.tau, boxes_overlap((gate.x, gate.y), gate.yaw, gate.half[:2], (gate.x, 0.0), 0.0,
                                                 (0.01, 0.01))))
    shut = [tau for tau, on in on_route if on]
    assert shut and k[1, 0] < shut[0] < k[2, 0] + 0.2 and k[3, 0] - 0.2 < shut[-1] < k[4, 0]
    assert not on_route[0][1] and not on_route[-1][1] and gate.tau > k[-1, 0]
    assert abs(car.y) > 5.0, "the parked vehicle should have driven out of the route's corridor"
    assert car.keys[1, 0] > 0


def test_movers_reproducible_per_seed_and_crossing_the_route():
    a = procedural.generate("dynamic", 4)
    b = procedural.generate("dynamic", 4)
    c = procedural.generate("dynamic", 5)
    assert a.info["movers"] == b.info["movers"] and a.info["movers"] != c.info["movers"]
    assert np.array_equal(a.height, b.height) and not a.hazard.any()
    p = MoverParams()
    kinds = sorted(m["kind"] for m in a.info["movers"])
    assert kinds == sorted([WALKER] * p.walkers + [PARKED] * p.parked + [GATE] * p.gates)
    for m in a.info["movers"]:
        if m["kind"] == WALKER:
            (xa, ya), (xb, yb) = m["a"], m["b"]
            assert ya * yb < 0 and min(abs(ya), abs(yb)) >= p.walker_reach_m[0] - 1e-9
            x0 = xa + (xb - xa) * (-ya) / (yb - ya)
            assert p.end_clear_m <= x0 <= 40.0 - p.end_clear_m
            assert p.walker_speed_mps[0] <= m["speed"] <= p.walker_speed_mps[1]
    # the same motion twice: the same poses
    poses = []
    for _ in range(2):
        ms = [Mover(i, s) for i, s in enumerate(a.info["movers"])]
        for _ in range(300):
            for m in ms:
                m.step(0.1, lambda *args: False)
        poses.append([(m.x, m.y, m.yaw) for m in ms])
    assert poses[0] == poses[1]


def test_movers_option_on_other_kinds_and_terrain_files(tmp_path):
    pits = procedural.generate("pits", 2)
    assert "movers" not in pits.info
    with_movers = procedural.generate("pits", 2, procedural.CourseParams(movers="on"))
    assert with_movers.info["movers"] and np.array_equal(with_movers.height, pits.height)
    assert specs_for(pits, "auto", 2) == [] and specs_for(with_movers, "off", 2) == []
    drawn = specs_for(pits, "on", 2)
    assert drawn == specs_for(pits, "on", 2) and len(drawn) == len(with_movers.info["movers"])
    # a terrain file carries its movers (the GeoTIFF tag nanuk_movers): what scripts/evaluate hands the simulator
    dyn = procedural.generate("dynamic", 1)
    back = read_terrain_tif(write_terrain_tif(dyn, tmp_path / "dyn.tif"))
    assert back.info["movers"] == dyn.info["movers"]
    assert specs_for(back, "auto", 1) == dyn.info["movers"]
    with pytest.raises(ValueError, match="movers mode"):
        specs_for(back, "sometimes", 1)
    with pytest.raises(ValueError, match="CourseParams.movers"):
        procedural.generate("flat", 1, procedural.CourseParams(movers="maybe"))
