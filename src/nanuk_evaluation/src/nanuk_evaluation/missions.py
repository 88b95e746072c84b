"""Waypoint missions on DEM bundles (issue 20, item 4): `scripts/evaluate --missions FILE|N`.

A mission is a start and waypoints on a cost-map bundle. Before it runs, the DEM planner's own A* (straightened,
as the planner node plans) joins start and waypoints into the mission's route; the simulator's tiled world
(nanuk_sim.tiles) is cut along that route, with the sub-DEM hazards of the trials and none near a waypoint. The
run is mission_stack.launch (sim_stack.launch + the mission node) under the trials' machinery (evaluation.run_launch:
the reused master, the teardown, Dask): trial_recorder --mission records the ground truth and ends with the
mission's result, and run_mission (nanuk_mission's client) sends the waypoints. Scoring: evaluation's metrics on
the whole route, plus mission_figures (completion, interventions, ratios, the map-frame error at each waypoint).

Missions come from a file (load_missions: YAML or JSON, a list of {bundle, start, waypoints, ...}) or are
generated (generate_missions: N missions of a length range over the given bundles, a pure function of the seed).
"""
from __future__ import annotations

import csv
import json
import logging
import math
import re
import subprocess
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from nanuk_evaluation.evaluation import (DEFAULT_ODOMETRY, RunParams, launch_command, recorder_command, run_launch,
                                         node_command)
from nanuk_evaluation.metrics import Trajectory, evaluate_trial, localisation_error

LOG = logging.getLogger(__name__)

MISSION_TOLERANCE_M = 2.0      # waypoint arrival radius of generated missions and the default of files (m)
LENGTH_RANGE_M = (500.0, 2000.0)   # route length of generated missions (m): the issue's 0.5-2 km
LEGS = (2, 4)                  # waypoints per generated mission (inclusive range)
EDGE_SHARE = 0.85              # generated points stay within this share of the bundle's radius
ATTEMPTS = 400                 # tries to draw one generated mission before giving up
REPLAN_GAP_S = 1.0             # a global_path this long (sim s) after the latest goal is a replan, not the goal's
BLOCKED = 3                    # LocalPlannerState.BLOCKED
# The tiled world's corridor along the route (m): the trials' 24 m left a replan round what the LiDAR saw room for
# 12 m each side, and a 1.2 km mission's replan took the vehicle 23 m off the route, out of the world (seed 1001).
WORLD_WIDTH_M = 48.0
RSS_WARM_UP_M = 100.0          # the simulator's RSS growth is measured from the first sample after this much driving
SIM_END_OUTCOMES = {"TIPPED_OVER": "tipped", "STUCK": "stuck", "TIME_LIMIT": "time_limit",
                    "WALL_TIMEOUT": "wall_timeout", "SHUTDOWN": "shutdown"}   # recorder ends without a mission result


class MissionError(ValueError):
    """A mission that cannot be run (missing bundle, malformed file, waypoint off the bundle): names the problem."""


@dataclass(frozen=True)
class MissionSpec:
    """One mission: a start and waypoints in the bundle's map frame (m), a seed for the hazards and sensors."""

    bundle: str                                   # the bundle's folder (absolute)
    start: tuple[float, float]                    # map x, y (m)
    waypoints: tuple[tuple[float, float], ...]    # map x, y (m), visited in order
    seed: int
    name: str
    method: str = "fused"
    tolerance_m: float = MISSION_TOLERANCE_M      # arrival radius of every waypoint (m)
    odometry: str = DEFAULT_ODOMETRY
    record_bag: bool = False
    # The DEM route through start and waypoints (map m) and each leg's length (m), planned where the spec is made:
    # a Dask worker started by a process that imported dem_global_planner may not import its A* binding (the
    # devel space's package __init__ puts the source folder first on sys.path, which the worker inherits).
    route: tuple[tuple[float, float], ...] = ()
    leg_m: tuple[float, ...] = ()

    @property
    def terrain(self) -> str:
        return f"bundle:{self.bundle}"

    @property
    def key(self) -> str:
        suffix = "" if self.odometry == DEFAULT_ODOMETRY else f"__{self.odometry}"
        return f"mission-{self.name}__{Path(self.bundle).name}__s{self.seed}__{self.method}{suffix}"

    def run(self, trial_dir: Path, rp: RunParams) -> dict:
        """The task's entry point (dispatch.run_trial_task)."""
        return run_mission(self, trial_dir, rp)


# ---- routes ------------------------------------------------------------------------------------------------------
def open_bundle(directory: str | Path):
    """dem_global_planner's Bundle of a folder; MissionError naming it when it is missing or not a bundle."""
    from dem_global_planner.bundle import load_bundle
    from dem_global_planner.errors import DemError
    if not Path(directory).is_dir():
        raise MissionError(f"bundle {directory} does not exist (make one with preprocess_dem)")
    try:
        return load_bundle(directory)
    except DemError as exc:
        raise MissionError(str(exc)) from None


def plan_route(bundle, points: list[tuple[float, float]], cost_weight: float = 1.0) -> tuple[np.ndarray, list[float]]:
    """The DEM planner's route through points (map m): A* per leg, straightened as the planner node does; the
    joined polyline [n, 2] and each leg's length (m). MissionError naming the leg when a point is unusable."""
    from dem_global_planner.errors import PlanError
    from dem_global_planner.planning import Point, plan_on_bundle
    parts, lengths = [], []
    for i, (a, b) in enumerate(zip(points[:-1], points[1:])):
        try:
            res = plan_on_bundle(bundle, Point("map", *a), Point("map", *b), cost_weight=cost_weight, straighten=True)
        except PlanError as exc:
            raise MissionError(f"leg {i} (to waypoint {i}): {exc}") from None
        xy = np.array(res.path_xy, dtype=np.float64)
        xy[0], xy[-1] = a, b   # the cell centres, but the exact points at the ends
        parts.append(xy if i == 0 else xy[1:])
        lengths.append(float(np.hypot(*np.diff(xy, axis=0).T).sum()))
    return np.vstack(parts), lengths


def polyline_length(xy: np.ndarray) -> float:
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0


# ---- missions from a file ----------------------------------------------------------------------------------------
def load_missions(path: str | Path, method: str = "fused", first_seed: int = 0) -> list[MissionSpec]:
    """Missions of a YAML or JSON file: a list (or {missions: [...]}) of {bundle: DIR, start: P, waypoints: [P, ...]
    or a waypoint FILE (GeoJSON, GPX, CSV), name, seed, tolerance_m}; P is [x, y] in map metres or {lat, lon} in
    degrees. Relative paths are from the current folder, else the file's. MissionError names the entry and the
    problem; every waypoint is checked on its bundle (inside, traversable, reachable)."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise MissionError(f"cannot read missions file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise MissionError(f"{path} is not YAML/JSON: {exc}") from None
    entries = doc.get("missions") if isinstance(doc, dict) else doc
    if not isinstance(entries, list) or not entries:
        raise MissionError(f"{path}: expected a list of missions (or missions: [...]), each {{bundle, start, "
                           "waypoints}}")
    specs = [_mission_entry(e, i, path, method, first_seed) for i, e in enumerate(entries)]
    names = [s.name for s in specs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise MissionError(f"{path}: mission names {dup} are used twice (give each its own name)")
    return specs


def _mission_entry(e, i: int, path: Path, method: str, first_seed: int) -> MissionSpec:
    where = f"{path}: mission {i}"
    if not isinstance(e, dict):
        raise MissionError(f"{where}: expected a mapping with bundle, start and waypoints, got {type(e).__name__}")
    missing = [k for k in ("bundle", "start", "waypoints") if k not in e]
    if missing:
        raise MissionError(f"{where}: missing {', '.join(missing)}")
    name = str(e.get("name") or f"m{i:02d}")
    where = f"{path}: mission {i} ({name})"
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise MissionError(f"{where}: name may hold only letters, digits, '_', '.' and '-' (it names a folder)")
    bundle_dir = _resolve(str(e["bundle"]), path)
    if not Path(bundle_dir).is_dir():
        raise MissionError(f"{where}: bundle {e['bundle']} does not exist (looked from the current folder and from "
                           f"{path.parent}); make one with preprocess_dem")
    try:
        bundle = open_bundle(bundle_dir)
        start = _point(e["start"], bundle, "start")
        wps = _waypoint_list(e["waypoints"], bundle, path)
        tol = float(e.get("tolerance_m", MISSION_TOLERANCE_M))
        seed = int(e.get("seed", first_seed + i))
    except (MissionError, ValueError, TypeError) as exc:
        raise MissionError(f"{where}: {exc}") from None
    if not tol > 0:
        raise MissionError(f"{where}: tolerance_m must be > 0 m, got {tol}")
    spec = MissionSpec(str(Path(bundle_dir).resolve()), start, tuple(wps), seed, name, method, tol)
    try:
        return with_route(spec, bundle)
    except MissionError as exc:
        raise MissionError(f"{where}: {exc}") from None


def _resolve(text: str, missions_file: Path) -> str:
    p = Path(text).expanduser()
    if p.is_absolute() or p.exists():
        return str(p)
    return str(missions_file.parent / p)


def _point(value, bundle, what: str) -> tuple[float, float]:
    """[x, y] map metres or {lat, lon} degrees -> map (x, y)."""
    if isinstance(value, dict) and {"lat", "lon"} <= value.keys():
        lat, lon = float(value["lat"]), float(value["lon"])
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise MissionError(f"{what}: lat {lat}, lon {lon} is not a WGS84 position (degrees)")
        x, y = bundle.wgs84_to_map(lat, lon)
        return float(x), float(y)
    if isinstance(value, (list, tuple)) and len(value) == 2:
        x, y = float(value[0]), float(value[1])
        if math.isfinite(x) and math.isfinite(y):
            return x, y
    raise MissionError(f"{what}: expected [x, y] in map metres or {{lat: DEG, lon: DEG}}, got {value!r}")


def _waypoint_list(value, bundle, path: Path) -> list[tuple[float, float]]:
    if isinstance(value, str):   # a waypoint file of nanuk_mission (GeoJSON, GPX, CSV)
        from nanuk_mission.waypoints import WGS84, WaypointFileError, load_waypoints
        try:
            specs = load_waypoints(_resolve(value, path))
        except (WaypointFileError, OSError) as exc:
            raise MissionError(str(exc)) from None
        return [_point({"lat": s.a, "lon": s.b} if s.frame == WGS84 else [s.a, s.b], bundle, f"waypoint {i}")
                for i, s in enumerate(specs)]
    if not isinstance(value, list) or not value:
        raise MissionError(f"waypoints: expected a non-empty list or a waypoint file, got {value!r}")
    return [_point(v, bundle, f"waypoint {i}") for i, v in enumerate(value)]


def with_route(spec: MissionSpec, bundle) -> MissionSpec:
    """The spec with its DEM route, once each point is checked inside the bundle and on a traversable cell and each
    leg reachable: MissionError naming every bad point (start = the vehicle's start, waypoint i) or leg."""
    from dem_global_planner.planning import effective_cost
    cost = effective_cost(bundle)
    problems = []
    for label, (x, y) in [("start", spec.start)] + [(f"waypoint {i}", p) for i, p in enumerate(spec.waypoints)]:
        r, c = (int(v) for v in bundle.map_to_pixel(x, y))
        b = bundle.bounds
        if not bundle.in_bounds(r, c):
            problems.append(f"{label} ({x:.1f}, {y:.1f}) m is outside the bundle {bundle.path} (x [{b['xmin']:g}, "
                            f"{b['xmax']:g}], y [{b['ymin']:g}, {b['ymax']:g}] m)")
        elif not np.isfinite(cost[r, c]):
            problems.append(f"{label} ({x:.1f}, {y:.1f}) m is on a cell that is not traversable (outside the "
                            f"{bundle.radius_m:g} m circle, too steep, or a DEM void)")
    if problems:
        raise MissionError("; ".join(problems))
    route, legs = plan_route(bundle, [spec.start, *spec.waypoints])
    return replace(spec, route=tuple(map(tuple, route.tolist())), leg_m=tuple(legs))


# ---- generated missions ------------------------------------------------------------------------------------------
def generate_missions(bundle_dirs: list[str], n: int, first_seed: int = 0, method: str = "fused",
                      length_range: tuple[float, float] = LENGTH_RANGE_M,
                      tolerance_m: float = MISSION_TOLERANCE_M) -> list[MissionSpec]:
    """N missions, mission i on bundle i mod len(bundle_dirs) with seed first_seed + i: 2-4 waypoints whose DEM route
    from the start is within length_range (m). A pure function of the bundles and the seeds."""
    bundles = [open_bundle(d) for d in bundle_dirs]
    out = []
    for i in range(n):
        d, seed = bundle_dirs[i % len(bundles)], first_seed + i
        start, wps = draw_mission(bundles[i % len(bundles)], seed, length_range)
        spec = MissionSpec(str(Path(d).resolve()), start, wps, seed, f"g{seed:03d}", method, tolerance_m)
        out.append(with_route(spec, bundles[i % len(bundles)]))
    return out


def draw_mission(bundle, seed: int, length_range: tuple[float, float]):
    """Start and waypoints of one generated mission (see generate_missions); MissionError when none fits."""
    from dem_global_planner.planning import effective_cost
    lo, hi = length_range
    rng = np.random.default_rng([int(seed), 2020, 4])
    ok = np.isfinite(effective_cost(bundle))
    reach = EDGE_SHARE * bundle.radius_m
    for _ in range(ATTEMPTS):
        target = rng.uniform(lo, hi)
        k = int(rng.integers(LEGS[0], LEGS[1] + 1))
        pts = [_random_point(bundle, ok, rng, reach)]
        for _ in range(k):
            step = target / k / 1.15 * rng.uniform(0.85, 1.0)   # A* routes run ~15 % over the straight line
            ang = rng.uniform(0, 2 * math.pi)
            pts.append((pts[-1][0] + step * math.cos(ang), pts[-1][1] + step * math.sin(ang)))
        if not all(_usable(bundle, ok, p, reach) for p in pts):
            continue
        try:
            route, _ = plan_route(bundle, pts)
        except MissionError:
            continue
        if lo <= polyline_length(route) <= hi:
            return pts[0], tuple(pts[1:])
    raise MissionError(f"no mission of {lo:g}-{hi:g} m fits in bundle {bundle.path} after {ATTEMPTS} tries (seed "
                       f"{seed}): give a larger bundle or a shorter --mission-length")


def _usable(bundle, ok: np.ndarray, p, reach: float) -> bool:
    r, c = (int(v) for v in bundle.map_to_pixel(*p))
    return math.hypot(*p) <= reach and bool(bundle.in_bounds(r, c)) and bool(ok[r, c])


def _random_point(bundle, ok: np.ndarray, rng, reach: float) -> tuple[float, float]:
    for _ in range(1000):
        p = (float(rng.uniform(-reach, reach)), float(rng.uniform(-reach, reach)))
        if _usable(bundle, ok, p, reach):
            return p
    raise MissionError(f"bundle {bundle.path} has no traversable cell within {reach:.0f} m of its centre")


# ---- running one ---------------------------------------------------------------------------------------------
def mission_limits(route_m: float, leg_m: list[float], rp: RunParams) -> tuple[float, float, float]:
    """(mission time limit, leg time limit, wall timeout), s: three times the route at cruise speed plus a margin
    (the trials' --time-limit and --wall-timeout when larger); the wall allows a real-time factor down to 1/3."""
    total = max(rp.time_limit_s, 3.0 * route_m / rp.linear_speed + 120.0)
    leg = 3.0 * max(leg_m) / rp.linear_speed + 120.0
    return total, leg, max(rp.wall_timeout_s, 3.0 * total)


def mission_world(spec: MissionSpec, route_csv: Path, route_m: float, rp: RunParams):
    """The simulator's tiled world of the mission (what sim_node makes from mission_stack.launch's parameters)."""
    from nanuk_sim.sources import BundleCropParams, crop_bundle
    course = replace(rp.course, course_length_m=route_m + 1.0, width_m=WORLD_WIDTH_M)
    crop = BundleCropParams(path_csv=str(route_csv), tiled="on", keep_clear=keep_clear_text(spec))
    return crop_bundle(spec.bundle, spec.seed, course, crop)


def keep_clear_text(spec: MissionSpec) -> str:
    return ";".join(f"{x:.3f},{y:.3f}" for x, y in spec.waypoints[:-1])   # the start and goal are kept clear anyway


def write_mission_files(spec: MissionSpec, route: np.ndarray, d: Path) -> tuple[Path, Path]:
    """route.csv (x_m, y_m: the world's route) and waypoints.csv (run_mission's input) in folder d."""
    d.mkdir(parents=True, exist_ok=True)
    route_csv, wp_csv = d / "route.csv", d / "waypoints.csv"
    with open(route_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x_m", "y_m"])
        w.writerows([[f"{x:.3f}", f"{y:.3f}"] for x, y in route])
    with open(wp_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "name", "tolerance_m"])
        w.writerows([[f"{x:.3f}", f"{y:.3f}", f"wp{i}", spec.tolerance_m] for i, (x, y) in enumerate(spec.waypoints)])
    return route_csv, wp_csv


def run_mission(spec: MissionSpec, trial_dir: Path, rp: RunParams) -> dict:
    """Run one mission with the real stack and simulator; its row (figures, or the failure and its logs)."""
    trial_dir = Path(trial_dir).resolve()   # the simulator runs in ROS_HOME: every path it gets must be absolute
    if not spec.route:
        spec = with_route(spec, open_bundle(spec.bundle))
    route, legs = np.array(spec.route, dtype=np.float64), list(spec.leg_m)
    route_m = polyline_length(route)
    route_csv, wp_csv = write_mission_files(spec, route, trial_dir)
    terrain = mission_world(spec, route_csv, route_m, rp)
    (trial_dir / "hazards.json").write_text(json.dumps([{k: h[k] for k in ("x", "y", "family", "on_line")}
                                                       for h in terrain.specs]))   # what the report draws
    limit_s, leg_s, wall_s = mission_limits(route_m, legs, rp)
    mrp = replace(rp, course=replace(rp.course, course_length_m=route_m + 1.0))
    sx, sy = terrain.start[:2]

    def launch(port: int) -> list[str]:
        return launch_command(spec, terrain, None, port, mrp, launch_file="mission_stack.launch", goal=(sx, sy)) + [
            f"route_csv:={route_csv}", f"keep_clear:={keep_clear_text(spec)}", f"track_dir:={trial_dir}",
            f"world_width_m:={WORLD_WIDTH_M}"]

    client = [*node_command("nanuk_mission", "run_mission"), "--waypoints", str(wp_csv), "--leg-timeout", f"{leg_s:.0f}",
              "--total-timeout", f"{limit_s:.0f}", "--track-dir", str(trial_dir), "--track-name", "track",
              "--server-wait", f"{rp.startup_timeout_s + 60:.0f}", "--quiet"]
    rec_cmd = recorder_command(trial_dir / "recording.npz", limit_s + 60.0, wall_s, "--mission", "--goal-resend-s", "0")
    row = run_launch(spec, trial_dir, rp, launch, rec_cmd, companion=lambda env: start_client(client, env, trial_dir),
                     wall_timeout_s=wall_s)
    row.update(name=spec.name, bundle=spec.bundle, route_m=route_m, legs=len(spec.waypoints))
    if row.get("status") == "error":
        return row
    return {**row, **score_mission(trial_dir, terrain, route, rp, limit_s, row["wall_time_s"])}


def start_client(cmd: list[str], env: dict, trial_dir: Path):
    """run_mission, its output in mission.log; the function that stops it."""
    log = open(trial_dir / "mission.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)

    def stop() -> None:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        log.close()
    return stop


# ---- scoring -------------------------------------------------------------------------------------------------
def score_mission(trial_dir: Path, terrain, route: np.ndarray, rp: RunParams, limit_s: float,
                  wall_s: float) -> dict:
    """The mission's row from its recording, its track and its world."""
    rec = np.load(trial_dir / "recording.npz", allow_pickle=False)
    poses = rec["poses"]
    if len(poses) < 2:
        return {"status": "error", "error": "no ground-truth poses were recorded"}
    traj = Trajectory(t=poses[:, 0], x=poses[:, 1], y=poses[:, 2], yaw=poses[:, 3], tilt=poses[:, 4])
    # the simulator's goal is the start: its GOAL_REACHED at t = 0 is no arrival
    events = [e for e in json.loads(str(rec["events"])) if e["type"] != "GOAL_REACHED"]
    m = evaluate_trial(terrain, traj, route, events, limit_s, rp.metrics, str(rec["end_reason"]))
    result = json.loads(str(rec["mission_result"]))
    fig = mission_figures(result, str(rec["end_reason"]), m.path_length_m, polyline_length(route), rp.linear_speed,
                          m.hazards_entered, m.tipped, rec["planner_states"], rec["goal_times"], rec["path_times"])
    return {"status": "ok", **fig, "reason": result.get("reason", ""), "hazards_met": m.hazards_met,
            "hazards_entered_events": m.hazards_entered_events, "stuck": m.stuck, "max_tilt_deg": m.max_tilt_deg,
            "deviation_mean_m": m.deviation_mean_m, "deviation_max_m": m.deviation_max_m,
            "waypoint_loc_error_m": waypoint_errors(trial_dir / "track.geojson"),
            "real_time_factor": fig["duration_s"] / wall_s if wall_s > 0 else None,
            "hazard_events": [e for e in events if e["type"] == "HAZARD_ENTERED"],
            **localisation_error(rec["loc"]),
            **rss_figures(rec["sim_rss"] if "sim_rss" in rec.files else [], traj)}


def rss_figures(samples, traj: Trajectory, warm_up_m: float = RSS_WARM_UP_M) -> dict:
    """The simulator's RSS (samples [n, 2]: sim t, MB) over the drive: the largest; at the first sample once
    warm_up_m were driven (the first tiles and caches are in) and at the last; the growth between them per km
    driven (None when they are less than warm_up_m apart)."""
    samples = np.asarray(samples, dtype=np.float64).reshape(-1, 2)
    if not len(samples):
        return {"sim_rss_mb_max": None, "sim_rss_mb_start": None, "sim_rss_mb_end": None,
                "sim_rss_growth_mb_per_km": None, "sim_rss_samples": 0}
    driven = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(traj.x), np.diff(traj.y)))])
    at = np.interp(samples[:, 0], traj.t, driven)   # metres driven at each sample
    i = int(np.searchsorted(at, warm_up_m))
    i = min(i, len(at) - 1)
    span_km = (at[-1] - at[i]) / 1000.0
    growth = (samples[-1, 1] - samples[i, 1]) / span_km if span_km * 1000.0 >= warm_up_m else None
    return {"sim_rss_mb_max": float(samples[:, 1].max()), "sim_rss_mb_start": float(samples[i, 1]),
            "sim_rss_mb_end": float(samples[-1, 1]), "sim_rss_growth_mb_per_km": growth,
            "sim_rss_samples": int(len(samples))}


def waypoint_errors(track_geojson: Path) -> list[float | None]:
    """The mission node's map-frame error at each waypoint (m; None = not reached), from its exported track."""
    try:
        doc = json.loads(track_geojson.read_text())
    except (OSError, json.JSONDecodeError):
        return []
    return list(doc["features"][0]["properties"].get("localisation_error_m") or [])


def mission_figures(result: dict, end_reason: str, driven_m: float, route_m: float, speed_mps: float,
                    hazards_entered: int, tipped: bool, planner_states, goal_times, path_times) -> dict:
    """Per-mission figures (docs/evaluation.md, Missions). result: the mission's (trial_recorder's JSON of
    mission/result; {} when the run ended first: tipped, stuck, time limit); planner_states [n, 2] (t, state at each
    change); goal_times (each goal sent to the planner); path_times [n, 2] (t, poses of each global_path); times in
    sim s. A replan is a global_path more than REPLAN_GAP_S after the latest goal (a goal's path comes at once; the
    planner publishes a replan only when its route changed)."""
    outcome = result.get("outcome") or SIM_END_OUTCOMES.get(end_reason, end_reason.lower() or "unknown")
    duration = result.get("duration_s")
    states = np.asarray(planner_states, dtype=np.float64).reshape(-1, 2)
    blocked_t = states[states[:, 1] == BLOCKED, 0]
    km = driven_m / 1000.0
    return {"outcome": outcome, "completed": outcome == "reached",
            "waypoints_reached": sum(t is not None for t in result.get("arrival_times", [])),
            "driven_m": driven_m, "distance_ratio": driven_m / route_m if route_m > 0 else None,
            "duration_s": duration, "time_ratio": duration / (route_m / speed_mps) if duration and route_m > 0 else None,
            "hazards_entered": int(hazards_entered), "hazards_per_km": hazards_entered / km if km > 0 else None,
            "tipped": bool(tipped), "blocked_episodes": int(len(blocked_t)),
            "blocked_legs": blocked_legs(blocked_t, result), "replans": replans(goal_times, path_times)}


def blocked_legs(blocked_t: np.ndarray, result: dict) -> int | None:
    """Legs during which the local planner went BLOCKED: leg i runs from waypoint i-1's arrival (the mission's start
    for leg 0) to waypoint i's; None without the mission's result (its start and arrivals)."""
    if not result or result.get("end_t") is None or result.get("duration_s") is None:
        return None
    t0 = result["end_t"] - result["duration_s"]
    arrivals = [t0 + a for a in result.get("arrival_times", []) if a is not None]
    legs = {int(np.searchsorted(arrivals, t)) for t in blocked_t if t >= t0}
    return len(legs)


def replans(goal_times, path_times) -> int:
    goals = np.sort(np.asarray(goal_times, dtype=np.float64).ravel())
    paths = np.asarray(path_times, dtype=np.float64).reshape(-1, 2)
    n = 0
    for t, _ in paths:
        i = np.searchsorted(goals, t, side="right")
        if i > 0 and t - goals[i - 1] > REPLAN_GAP_S:   # paths before any goal are the start-up's
            n += 1
    return n
