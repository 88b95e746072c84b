"""End to end: scripts/evaluate with two seeds on flat and pits for both methods (issue 5, section 4).

Runs the real stack (a roscore per trial, the Bullet simulator, the corrector nodelets, the adjuster)
through scripts/evaluate, then checks the report's structure and the paper's qualitative result:
our approach avoids the pits on the route, the baseline does not.
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(not (ROOT / "devel" / "setup.bash").exists(),
                                reason="workspace not built (run scripts/setup)")


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("eval")
    cmd = [str(ROOT / "scripts" / "evaluate"), "--terrains", "flat,pits", "--seeds", "2",
           "--methods", "baseline,paper", "--jobs", "2", "--course-length", "25", "--time-limit", "90",
           "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1500, env=dict(os.environ))
    sys.stdout.write(proc.stdout[-4000:])
    sys.stderr.write(proc.stderr[-4000:])
    assert proc.returncode == 0, f"scripts/evaluate failed ({proc.returncode}); trial logs in {out}/trials"
    return out


def test_report_structure(evaluation: Path):
    md = (evaluation / "report.md").read_text()
    header = "| Metric | Our approach — Non-rough | Our approach — Obstacle | Baseline — Non-rough | Baseline — Obstacle |"
    assert header in md
    for label in ("Avoidance rate (%)", "Average slope (°)", "Time to goal (s)", "Path deviation, max (m)",
                  "Success rate (%)", "Path length (m)", "Min. clearance (m)", "Trials"):
        assert f"| {label} |" in md
    with open(evaluation / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    assert {(r["terrain"], r["method"]) for r in rows} == {(t, m) for t in ("flat", "pits") for m in ("baseline", "paper")}
    for png in ("trajectories.png", "slope_profile.png", "obstacle_heights.png", "per_terrain.png"):
        assert (evaluation / png).stat().st_size > 10_000
    assert len((evaluation / "trials.jsonl").read_text().splitlines()) == 8


def test_paper_result_ours_avoids_the_baseline_does_not(evaluation: Path):
    s = json.loads((evaluation / "summary.json").read_text())["by_group"]
    ours, base = s["paper/obstacle"], s["baseline/obstacle"]
    # About 7 hazards are met in these two trials. At the paper method's measured rate (README Table II: 87 %
    # [82, 91]) "at least 6 of 7" fails one run in four; "at least 4 of 7" fails under 1 %, and an
    # implementation that does not avoid (the baseline's 0 %) still fails it.
    assert ours["avoidance_rate"]["value"] >= 0.5, ours["avoidance_rate"]
    assert base["avoidance_rate"]["value"] <= 0.25, base["avoidance_rate"]
    assert ours["avoidance_rate"]["value"] > base["avoidance_rate"]["value"] + 0.4
    # Reaching the goal (a trial that clips one pit's edge of the ~7 still counts); the baseline stays in the first.
    assert ours["reached_rate"]["value"] > base["reached_rate"]["value"]
    # On non-rough terrain both reach the goal and stay on the path.
    for m in ("paper", "baseline"):
        flat = s[f"{m}/non_rough"]
        assert flat["success_rate"]["value"] == 1.0
        assert flat["deviation_mean_m"]["value"] < 0.2


def test_rerun_resumes_without_new_trials(evaluation: Path):
    cmd = [str(ROOT / "scripts" / "evaluate"), "--terrains", "flat,pits", "--seeds", "2",
           "--methods", "baseline,paper", "--course-length", "25", "--time-limit", "90", "--out", str(evaluation)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0
    assert "8 trials (8 already done" in proc.stderr
    assert len((evaluation / "trials.jsonl").read_text().splitlines()) == 8
