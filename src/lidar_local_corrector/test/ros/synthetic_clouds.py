"""Synthetic LiDAR scenes for the corrector's rostests, and an independent oracle of the decision.

The scene is flat ground (z = 0 in base_link) sampled on a grid, optionally with a rectangular pit
ahead whose floor lies ``depth`` below the ground and whose walls slope over ``wall`` metres. The
sensor frame sits ``sensor_height`` above base_link with the same orientation.

The oracle recomputes the paper's steering quantities (W, D, S, side, omega; eq. 7-11) from the exact
geometry (heights relative to the true ground plane z = 0), not from the nodelets' segmentation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header


@dataclass
class PitScene:
    """Geometry of the synthetic scene (base_link, metres)."""

    x_range: tuple = (-8.0, 14.0)   # ground extent along x (m)
    y_range: tuple = (-8.0, 8.0)    # ground extent along y (m)
    spacing: float = 0.12           # grid spacing of the samples (m)
    pit: bool = True                # include the pit
    pit_x: tuple = (2.2, 3.6)       # pit extent along x (m)
    pit_y: tuple = (-1.3, 0.3)      # pit extent along y (m): mostly on the right (y < 0)
    depth: float = 0.5              # pit floor below the ground (m)
    wall: float = 0.35              # horizontal width of the sloped pit walls (m)
    noise: float = 0.01             # standard deviation of the height noise (m)
    seed: int = 7                   # random seed of the noise


def pit_depth(scene: PitScene, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Depth below the ground (m, >= 0) at x, y: full depth inside, linear along the walls."""
    inside_x = np.minimum(x - scene.pit_x[0], scene.pit_x[1] - x)
    inside_y = np.minimum(y - scene.pit_y[0], scene.pit_y[1] - y)
    inside = np.minimum(inside_x, inside_y)  # distance to the rim, negative outside
    return scene.depth * np.clip(inside / scene.wall, 0.0, 1.0)


def scene_points(scene: PitScene) -> np.ndarray:
    """Points [n, 3] float32 in base_link."""
    xs = np.arange(scene.x_range[0], scene.x_range[1], scene.spacing)
    ys = np.arange(scene.y_range[0], scene.y_range[1], scene.spacing)
    x, y = (a.ravel() for a in np.meshgrid(xs, ys, indexing="xy"))
    z = np.random.default_rng(scene.seed).normal(0.0, scene.noise, x.size)
    if scene.pit:
        z = z - pit_depth(scene, x, y)
    return np.stack([x, y, z], axis=1).astype(np.float32)


def to_sensor(points: np.ndarray, sensor_height: float) -> np.ndarray:
    """base_link -> sensor frame (sensor sensor_height m above base_link, same orientation)."""
    out = points.copy()
    out[:, 2] -= sensor_height
    return out


def _field(name: str, offset: int, datatype: int) -> PointField:
    return PointField(name=name, offset=offset, datatype=datatype, count=1)


def xyz_cloud(points: np.ndarray, frame_id: str, stamp, big_endian: bool = False) -> PointCloud2:
    """Unorganised cloud with float32 x, y, z only (little-endian unless big_endian)."""
    data = np.ascontiguousarray(points, dtype=">f4" if big_endian else "<f4")
    return PointCloud2(
        header=Header(frame_id=frame_id, stamp=stamp), height=1, width=len(data),
        fields=[_field("x", 0, PointField.FLOAT32), _field("y", 4, PointField.FLOAT32),
                _field("z", 8, PointField.FLOAT32)],
        is_bigendian=big_endian, point_step=12, row_step=12 * len(data), data=data.tobytes(), is_dense=True)


RICH_DTYPE = np.dtype([("intensity", "u1"), ("ring", "<u2"), ("x", "<f8"), ("time", "<f8"),
                       ("y", "<f8"), ("z", "<f8"), ("flags", "i1")])


def rich_cloud(points: np.ndarray, frame_id: str, stamp, rows: int = 1) -> PointCloud2:
    """Cloud in another layout: float64 x/y/z at odd offsets between uint8/uint16/float64/int8 fields,
    organised into ``rows`` rows (the point count must be a multiple of rows)."""
    n = len(points)
    if n % rows:
        raise ValueError(f"{n} points do not fill {rows} rows; pass a multiple of rows")
    arr = np.zeros(n, dtype=RICH_DTYPE)
    arr["x"], arr["y"], arr["z"] = points[:, 0], points[:, 1], points[:, 2]
    arr["intensity"] = np.arange(n) % 256
    arr["ring"] = np.arange(n) % rows
    arr["time"] = np.linspace(0.0, 0.1, n)
    arr["flags"] = -1
    types = {"u1": PointField.UINT8, "u2": PointField.UINT16, "f8": PointField.FLOAT64, "i1": PointField.INT8}
    fields = [_field(name, RICH_DTYPE.fields[name][1], types[RICH_DTYPE.fields[name][0].str[1:]])
              for name in RICH_DTYPE.names]
    step = RICH_DTYPE.itemsize
    return PointCloud2(
        header=Header(frame_id=frame_id, stamp=stamp), height=rows, width=n // rows, fields=fields,
        is_bigendian=False, point_step=step, row_step=step * (n // rows), data=arr.tobytes(),
        is_dense=False)


def cloud_without_z(points: np.ndarray, frame_id: str, stamp) -> PointCloud2:
    """A cloud whose fields are x, y and intensity (no z)."""
    data = np.ascontiguousarray(points, dtype=np.float32)
    return PointCloud2(
        header=Header(frame_id=frame_id, stamp=stamp), height=1, width=len(data),
        fields=[_field("x", 0, PointField.FLOAT32), _field("y", 4, PointField.FLOAT32),
                _field("intensity", 8, PointField.FLOAT32)],
        is_bigendian=False, point_step=12, row_step=12 * len(data), data=data.tobytes(), is_dense=True)


@dataclass
class Oracle:
    """The steering quantities computed from the true geometry (eq. 7-11)."""

    points: int
    W: float
    D: float
    S: float
    side: int
    omega: float


def oracle_decision(points_base: np.ndarray, params: Dict[str, float]) -> Optional[Oracle]:
    """W, D, S, side and omega over the corridor's obstacle points; heights are exact (ground z = 0).
    params holds the LocalCorrector parameters (config/local_corrector.yaml). None: no obstacle."""
    x, y, h = (points_base[:, i].astype(float) for i in range(3))
    sel = ((x >= 0.0) & (x <= params["lookahead_distance"]) & (np.abs(y) <= params["corridor_half_width"])
           & (np.abs(h) >= params["min_obstacle_height"]))
    if sel.sum() < params["min_obstacle_points"]:
        return None
    xs, ys, hs = x[sel], y[sel], h[sel]
    W, D = float(ys.max() - ys.min()), float(xs.min())           # eq. 7, 8
    std = float(hs.std())
    S = 3.0 * (float(hs.mean()) - float(np.median(hs))) / std if std > 0 else 0.0  # eq. 9
    if abs(S) >= params["tau_skew"]:
        side = 1 if S > 0 else -1
    else:
        h_left = float(np.median(hs[ys >= 0])) if (ys >= 0).any() else 0.0
        h_right = float(np.median(hs[ys < 0])) if (ys < 0).any() else 0.0
        side = -1 if h_left > h_right else 1
    theta = math.atan2(W, D)                                      # eq. 10
    omega = side * min(params["omega_max"], params["omega_base"] * theta)  # eq. 11
    return Oracle(int(sel.sum()), W, D, S, side, omega)


_NUMPY_TO_FIELD = {"i1": PointField.INT8, "u1": PointField.UINT8, "i2": PointField.INT16,
                   "u2": PointField.UINT16, "i4": PointField.INT32, "u4": PointField.UINT32, "f4": PointField.FLOAT32,
                   "f8": PointField.FLOAT64}


def fields_cloud(fields: Dict[str, np.ndarray], frame_id: str, stamp, height: int = 1) -> PointCloud2:
    """Packs every field (name -> array of length n, any numeric type) in the given order into a
    little-endian PointCloud2 of height rows (organised when height > 1)."""
    dtype = np.dtype([(name, arr.dtype.newbyteorder("<")) for name, arr in fields.items()])
    n = len(next(iter(fields.values())))
    packed = np.zeros(n, dtype=dtype)
    for name, arr in fields.items():
        packed[name] = arr
    out_fields = [_field(name, dtype.fields[name][1], _NUMPY_TO_FIELD[dtype[name].str[1:]])
                  for name in dtype.names]
    width = n // height
    return PointCloud2(header=Header(frame_id=frame_id, stamp=stamp), height=height, width=width,
                       fields=out_fields, is_bigendian=False, point_step=dtype.itemsize,
                       row_step=dtype.itemsize * width, data=packed.tobytes(), is_dense=False)
