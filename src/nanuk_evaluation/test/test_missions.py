"""Missions of `scripts/evaluate --missions` (nanuk_evaluation.missions, mission_report) without the simulator: the
per-mission figures against hand-computed values, the missions file's errors (each names the problem) and the
generated missions, on a real bundle made by preprocess_dem from an SRTM tile of ../shared/data/dem."""
from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nanuk_evaluation.mission_report import summarise
from nanuk_evaluation.metrics import Trajectory
from nanuk_evaluation.missions import (BLOCKED, MissionError, blocked_legs, generate_missions, load_missions,
                                       mission_figures, polyline_length, replans, rss_figures)

ROOT = Path(__file__).resolve().parents[3]
OK, NO_PATH = 0, 1


@pytest.fixture
def bundle(warsaw_bundle) -> Path:
    return warsaw_bundle


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "missions.yaml"
    p.write_text(text)
    return p


# ---- the figures, by hand ----------------------------------------------------------------------------------------
def test_figures_of_a_reached_mission_by_hand():
    # mission from t = 100 s (end 400 s, duration 300 s); waypoints reached at 100 s and 250 s after the start:
    # leg 0 is [100, 200), leg 1 [200, 350), leg 2 [350, 400]. BLOCKED at 150 s (leg 0) and twice in leg 2 (360,
    # 380 s), so 3 episodes on 2 legs.
    result = {"outcome": "reached", "arrival_times": [100.0, 250.0, 300.0], "duration_s": 300.0, "end_t": 400.0}
    states = [[90, OK], [150, BLOCKED], [155, OK], [360, BLOCKED], [365, NO_PATH], [380, BLOCKED], [385, OK]]
    goals = [0.5, 100.0, 200.0, 350.0]         # the start-up relay's, then one per leg
    paths = [[0.6, 1], [100.1, 30], [170.0, 40], [200.2, 50], [350.1, 60], [390.0, 20]]   # 170 and 390: replans
    f = mission_figures(result, "MISSION", driven_m=1250.0, route_m=1000.0, speed_mps=0.8, hazards_entered=2,
                        tipped=False, planner_states=states, goal_times=goals, path_times=paths)
    assert f["outcome"] == "reached" and f["completed"] is True and f["waypoints_reached"] == 3
    assert f["distance_ratio"] == pytest.approx(1.25)
    assert f["time_ratio"] == pytest.approx(300.0 / (1000.0 / 0.8))   # 0.24
    assert f["hazards_per_km"] == pytest.approx(2 / 1.25)
    assert (f["blocked_episodes"], f["blocked_legs"], f["replans"]) == (3, 2, 2)


def test_a_run_the_simulator_ended_takes_its_ending_and_has_no_leg_figures():
    f = mission_figures({}, "TIPPED_OVER", driven_m=0.0, route_m=500.0, speed_mps=0.8, hazards_entered=0,
                        tipped=True, planner_states=np.zeros((0, 2)), goal_times=[], path_times=np.zeros((0, 2)))
    assert (f["outcome"], f["completed"], f["tipped"]) == ("tipped", False, True)
    assert f["hazards_per_km"] is None and f["time_ratio"] is None and f["blocked_legs"] is None
    assert f["distance_ratio"] == 0.0 and f["waypoints_reached"] == 0


def test_blocked_before_the_mission_start_is_not_a_leg():
    result = {"arrival_times": [50.0, None], "duration_s": 80.0, "end_t": 90.0}   # start at 10 s; leg 1 unfinished
    assert blocked_legs(np.array([5.0, 20.0, 59.0, 61.0, 85.0]), result) == 2          # leg 0 (20, 59), leg 1
    assert blocked_legs(np.array([5.0]), result) == 0


def test_a_path_right_after_a_goal_is_the_goals_and_paths_before_any_goal_are_not_replans():
    assert replans([10.0, 20.0], [[1.0, 5], [10.2, 5], [12.0, 5], [20.9, 5], [21.1, 5]]) == 2   # 12.0, 21.1


def test_summary_pools_the_missions_that_ran():
    row = {"status": "ok", "completed": True, "driven_m": 1000.0, "hazards_entered": 1, "tipped": False,
           "blocked_legs": 1, "replans": 2, "waypoint_loc_error_m": [0.5, 1.5, None], "distance_ratio": 1.1,
           "time_ratio": 1.3, "duration_s": 1500.0, "wall_time_s": 500.0, "sim_rss_mb_max": 320.0,
           "sim_rss_growth_mb_per_km": 10.0}
    other = {**row, "completed": False, "driven_m": 500.0, "hazards_entered": 0, "tipped": True,
             "waypoint_loc_error_m": [3.0], "duration_s": 500.0, "wall_time_s": 500.0, "sim_rss_mb_max": 330.0,
             "sim_rss_growth_mb_per_km": 60.0}
    s = summarise([row, other, {"status": "error", "key": "x"}])
    assert (s["missions"], s["ran"], s["completed"], s["tip_overs"]) == (3, 2, 1, 1)
    assert s["completed_share"] == 0.5 and s["driven_km"] == 1.5
    assert s["hazards_per_km"] == pytest.approx(1 / 1.5)
    assert s["waypoint_error_m_median"] == 1.5 and s["waypoint_error_m_max"] == 3.0
    assert s["real_time_factor"] == pytest.approx(2.0)
    assert s["sim_rss_growth_mb_per_km_max"] == 60.0 and s["sim_rss_mb_max"] == 330.0


def test_rss_growth_is_per_km_driven_after_the_warm_up():
    # 1 m/s along x for 1000 s; RSS sampled every 100 s: 300 MB until 200 s, then +0.02 MB per metre
    t = np.arange(0.0, 1001.0)
    traj = Trajectory(t=t, x=t.copy(), y=np.zeros_like(t), yaw=np.zeros_like(t))
    st = np.arange(0.0, 1001.0, 100.0)
    samples = np.stack([st, np.where(st < 200, 300.0, 300.0 + 0.02 * (st - 200.0))], axis=1)
    f = rss_figures(samples, traj, warm_up_m=150.0)     # the first sample at >= 150 m is at 200 m (300 MB)
    assert (f["sim_rss_mb_start"], f["sim_rss_mb_end"], f["sim_rss_mb_max"]) == (300.0, 316.0, 316.0)
    assert f["sim_rss_growth_mb_per_km"] == pytest.approx(16.0 / 0.8) and f["sim_rss_samples"] == 11
    short = rss_figures(samples[:3], traj, warm_up_m=150.0)   # 200 m driven in all: no span after the warm-up
    assert short["sim_rss_growth_mb_per_km"] is None and short["sim_rss_mb_max"] == 300.0
    assert rss_figures(np.zeros((0, 2)), traj)["sim_rss_samples"] == 0


# ---- missions files: good and bad ----------------------------------------------------------------------------------
def test_a_file_mission_gets_its_dem_route(bundle, tmp_path):
    f = write(tmp_path, f"missions:\n- name: east\n  bundle: {bundle}\n  start: [0, 0]\n"
                        "  waypoints: [[60, 10], {lat: 52.5, lon: 21.5015}]\n  seed: 7\n")
    (spec,) = load_missions(f)
    assert (spec.name, spec.seed, spec.method, len(spec.waypoints)) == ("east", 7, "fused", 2)
    assert spec.waypoints[1] == pytest.approx((101.8, 0.0), abs=0.5)   # 0.0015 deg of longitude at 52.5 N
    route = np.array(spec.route)
    assert tuple(route[0]) == (0.0, 0.0) and tuple(route[-1]) == pytest.approx(spec.waypoints[1])
    straight = math.hypot(60, 10) + math.hypot(spec.waypoints[1][0] - 60, spec.waypoints[1][1] - 10)
    assert sum(spec.leg_m) == pytest.approx(polyline_length(route))
    assert straight - 1e-6 <= polyline_length(route) < 1.2 * straight


@pytest.mark.parametrize("text, message", [
    ("- bundle: {missing}\n  start: [0, 0]\n  waypoints: [[10, 0]]\n", r"mission 0 \(m00\): bundle .*nope does not exist"),
    ("- bundle: {bundle}\n  start: [0, 0\n", r"is not YAML/JSON"),
    ("- bundle: {bundle}\n  waypoints: [[10, 0]]\n", r"mission 0: missing start"),
    ("- bundle: {bundle}\n  start: [0, 0]\n  waypoints: [[10, 0], [900, 0]]\n",
     r"waypoint 1 \(900.0, 0.0\) m is outside the bundle .*x \[-400, 400\]"),
    ("- bundle: {bundle}\n  start: [0, 0]\n  waypoints: [[10, 0], [395, 395]]\n",
     r"waypoint 1 \(395.0, 395.0\) m is on a cell that is not traversable \(outside the 400 m circle"),
    ("- bundle: {bundle}\n  start: [0, 0]\n  waypoints: [[10, 0], 'x']\n",
     r"waypoint 1: expected \[x, y\] in map metres or .lat: DEG, lon: DEG., got 'x'"),
    ("- bundle: {bundle}\n  start: {{lat: 95, lon: 21.5}}\n  waypoints: [[10, 0]]\n", r"start: lat 95.0.*not a WGS84"),
    ("{{name: x}}\n", r"expected a list of missions"),
    ("- name: a\n  bundle: {bundle}\n  start: [0, 0]\n  waypoints: [[10, 0]]\n"
     "- name: a\n  bundle: {bundle}\n  start: [0, 0]\n  waypoints: [[20, 0]]\n", r"names \['a'\] are used twice"),
])
def test_bad_missions_files_name_the_problem(bundle, tmp_path, text, message):
    f = write(tmp_path, text.format(bundle=bundle, missing=tmp_path / "nope"))
    with pytest.raises(MissionError, match=message):
        load_missions(f)


def test_evaluate_exits_2_naming_the_bad_waypoint(bundle, tmp_path):
    f = write(tmp_path, f"- name: far\n  bundle: {bundle}\n  start: [0, 0]\n  waypoints: [[10, 0], [0, 900]]\n")
    run = subprocess.run([str(ROOT / "scripts" / "evaluate"), "--missions", str(f), "--out", str(tmp_path / "out")],
                         capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    assert "mission 0 (far): waypoint 1 (0.0, 900.0) m is outside the bundle" in run.stderr
    assert not (tmp_path / "out" / "trials.jsonl").exists()


# ---- generated missions ------------------------------------------------------------------------------------------
def test_generated_missions_are_in_the_length_range_and_repeatable(bundle):
    a = generate_missions([str(bundle)], 3, first_seed=40, length_range=(200.0, 300.0))
    assert a == generate_missions([str(bundle)], 3, first_seed=40, length_range=(200.0, 300.0))
    assert [s.seed for s in a] == [40, 41, 42] and len({s.waypoints for s in a}) == 3
    for s in a:
        assert 200.0 <= polyline_length(np.array(s.route)) <= 300.0
        assert 2 <= len(s.waypoints) <= 4 and all(math.hypot(*p) <= 0.85 * 400 for p in (s.start, *s.waypoints))


def test_a_length_the_bundle_cannot_hold_is_an_error(bundle):
    with pytest.raises(MissionError, match="no mission of 5000-6000 m fits in bundle"):
        generate_missions([str(bundle)], 1, length_range=(5000.0, 6000.0))


@pytest.mark.parametrize("args, says", [
    (["--missions", "3"], "--missions N needs N >= 1 and the bundles to draw them on: --terrain-bundle DIR"),
    (["--missions", "2", "--terrain-bundle", "BUNDLE", "--mission-length", "900,100"],
     "expected MIN,MAX in metres with 0 < MIN <= MAX, got '900,100'"),
    (["--missions", "2", "--terrain-bundle", "BUNDLE", "--mission-length", "5000,6000"], "no mission of 5000-6000 m"),
    (["--missions", "nope.yaml"], "cannot read missions file nope.yaml"),
])
def test_evaluate_refuses_bad_mission_arguments_with_exit_2(bundle, tmp_path, args, says):
    args = [str(bundle) if a == "BUNDLE" else a for a in args]
    run = subprocess.run([str(ROOT / "scripts" / "evaluate"), *args, "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 2 and says in run.stderr, run.stderr
