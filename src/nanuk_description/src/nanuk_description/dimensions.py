"""The vehicle's dimensions, read from its URDF (ROS-free): the one source of the footprint, the wheel
geometry and the wheel limits.

The simulator (nanuk_sim: wheel speeds, footprint on the hazard mask, the terrains' way-around check),
the outcomes and metrics (footprint, route corridor) read them here; values a C++ node or a YAML file
holds (terrain_local_planner, lidar_local_corrector) are checked against them by
nanuk_bringup/test/test_vehicle_dimensions.py.
"""
from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

LOG = logging.getLogger(__name__)

URDF_PATH = Path(__file__).resolve().parents[2] / "urdf" / "nanuk.urdf"
WHEEL_JOINT_TYPES = ("continuous", "revolute")   # a wheel: a joint of these types whose link has a cylinder


@dataclass(frozen=True)
class VehicleDimensions:
    """What the URDF says about the vehicle's size and its wheels (base_link: x forward, y left)."""

    length_m: float               # footprint along x: extent of every link's visual, mirrored about base_link (m)
    width_m: float                # footprint along y, the same way (m)
    collision_length_m: float     # the same extent of the collision shapes (m)
    collision_width_m: float      # ... along y (m): what the simulator's physics holds (the tyres' cut spheres)
    wheel_radius_m: float         # tyre radius: the wheels' visual cylinders (m)
    track_m: float                # distance between the left and right wheel centres (m)
    wheelbase_m: float            # distance between the front and rear wheel centres (m)
    wheel_rate_limit_rps: float   # velocity limit of the wheel joints (rad/s)
    wheel_effort_limit_nm: float  # effort (torque) limit of the wheel joints (N m)

    @property
    def half_diagonal_m(self) -> float:
        """Radius of the circle about base_link that covers the footprint (m)."""
        return math.hypot(self.length_m / 2, self.width_m / 2)


def _rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF rpy (fixed-axis roll, pitch, yaw; rad) as a rotation matrix."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    """Translation and rotation of a URDF <origin> (identity when absent)."""
    if el is None:
        return np.zeros(3), np.eye(3)
    xyz = np.array([float(v) for v in el.get("xyz", "0 0 0").split()])
    rpy = tuple(float(v) for v in el.get("rpy", "0 0 0").split())
    return xyz, _rpy_matrix(rpy)


def _package_file(uri: str, urdf: Path) -> Path:
    """The file a URDF mesh's filename names: package://PKG/rest (PKG: the nearest directory above the URDF
    whose package.xml names it), file:///abs, or a path relative to the URDF's directory."""
    if uri.startswith("file://"):
        return Path(uri[len("file://"):])
    if not uri.startswith("package://"):
        return urdf.parent / uri
    pkg, _, rest = uri[len("package://"):].partition("/")
    for d in urdf.resolve().parents:
        manifest = d / "package.xml"
        if manifest.is_file() and ET.parse(manifest).getroot().findtext("name", "").strip() == pkg:
            return d / rest
    raise FileNotFoundError(f"vehicle URDF {urdf}: mesh {uri}: no directory above it holds package {pkg!r}")


def _mesh_bounds(geom: ET.Element, urdf: Path) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest corner (m) of a URDF <mesh>'s vertices (Wavefront OBJ), scaled."""
    mesh = geom.find("mesh")
    path = _package_file(mesh.get("filename", ""), urdf)
    if path.suffix.lower() != ".obj":
        raise ValueError(f"vehicle URDF {urdf}: mesh {path}: only Wavefront .obj meshes can be measured")
    if not path.is_file():
        raise FileNotFoundError(f"vehicle URDF {urdf}: mesh {path} not found")
    verts = np.array([[float(v) for v in line.split()[1:4]] for line in path.read_text().splitlines()
                      if line.startswith("v ")])
    if verts.size == 0:
        raise ValueError(f"vehicle URDF {urdf}: mesh {path} has no vertices")
    scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
    verts = verts * scale
    return verts.min(axis=0), verts.max(axis=0)


def _geometry_corners(geom: ET.Element, urdf: Path) -> np.ndarray | None:
    """Corners [8, 3] of the bounding box of a URDF <geometry> in its own frame (None: unknown shape)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    if geom.find("mesh") is not None:
        lo, hi = _mesh_bounds(geom, urdf)
        return np.where(signs < 0, lo, hi)
    if (box := geom.find("box")) is not None:
        half = np.array([float(v) for v in box.get("size").split()]) / 2
    elif (cyl := geom.find("cylinder")) is not None:   # axis along the shape's z
        r = float(cyl.get("radius"))
        half = np.array([r, r, float(cyl.get("length")) / 2])
    elif (sph := geom.find("sphere")) is not None:
        half = np.full(3, float(sph.get("radius")))
    else:
        return None
    return signs * half


class _Robot:
    """A parsed URDF: its links, and each link's pose in the root link's frame."""

    def __init__(self, path: Path) -> None:
        if not path.is_file():
            raise FileNotFoundError(f"vehicle URDF {path} not found; pass the path of nanuk_description/urdf/nanuk.urdf")
        self.path = path
        self.root = ET.parse(path).getroot()
        self.joints = {j.find("child").get("link"): j for j in self.root.findall("joint")}

    def link_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Translation and rotation of link `name` in the root link's frame."""
        joint = self.joints.get(name)
        if joint is None:
            return np.zeros(3), np.eye(3)
        t, R = _origin(joint.find("origin"))
        pt, pR = self.link_pose(joint.find("parent").get("link"))
        return pt + pR @ t, pR @ R

    def extent_m(self, shape: str) -> tuple[float, float]:
        """Length (x) and width (y) of the horizontal extent of every link's `shape` (visual or collision)
        geometry, mirrored about the root link so the rectangle is centred on it."""
        pts = []
        for link in self.root.findall("link"):
            lt, lR = self.link_pose(link.get("name"))
            for el in link.findall(shape):
                corners = _geometry_corners(el.find("geometry"), self.path)
                if corners is None:
                    continue
                vt, vR = _origin(el.find("origin"))
                pts.append((lt + lR @ vt) + (lR @ vR @ corners.T).T)
        if not pts:
            raise ValueError(f"vehicle URDF {self.path} has no box/cylinder/sphere {shape}: cannot tell its footprint")
        xy = np.abs(np.concatenate(pts)[:, :2])
        # to 0.1 mm: the URDF's rpy 1.5708 (not pi/2) would otherwise leave 1e-6 m of cylinder radius in y
        return round(2 * float(xy[:, 0].max()), 4), round(2 * float(xy[:, 1].max()), 4)

    def wheels(self) -> list[tuple[ET.Element, ET.Element]]:
        """(joint, link) of every wheel: a rotating joint whose child link has a cylinder visual."""
        links = {link.get("name"): link for link in self.root.findall("link")}
        out = []
        for child, joint in self.joints.items():
            link = links.get(child)
            if joint.get("type") in WHEEL_JOINT_TYPES and link is not None \
                    and link.find("visual/geometry/cylinder") is not None:
                out.append((joint, link))
        if not out:
            raise ValueError(f"vehicle URDF {self.path} has no wheel (a continuous joint with a cylinder link)")
        return out


def _one_value(values: list[float], what: str, path: Path) -> float:
    """The value every wheel shares; an error naming `what` when the wheels differ."""
    if max(values) - min(values) > 1e-9:
        raise ValueError(f"vehicle URDF {path}: the wheels' {what} differ ({values}); one value is expected")
    return values[0]


@lru_cache(maxsize=8)
def vehicle_footprint_m(urdf: str = str(URDF_PATH)) -> tuple[float, float]:
    """Length (along base_link x) and width (along y) of the vehicle's footprint (m): the horizontal
    extent of every link's VISUAL geometry (chassis box, tyre cylinders), mirrored about base_link so the
    rectangle is centred on it. Visuals, the real outline; the collision shapes the simulator's physics holds
    are measured by vehicle_dimensions() (collision_length_m, collision_width_m)."""
    return _Robot(Path(urdf)).extent_m("visual")


@lru_cache(maxsize=8)
def vehicle_dimensions(urdf: str = str(URDF_PATH)) -> VehicleDimensions:
    """The dimensions of the vehicle described by the URDF file `urdf`."""
    robot = _Robot(Path(urdf))
    wheels = robot.wheels()
    length, width = vehicle_footprint_m(urdf)
    collision_length, collision_width = robot.extent_m("collision")
    centres = np.array([robot.link_pose(link.get("name"))[0] for _, link in wheels])
    limits = [joint.find("limit") for joint, _ in wheels]
    if any(lim is None for lim in limits):
        raise ValueError(f"vehicle URDF {robot.path}: every wheel joint needs a <limit effort velocity>")
    dims = VehicleDimensions(
        length_m=length, width_m=width, collision_length_m=collision_length, collision_width_m=collision_width,
        wheel_radius_m=_one_value([float(link.find("visual/geometry/cylinder").get("radius")) for _, link in wheels],
                                  "radii", robot.path),
        track_m=float(centres[:, 1].max() - centres[:, 1].min()),
        wheelbase_m=float(centres[:, 0].max() - centres[:, 0].min()),
        wheel_rate_limit_rps=_one_value([float(lim.get("velocity")) for lim in limits], "velocity limits", robot.path),
        wheel_effort_limit_nm=_one_value([float(lim.get("effort")) for lim in limits], "effort limits", robot.path))
    LOG.debug("vehicle dimensions from %s: %s", robot.path, dims)
    return dims
