"""Trials of the evaluation protocol (DESIGN.md section 7): run one with the real stack, score it.

A trial is (terrain, seed, method). The terrain is built here with the simulator's own generator
(nanuk_sim.sources.make_terrain) and written as a terrain GeoTIFF into the trial folder; the simulator
is started on that file, so the ground truth the metrics use is exactly the terrain that was simulated.
Each trial runs `roslaunch nanuk_sim sim_stack.launch` under its own ROS master port, with
`trial_recorder` collecting ground truth until the trial ends.
"""
from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from nanuk_sim.geotiff import read_terrain_tif, write_terrain_tif
from nanuk_sim.metrics import MetricParams, Trajectory, evaluate_trial
from nanuk_sim.procedural import KINDS, CourseParams
from nanuk_sim.sources import make_terrain

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrialSpec:
    """One trial: a procedural kind or a terrain file, a seed, a method."""

    terrain: str                       # a procedural kind (flat, pits, ...), file:/path/terrain.tif or
                                       # bundle:/path/costmap_dir (a DEM bundle cropped along its path)
    seed: int
    method: str                        # baseline | paper | any method sim_stack.launch knows
    start: tuple[float, float] | None = None   # terrain files only: start x, y (m, the file's metres)
    goal: tuple[float, float] | None = None    # terrain files only: goal x, y (m)

    @property
    def key(self) -> str:
        return f"{terrain_label(self.terrain)}__s{self.seed}__{self.method}"


def terrain_label(terrain: str) -> str:
    """Short name of a terrain source: the kind, the file's stem, or bundle-<folder>."""
    if terrain.startswith("file:"):
        return Path(terrain[5:]).stem
    if terrain.startswith("bundle:"):
        return "bundle-" + Path(terrain[7:]).name
    return terrain


@dataclass
class RunParams:
    """How trials are run."""

    course: CourseParams = field(default_factory=CourseParams)
    time_limit_s: float = 150.0        # sim seconds before a trial counts as not reaching the goal
    wall_timeout_s: float = 900.0      # wall seconds before a trial is abandoned (a failure, logged)
    real_time_factor: float = 0.0      # 0 = as fast as possible
    linear_speed: float = 0.8          # adjuster cruise speed (m/s)
    startup_timeout_s: float = 60.0    # wall seconds for the stack to come up
    metrics: MetricParams = field(default_factory=MetricParams)


def free_port() -> int:
    """A TCP port nobody listens on now (the trial's ROS master)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def trial_terrain(spec: TrialSpec, course: CourseParams):
    """The terrain of a trial: from the generator for a kind, from the file otherwise."""
    if spec.terrain.startswith("file:"):
        t = read_terrain_tif(spec.terrain[5:], course.thresholds)
        if spec.start is not None:
            t.start = (spec.start[0], spec.start[1], float(np.arctan2(t.goal[1] - spec.start[1], t.goal[0] - spec.start[0])))
        if spec.goal is not None:
            t.goal = spec.goal
            t.start = (t.start[0], t.start[1], float(np.arctan2(spec.goal[1] - t.start[1], spec.goal[0] - t.start[0])))
        return t
    if spec.terrain not in KINDS and not spec.terrain.startswith("bundle:"):
        raise ValueError(f"unknown terrain {spec.terrain!r}: a kind ({', '.join(KINDS)}), file:PATH.tif or bundle:DIR")
    return make_terrain(spec.terrain, spec.seed, course)


def _stop(proc: subprocess.Popen, env: dict, grace_s: float = 25.0) -> None:
    """Shut a trial's launch down: ask every node to exit (rosnode kill -a), SIGINT roslaunch (it gives its
    nodes 15 s), then SIGTERM/SIGKILL; last, kill any process still on this trial's master (roslaunch
    starts each node in a session of its own, so signals to its group do not reach them)."""
    if proc.poll() is None:
        try:
            subprocess.run(["rosnode", "kill", "-a"], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=20, check=False)
        except subprocess.TimeoutExpired:
            pass
        for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(proc.pid, sig)
                proc.wait(wait)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue
    _kill_processes_on(env["ROS_MASTER_URI"])


def _kill_processes_on(master_uri: str) -> None:
    """SIGKILL every process whose environment names this ROS master (leftovers of a trial)."""
    needle = f"ROS_MASTER_URI={master_uri}".encode()
    me = os.getpid()
    for pid_dir in Path("/proc").iterdir():
        if not pid_dir.name.isdigit() or int(pid_dir.name) == me:
            continue
        try:
            if needle in (pid_dir / "environ").read_bytes().split(b"\0"):
                os.kill(int(pid_dir.name), signal.SIGKILL)
        except (OSError, ProcessLookupError):
            continue


def _wait_recorder(rec: subprocess.Popen, launch: subprocess.Popen, timeout_s: float) -> tuple[int, str]:
    """Wait for the recorder; stop it early when the launch dies (a required node crashed)."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        rc = rec.poll()
        if rc is not None:
            return rc, ""
        if launch.poll() is not None:
            time.sleep(2.0)   # let the recorder see the last events
            if rec.poll() is None:
                rec.kill()
                rec.wait()
                return -1, f"the launch exited ({launch.returncode}) before the trial ended"
        time.sleep(0.5)
    rec.kill()
    rec.wait()
    return -1, f"no result within {timeout_s:.0f} s (wall)"


def run_trial(spec: TrialSpec, trial_dir: Path, rp: RunParams) -> dict:
    """Run one trial with the real stack; return its row (metrics or the failure and its log)."""
    trial_dir.mkdir(parents=True, exist_ok=True)
    terrain = trial_terrain(spec, rp.course)
    tif = write_terrain_tif(terrain, trial_dir / "terrain.tif")
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_LOG_DIR=str(trial_dir / "ros_log"),
               ROS_HOME=str(trial_dir / "ros_home"), PYTHONUNBUFFERED="1")
    sx, sy, syaw = terrain.start
    launch_cmd = ["roslaunch", "--port", str(port), "--screen", "nanuk_sim", "sim_stack.launch",
                  f"terrain:=file:{tif}", f"seed:={spec.seed}", f"method:={spec.method}",
                  f"real_time_factor:={rp.real_time_factor}", f"linear_speed:={rp.linear_speed}",
                  f"start_x:={sx}", f"start_y:={sy}", f"start_yaw:={syaw}",
                  f"goal_x:={terrain.goal[0]}", f"goal_y:={terrain.goal[1]}", "gui:=false", "rviz:=false"]
    if spec.terrain.startswith("bundle:"):   # the global path comes from the DEM planner on that bundle
        launch_cmd += ["planner:=dem", f"bundle:={spec.terrain[7:]}"]
    rec_file = trial_dir / "recording.npz"
    rec_cmd = ["rosrun", "nanuk_sim", "trial_recorder", "--out", str(rec_file),
               "--time-limit", str(rp.time_limit_s), "--wall-timeout", str(rp.wall_timeout_s)]
    t_wall = time.monotonic()
    row: dict = {"key": spec.key, "terrain": spec.terrain, "seed": spec.seed, "method": spec.method}
    with open(trial_dir / "launch.log", "w") as log, open(trial_dir / "recorder.log", "w") as rlog:
        launch = subprocess.Popen(launch_cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            rec = subprocess.Popen(rec_cmd, stdout=rlog, stderr=subprocess.STDOUT, env=env)
            rec_rc, why = _wait_recorder(rec, launch, rp.wall_timeout_s + rp.startup_timeout_s)
        finally:
            launch_rc = launch.poll()
            _stop(launch, env)
    row["wall_time_s"] = time.monotonic() - t_wall
    if rec_rc != 0 or not rec_file.exists():
        row.update(status="error", error=f"{why or 'recorder exit ' + str(rec_rc)} (launch exit {launch_rc}); "
                                         f"see {trial_dir}/launch.log and recorder.log")
        return row
    return {**row, **score_recording(rec_file, terrain, rp)}


def score_recording(rec_file: Path, terrain, rp: RunParams) -> dict:
    """Metrics of a recorded trial (nanuk_sim.metrics), plus what the report plots need."""
    rec = np.load(rec_file, allow_pickle=False)
    poses = rec["poses"]
    if len(poses) < 2:
        return {"status": "error", "error": "no ground-truth poses were recorded"}
    traj = Trajectory(t=poses[:, 0], x=poses[:, 1], y=poses[:, 2], yaw=poses[:, 3], tilt=poses[:, 4])
    reference = rec["path"] if len(rec["path"]) >= 2 else np.array([terrain.start[:2], terrain.goal])
    events = json.loads(str(rec["events"]))
    m = evaluate_trial(terrain, traj, reference, terrain.goal, rp.time_limit_s, rp.metrics, events)
    states = rec["states"]
    override_share = float(np.mean(states[:, 1] > 0)) if len(states) else 0.0
    return {"status": "ok", "end_reason": str(rec["end_reason"]), **m.as_dict(),
            "override_share": override_share, "events": [e["type"] for e in events]}


def load_rows(jsonl: Path) -> list[dict]:
    """Finished trials of an output folder (one JSON object per line; a torn last line is ignored)."""
    rows = []
    if jsonl.exists():
        for line in jsonl.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                LOG.warning("ignoring a torn line in %s", jsonl)
    return rows


def append_row(jsonl: Path, row: dict) -> None:
    """Append one finished trial (flushed and fsynced: a crash loses at most the trial under way)."""
    with open(jsonl, "a") as f:
        f.write(json.dumps(row, default=float) + "\n")
        f.flush()
        os.fsync(f.fileno())

