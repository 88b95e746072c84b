"""One real mission through `scripts/evaluate --missions FILE` (issue 20, item 4): the real stack (fused), the real
simulator on a tiled world cut from a real SRTM bundle, the mission node and run_mission, on Dask with one worker.
About 110 m with two waypoints; the row's fields are checked against the recording and the files they come from."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
pytestmark = pytest.mark.skipif(shutil.which("rosmaster") is None or not (ROOT / "devel" / "setup.bash").exists(),
                                reason="needs the built, sourced workspace (rosmaster on PATH)")
WAYPOINTS = [(50.0, 20.0), (100.0, -10.0)]   # map m, from the start (0, 0)
TOLERANCE_M = 2.0


@pytest.fixture(scope="module")
def run(warsaw_bundle, tmp_path_factory):
    d = tmp_path_factory.mktemp("missions")
    f = d / "missions.yaml"
    f.write_text(f"- name: short\n  bundle: {warsaw_bundle}\n  start: [0, 0]\n"
                 f"  waypoints: {json.dumps([list(p) for p in WAYPOINTS])}\n  tolerance_m: {TOLERANCE_M}\n  seed: 3\n")
    out = d / "out"
    proc = subprocess.run([str(ROOT / "scripts" / "evaluate"), "--missions", str(f), "--jobs", "1", "--out", str(out)],
                          capture_output=True, text=True)
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()] if proc.returncode == 0 else []
    assert proc.returncode == 0 and len(rows) == 1, proc.stdout[-2000:] + proc.stderr[-3000:]
    return rows[0], out


def test_the_mission_is_reached_with_every_figure(run):
    row, out = run
    assert row["status"] == "ok", row.get("error")
    assert (row["outcome"], row["completed"], row["legs"], row["waypoints_reached"]) == ("reached", True, 2, 2), row
    assert row["reason"] == "all 2 waypoints reached"
    assert row["tipped"] is False and row["blocked_legs"] >= 0 and row["replans"] >= 0


def test_distances_and_times_are_those_of_the_route_and_the_recording(run):
    row, out = run
    d = out / "trials" / row["key"]
    route = np.loadtxt(d / "route.csv", delimiter=",", skiprows=1)
    assert tuple(route[0]) == (0.0, 0.0) and tuple(route[-1]) == WAYPOINTS[-1]
    route_m = float(np.hypot(*np.diff(route, axis=0).T).sum())
    straight = math.hypot(*WAYPOINTS[0]) + math.dist(*WAYPOINTS)
    assert row["route_m"] == pytest.approx(route_m) and straight <= route_m < 1.1 * straight
    poses = np.load(d / "recording.npz")["poses"]
    assert row["driven_m"] == pytest.approx(float(np.hypot(*np.diff(poses[:, 1:3], axis=0).T).sum()))
    # the vehicle cuts each waypoint's corner by up to its tolerance, and follows the route within a few metres
    assert route_m - 2 * TOLERANCE_M * len(WAYPOINTS) < row["driven_m"] < 1.2 * route_m
    assert row["distance_ratio"] == pytest.approx(row["driven_m"] / row["route_m"])
    assert row["time_ratio"] == pytest.approx(row["duration_s"] / (row["route_m"] / 0.8))
    assert row["time_ratio"] > 0.85   # never faster than the 0.8 m/s cruise speed over the route less the corners
    assert row["hazards_per_km"] == pytest.approx(row["hazards_entered"] / (row["driven_m"] / 1000.0))
    # the true end is at the last waypoint: its tolerance plus the localisation error
    assert math.dist(poses[-1, 1:3], WAYPOINTS[-1]) < TOLERANCE_M + 1.0


def test_waypoint_errors_rss_and_wall_time_are_measured(run):
    row, out = run
    errors = row["waypoint_loc_error_m"]
    assert len(errors) == 2 and all(e is not None and 0.0 < e < 1.0 for e in errors), errors   # RTK-class GNSS
    track = json.loads((out / "trials" / row["key"] / "track.geojson").read_text())
    assert track["features"][0]["properties"]["localisation_error_m"] == errors
    # sampled every 10 s of sim time (the mission takes ~140 s); growth over the ~10 m after the 100 m warm-up: None
    assert row["sim_rss_samples"] >= 10 and 100.0 < row["sim_rss_mb_max"] < 4000.0   # a pybullet simulator's
    assert row["sim_rss_mb_start"] <= row["sim_rss_mb_max"] and row["wall_time_s"] > 0


def test_the_report_has_the_mission_and_its_plot(run):
    row, out = run
    report = (out / "report.md").read_text()
    assert "| short | warsaw | reached |" in report
    png = out / "plots" / f"{row['key']}.png"
    assert png.is_file() and png.stat().st_size > 20000 and f"plots/{png.name}" in report
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["ran"], summary["completed"], summary["tip_overs"]) == (1, 1, 0)
