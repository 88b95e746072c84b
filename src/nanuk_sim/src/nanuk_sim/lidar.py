"""Simulated spinning LiDAR (VLP-16-like by default) cast on the terrain mesh (ROS-free).

Every scan is instantaneous (no motion distortion during the sweep). Rays are built and filtered with
numpy and first clipped to the terrain's bounding box (an exact speed-up: nothing can be hit outside it);
rays that miss are dropped. Two ray casters (`LidarParams.backend`) hold the same triangle mesh:

- embree: Intel Embree 4 through the embreex binding (PyPI, in the workspace venv), single-threaded
  rtcIntersect1 per ray, watertight ("robust") intersection; a cast takes about 5x less CPU than Bullet's,
  a whole scan about 4x less (scripts/bench_sim). Falls back to bullet, with a warning, when embreex
  cannot be imported.
- bullet: pybullet's rayTestBatch on a BVH triangle mesh, in batches of at most MAX_BATCH rays.

Both give the same points within float32 precision (~1e-5 m, far under the 0.02 m range noise), except
rare rays (about 1 in 10^5) on which Bullet reports a hit metres short of the surface; Embree agrees with
the exact mesh there (test_lidar.py). Debian's python3-open3d (0.16) is not an option: its
RaycastingScene casts with ray mask 0 against Debian's Embree 3, which is built with ray masks enabled,
so no ray ever hits.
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
    backend: str = "embree"            # ray caster: embree (Embree 4 via embreex; bullet if not importable) | bullet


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
    enter = np.full(len(dirs), float(t0))
    leave = np.full(len(dirs), float(t1))
    # One axis at a time on contiguous columns: 10x faster than reducing [n, 3] arrays along axis 1.
    for k, d in enumerate(np.ascontiguousarray(np.asarray(dirs, float).T)):
        # A zero direction component becomes 1e-12: inside that slab the limits are then +-huge (no limit),
        # outside they have one sign (never inside), without inf/NaN handling.
        safe = np.where(d == 0.0, 1e-12, d)
        ta = (lo[k] - origin[k]) / safe
        tb = (hi[k] - origin[k]) / safe
        np.maximum(enter, np.minimum(ta, tb), out=enter)
        np.minimum(leave, np.maximum(ta, tb), out=leave)
    return enter, leave, enter <= leave


BACKENDS = ("embree", "bullet")


class BulletCaster:
    """The terrain as a static BVH triangle mesh in its own pybullet DIRECT client, cast with rayTestBatch."""

    name = "bullet"

    def __init__(self, pb, num_threads: int = 1) -> None:
        self.pb, self.num_threads = pb, num_threads
        self.client = pb.connect(pb.DIRECT)
        self.body: int | None = None
        self.batches_last_scan = 0

    def load(self, verts: np.ndarray, tris: np.ndarray) -> None:
        """(Re)build the ray world: vertices [n, 3] (m), 0-based triangles [m, 3]."""
        self.pb.resetSimulation(physicsClientId=self.client)
        self.body = add_ray_mesh(self.pb, self.client, verts, tris)

    def cast(self, frm: np.ndarray, dirs: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rays from frm [n, 3] along unit dirs [n, 3] up to length [n] (m): distance from frm to the first
        hit (m, inf = no hit) and the unit surface normal there [n, 3]."""
        n_all = len(frm)
        dist = np.full(n_all, np.inf)
        normals = np.zeros((n_all, 3))
        to = frm + dirs * length[:, None]
        self.batches_last_scan = 0
        for s in range(0, n_all, MAX_BATCH):
            e = min(s + MAX_BATCH, n_all)
            res = self.pb.rayTestBatch(frm[s:e], to[s:e], numThreads=self.num_threads, physicsClientId=self.client)
            self.batches_last_scan += 1
            n = e - s   # C-level extraction of the result tuples (no Python loop per ray)
            hit = np.fromiter(map(itemgetter(0), res), dtype=np.int64, count=n) >= 0
            frac = np.fromiter(map(itemgetter(2), res), dtype=np.float64, count=n)
            dist[s:e] = np.where(hit, frac * length[s:e], np.inf)
            normals[s:e] = np.fromiter(itertools.chain.from_iterable(map(itemgetter(4), res)), dtype=np.float64,
                                       count=3 * n).reshape(n, 3)
        return dist, normals

    def close(self) -> None:
        try:
            self.pb.disconnect(physicsClientId=self.client)
        except Exception:  # already gone  # noqa: BLE001
            pass


class EmbreeCaster:
    """The terrain mesh in an Embree 4 scene (embreex). Embree works in float32: the mesh and the rays are
    shifted by the mesh's centre first, so precision does not depend on where the map's origin is (DEM
    crops can lie kilometres from it). The cast is one thread (rtcIntersect1 per ray, in the caller's
    thread: deterministic, and no thread pool competing for 2 shared cores); the BVH build at load uses
    Embree's TBB pool."""

    name = "embree"

    def __init__(self) -> None:
        from embreex import rtcore_scene   # ImportError: see make_caster
        from embreex.mesh_construction import TriangleMesh
        self._scene_cls, self._mesh_cls = rtcore_scene.EmbreeScene, TriangleMesh
        self.scene = None
        self.offset = np.zeros(3)

    def load(self, verts: np.ndarray, tris: np.ndarray) -> None:
        """(Re)build the scene: vertices [n, 3] (m), 0-based triangles [m, 3]; the BVH is built here."""
        verts = np.asarray(verts, np.float64)
        self.offset = 0.5 * (verts.min(axis=0) + verts.max(axis=0))
        scene = self._scene_cls()   # robust (watertight) intersection by default
        self._mesh_cls(scene, np.ascontiguousarray(verts - self.offset, np.float32),
                       np.ascontiguousarray(tris, np.int32))
        # embreex commits the scene (builds the BVH) at its first cast: do it now, not in the first scan.
        scene.run(np.zeros((1, 3), np.float32), np.array([[0.0, 0.0, -1.0]], np.float32), dists=0.0)
        self.scene = scene

    def cast(self, frm: np.ndarray, dirs: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Same contract as BulletCaster.cast."""
        if self.scene is None:
            raise RuntimeError("EmbreeCaster.cast before load(): no terrain mesh")
        out = self.scene.run(np.ascontiguousarray(frm - self.offset, np.float32),
                             np.ascontiguousarray(dirs, np.float32),
                             dists=np.ascontiguousarray(length, np.float32), output=1)
        hit = out["geomID"] >= 0
        dist = np.full(len(frm), np.inf)
        dist[hit] = out["tfar"][hit]
        normals = np.zeros((len(frm), 3))
        ng = out["Ng"][hit].astype(np.float64)   # unnormalised geometric normal (undefined where no hit)
        normals[hit] = ng / np.maximum(np.linalg.norm(ng, axis=1), 1e-30)[:, None]
        return dist, normals

    def close(self) -> None:
        self.scene = None


def make_caster(p: LidarParams, pb=None):
    """The ray caster of p.backend; embree falls back to bullet (logged) when embreex is not importable."""
    if p.backend not in BACKENDS:
        raise ValueError(f"lidar backend must be one of {', '.join(BACKENDS)}, got {p.backend!r}")
    if p.backend == "embree":
        try:
            return EmbreeCaster()
        except ImportError as exc:
            LOG.warning("lidar backend embree: cannot import embreex (%s); casting with bullet instead, about 7x "
                        "slower. Fix: scripts/setup (installs embreex into the workspace venv)", exc)
    if pb is None:
        import pybullet as pb  # the workspace venv (env hook of nanuk_sim) provides it
    return BulletCaster(pb, p.num_threads)


class TileCaster:
    """The ray world of a tiled terrain: one caster (make_caster's backend) per loaded tile, built once when
    the tile is loaded, so driving on costs one tile's BVH build per new tile instead of a rebuild of every
    loaded tile (an Embree build of 10 tiles took 2 s on the loaded 2 cores). A ray is cast only against the
    tiles whose box it crosses (clip_to_box), from where it enters the box; its hit is the nearest over them.
    The tiles' meshes share their edge vertices and are the one raster's triangles (tiles.py), so the nearest
    hit is the one the single mesh gives (to float32 precision: each Embree tile is shifted by its own centre)."""

    name = "tiles"

    def __init__(self, p: LidarParams, pb=None) -> None:
        self.p, self.pb = p, pb
        self.tiles: dict = {}   # key -> (caster, lo [3], hi [3])

    def set_tiles(self, wanted: dict) -> None:
        """wanted: key -> a function returning (verts, tris) of that tile; loads the new keys, closes the gone."""
        for key in [k for k in self.tiles if k not in wanted]:
            self.tiles.pop(key)[0].close()
        for key in sorted(k for k in wanted if k not in self.tiles):
            verts, tris = wanted[key]()
            caster = make_caster(self.p, self.pb)
            caster.load(verts, tris)
            self.tiles[key] = (caster, verts.min(axis=0) - 1e-3, verts.max(axis=0) + 1e-3)

    def load(self, verts: np.ndarray, tris: np.ndarray) -> None:
        raise RuntimeError("TileCaster holds tiles: use set_tiles")

    def cast(self, frm: np.ndarray, dirs: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Same contract as BulletCaster.cast."""
        dist = np.full(len(frm), np.inf)
        normals = np.zeros((len(frm), 3))
        f_cols = np.ascontiguousarray(np.asarray(frm, float).T)
        d = np.ascontiguousarray(np.asarray(dirs, float).T)
        inv = 1.0 / np.where(d == 0.0, 1e-12, d)   # slab clipping as clip_to_box, one division for every tile
        length = np.asarray(length, float)
        for key in sorted(self.tiles):
            caster, lo, hi = self.tiles[key]
            enter, leave = np.zeros(len(dist)), length.copy()
            for k in range(3):
                ta, tb = (lo[k] - f_cols[k]) * inv[k], (hi[k] - f_cols[k]) * inv[k]
                np.maximum(enter, np.minimum(ta, tb), out=enter)
                np.minimum(leave, np.maximum(ta, tb), out=leave)
            idx = np.nonzero((enter <= leave) & (enter < dist))[0]
            if not len(idx):
                continue
            t, n = caster.cast(frm[idx] + dirs[idx] * enter[idx, None], dirs[idx], leave[idx] - enter[idx])
            t = enter[idx] + t
            better = t < dist[idx]
            dist[idx[better]], normals[idx[better]] = t[better], n[better]
        return dist, normals

    def close(self) -> None:
        for caster, _, _ in self.tiles.values():
            caster.close()
        self.tiles = {}


class Lidar:
    """Casts one scan with a ray caster holding the terrain mesh and returns hits in the lidar frame."""

    def __init__(self, p: LidarParams, rng: np.random.Generator, caster=None) -> None:
        self.p, self.rng, self.caster = p, rng, caster
        self.dirs, self.rings = ray_directions(p)
        self.mount_R = rpy_matrix(p.mount_roll_rad, p.mount_pitch_rad, p.mount_yaw_rad)
        self.mount_t = np.array([p.mount_x_m, p.mount_y_m, p.mount_z_m])
        self.box_lo = np.full(3, -np.inf)
        self.box_hi = np.full(3, np.inf)

    @property
    def ray_count(self) -> int:
        return len(self.dirs)

    def set_bounds(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """World box (m) outside which nothing can be hit (the terrain's bounds)."""
        self.box_lo, self.box_hi = np.asarray(lo, float), np.asarray(hi, float)

    def sensor_pose(self, base_pos: np.ndarray, base_R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of the lidar frame for a base_link pose."""
        return base_pos + base_R @ self.mount_t, base_R @ self.mount_R

    def scan(self, base_pos: np.ndarray, base_R: np.ndarray, boxes=()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One sweep: points [m, 3] in the lidar frame (metres), intensity [m] (0-255) and ring [m].
        boxes: upright boxes (centre xyz m, yaw rad, half extents m) besides the terrain (the movers), cast
        analytically (cast_boxes) and merged with the terrain's hits by nearest range."""
        if self.caster is None:
            raise RuntimeError("Lidar.scan without a ray caster (the scans are cast in the worker process)")
        p = self.p
        origin, R = self.sensor_pose(base_pos, base_R)
        world_dirs = self.dirs @ R.T
        enter, leave, crosses = clip_to_box(origin, world_dirs, p.min_range_m, p.max_range_m, self.box_lo, self.box_hi)
        idx = np.nonzero(crosses)[0]
        d = world_dirs[idx]
        dist, normals = self.caster.cast(origin + d * enter[idx, None], d, leave[idx] - enter[idx])
        if len(boxes):
            # Terrain ranges of every ray (inf: no hit), then the nearer of terrain and box per ray.
            t_all = np.full(len(world_dirs), np.inf)
            n_all = np.zeros((len(world_dirs), 3))
            t_all[idx] = enter[idx] + dist
            n_all[idx] = normals
            t_box, n_box = cast_boxes(origin, world_dirs, p.min_range_m, p.max_range_m, boxes)
            nearer = t_box < t_all
            t_all[nearer], n_all[nearer] = t_box[nearer], n_box[nearer]
            idx = np.nonzero(np.isfinite(t_all))[0]   # ranges from the sensor now: no entry offset
            d, dist, normals, enter = world_dirs[idx], t_all[idx], n_all[idx], np.zeros(len(world_dirs))
        hit = np.isfinite(dist)
        idx, cos_inc = idx[hit], np.abs(np.einsum("ij,ij->i", normals[hit], d[hit]))
        rng_m = enter[idx] + dist[hit]
        if p.range_noise_std_m > 0:
            rng_m = rng_m + self.rng.normal(0.0, p.range_noise_std_m, size=rng_m.shape)
        keep = (rng_m >= p.min_range_m) & (rng_m <= p.max_range_m)
        idx, rng_m, cos_inc = idx[keep], rng_m[keep], cos_inc[keep]
        pts = self.dirs[idx] * rng_m[:, None]
        # Intensity: Lambertian return falling off with range, 0-255 like a Velodyne's reflectivity byte.
        intensity = np.clip(255.0 * cos_inc / (1.0 + (rng_m / 30.0) ** 2), 0, 255)
        return pts, intensity, self.rings[idx]


def cast_boxes(origin: np.ndarray, dirs: np.ndarray, t0: float, t1: float, boxes) -> tuple[np.ndarray, np.ndarray]:
    """Rays origin + t * dirs (unit [n, 3], world), t in [t0, t1], against upright boxes (centre xyz m, yaw rad,
    half extents xyz m): range to the nearest box face hit (m, inf = none) and its unit normal [n, 3] (world).
    Analytic slab test in each box's frame (the movers are few: a second ray world would cost more to rebuild
    at every scan than this costs, see scripts/bench_sim --movers)."""
    n = len(dirs)
    best = np.full(n, np.inf)
    normal = np.zeros((n, 3))
    horiz = None
    for centre, yaw, half in boxes:
        c, s = math.cos(yaw), math.sin(yaw)
        rel = np.asarray(origin, float) - np.asarray(centre, float)
        reach = math.hypot(half[0], half[1])   # the box's bounding circle in plan view
        dist_xy = math.hypot(rel[0], rel[1])
        if dist_xy - reach > t1:
            continue   # beyond the longest ray
        if dist_xy > reach:
            # only the rays whose azimuth points into the bounding circle can hit (a cone of half angle
            # asin(reach / distance) about the box's direction, with a little slack)
            if horiz is None:
                horiz = dirs[:, :2] / np.maximum(np.hypot(dirs[:, 0], dirs[:, 1]), 1e-12)[:, None]
            cos_half = math.cos(min(math.pi / 2, math.asin(reach / dist_xy) + 1e-3))
            sel = np.nonzero(horiz @ (-rel[:2] / dist_xy) >= cos_half)[0]
        else:
            sel = np.arange(n)
        if len(sel) == 0:
            continue
        o = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]])
        ds = dirs[sel]
        dl = np.stack([c * ds[:, 0] + s * ds[:, 1], -s * ds[:, 0] + c * ds[:, 1], ds[:, 2]], axis=1)
        m = len(sel)
        enter = np.full(m, float(t0))
        leave = np.full(m, float(t1))
        axis = np.zeros(m, np.int64)
        sign = np.zeros(m)
        for k in range(3):
            dk = dl[:, k]
            safe = np.where(dk == 0.0, 1e-12, dk)
            ta, tb = (-half[k] - o[k]) / safe, (half[k] - o[k]) / safe
            near = np.minimum(ta, tb)
            better = near > enter
            enter = np.where(better, near, enter)
            axis = np.where(better, k, axis)
            sign = np.where(better, -np.sign(safe), sign)   # the face the ray enters faces against it
            np.minimum(leave, np.maximum(ta, tb), out=leave)
        # A hit enters the box through a face (sign set) inside [t0, t1]; a ray starting inside is ignored.
        hit = (enter <= leave) & (sign != 0) & (enter < best[sel])
        if not hit.any():
            continue
        rows = sel[hit]
        best[rows] = enter[hit]
        ln = np.zeros((len(rows), 3))
        ln[np.arange(len(rows)), axis[hit]] = sign[hit]
        normal[rows] = np.stack([c * ln[:, 0] - s * ln[:, 1], s * ln[:, 0] + c * ln[:, 1], ln[:, 2]], axis=1)
    return best, normal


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
