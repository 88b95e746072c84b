"""Moving bodies of the simulated world (ROS-free): walkers, a parked vehicle that leaves, a sliding gate.

Every mover is an upright box (length along its heading x, width y, height z; standing on the ground at its
centre) moved kinematically: world.py puts it in Bullet as a mass-0 body placed at each physics step (solid
for the vehicle), hands its box to the LiDAR (lidar.cast_boxes: analytic ray-box casts merged with the
terrain's by nearest range), and reports a COLLISION event when the vehicle's footprint overlaps it.

Kinds (sizes and speeds: MoverParams):
- walker: a person (0.5 m x 0.5 m x 1.7 m) pacing to and fro at 0.5-1.5 m/s along a path that crosses the
  route (the start-goal line) square to it within walker_angle_deg, from walker_reach_m on one side to the
  other; it starts at a seeded phase.
- parked: a vehicle-sized box (4.5 x 1.9 x 1.6 m) standing across the route until leave_s, then driving off
  along its heading at parked_speed_mps out of the route's corridor, where it stays.
- gate: a panel (0.15 m thick, 5 m wide, 1.2 m high) across the route that stands open (slid aside, off the
  route) until close_s, slides shut at gate_speed_mps, stays shut for closed_s, then slides open again.

Movers are polite: a mover does not move into the vehicle (a step that would bring its box within yield_m of
the vehicle's footprint is not taken, its clock waits), so every contact is the vehicle's doing; a walker
held longer than walker_turn_s turns back (no deadlock with a vehicle standing on its path).

A mover's spec is a JSON-able dict (Terrain.info["movers"], the GeoTIFF tag nanuk_movers), made from a seed:
the same seed gives the same movers and, with the same vehicle motion, the same poses.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

LOG = logging.getLogger(__name__)

WALKER, PARKED, GATE = "walker", "parked", "gate"
MOVER_KINDS = (WALKER, PARKED, GATE)
MODES = ("auto", "on", "off")   # CourseParams.movers / ~movers: the terrain's own | the default mix on any | none


@dataclass
class MoverParams:
    """The mix of moving bodies, their sizes (m), speeds (m/s) and times (sim s from the terrain's load).
    Every (low, high) pair is drawn uniformly per seed."""

    walkers: int = 2                        # walkers crossing the route (count)
    walker_size_m: tuple[float, float, float] = (0.5, 0.5, 1.7)   # length, width, height (m)
    walker_speed_mps: tuple[float, float] = (0.5, 1.5)            # walking speed (m/s)
    walker_reach_m: tuple[float, float] = (4.0, 7.0)              # the path reaches this far each side of the route (m)
    walker_angle_deg: float = 30.0          # the path crosses the route within this of square to it (deg)
    walker_turn_s: float = 2.0              # a walker held this long by the vehicle turns back (s)
    parked: int = 1                         # parked vehicles on the route (count, 0 or more)
    parked_size_m: tuple[float, float, float] = (4.5, 1.9, 1.6)   # length, width, height (m)
    parked_leave_s: tuple[float, float] = (-8.0, 8.0)   # leaves this long after the vehicle would reach it at
                                                       # nominal_speed_mps (s): found there, or just gone
    parked_speed_mps: float = 2.0           # speed when it drives off (m/s)
    parked_drive_m: float = 12.0            # how far it drives off along its heading (m)
    gates: int = 1                          # sliding gates across the route (count)
    gate_size_m: tuple[float, float, float] = (0.15, 5.0, 1.2)    # thickness (along the route), width, height (m)
    gate_close_s: tuple[float, float] = (2.0, 10.0)   # shuts this long before the vehicle would reach it (s)
    gate_closed_s: tuple[float, float] = (5.0, 15.0)  # stays shut this long (s)
    gate_speed_mps: float = 1.0             # sliding speed (m/s)
    nominal_speed_mps: float = 0.75         # the vehicle's cruise the timings assume (m/s, the adjuster's 0.8 less turns)
    end_clear_m: float = 7.0                # no mover's crossing within this of the start or the goal along the route (m)
    spacing_m: float = 6.0                  # crossings keep this far apart along the route (m)
    lateral_jitter_m: float = 0.5           # parked vehicle / gate centre off the route by up to this (m)
    yield_m: float = 0.3                    # a mover keeps this far from the vehicle's footprint (m)


# ---- generation -------------------------------------------------------------------------------------------
def generate(rng: np.random.Generator, start: tuple[float, float], goal: tuple[float, float],
             p: MoverParams | None = None) -> list[dict]:
    """Specs of p's mix of movers crossing the straight route start -> goal (map m), drawn from rng."""
    p = p or MoverParams()
    s0, g = np.asarray(start[:2], float), np.asarray(goal[:2], float)
    length = float(np.hypot(*(g - s0)))
    along = (g - s0) / max(length, 1e-9)
    left = np.array([-along[1], along[0]])
    heading = math.atan2(along[1], along[0])
    n = p.walkers + p.parked + p.gates
    lo, hi = p.end_clear_m, length - p.end_clear_m
    if n == 0:
        return []
    if hi - lo < (n - 1) * p.spacing_m:
        raise ValueError(f"movers: {n} crossings {p.spacing_m} m apart do not fit between {lo:.1f} and {hi:.1f} m "
                         f"of the {length:.1f} m route; lower MoverParams.spacing_m or the counts, or lengthen the course")
    # n crossings at least spacing_m apart: sorted uniform slack over the free length
    slack = np.sort(rng.uniform(0.0, (hi - lo) - (n - 1) * p.spacing_m, n))
    arcs = lo + slack + p.spacing_m * np.arange(n)
    kinds = [WALKER] * p.walkers + [PARKED] * p.parked + [GATE] * p.gates
    order = rng.permutation(n)
    specs: list[dict] = []
    for k, i in enumerate(order):
        kind, s = kinds[i], float(arcs[k])
        centre = s0 + along * s
        eta = s / p.nominal_speed_mps   # when the vehicle would get there (s)
        name = f"{kind} {len([m for m in specs if m['kind'] == kind])}"
        if kind == WALKER:
            reach = rng.uniform(*p.walker_reach_m)
            ang = heading + math.pi / 2 + math.radians(rng.uniform(-p.walker_angle_deg, p.walker_angle_deg))
            d = np.array([math.cos(ang), math.sin(ang)])
            a, b = centre - d * reach / abs(math.sin(ang - heading)), centre + d * reach / abs(math.sin(ang - heading))
            span = float(np.hypot(*(b - a)))
            specs.append(dict(kind=WALKER, name=name, size=list(p.walker_size_m), a=a.tolist(), b=b.tolist(),
                              speed=float(rng.uniform(*p.walker_speed_mps)), u0=float(rng.uniform(0.0, span)),
                              dir0=int(rng.choice([-1, 1])), turn_s=p.walker_turn_s, yield_m=p.yield_m))
        elif kind == PARKED:
            c = centre + left * rng.uniform(-p.lateral_jitter_m, p.lateral_jitter_m)
            yaw = heading + math.pi / 2 * float(rng.choice([-1, 1])) + math.radians(rng.uniform(-15, 15))
            leave = max(0.0, eta + rng.uniform(*p.parked_leave_s))
            end = c + p.parked_drive_m * np.array([math.cos(yaw), math.sin(yaw)])
            keys = [[0.0, *c, yaw], [leave, *c, yaw], [leave + p.parked_drive_m / p.parked_speed_mps, *end, yaw]]
            specs.append(dict(kind=PARKED, name=name, size=list(p.parked_size_m), keys=keys, yield_m=p.yield_m))
        else:
            thick, width, height = p.gate_size_m
            c = centre + left * rng.uniform(-p.lateral_jitter_m, p.lateral_jitter_m)
            side = float(rng.choice([-1, 1]))
            opened = c + left * side * (width + 0.5)   # slid aside: the panel clears the route by 0.5 m
            yaw = heading   # box x = thickness along the route, y = width across it
            slide = (width + 0.5) / p.gate_speed_mps
            t_close = max(0.0, eta - rng.uniform(*p.gate_close_s) - slide)
            t_open = t_close + slide + rng.uniform(*p.gate_closed_s)
            keys = [[0.0, *opened, yaw], [t_close, *opened, yaw], [t_close + slide, *c, yaw], [t_open, *c, yaw],
                    [t_open + slide, *opened, yaw]]
            specs.append(dict(kind=GATE, name=name, size=[thick, width, height], keys=keys, yield_m=p.yield_m))
    return specs


def specs_for(terrain, mode: str, seed: int, p: MoverParams | None = None) -> list[dict]:
    """The movers of a terrain under mode (MODES): auto = the terrain's own (Terrain.info["movers"]: kind
    `dynamic`, or a file that carries them), on = those, or else the default mix drawn from seed along the
    terrain's start-goal line, off = none."""
    if mode not in MODES:
        raise ValueError(f"movers mode must be one of {', '.join(MODES)}, got {mode!r} (auto: the terrain's own; "
                         "on: moving bodies on any terrain; off: none)")
    own = list(terrain.info.get("movers") or [])
    if mode == "off":
        return []
    if own or mode == "auto":
        return own
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 7707]))
    return generate(rng, terrain.start[:2], terrain.goal, p)


# ---- motion -----------------------------------------------------------------------------------------------
def boxes_overlap(c1, yaw1: float, half1, c2, yaw2: float, half2, grow: float = 0.0) -> bool:
    """Whether two rectangles (centre (x, y), yaw, half extents (hx, hy), m) overlap, the first grown by
    `grow` on every side (separating-axis test; touching is not overlapping)."""
    d = np.asarray(c2, float)[:2] - np.asarray(c1, float)[:2]
    h1 = (half1[0] + grow, half1[1] + grow)
    axes1 = ((math.cos(yaw1), math.sin(yaw1)), (-math.sin(yaw1), math.cos(yaw1)))
    axes2 = ((math.cos(yaw2), math.sin(yaw2)), (-math.sin(yaw2), math.cos(yaw2)))
    def radius(ax, axes, h) -> float:   # half extent of a rectangle projected on axis ax
        return h[0] * abs(ax[0] * axes[0][0] + ax[1] * axes[0][1]) + h[1] * abs(ax[0] * axes[1][0] + ax[1] * axes[1][1])

    for ax in axes1 + axes2:
        r1, r2 = radius(ax, axes1, h1), radius(ax, axes2, half2)
        if abs(d[0] * ax[0] + d[1] * ax[1]) >= r1 + r2:
            return False
    return True


class Mover:
    """One moving body: its spec, its own clock and pose (x, y m, yaw rad; z from the ground)."""

    def __init__(self, index: int, spec: dict) -> None:
        if spec.get("kind") not in MOVER_KINDS:
            raise ValueError(f"mover {index}: kind must be one of {', '.join(MOVER_KINDS)}, got {spec.get('kind')!r}")
        size = [float(v) for v in spec["size"]]
        if len(size) != 3 or min(size) <= 0:
            raise ValueError(f"mover {index}: size must be 3 positive lengths (m), got {spec['size']}")
        self.index, self.spec, self.kind = index, spec, spec["kind"]
        self.name = str(spec.get("name", f"{self.kind} {index}"))
        self.size = np.array(size)
        self.half = self.size / 2
        self.yield_m = float(spec.get("yield_m", 0.3))
        self.tau = 0.0          # own clock (s): stands still while the vehicle holds it
        self.held_s = 0.0       # how long it has been held (s)
        if self.kind == WALKER:
            self.a, self.b = np.asarray(spec["a"], float), np.asarray(spec["b"], float)
            self.span = float(np.hypot(*(self.b - self.a)))
            self.speed = float(spec["speed"])
            self.u = float(spec.get("u0", 0.0))
            self.dir = int(spec.get("dir0", 1))
            self.turn_s = float(spec.get("turn_s", 2.0))
        else:
            self.keys = np.asarray(spec["keys"], float)
            if self.keys.ndim != 2 or self.keys.shape[1] != 4 or np.any(np.diff(self.keys[:, 0]) < 0):
                raise ValueError(f"mover {index}: keys must be [t s, x m, y m, yaw rad] rows in time order")
        self.x, self.y, self.yaw = self._pose_at(self.tau, self.u if self.kind == WALKER else 0.0,
                                                 getattr(self, "dir", 1))

    def _pose_at(self, tau: float, u: float, direction: int) -> tuple[float, float, float]:
        if self.kind == WALKER:
            d = (self.b - self.a) / max(self.span, 1e-9)
            p = self.a + d * u
            return float(p[0]), float(p[1]), math.atan2(d[1], d[0]) if direction > 0 else math.atan2(-d[1], -d[0])
        k = self.keys
        if tau >= k[-1, 0]:
            return float(k[-1, 1]), float(k[-1, 2]), float(k[-1, 3])
        j = int(np.searchsorted(k[:, 0], tau, side="right"))
        j = max(1, j)
        t0, t1 = k[j - 1, 0], k[j, 0]
        w = 0.0 if t1 <= t0 else (tau - t0) / (t1 - t0)
        x = k[j - 1, 1] + w * (k[j, 1] - k[j - 1, 1])
        y = k[j - 1, 2] + w * (k[j, 2] - k[j - 1, 2])
        dyaw = math.atan2(math.sin(k[j, 3] - k[j - 1, 3]), math.cos(k[j, 3] - k[j - 1, 3]))
        return float(x), float(y), float(k[j - 1, 3] + w * dyaw)

    def step(self, dt: float, blocked) -> None:
        """Advance dt (s) unless the next pose is blocked(x, y, yaw, half, grow) (the vehicle is in the way)."""
        if self.kind == WALKER:
            u = self.u + self.dir * self.speed * dt
            if u > self.span or u < 0.0:
                self.dir = -self.dir
                u = min(max(u, 0.0), self.span)
            nxt = self._pose_at(0.0, u, self.dir)
            if blocked(*nxt, self.half, self.yield_m):
                self.held_s += dt
                if self.held_s >= self.turn_s:   # turn back: the vehicle stands on the path
                    self.dir, self.held_s = -self.dir, 0.0
                    self.yaw = self._pose_at(0.0, self.u, self.dir)[2]
                return
            self.u, self.held_s = u, 0.0
            self.x, self.y, self.yaw = nxt
            return
        nxt = self._pose_at(self.tau + dt, 0.0, 1)
        if (nxt != (self.x, self.y, self.yaw)) and blocked(*nxt, self.half, self.yield_m):
            self.held_s += dt
            return
        self.tau += dt
        self.held_s = 0.0
        self.x, self.y, self.yaw = nxt

    def box(self, ground_z: float) -> tuple[np.ndarray, float, np.ndarray]:
        """(centre xyz m, yaw rad, half extents m) with the box standing on ground_z."""
        return np.array([self.x, self.y, ground_z + self.half[2]]), self.yaw, self.half
