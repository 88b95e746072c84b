"""Report aggregation: intervals against scipy/hand values, pooled avoidance, the Table II layout."""
from __future__ import annotations

import json
import math

import pytest
from scipy import stats

from nanuk_sim.report import aggregate, mean_ci, table_markdown, wilson, write_report


def row(method: str, terrain: str, seed: int, on_route: int, entered: int, reached: bool = True, **kw) -> dict:
    r = dict(key=f"{terrain}__s{seed}__{method}", terrain=terrain, seed=seed, method=method, status="ok",
             end_reason="GOAL_REACHED" if reached else "STUCK", reached_goal=reached, success=reached and not entered,
             stuck=not reached, tipped=False, time_to_goal_s=50.0 + seed if reached else None,
             hazards_on_route=on_route, hazards_on_route_entered=entered, hazards_entered=entered,
             avoidance_rate=(1 - entered / on_route) if on_route else None, average_slope_deg=1.0 + seed,
             max_slope_deg=5.0, deviation_mean_m=0.1, deviation_max_m=0.5, path_length_m=40.0,
             reference_length_m=40.0, min_clearance_m=0.3 if not entered else 0.0, override_share=0.1,
             wall_time_s=10.0)
    r.update(kw)
    return r


def test_wilson_matches_the_closed_form():
    f = wilson(19, 20)
    assert f.value == pytest.approx(0.95)
    # Wilson score interval for 19/20 (published value: 0.7639 .. 0.9911)
    assert f.low == pytest.approx(0.7639, abs=1e-3) and f.high == pytest.approx(0.9911, abs=1e-3)
    assert wilson(0, 0).value is None


def test_mean_ci_is_student_t():
    vals = [1.0, 2.0, 4.0, 7.0]
    f = mean_ci(vals)
    lo, hi = stats.t.interval(0.95, len(vals) - 1, loc=3.5, scale=stats.sem(vals))
    assert (f.value, f.n) == (3.5, 4)
    assert f.low == pytest.approx(lo) and f.high == pytest.approx(hi)
    assert mean_ci([None, float("nan")]).value is None


def test_avoidance_is_pooled_over_hazards_and_groups_split_flat():
    rows = [row("paper", "pits", 0, 3, 0), row("paper", "pits", 1, 3, 1), row("paper", "flat", 0, 0, 0),
            row("baseline", "pits", 0, 3, 3, reached=False), row("baseline", "flat", 0, 0, 0),
            {"key": "x", "terrain": "pits", "seed": 9, "method": "paper", "status": "error", "error": "boom"}]
    agg = aggregate(rows)
    assert agg["failed_trials"] == 1
    ours = agg["by_group"]["paper/obstacle"]
    assert ours["trials"] == 2
    assert ours["avoidance_rate"]["value"] == pytest.approx(5 / 6)
    assert ours["time_to_goal_s"]["value"] == pytest.approx(50.5)
    base = agg["by_group"]["baseline/obstacle"]
    assert base["avoidance_rate"]["value"] == 0.0 and base["time_to_goal_s"]["value"] is None
    assert agg["by_group"]["paper/non_rough"]["avoidance_rate"]["value"] is None

    md = table_markdown(agg, with_paper=True)
    header = md.splitlines()[0]
    assert header.startswith("| Metric | Our approach — Non-rough | Our approach — Obstacle | Baseline — Non-rough")
    assert "| Avoidance rate (%) | * | 83 [" in md            # the paper's "*" on non-rough
    assert "Stuck / not reached" in md                         # the baseline's time to goal
    assert "| 95 | " in md.split("The paper's Table II")[1]    # the paper's own figures beside


def test_write_report_files(tmp_path):
    rows = [row("paper", "pits", s, 2, 0) for s in range(3)] + [row("baseline", "pits", s, 2, 2) for s in range(3)]
    write_report(rows, tmp_path, "scripts/evaluate --seeds 3", {"x": 1})
    assert (tmp_path / "report.md").read_text().count("| Metric |") == 2
    lines = (tmp_path / "trials.csv").read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith("key,terrain,seed,method,status")
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["by_group"]["paper/obstacle"]["success_rate"]["value"] == 1.0
    assert math.isclose(summary["by_group"]["baseline/obstacle"]["success_rate"]["value"], 0.0)
