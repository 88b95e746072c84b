"""The one definition of what happened to the vehicle (ROS-free): its footprint on the terrain grid,
hazard entry, stuck, tipped over and goal reached.

The simulator (world.py) applies these rules online and publishes the events; the evaluation's metrics
(nanuk_evaluation.metrics, a package above this one) read the simulator's events for goal, stuck and
tipped, and apply the same footprint rule to the recorded ground-truth trajectory for hazard entry
(denser than the simulator's checks; both are unioned). The vehicle's footprint comes from the URDF
(nanuk_description.dimensions.vehicle_footprint_m), nowhere else.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .terrain import Terrain

HAZARD_ENTERED, HAZARD_EXITED = "HAZARD_ENTERED", "HAZARD_EXITED"
TIPPED_OVER, STUCK, GOAL_REACHED, RESET = "TIPPED_OVER", "STUCK", "GOAL_REACHED", "RESET"
COLLISION = "COLLISION"   # the vehicle's footprint started to overlap a moving body (detail "mover I NAME")
_MOVER_DETAIL = re.compile(r"mover (\d+)")
_HAZARD_DETAIL = re.compile(r"hazard (\d+)")


# ---- footprint cells --------------------------------------------------------------------------
def footprint_cells(terrain: Terrain, x, y, yaw, length_m: float, width_m: float,
                    chunk: int = 20000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every grid cell the length_m x width_m rectangle centred at (x, y) with heading yaw overlaps
    with positive area, for each pose: (pose index, row, col) arrays, cells outside the grid dropped.

    Exact (separating-axis test of each candidate cell square against the rectangle, strict
    inequalities: a cell that only shares an edge or a corner with the rectangle is not counted)."""
    x, y, yaw = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (x, y, yaw))
    res = terrain.resolution
    k = int(math.ceil(math.hypot(length_m, width_m) / res)) + 2          # candidate window, cells
    dc, dr = (a.ravel() for a in np.meshgrid(np.arange(k), np.arange(k)))
    out = ([], [], [])
    for s in range(0, len(x), chunk):
        px, py, pyaw = x[s:s + chunk], y[s:s + chunk], yaw[s:s + chunk]
        c, si = np.cos(pyaw), np.sin(pyaw)
        half_x = (abs(c) * length_m + abs(si) * width_m) / 2              # half extents of the bounding box
        half_y = (abs(si) * length_m + abs(c) * width_m) / 2
        c0 = np.floor((px - half_x - terrain.x_west) / res).astype(np.int64)
        r0 = np.floor((terrain.y_north - (py + half_y)) / res).astype(np.int64)
        cols, rows = c0[:, None] + dc, r0[:, None] + dr                    # [n, k*k]
        cx = terrain.x_west + (cols + 0.5) * res - px[:, None]            # cell centre relative to the pose
        cy = terrain.y_north - (rows + 0.5) * res - py[:, None]
        cell_half_uv = res / 2 * (abs(c) + abs(si))[:, None]              # the cell's half extent on u and v
        hit = ((np.abs(cx) < half_x[:, None] + res / 2) & (np.abs(cy) < half_y[:, None] + res / 2)
               & (np.abs(cx * c[:, None] + cy * si[:, None]) < length_m / 2 + cell_half_uv)
               & (np.abs(-cx * si[:, None] + cy * c[:, None]) < width_m / 2 + cell_half_uv)
               & (rows >= 0) & (rows < terrain.rows) & (cols >= 0) & (cols < terrain.cols))
        i, j = np.nonzero(hit)
        out[0].append(i + s)
        out[1].append(rows[i, j])
        out[2].append(cols[i, j])
    return tuple(np.concatenate(a) if a else np.zeros(0, np.int64) for a in out)


def densify_poses(x, y, yaw, max_step_m: float, reach_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses interpolated in between so that no point of a body reaching reach_m from its centre moves
    more than max_step_m from one pose to the next (a footprint check then misses no cell it swept)."""
    x, y, yaw = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (x, y, yaw))
    yaw = np.unwrap(yaw)
    if len(x) < 2:
        return x, y, yaw
    move = np.hypot(np.diff(x), np.diff(y)) + np.abs(np.diff(yaw)) * reach_m
    parts = np.maximum(1, np.ceil(move / max_step_m).astype(np.int64))
    u = np.concatenate([np.arange(n) / n + i for i, n in enumerate(parts)] + [[len(x) - 1.0]])
    idx = np.arange(len(x), dtype=np.float64)
    return np.interp(u, idx, x), np.interp(u, idx, y), np.interp(u, idx, yaw)


def hazards_touched(terrain: Terrain, labels: np.ndarray, x, y, yaw, length_m: float, width_m: float) -> set[int]:
    """Labels of the hazard regions any of the footprints (x, y, yaw arrays) overlaps."""
    _, r, c = footprint_cells(terrain, x, y, yaw, length_m, width_m)
    ids = labels[r, c]
    return set(np.unique(ids[ids > 0]).tolist())


# ---- stuck, tipped, goal ----------------------------------------------------------------------
@dataclass
class StuckRule:
    """STUCK: commanded to move but neither moved distance_m nor turned yaw_rad for time_s."""

    time_s: float = 5.0            # sim seconds without progress while commanded to move, s
    distance_m: float = 0.2        # progress = moving more than this (m) ...
    yaw_rad: float = 0.35          # ... or turning more than this (rad) since the last progress
    moving_cmd_mps: float = 0.05   # a command counts as "move" above this speed (m/s) or yaw rate (rad/s)


def stuck_check(anchor: tuple[float, float, float, float], t: float, x: float, y: float, yaw: float,
                v_cmd: float, w_cmd: float, rule: StuckRule) -> tuple[tuple[float, float, float, float], bool]:
    """One check of the stuck rule. anchor = (t, x, y, yaw) of the last progress (or of the last time the
    vehicle was not commanded to move). Returns the new anchor and whether the vehicle is stuck now."""
    t0, x0, y0, yaw0 = anchor
    moving_cmd = abs(v_cmd) > rule.moving_cmd_mps or abs(w_cmd) > rule.moving_cmd_mps
    dyaw = abs(math.atan2(math.sin(yaw - yaw0), math.cos(yaw - yaw0)))
    progressed = math.hypot(x - x0, y - y0) > rule.distance_m or dyaw > rule.yaw_rad
    if progressed or not moving_cmd:
        return (t, x, y, yaw), False
    return anchor, t - t0 >= rule.time_s


def is_tipped(tilt_rad: float, tip_over_deg: float) -> bool:
    """TIPPED_OVER: the body z axis is more than tip_over_deg from vertical."""
    return math.degrees(tilt_rad) > tip_over_deg


def at_goal(x: float, y: float, goal: tuple[float, float], tolerance_m: float) -> bool:
    """GOAL_REACHED: base_link within tolerance_m (horizontal) of the goal."""
    return math.hypot(x - goal[0], y - goal[1]) <= tolerance_m


# ---- a recorded trial's outcome from the simulator's events ----------------------------------
@dataclass
class Outcome:
    """What the simulator's events say about a trial (times relative to the trial's start, s)."""

    goal_time_s: float | None = None       # first GOAL_REACHED
    stuck_time_s: float | None = None      # first STUCK
    tipped_time_s: float | None = None     # first TIPPED_OVER
    hazards_entered: set[int] = field(default_factory=set)   # ids of HAZARD_ENTERED events
    collisions: int = 0                    # COLLISION events (contacts started with moving bodies)
    movers_hit: set[int] = field(default_factory=set)         # indices of the movers of those events


def entered_hazard_id(event: dict) -> int | None:
    """The hazard id a HAZARD_ENTERED event names (detail "hazard 3"), None for any other event."""
    m = _HAZARD_DETAIL.search(str(event.get("detail", ""))) if event.get("type") == HAZARD_ENTERED else None
    return int(m.group(1)) if m else None


def outcome_from_events(events: list[dict], t0: float) -> Outcome:
    """First goal / stuck / tipped time and the entered hazard ids of a recording's events
    ({"t": s, "type": ..., "detail": "hazard 3", ...}); t0 = the trial's start (s)."""
    o = Outcome()
    slot = {GOAL_REACHED: "goal_time_s", STUCK: "stuck_time_s", TIPPED_OVER: "tipped_time_s"}
    for e in sorted(events, key=lambda e: float(e["t"])):
        name = slot.get(e["type"])
        if name is not None and getattr(o, name) is None:
            setattr(o, name, float(e["t"]) - t0)
        elif e["type"] == HAZARD_ENTERED:
            h = entered_hazard_id(e)
            if h is not None:
                o.hazards_entered.add(h)
        elif e["type"] == COLLISION:
            o.collisions += 1
            m = _MOVER_DETAIL.search(str(e.get("detail", "")))
            if m:
                o.movers_hit.add(int(m.group(1)))
    return o
