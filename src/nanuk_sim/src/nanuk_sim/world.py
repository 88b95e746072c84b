"""The headless Bullet world: terrain, vehicle, LiDAR, events (ROS-free; the node wraps it).

A pybullet DIRECT client for the physics world (terrain as a GEOM_HEIGHTFIELD + the vehicle) and a
ray world holding the same terrain as a triangle mesh (cell centres as vertices, the heightfield's own
sample points), cast by the LiDAR's ray caster (lidar.py: Embree, or a Bullet BVH mesh in a second
client). Bullet's heightfield ray test walks every triangle under the ray's bounding box and was 3-4x
slower here than the BVH mesh; the ray world also cannot see the vehicle, so the LiDAR never returns
points on its own body. Deterministic: fixed time step, one seeded RNG for the noise.
With `lidar_worker` the ray world lives in a worker process (scan_worker.py) and scans overlap physics.
Moving bodies (movers.py) are mass-0 boxes in the physics world placed at every step (solid for the vehicle),
cast analytically by the LiDAR beside the terrain mesh (lidar.cast_boxes), and checked against the vehicle's
footprint with the events (COLLISION, naming the body).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
from nanuk_description.dimensions import vehicle_footprint_m
from nav_geometry.angles import tilt_of_quaternion, yaw_of_quaternion

from .lidar import Lidar, LidarParams, TileCaster, make_caster
from . import outcomes
from .movers import Mover, boxes_overlap
from .outcomes import COLLISION, GOAL_REACHED, HAZARD_ENTERED, HAZARD_EXITED, RESET, STUCK, TIPPED_OVER  # noqa: F401
from .scan_worker import ScanWorker
from .terrain import Terrain
from .vehicle import BulletVehicle, CommandLimiter, VehicleParams, wheel_rates

LOG = logging.getLogger(__name__)


@dataclass
class SimParams:
    """Physics, command handling and event detection."""

    physics_rate_hz: float = 100.0     # fixed physics time step = 1 / physics_rate_hz, Hz
    solver_iterations: int = 20        # Bullet constraint solver iterations per step
    gravity_mps2: float = 9.81         # gravity, m/s^2
    cmd_timeout_s: float = 0.2         # the last cmd_vel is held this long (sim s), then zero: the base's own
                                       # watchdog (4 missed commands of the 20 Hz adjuster)
    goal_tolerance_m: float = 1.0      # GOAL_REACHED when base_link is this close (m, horizontal) to the goal
    tip_over_deg: float = 60.0         # TIPPED_OVER when body z is this far (deg) from vertical
    stuck_time_s: float = 5.0          # STUCK after this long (sim s) commanded to move without progress
    stuck_distance_m: float = 0.2      # progress = moving more than this (m) ...
    stuck_yaw_rad: float = 0.35        # ... or turning more than this (rad) since the last progress
    moving_cmd_mps: float = 0.05       # a command counts as "move" above this speed (m/s) or yaw rate (rad/s)
    event_rate_hz: float = 20.0        # hazard / stuck / goal checks per sim second, Hz
    # The footprint checked against the hazard mask is the vehicle's, from vehicle.urdf
    # (nanuk_description.dimensions): no parameter of its own, so simulator and metrics cannot disagree.
    seed: int = 0                      # seed of the LiDAR noise
    lidar_worker: bool = False         # cast scans in a worker process (scan_submit / scan_collect overlap physics)
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    lidar: LidarParams = field(default_factory=LidarParams)


@dataclass
class Event:
    """Something that happened in the simulation (sim time in seconds, map position)."""

    stamp: float
    type: str
    detail: str
    position: tuple[float, float, float]


class Simulation:
    """A terrain, a vehicle on it and its LiDAR; step() advances one fixed physics step."""

    def __init__(self, params: SimParams, pb=None) -> None:
        if pb is None:
            import pybullet as pb  # the workspace venv (env hook of nanuk_sim) provides it
        self.pb = pb
        self.p = params
        self.phys = pb.connect(pb.DIRECT)
        self.worker = ScanWorker(params.lidar) if params.lidar_worker else None
        self.caster = None if self.worker is not None else make_caster(params.lidar, pb)   # the ray world
        self._scan = None   # in-process scan of scan_submit() awaiting scan_collect()
        self.time = 0.0
        self.steps = 0
        self.terrain: Terrain | None = None
        self.tiles: TileStreamer | None = None   # the tiled world's streamer (None: one raster)
        self.vehicle: BulletVehicle | None = None
        self.lidar: Lidar | None = None
        self.limiter = CommandLimiter(params.vehicle)
        self.events: list[Event] = []
        self.movers: list[Mover] = []
        self.mover_bodies: list[int] = []
        self.touching: set[int] = set()

    # ---- set-up -------------------------------------------------------------------------------
    def load(self, terrain: Terrain, start: tuple[float, float, float], goal: tuple[float, float],
             seed: int | None = None, movers: list[dict] | None = None) -> None:
        """(Re)build both worlds on `terrain`, put the vehicle at `start` (x, y m, yaw rad) at rest; `movers`:
        specs of moving bodies (movers.py), their clocks starting now."""
        pb, p = self.pb, self.p
        for xy, what in ((start[:2], "start"), (goal, "goal")):
            outside = not (terrain.x_west <= xy[0] <= terrain.x_east and terrain.y_south <= xy[1] <= terrain.y_north)
            if outside or (getattr(terrain, "tiled", False) and not terrain.in_world(*xy)):
                raise ValueError(f"{what} ({xy[0]:.2f}, {xy[1]:.2f}) m is outside the terrain "
                                 f"x [{terrain.x_west:.1f}, {terrain.x_east:.1f}] "
                                 f"y [{terrain.y_south:.1f}, {terrain.y_north:.1f}]")
        if seed is not None:
            p.seed = int(seed)
        self.terrain, self.start, self.goal = terrain, tuple(start), tuple(goal)
        self.labels, _ = terrain.hazard_labels()
        self._hazard_clearance = self._clearance_grid(terrain, self.labels)
        pb.resetSimulation(physicsClientId=self.phys)
        pb.setGravity(0, 0, -p.gravity_mps2, physicsClientId=self.phys)
        pb.setPhysicsEngineParameter(fixedTimeStep=1.0 / p.physics_rate_hz, numSolverIterations=p.solver_iterations,
                                     deterministicOverlappingPairs=1, physicsClientId=self.phys)
        self.tiles = None
        if getattr(terrain, "tiled", False):   # a world at DEM scale: the tiles near the start now, more as it drives
            self._tiled_ray_world()
            self.tiles = TileStreamer(terrain, pb, self.phys, p.vehicle.ground_friction)
            self.tiles.update(start[0], start[1])
            self.caster.set_tiles(self.tiles.ray_tile_meshes())
            lo, hi = self.tiles.bounds()
            self.lidar = Lidar(p.lidar, np.random.default_rng(p.seed), self.caster)
            self.lidar.set_bounds(lo, hi)
        else:
            self._add_heightfield(terrain)
            lo = [terrain.x_west, terrain.y_south, float(terrain.height.min()) - 0.05]
            hi = [terrain.x_east, terrain.y_north, float(terrain.height.max()) + 0.05]
            verts, tris = terrain.mesh()
            if isinstance(self.caster, TileCaster):   # a one-raster world after a tiled one
                self.caster.close()
                self.caster = make_caster(p.lidar, pb)
            self.lidar = Lidar(p.lidar, np.random.default_rng(p.seed), self.caster)
            self.lidar.set_bounds(lo, hi)
            if self.worker is not None:
                self.worker.load(verts, tris, lo, hi, p.seed)
            else:
                self.caster.load(verts, tris)
        self._scan = None
        self.vehicle = BulletVehicle(pb, self.phys, p.vehicle)
        self._add_movers(movers or [])
        self.reset_vehicle(start)
        self.events.append(Event(self.time, RESET, f"terrain {terrain.source} seed {p.seed}", self.position()))

    def _add_movers(self, specs: list[dict]) -> None:
        pb = self.pb
        self.movers = [Mover(i, s) for i, s in enumerate(specs)]
        self.mover_bodies = []
        for m in self.movers:
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=m.half.tolist(), physicsClientId=self.phys)
            body = pb.createMultiBody(0, shape, basePosition=self._mover_box(m)[0].tolist(), physicsClientId=self.phys)
            self.mover_bodies.append(body)
        self.touching: set[int] = set()
        self._place_movers()

    def _mover_box(self, m: Mover) -> tuple[np.ndarray, float, np.ndarray]:
        """Mover m's box standing on the terrain: its bottom at the lowest ground under its centre and
        corners, less 2 cm (no gap under it on rough ground)."""
        c, s = math.cos(m.yaw), math.sin(m.yaw)
        hx, hy = m.half[0], m.half[1]
        xs = m.x + np.array([0.0, hx, hx, -hx, -hx]) * c - np.array([0.0, hy, -hy, hy, -hy]) * s
        ys = m.y + np.array([0.0, hx, hx, -hx, -hx]) * s + np.array([0.0, hy, -hy, hy, -hy]) * c
        return m.box(float(self.terrain.height_at(xs, ys).min()) - 0.02)

    def _place_movers(self) -> None:
        pb = self.pb
        for m, body in zip(self.movers, self.mover_bodies):
            centre, yaw, _ = self._mover_box(m)
            pb.resetBasePositionAndOrientation(body, centre.tolist(), [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)],
                                               physicsClientId=self.phys)

    def mover_boxes(self) -> list[tuple[np.ndarray, float, np.ndarray]]:
        """Every mover's box now: (centre xyz m, yaw rad, half extents m), in map (ground truth)."""
        return [self._mover_box(m) for m in self.movers]

    def _vehicle_rect(self) -> tuple[np.ndarray, float, tuple[float, float]]:
        pos, quat, _, _ = self.vehicle.state()
        length, width = vehicle_footprint_m(self.p.vehicle.urdf)
        return pos[:2], yaw_of_quaternion(*quat), (length / 2, width / 2)

    def _step_movers(self) -> None:
        if not self.movers:
            return
        vxy, vyaw, vhalf = self._vehicle_rect()

        def blocked(x: float, y: float, yaw: float, half: np.ndarray, grow: float) -> bool:
            return boxes_overlap((x, y), yaw, half[:2], vxy, vyaw, vhalf, grow)

        for m in self.movers:
            m.step(self.dt, blocked)
        self._place_movers()

    def movers_touching(self) -> set[int]:
        """Indices of the movers in contact with the vehicle now: the box overlaps the vehicle's footprint
        (2-D, the URDF's) or Bullet reports a contact between the two bodies (solid: the body may stop the
        vehicle before the footprints overlap)."""
        if not self.movers:
            return set()
        vxy, vyaw, vhalf = self._vehicle_rect()
        return {m.index for m, body in zip(self.movers, self.mover_bodies)
                if boxes_overlap((m.x, m.y), m.yaw, m.half[:2], vxy, vyaw, vhalf)
                or self.pb.getContactPoints(self.vehicle.body, body, physicsClientId=self.phys)}

    def _add_heightfield(self, t: Terrain) -> None:
        pb = self.pb
        data, n_x, n_y, centre = t.bullet_heightfield()
        shape = pb.createCollisionShape(pb.GEOM_HEIGHTFIELD, meshScale=[t.resolution, t.resolution, 1.0],
                                        heightfieldData=data, numHeightfieldRows=n_x, numHeightfieldColumns=n_y,
                                        physicsClientId=self.phys)
        self.ground = pb.createMultiBody(0, shape, basePosition=centre, physicsClientId=self.phys)
        pb.changeDynamics(self.ground, -1, lateralFriction=self.p.vehicle.ground_friction, physicsClientId=self.phys)

    def reset_vehicle(self, start: tuple[float, float, float]) -> None:
        """Vehicle at rest at start, wheels just above the highest ground under its footprint."""
        x, y, yaw = start
        fx, fy = self._footprint_xy(np.array([x, y]), yaw)
        ground = float(self.terrain.height_at(fx, fy).max())
        self.vehicle.place(x, y, yaw, ground)
        self.limiter.reset()
        self.cmd = (0.0, 0.0)
        self.cmd_time = -math.inf
        self.applied = (0.0, 0.0)
        self.rates = (0.0, 0.0)
        self.vehicle.drive(0.0, 0.0)
        self.inside: set[int] = set()
        self.tipped = self.goal_reached = self.stuck = False
        self.anchor = (self.time, x, y, yaw)
        self.next_scan = self.time
        self.next_event = self.time

    # ---- running ------------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        return 1.0 / self.p.physics_rate_hz

    def set_command(self, v: float, omega: float) -> None:
        """A cmd_vel (m/s, rad/s; positive omega = left) received now (held cmd_timeout_s)."""
        self.cmd = (float(v) if math.isfinite(v) else 0.0, float(omega) if math.isfinite(omega) else 0.0)
        self.cmd_time = self.time

    def step(self) -> None:
        """One physics step: command limits -> wheel motors -> Bullet step -> events."""
        fresh = self.time - self.cmd_time <= self.p.cmd_timeout_s
        v_cmd, w_cmd = self.cmd if fresh else (0.0, 0.0)
        self.applied = self.limiter.step(v_cmd, w_cmd, self.dt)
        rates = wheel_rates(*self.applied, self.p.vehicle)
        if rates != self.rates:
            self.vehicle.drive(*rates)
            self.rates = rates
        self.vehicle.assist_yaw(self.applied[1], self.dt)
        self._step_movers()
        self.pb.stepSimulation(physicsClientId=self.phys)
        self.vehicle.stepped()
        self.steps += 1
        self.time = self.steps * self.dt   # never reset: /clock stays monotonic across resets
        if self.time + 1e-9 >= self.next_event:
            self.next_event += 1.0 / self.p.event_rate_hz
            self._check_events(v_cmd, w_cmd)

    def scan_due(self) -> bool:
        """True when the LiDAR should fire (rate_hz of sim time); advances the schedule."""
        if self.time + 1e-9 >= self.next_scan:
            self.next_scan += 1.0 / self.p.lidar.rate_hz
            return True
        return False

    def scan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points [n, 3] in the lidar frame, intensity [n], ring [n], from the pose now."""
        self.scan_submit()
        return self.scan_collect()

    def scan_submit(self) -> None:
        """Start a scan from the pose now (in the worker, if any: the caller may go on stepping)."""
        pos, quat, _, _ = self.vehicle.state()
        boxes = self.mover_boxes()
        if self.worker is not None:
            self.worker.submit(pos, self.vehicle.rotation(), boxes)
        elif self._scan is not None:
            raise RuntimeError("a scan is already in flight: scan_collect() it first")
        else:
            self._scan = self.lidar.scan(pos, self.vehicle.rotation(), boxes)

    def scan_pending(self) -> bool:
        return self.worker.pending if self.worker is not None else self._scan is not None

    def scan_ready(self) -> bool:
        """True when the scan in flight can be collected without waiting."""
        return self.worker.ready() if self.worker is not None else self._scan is not None

    def scan_collect(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scan of the last scan_submit() (waits for the worker)."""
        if self.worker is not None:
            return self.worker.collect()
        if self._scan is None:
            raise RuntimeError("no scan in flight")
        out, self._scan = self._scan, None
        return out

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """base_link position (m) and quaternion (x, y, z, w) in map."""
        pos, quat, _, _ = self.vehicle.state()
        return pos, quat

    def twist_body(self) -> tuple[np.ndarray, np.ndarray]:
        """Linear (m/s) and angular (rad/s) velocity of base_link in base_link axes."""
        _, _, lin, ang = self.vehicle.state()
        R = self.vehicle.rotation()
        return R.T @ lin, R.T @ ang

    def position(self) -> tuple[float, float, float]:
        if self.vehicle is None:
            return (0.0, 0.0, 0.0)
        return tuple(float(v) for v in self.vehicle.state()[0])

    def take_events(self) -> list[Event]:
        out, self.events = self.events, []
        return out

    # ---- events -------------------------------------------------------------------------------
    def _footprint_cells(self, xy: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows, columns of every terrain cell the vehicle's footprint (from its URDF) overlaps."""
        length, width = vehicle_footprint_m(self.p.vehicle.urdf)
        _, r, c = outcomes.footprint_cells(self.terrain, xy[0], xy[1], yaw, length, width)
        return r, c

    def _footprint_xy(self, xy: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Map x, y of the centres of the cells under the footprint (their heights are the grid's own)."""
        r, c = self._footprint_cells(xy, yaw)
        xs, ys = self.terrain.cell_centres()
        return xs[c], ys[r]

    @staticmethod
    def _clearance_grid(terrain: Terrain, labels: np.ndarray) -> np.ndarray | None:
        """Distance (m) from each cell centre to the nearest hazard cell centre (inf without hazards);
        hazards_under's exact shortcut far from every hazard. None for a tiled world (no shortcut)."""
        if getattr(terrain, "tiled", False):
            return None
        if not labels.any():
            return np.full(labels.shape, np.inf)
        from scipy import ndimage
        return ndimage.distance_transform_edt(labels == 0, sampling=terrain.resolution)

    def _far_from_hazards(self, x: float, y: float) -> bool:
        """True when no cell the footprint can overlap at (x, y) is a hazard, whatever the heading: the
        nearest hazard cell centre is further than any footprint cell centre can be (exact, not a guess:
        footprint_cells only returns cells whose centres are within half the bounding box plus half a
        cell of the pose on each axis, i.e. within `reach` below)."""
        t = self.terrain
        if self._hazard_clearance is None:
            return False
        r = int(math.floor((t.y_north - y) / t.resolution))
        c = int(math.floor((x - t.x_west) / t.resolution))
        if not (0 <= r < t.rows and 0 <= c < t.cols):
            return False
        length, width = vehicle_footprint_m(self.p.vehicle.urdf)
        diag = math.hypot(length, width)
        # footprint cell centres lie within diag/2 + res/2 of the pose on each axis; the pose lies within
        # res * sqrt(2) / 2 of its own cell's centre; one more cell of slack for rounding
        reach = math.sqrt(2.0) * (diag / 2 + t.resolution / 2) + t.resolution * (math.sqrt(2.0) / 2 + 1.0)
        return bool(self._hazard_clearance[r, c] > reach)

    def hazards_under(self) -> set[int]:
        """Labels of the hazard regions the vehicle footprint overlaps now."""
        pos, quat, _, _ = self.vehicle.state()
        if self._far_from_hazards(float(pos[0]), float(pos[1])):
            return set()
        r, c = self._footprint_cells(pos[:2], yaw_of_quaternion(*quat))
        ids = self.labels[r, c]
        return set(int(i) for i in np.unique(ids[ids > 0]))

    def _tiled_ray_world(self) -> None:
        """A tiled world casts in this process, one caster per tile (lidar.TileCaster): the worker process
        holds one mesh, and reloading it whole at every new tile is what the tiles avoid."""
        if self.worker is not None:
            LOG.info("tiled world: the LiDAR casts in the simulator's process (lidar_worker is for one-raster worlds)")
            self.worker.close()
            self.worker = None
        if not isinstance(self.caster, TileCaster):
            if self.caster is not None:
                self.caster.close()
            self.caster = TileCaster(self.p.lidar, self.pb)

    def _stream_tiles(self, x: float, y: float) -> None:
        """Tiled world: move the physics window if due; load the ray-world tiles that came within the load
        radius and drop those left behind."""
        if not self.tiles.update(x, y):
            return
        self.caster.set_tiles(self.tiles.ray_tile_meshes())
        self.lidar.set_bounds(*self.tiles.bounds())

    def _check_events(self, v_cmd: float, w_cmd: float) -> None:
        pos, quat, _, _ = self.vehicle.state()
        if self.tiles is not None:
            self._stream_tiles(float(pos[0]), float(pos[1]))
        here = tuple(float(v) for v in pos)
        now = self.hazards_under()
        for i in sorted(now - self.inside):
            self.events.append(Event(self.time, HAZARD_ENTERED, f"hazard {i}", here))
        for i in sorted(self.inside - now):
            self.events.append(Event(self.time, HAZARD_EXITED, f"hazard {i}", here))
        self.inside = now
        touching = self.movers_touching()
        for i in sorted(touching - self.touching):
            m = self.movers[i]
            self.events.append(Event(self.time, COLLISION, f"mover {i} {m.name}", here))
        self.touching = touching
        tilt = tilt_of_quaternion(*quat)
        if not self.tipped and outcomes.is_tipped(tilt, self.p.tip_over_deg):
            self.tipped = True
            self.events.append(Event(self.time, TIPPED_OVER, f"tilt {math.degrees(tilt):.0f} deg", here))
        if not self.goal_reached and outcomes.at_goal(pos[0], pos[1], self.goal, self.p.goal_tolerance_m):
            self.goal_reached = True
            d_goal = math.hypot(pos[0] - self.goal[0], pos[1] - self.goal[1])
            self.events.append(Event(self.time, GOAL_REACHED, f"{d_goal:.2f} m from the goal", here))
        self._check_stuck(pos, yaw_of_quaternion(*quat), v_cmd, w_cmd, here)

    def _check_stuck(self, pos: np.ndarray, yaw: float, v_cmd: float, w_cmd: float, here) -> None:
        p = self.p
        rule = outcomes.StuckRule(p.stuck_time_s, p.stuck_distance_m, p.stuck_yaw_rad, p.moving_cmd_mps)
        t0 = self.anchor[0]
        self.anchor, stuck_now = outcomes.stuck_check(self.anchor, self.time, float(pos[0]), float(pos[1]), yaw,
                                                      v_cmd, w_cmd, rule)
        if stuck_now and not self.stuck:
            self.events.append(Event(self.time, STUCK, f"no progress for {self.time - t0:.1f} s", here))
        self.stuck = stuck_now

    def close(self) -> None:
        if self.worker is not None:
            self.worker.close()
        if self.caster is not None:
            self.caster.close()
        try:
            self.pb.disconnect(physicsClientId=self.phys)
        except Exception:  # already gone  # noqa: BLE001
            pass



class TileStreamer:
    """The tiled world (tiles.TiledTerrain) near the vehicle.

    Ray world: one triangle mesh of the corridor tiles whose square comes within load_radius_m of the vehicle,
    rebuilt when that set changes; a tile is dropped once further than load_radius_m + tile_m / 2 (hysteresis).
    Physics: ONE heightfield of physics_cells x physics_cells samples on the global lattice, its data replaced
    in place (pybullet replaceHeightfieldIndex) and the body moved when the vehicle is more than a quarter of
    the window from its centre. A pybullet heightfield costs about 1 kB per sample and a removed one's memory
    is not given back (measured: 12 tiles of 257 x 257 samples took 900 MB, and removing them freed ~10 %), so
    one window reused is what keeps the physics world's memory constant. The window's samples are the
    lattice's own cell centres, so the ground under the wheels is the same before and after a move. The shape
    is created with the terrain's height bounds in two samples: Bullet keeps the range (its AABB and local
    origin) of the creation data, and every window's heights lie inside it."""

    def __init__(self, terrain, pb, client: int, friction: float) -> None:
        self.terrain, self.pb, self.client, self.friction = terrain, pb, client, float(friction)
        self.radius = float(terrain.settings.load_radius_m)
        self.cells = int(terrain.settings.physics_cells) | 1     # odd: the vehicle's cell at the centre
        self.lo_z, self.hi_z = terrain.height_bounds()
        self.ray_tiles: set[tuple[int, int]] = set()
        self.reloads = -1          # ray-world rebuilds after the first
        self.loads = self.drops = self.moves = 0
        self.origin: tuple[int, int] | None = None                # global (row, col) of the window's first sample
        self._last: tuple[float, float] | None = None
        data = np.full(self.cells * self.cells, self.lo_z, np.float32)   # Bullet's range: [lo_z, hi_z]
        data[1] = self.hi_z
        self.shape = pb.createCollisionShape(pb.GEOM_HEIGHTFIELD, meshScale=[terrain.resolution, terrain.resolution, 1.0],
                                             heightfieldData=data, numHeightfieldRows=self.cells,
                                             numHeightfieldColumns=self.cells, physicsClientId=client)
        self.ground = pb.createMultiBody(0, self.shape, basePosition=[0.0, 0.0, (self.lo_z + self.hi_z) / 2],
                                         physicsClientId=client)
        pb.changeDynamics(self.ground, -1, lateralFriction=self.friction, physicsClientId=client)

    def update(self, x: float, y: float, min_move_m: float = 0.5) -> bool:
        """Move the physics window if due, load / drop ray-world tiles for a vehicle at (x, y) (m); True when
        the ray world's tiles changed. The tile set is not checked again within min_move_m of the last check."""
        self._physics(x, y)
        if self._last is not None and math.hypot(x - self._last[0], y - self._last[1]) < min_move_m:
            return False
        self._last = (x, y)
        t = self.terrain
        want = t.tiles_around(x, y, self.radius)
        keep = t.tiles_around(x, y, self.radius + t.n * t.resolution / 2)
        gone, new = {k for k in self.ray_tiles if k not in keep}, want - self.ray_tiles
        if not gone and not new:
            return False
        self.ray_tiles = (self.ray_tiles - gone) | new
        self.drops += len(gone)
        self.loads += len(new)
        self.reloads += 1
        LOG.debug("tiles: %d in the ray world at (%.1f, %.1f) (%d loads, %d drops)", len(self.ray_tiles), x, y,
                  self.loads, self.drops)
        return True

    def _physics(self, x: float, y: float) -> None:
        t, half = self.terrain, self.cells // 2
        r = int(math.floor((t.y_north - y) / t.resolution))
        c = int(math.floor((x - t.x_west) / t.resolution))
        if self.origin is not None:
            dr, dc = r - (self.origin[0] + half), c - (self.origin[1] + half)
            if max(abs(dr), abs(dc)) <= self.cells // 4:
                return
        self.origin = (r - half, c - half)
        h = t.heights_window(self.origin[0], self.origin[1], self.cells, self.cells)
        if h.min() < self.lo_z or h.max() > self.hi_z:
            raise ValueError(f"terrain heights [{h.min():.2f}, {h.max():.2f}] m outside the physics window's "
                             f"bounds [{self.lo_z:.2f}, {self.hi_z:.2f}] m")
        pb = self.pb
        pb.createCollisionShape(pb.GEOM_HEIGHTFIELD, meshScale=[t.resolution, t.resolution, 1.0],
                                heightfieldData=np.ascontiguousarray(np.flipud(h), np.float32).ravel(),
                                numHeightfieldRows=self.cells, numHeightfieldColumns=self.cells,
                                replaceHeightfieldIndex=self.shape, physicsClientId=self.client)
        cx = t.x_west + (self.origin[1] + half + 0.5) * t.resolution
        cy = t.y_north - (self.origin[0] + half + 0.5) * t.resolution
        pb.resetBasePositionAndOrientation(self.ground, [cx, cy, (self.lo_z + self.hi_z) / 2], [0.0, 0.0, 0.0, 1.0],
                                           physicsClientId=self.client)
        self.moves += 1

    def loaded(self) -> set[tuple[int, int]]:
        return set(self.ray_tiles)

    def ray_tile_meshes(self) -> dict:
        """Loaded tile -> a function giving its mesh (lidar.TileCaster.set_tiles)."""
        t = self.terrain
        return {key: (lambda key=key: t.tile_mesh(t.tile(*key))) for key in self.ray_tiles}

    def bounds(self) -> tuple[list[float], list[float]]:
        """The box (m) holding the loaded tiles (Lidar.set_bounds)."""
        t = self.terrain
        if not self.ray_tiles:
            raise ValueError("no tile of the tiled world lies within the load radius of the vehicle")
        boxes = np.array([t.tile_box(*k) for k in self.ray_tiles])
        hs = [t.tile(*k).height for k in self.ray_tiles]
        r = t.resolution   # a tile's mesh reaches half a cell past its box (its neighbours' first samples)
        return ([float(boxes[:, 0].min()) - r, float(boxes[:, 1].min()) - r, min(float(h.min()) for h in hs) - 0.05],
                [float(boxes[:, 2].max()) + r, float(boxes[:, 3].max()) + r, max(float(h.max()) for h in hs) + 0.05])
