"""LiDAR model: ray pattern, batching (<= 16383 rays per rayTestBatch), box clipping, and hits against
the terrain in both Bullet worlds at the right place (row order and re-centring of the heightfield)."""
import math

import numpy as np
import pybullet as pb
import pytest

from nanuk_sim.lidar import MAX_BATCH, LidarParams, clip_to_box, ray_directions
from nanuk_sim.terrain import Terrain
from nanuk_sim.vehicle import quat_to_matrix
from nanuk_sim.world import SimParams, Simulation


class RecordingBullet:
    """The real pybullet module, recording the size of every rayTestBatch call."""

    def __init__(self):
        self.batches = []

    def __getattr__(self, name):
        return getattr(pb, name)

    def rayTestBatch(self, frm, to, **kw):
        self.batches.append(len(frm))
        return pb.rayTestBatch(frm, to, **kw)


def test_ray_pattern_vlp16():
    p = LidarParams()
    dirs, rings = ray_directions(p)
    n_az = round(360 / p.horizontal_resolution_deg)
    assert dirs.shape == (16 * n_az, 3) and rings.shape == (16 * n_az,)
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    el = np.degrees(np.arcsin(dirs[:, 2]))
    for r in range(16):
        assert np.allclose(el[rings == r], -15.0 + 2.0 * r)     # VLP-16: 2 deg apart over +-15 deg
    az = np.degrees(np.arctan2(dirs[rings == 0, 1], dirs[rings == 0, 0])) % 360
    assert np.allclose(np.diff(np.sort(az)), p.horizontal_resolution_deg)


def test_clip_to_box_matches_sampling():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.array([0.5, -0.2, 0.3])
    lo, hi = np.array([-2.0, -1.0, -0.5]), np.array([3.0, 1.0, 0.1])
    enter, leave, crosses = clip_to_box(o, d, 0.1, 10.0, lo, hi)
    t = np.linspace(0.1, 10.0, 4000)
    pts = o + d[:, None, :] * t[None, :, None]
    inside = np.all((pts >= lo) & (pts <= hi), axis=2)
    assert np.array_equal(crosses, inside.any(axis=1))
    for i in np.nonzero(crosses)[0]:
        ts = t[inside[i]]
        assert abs(ts.min() - enter[i]) < 0.01 and abs(ts.max() - leave[i]) < 0.01


def asymmetric_terrain():
    """Rises 1 m to the east, a 2 m step along the north edge: any flip or offset shows."""
    rows, cols, res = 60, 100, 0.1
    h = np.tile(np.linspace(0.0, 1.0, cols, dtype=np.float32), (rows, 1))
    h[:10] += 2.0
    return Terrain(h, np.zeros_like(h, bool), res, x_west=3.0, y_north=7.0)


@pytest.mark.parametrize("world", ["physics", "rays"])
def test_heightfield_orientation_and_offset(world):
    t = asymmetric_terrain()
    sim = Simulation(SimParams())
    sim.load(t, (t.x_west + 1.0, t.y_south + 1.0, 0.0), (t.x_east - 1.0, t.y_south + 1.0))
    sim.vehicle.place(100.0, 100.0, 0.0, 0.0)   # out of the way of the rays
    client = sim.phys if world == "physics" else sim.rays
    xs, ys = t.cell_centres()
    rr, cc = np.meshgrid(np.arange(1, t.rows - 1, 4), np.arange(1, t.cols - 1, 7), indexing="ij")   # interior vertices
    frm = np.stack([xs[cc.ravel()], ys[rr.ravel()], np.full(rr.size, 10.0)], axis=1)
    to = frm.copy()
    to[:, 2] = -10.0
    res = pb.rayTestBatch(frm, to, physicsClientId=client)
    ids = np.array([r[0] for r in res])
    assert np.all(ids == (sim.ground if world == "physics" else sim.ray_ground))
    z = np.array([r[3][2] for r in res])
    assert np.allclose(z, t.height[rr.ravel(), cc.ravel()], atol=1e-4)
    sim.close()


def test_batches_at_most_16383_and_flat_ground_geometry():
    rows, cols = 400, 400
    t = Terrain(np.zeros((rows, cols), np.float32), np.zeros((rows, cols), bool), 0.1, -20.0, 20.0)
    lp = LidarParams(horizontal_resolution_deg=0.1, range_noise_std_m=0.0)   # 57 600 rays
    rec = RecordingBullet()
    sim = Simulation(SimParams(lidar=lp), pb=rec)
    sim.load(t, (0.0, 0.0, 0.0), (5.0, 0.0))
    for _ in range(200):
        sim.step()
    rec.batches.clear()
    pts, inten, ring = sim.scan()
    assert rec.batches and max(rec.batches) <= MAX_BATCH
    # Upward rays are clipped away before Bullet: at most the 8 downward rings are cast, in batches.
    assert 7 * 3600 <= sum(rec.batches) <= 8 * 3600
    assert len(rec.batches) == math.ceil(sum(rec.batches) / MAX_BATCH)
    height = 0.165 + lp.mount_z_m
    # Oracle: a ray returns iff it meets the plane z = 0 inside the 40 m square.
    dirs, rings = ray_directions(lp)
    down = dirs[:, 2] < 0
    tt = height / -dirs[down, 2]
    gx, gy = 0.2 + tt * dirs[down, 0], tt * dirs[down, 1]
    inside = (np.abs(gx) < 20.0) & (np.abs(gy) < 20.0) & (tt <= lp.max_range_m)
    edge = (np.abs(np.abs(gx) - 20.0) < 0.2) | (np.abs(np.abs(gy) - 20.0) < 0.2)
    assert abs(len(pts) - inside.sum()) <= edge.sum()
    assert np.all(ring < 8)
    # Every point, put back into the world with the sensor pose, lies on the ground plane z = 0.
    pos, quat = sim.pose()
    origin, R = sim.lidar.sensor_pose(pos, quat_to_matrix(quat))
    world = pts @ R.T + origin
    assert np.allclose(world[:, 2], 0.0, atol=2e-3)
    assert abs(origin[2] - height) < 0.02
    r0 = np.linalg.norm(pts[ring == 0], axis=1)
    assert np.allclose(r0, origin[2] / math.sin(math.radians(15)), atol=0.05)
    assert np.all((inten >= 0) & (inten <= 255))
    sim.close()


def test_no_hit_rays_are_dropped():
    t = Terrain(np.zeros((50, 50), np.float32), np.zeros((50, 50), bool), 0.1, -2.5, 2.5)
    sim = Simulation(SimParams(lidar=LidarParams(range_noise_std_m=0.0)))
    sim.load(t, (0.0, 0.0, 0.0), (1.0, 0.0))
    for _ in range(100):
        sim.step()
    pts, _, _ = sim.scan()
    # 5 m square terrain: only rays landing on it return, all within the square.
    pos, quat = sim.pose()
    origin, R = sim.lidar.sensor_pose(pos, quat_to_matrix(quat))
    world = pts @ R.T + origin
    assert len(pts) > 0 and np.all(np.abs(world[:, :2]) <= 2.5 + 0.25)
    sim.close()


def test_worker_process_gives_the_same_scans_as_in_process():
    """lidar_worker casts in a child process with its own ray world and RNG: same seed, same points,
    while physics steps on between submit and collect; and it follows a reload to a new terrain."""
    from nanuk_sim.sources import make_terrain
    t = make_terrain("pits", 4)
    runs = []
    for worker in (False, True):
        sim = Simulation(SimParams(seed=7, lidar_worker=worker))
        try:
            sim.load(t, t.start, t.goal)
            sim.set_command(0.8, 0.2)
            scans = []
            for i in range(60):
                sim.step()
                if i % 20 == 0:
                    sim.scan_submit()
                    assert sim.scan_pending()
                if i % 20 == 2:
                    scans.append(sim.scan_collect())
                    assert not sim.scan_pending()
            flat = make_terrain("flat", 0)
            sim.load(flat, flat.start, flat.goal)
            scans.append(sim.scan())
            runs.append(scans)
        finally:
            sim.close()
    assert len(runs[0]) == len(runs[1]) == 4
    for a, b in zip(*runs):
        assert len(a[0]) > 1000
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])
    assert np.ptp(runs[1][-1][0][:, 2]) < np.ptp(runs[1][0][0][:, 2])   # flat after pits: the reload took


def test_worker_errors_are_raised_in_the_simulator():
    from nanuk_sim.scan_worker import ScanWorker
    w = ScanWorker(LidarParams())
    try:
        w.submit(np.zeros(3), np.eye(3))   # no terrain loaded yet
        with pytest.raises(RuntimeError, match="scan before load"):
            w.collect()
        with pytest.raises(RuntimeError, match="no scan in flight"):
            w.collect()
    finally:
        w.close()
    assert w.proc.poll() is not None
