"""scripts/evaluate on Dask distributed (issue 9 sections 4 and 5): a real `dask-scheduler` and two
`dask-worker` processes started here on 127.0.0.1, real short trials (flat, 10 m, baseline).

- two trials through --scheduler: rows in trials.jsonl, the report, a bag for the showcase trial that
  opens with the rosbag API; a rerun skips both;
- a worker killed mid-trial, twice for the same trial: the trial is retried once on a worker, then
  recorded as failed with the reason; the other trial finishes; no process of the killed trials is left;
- Ctrl-C of a LocalCluster run: exit 130, no process of the trial is left.
"""
from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SETUP = ROOT / "devel" / "setup.bash"
pytestmark = [pytest.mark.skipif(not SETUP.exists(), reason="workspace not built (run scripts/setup)"),
              pytest.mark.skipif(shutil.which("dask-scheduler") is None,
                                 reason="no dask-scheduler (apt-get install python3-distributed)")]

OWNER_ENV = b"NANUK_EVAL_OWNER="
TRIAL_ARGS = ["--terrains", "flat", "--seeds", "2", "--methods", "baseline", "--course-length", "10",
              "--time-limit", "40"]
WAIT_S = 240.0   # generous bound for anything to happen on a loaded 2-core machine (wall s); not a measurement


def wait_for(what: str, probe, timeout_s: float = WAIT_S):
    """Poll probe() until it returns something truthy; fail naming WHAT after timeout_s."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        got = probe()
        if got:
            return got
        time.sleep(0.2)
    pytest.fail(f"timed out waiting for {what}")


def environ(pid: int) -> list[bytes]:
    try:
        return Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:
        return []


def trial_processes(out: Path) -> list[tuple[int, str, str]]:
    """(pid, trial key, owner tag) of every process of a trial under OUT (by its ROS_LOG_DIR)."""
    found = []
    prefix = f"ROS_LOG_DIR={out}/trials/".encode()
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        env = environ(int(d.name))
        log = [e for e in env if e.startswith(prefix)]
        owner = [e for e in env if e.startswith(OWNER_ENV)]
        if log and owner:
            key = log[0][len(prefix):].decode().split("/")[0]
            found.append((int(d.name), key, owner[0][len(OWNER_ENV):].decode()))
    return found


def roslaunch_of(out: Path) -> list[tuple[int, str, str]]:
    """The trials' roslaunch processes under OUT: (pid, key, owner tag)."""
    def is_roslaunch(pid: int) -> bool:
        try:
            return b"roslaunch" in Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            return False
    return [p for p in trial_processes(out) if is_roslaunch(p[0])]


def rows_of(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory) -> Iterator[str]:
    """A dask-scheduler on a free port and two dask-worker processes (one single-thread worker each)."""
    d = tmp_path_factory.mktemp("dask")
    sfile = d / "scheduler.json"
    procs = [subprocess.Popen(["dask-scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sfile)], cwd=d, stdout=open(d / "scheduler.log", "w"),
                              stderr=subprocess.STDOUT, start_new_session=True)]
    try:
        address = wait_for("the scheduler file", lambda: sfile.exists() and json.loads(sfile.read_text() or "{}")
                           .get("address"), 60)
        for i in range(2):
            # as a user starts one on a lab machine: in a shell where the workspace is sourced
            worker = ["dask-worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                      "--host", "127.0.0.1", "--name", f"w{i}", "--local-directory", str(d / f"w{i}")]
            shell = f"set +u; source {shlex.quote(str(SETUP))}; exec {shlex.join(worker)}"
            procs.append(subprocess.Popen(["/bin/bash", "-c", shell], cwd=d,
                                          stdout=open(d / f"worker{i}.log", "w"), stderr=subprocess.STDOUT,
                                          start_new_session=True))
        from distributed import Client
        with Client(address, timeout=30) as c:
            c.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def evaluate(args: list[str], **kw) -> subprocess.Popen:
    return subprocess.Popen([str(ROOT / "scripts" / "evaluate"), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def finish(proc: subprocess.Popen, timeout_s: float = 600) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=timeout_s)
    sys.stdout.write(out[-3000:])
    sys.stderr.write(err[-3000:])
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def evaluation(scheduler: str, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("eval_dask")
    rc, _, _ = finish(evaluate([*TRIAL_ARGS, "--scheduler", scheduler, "--out", str(out)]))
    assert rc == 0, f"scripts/evaluate failed ({rc}); trial logs in {out}/trials"
    return out


def test_rows_stream_into_trials_jsonl_and_the_report(evaluation: Path):
    rows = rows_of(evaluation)
    assert sorted(r["key"] for r in rows) == ["flat__s0__baseline", "flat__s1__baseline"]
    assert all(r["status"] == "ok" and r["reached_goal"] and r["odometry"] == "realistic" for r in rows), rows
    assert "| Baseline — Non-rough |" in (evaluation / "report.md").read_text()
    summary = json.loads((evaluation / "summary.json").read_text())
    assert summary["evaluation_wall_time_s"] > 0
    assert summary["parameters"]["run"]["odometry"] == "realistic"
    for key in ("flat__s0__baseline", "flat__s1__baseline"):
        assert (evaluation / "trials" / key / "recording.npz").stat().st_size > 0


def test_showcase_trial_bag_opens_with_the_expected_topics(evaluation: Path):
    import rosbag
    assert not (evaluation / "trials" / "flat__s1__baseline" / "trial.bag").exists()   # not a showcase trial
    bag_file = evaluation / "trials" / "flat__s0__baseline" / "trial.bag"
    assert not bag_file.with_suffix(".bag.active").exists()
    with rosbag.Bag(str(bag_file)) as bag:
        info = bag.get_type_and_topic_info().topics
        expected = {"/odom": "nav_msgs/Odometry", "/ground_truth/odom": "nav_msgs/Odometry",
                    "/tf": "tf2_msgs/TFMessage", "/tf_static": "tf2_msgs/TFMessage", "/global_path": "nav_msgs/Path",
                    "/cmd_vel": "geometry_msgs/Twist", "/sim/events": "nanuk_sim/SimEvent",
                    "/bag/points": "sensor_msgs/PointCloud2", "/terrain_cloud": "sensor_msgs/PointCloud2",
                    "/terrain_hazards": "nav_msgs/OccupancyGrid", "/adjuster/status": "path_adjuster/AdjusterStatus"}
        assert {t: info[t].msg_type for t in expected if t in info} == expected
        truth = [(m.header.stamp.to_sec(), m.pose.pose.position.x)
                 for _, m, _ in bag.read_messages(topics=["/ground_truth/odom"])]
    import numpy as np
    poses = np.load(bag_file.parent / "recording.npz")["poses"]
    # The bag covers the drive to where the recording ended (the goal; the vehicle may roll on a little after
    # the simulator's goal event, until the adjuster's own tolerance stops it): at the recording's last stamp,
    # the bag's ground truth is where the recording says the vehicle was.
    t_end, x_end = poses[-1, 0], poses[-1, 1]
    assert truth[-1][0] >= t_end - 0.05
    at_end = min(truth, key=lambda tx: abs(tx[0] - t_end))
    assert abs(at_end[0] - t_end) < 0.1 and abs(at_end[1] - x_end) < 0.05
    assert x_end > 8.0


def test_rerun_skips_finished_trials(evaluation: Path, scheduler: str):
    rc, _, err = finish(evaluate([*TRIAL_ARGS, "--scheduler", scheduler, "--out", str(evaluation)]), 300)
    assert rc == 0
    assert "2 trials (2 already done" in err
    assert len(rows_of(evaluation)) == 2


def test_a_worker_killed_twice_fails_only_its_trial(scheduler: str, tmp_path: Path):
    out = tmp_path / "eval_kill"
    proc = evaluate([*TRIAL_ARGS, "--record-bag", "none", "--scheduler", scheduler, "--out", str(out)])
    first = wait_for("a trial's roslaunch", lambda: roslaunch_of(out))
    victim, killed = first[0][1], [first[0][2]]
    os.kill(int(killed[0].split(":")[0]), signal.SIGKILL)   # the worker process running the trial
    again = wait_for(f"{victim} retried on a live worker",
                     lambda: [p for p in roslaunch_of(out) if p[1] == victim and p[2] not in killed])
    killed.append(again[0][2])
    os.kill(int(killed[1].split(":")[0]), signal.SIGKILL)
    rc, _, err = finish(proc)
    assert rc == 1, "a trial that failed to run makes the exit status 1"
    rows = {r["key"]: r for r in rows_of(out)}
    assert set(rows) == {"flat__s0__baseline", "flat__s1__baseline"}
    assert rows[victim]["status"] == "error" and "died" in rows[victim]["error"], rows[victim]
    other = ({"flat__s0__baseline", "flat__s1__baseline"} - {victim}).pop()
    assert rows[other]["status"] == "ok", rows[other]
    left = [p for p in trial_processes(out) if p[2] in killed]
    assert not left, f"processes of the killed workers' trials survived: {left}"


@pytest.mark.parametrize("how", ["ctrl_c", "sigterm"])
def test_ctrl_c_or_sigterm_of_a_local_run_leaves_no_trial_process(tmp_path: Path, how: str):
    out = tmp_path / f"eval_{how}"
    proc = evaluate(["--terrains", "flat", "--seeds", "1", "--methods", "baseline", "--course-length", "30",
                     "--jobs", "1", "--out", str(out)], start_new_session=True)
    wait_for("the trial's roslaunch", lambda: roslaunch_of(out))
    if how == "ctrl_c":
        os.killpg(proc.pid, signal.SIGINT)   # what a terminal's Ctrl-C does: the whole foreground group
    else:
        os.kill(proc.pid, signal.SIGTERM)    # `kill PID` of a background run (which ignores SIGINT)
    rc, _, _ = finish(proc, 120)
    assert rc == 130
    assert not trial_processes(out), f"a trial process survived {how}"
    # The interrupted trial is not recorded as done (a rerun runs it).
    assert not any(r["status"] == "ok" for r in (rows_of(out) if (out / "trials.jsonl").exists() else []))


@pytest.mark.parametrize("args, says", [
    (["--terrains", "moon"], "unknown terrain kind(s) ['moon']"),
    (["--terrain-file", "/nonexistent/field.tif"], "does not exist"),
    (["--scheduler", "10.0.0.5:8786"], "expected a Dask scheduler address tcp://HOST:PORT"),
    (["--jobs", "0"], "expected a whole number >= 1"),
])
def test_bad_input_exits_2_naming_the_problem(args: list[str], says: str, tmp_path: Path):
    rc, _, err = finish(evaluate([*args, "--out", str(tmp_path / "out")]), 120)
    assert rc == 2 and says in err, err


def test_no_scheduler_at_the_address_exits_2(tmp_path: Path):
    from nanuk_evaluation.evaluation import free_port
    rc, _, err = finish(evaluate(["--terrains", "flat", "--scheduler", f"tcp://127.0.0.1:{free_port()}",
                                  "--out", str(tmp_path / "out")]), 120)
    assert rc == 2 and "no Dask scheduler answers" in err and "dask-scheduler" in err, err


def test_odometry_is_in_the_key_and_the_launch_command(tmp_path: Path):
    from nanuk_evaluation.evaluation import RunParams, TrialSpec, launch_command, launch_declares, trial_terrain
    perfect, default = TrialSpec("pits", 3, "paper", odometry="perfect"), TrialSpec("pits", 3, "paper")
    assert (perfect.key, default.key) == ("pits__s3__paper__perfect", "pits__s3__paper")   # old out dirs resume
    rp = RunParams()
    cmd = launch_command(perfect, trial_terrain(perfect, rp.course), tmp_path / "t.tif", 11311, rp)
    launch = (ROOT / "src" / "nanuk_evaluation" / "launch" / "sim_stack.launch").read_text()
    assert launch_declares("odometry") == ('name="odometry"' in launch)
    assert ("odometry:=perfect" in cmd) == ('name="odometry"' in launch)


def test_a_worker_without_the_output_folder_returns_the_trial_files(tmp_path: Path):
    """What a worker on another machine does (it cannot read the client's token in OUT): the trial runs in
    a temporary folder and its files come back with the row, for the client to write into OUT."""
    from nanuk_evaluation.dispatch import TOKEN_FILE, _keep_files, run_trial_task
    from nanuk_evaluation.evaluation import RunParams, TrialSpec
    from nanuk_sim.procedural import CourseParams
    out = tmp_path / "out"
    out.mkdir()
    (out / TOKEN_FILE).write_text("the client's token\n")
    spec = TrialSpec("flat", 0, "baseline", record_bag=True)
    rp = RunParams(course=CourseParams(course_length_m=10.0), time_limit_s=40.0)
    row = run_trial_task(spec, str(out), "another client's token", rp)
    assert row["status"] == "ok", row
    assert not (out / "trials").exists(), "the worker wrote into a folder it does not share"
    assert not Path(row["worker_dir"]).exists(), "the worker's temporary folder was left behind"
    assert {"recording.npz", "terrain.tif", "launch.log", "recorder.log", "trial.bag"} <= set(row["files"])
    kept = _keep_files(row, out / "trials" / spec.key)
    assert "files" not in kept and "worker_dir" not in kept
    for name in ("recording.npz", "terrain.tif", "trial.bag"):
        assert (out / "trials" / spec.key / name).stat().st_size > 0
    import numpy as np
    from nanuk_evaluation.evaluation import score_recording
    from nanuk_sim.geotiff import read_terrain_tif
    d = out / "trials" / spec.key   # --rescore reads exactly these files
    rescored = score_recording(d / "recording.npz", read_terrain_tif(d / "terrain.tif"), rp)
    assert rescored["time_to_goal_s"] == row["time_to_goal_s"]
    assert np.load(d / "recording.npz")["poses"].shape[0] > 10
