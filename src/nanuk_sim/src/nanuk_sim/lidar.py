"""Simulated spinning LiDAR (VLP-16-like by default) cast with pybullet's rayTestBatch (ROS-free).

Every scan is instantaneous (no motion distortion during the sweep). Rays are built and filtered with
numpy; rayTestBatch is called once per batch of at most MAX_BATCH rays. Rays are first clipped to the
terrain's bounding box (an exact speed-up: nothing can be hit outside it); rays that miss are dropped.
"""
from __future__ import annotations

import itertools
import logging
import math
import os
import tempfile
from operator import itemgetter
from dataclasses import dataclass

import numpy as np

LOG = logging.getLogger(__name__)

MAX_BATCH = 16383   # pybullet's limit of rays per rayTestBatch call

# PointCloud2 layout of a point: x, y, z, intensity (float32), ring (uint16), 2 bytes padding.
POINT_DTYPE = np.dtype({"names": ["x", "y", "z", "intensity", "ring"],
                        "formats": ["<f4", "<f4", "<f4", "<f4", "<u2"],
                        "offsets": [0, 4, 8, 12, 16], "itemsize": 20})


@dataclass
class LidarParams:
    """Beam pattern, range and noise of the LiDAR, and its mount on base_link."""

    channels: int = 16                 # number of beams (rings), ring 0 = lowest
    min_elevation_deg: float = -15.0   # lowest beam elevation, degrees
    max_elevation_deg: float = 15.0    # highest beam elevation, degrees
    horizontal_resolution_deg: float = 0.4   # azimuth step, degrees (VLP-16: 0.2 at 10 Hz, 0.4 at 20 Hz)
    rate_hz: float = 10.0              # scans per second of simulated time
    min_range_m: float = 0.4           # rays start this far from the sensor, metres
    max_range_m: float = 100.0         # maximum range, metres
    range_noise_std_m: float = 0.02    # Gaussian range noise (1 sigma), metres
    mount_x_m: float = 0.2             # mount position in base_link, metres
    mount_y_m: float = 0.0
    mount_z_m: float = 0.5
    mount_roll_rad: float = 0.0        # mount orientation in base_link, radians
    mount_pitch_rad: float = 0.0
    mount_yaw_rad: float = 0.0
    num_threads: int = 1               # rayTestBatch threads (0 = Bullet decides, 1 = single core: best on 2 shared cores)


def beam_elevations(p: LidarParams) -> np.ndarray:
    """Elevation angle (rad) of each ring, ring 0 the lowest."""
    if p.channels < 1:
        raise ValueError(f"lidar channels must be >= 1, got {p.channels}")
    if p.channels == 1:
        return np.radians([p.min_elevation_deg])
    return np.radians(np.linspace(p.min_elevation_deg, p.max_elevation_deg, p.channels))


def ray_directions(p: LidarParams) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions [n, 3] in the lidar frame (x forward, z up) and the ring [n] of each ray.
    Ray order: azimuth-major (all rings of azimuth 0, then the next azimuth, counter-clockwise)."""
    if not 0 < p.horizontal_resolution_deg <= 360:
        raise ValueError(f"horizontal_resolution_deg must be in (0, 360], got {p.horizontal_resolution_deg}")
    n_az = int(round(360.0 / p.horizontal_resolution_deg))
    az = np.arange(n_az) * (2 * math.pi / n_az)
    el = beam_elevations(p)
    A, E = np.meshgrid(az, el, indexing="ij")
    dirs = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1).reshape(-1, 3)
    rings = np.tile(np.arange(len(el), dtype=np.uint16), n_az)
    return dirs, rings


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def clip_to_box(origin: np.ndarray, dirs: np.ndarray, t0: float, t1: float, lo: np.ndarray,
                hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slab clipping of rays origin + t * dirs, t in [t0, t1], to the box [lo, hi].
    Returns per-ray entry and exit t and a bool of rays that cross the box."""
    # A zero direction component becomes 1e-12: inside that slab the limits are then +-huge (no limit),
    # outside they have one sign (never inside), without inf/NaN handling.
    safe = np.where(dirs == 0.0, 1e-12, dirs)
    ta = (lo - origin) / safe
    tb = (hi - origin) / safe
    tmin = np.minimum(ta, tb)
    tmax = np.maximum(ta, tb)
    enter = np.maximum(tmin.max(axis=1), t0)
    leave = np.minimum(tmax.min(axis=1), t1)
    return enter, leave, enter <= leave


class Lidar:
    """Casts one scan into a pybullet world and returns hits in the lidar frame."""

    def __init__(self, pb, client: int, p: LidarParams, rng: np.random.Generator) -> None:
        self.pb, self.client, self.p, self.rng = pb, client, p, rng
        self.dirs, self.rings = ray_directions(p)
        self.mount_R = rpy_matrix(p.mount_roll_rad, p.mount_pitch_rad, p.mount_yaw_rad)
        self.mount_t = np.array([p.mount_x_m, p.mount_y_m, p.mount_z_m])
        self.box_lo = np.full(3, -np.inf)
        self.box_hi = np.full(3, np.inf)
        self.batches_last_scan = 0

    @property
    def ray_count(self) -> int:
        return len(self.dirs)

    def set_bounds(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """World box (m) outside which nothing can be hit (the terrain's bounds)."""
        self.box_lo, self.box_hi = np.asarray(lo, float), np.asarray(hi, float)

    def sensor_pose(self, base_pos: np.ndarray, base_R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of the lidar frame for a base_link pose."""
        return base_pos + base_R @ self.mount_t, base_R @ self.mount_R

    def scan(self, base_pos: np.ndarray, base_R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One sweep: points [m, 3] in the lidar frame (metres), intensity [m] (0-255) and ring [m]."""
        p = self.p
        origin, R = self.sensor_pose(base_pos, base_R)
        world_dirs = self.dirs @ R.T
        enter, leave, crosses = clip_to_box(origin, world_dirs, p.min_range_m, p.max_range_m, self.box_lo, self.box_hi)
        idx = np.nonzero(crosses)[0]
        frm = origin + world_dirs[idx] * enter[idx, None]
        to = origin + world_dirs[idx] * leave[idx, None]
        frac = np.ones(len(idx))
        cos_inc = np.zeros(len(idx))
        self.batches_last_scan = 0
        for s in range(0, len(idx), MAX_BATCH):
            e = min(s + MAX_BATCH, len(idx))
            res = self.pb.rayTestBatch(frm[s:e], to[s:e], numThreads=p.num_threads, physicsClientId=self.client)
            self.batches_last_scan += 1
            n = e - s   # C-level extraction of the result tuples (no Python loop per ray)
            hit = np.fromiter(map(itemgetter(0), res), dtype=np.int64, count=n) >= 0
            frac[s:e] = np.where(hit, np.fromiter(map(itemgetter(2), res), dtype=np.float64, count=n), 1.0)
            normals = np.fromiter(itertools.chain.from_iterable(map(itemgetter(4), res)), dtype=np.float64,
                                  count=3 * n).reshape(n, 3)
            cos_inc[s:e] = np.abs(np.einsum("ij,ij->i", normals, world_dirs[idx[s:e]]))
        hit = frac < 1.0
        idx, frac, cos_inc = idx[hit], frac[hit], cos_inc[hit]
        rng_m = enter[idx] + frac * (leave[idx] - enter[idx])
        if p.range_noise_std_m > 0:
            rng_m = rng_m + self.rng.normal(0.0, p.range_noise_std_m, size=rng_m.shape)
        keep = (rng_m >= p.min_range_m) & (rng_m <= p.max_range_m)
        idx, rng_m, cos_inc = idx[keep], rng_m[keep], cos_inc[keep]
        pts = self.dirs[idx] * rng_m[:, None]
        # Intensity: Lambertian return falling off with range, 0-255 like a Velodyne's reflectivity byte.
        intensity = np.clip(255.0 * cos_inc / (1.0 + (rng_m / 30.0) ** 2), 0, 255)
        return pts, intensity, self.rings[idx]


def add_ray_mesh(pb, client: int, verts: np.ndarray, tris: np.ndarray) -> int:
    """The terrain as a static BVH triangle mesh in a pybullet client (vertices m, 0-based triangles)."""
    fd, path = tempfile.mkstemp(suffix=".obj", prefix="nanuk_terrain_")
    try:
        with os.fdopen(fd, "w") as f:
            np.savetxt(f, verts, fmt="v %.5f %.5f %.5f")
            np.savetxt(f, tris + 1, fmt="f %d %d %d")
        shape = pb.createCollisionShape(pb.GEOM_MESH, fileName=path, flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
                                        physicsClientId=client)
    finally:
        os.unlink(path)
    return pb.createMultiBody(0, shape, physicsClientId=client)


def pack_points(pts: np.ndarray, intensity: np.ndarray, ring: np.ndarray) -> bytes:
    """PointCloud2 data bytes in POINT_DTYPE layout."""
    buf = np.zeros(len(pts), dtype=POINT_DTYPE)
    buf["x"], buf["y"], buf["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    buf["intensity"], buf["ring"] = intensity, ring
    return buf.tobytes()
