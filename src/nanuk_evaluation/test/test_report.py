"""Report aggregation: intervals (Wilson, bootstrap clustered by trial, censored median) against closed
forms and hand values, pooled avoidance over the hazards met, the Table II layout, before/after."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from nanuk_evaluation.report import (ENDINGS, aggregate, censored_median, compare_markdown, ending, endings,
                                     TALLIES, entered_markdown, ghosts_markdown, passages_markdown, required_passage_m,
                                     rerun_markdown,
                                     endings_markdown, main, mean_ci, per_family_tables_markdown, pooled_ratio_ci,
                                     table_markdown, wilson, write_report)


def row(method: str, terrain: str, seed: int, met: int, entered: int, reached: bool = True, **kw) -> dict:
    """A trial row as metrics version 2 writes it (score_recording)."""
    r = dict(key=f"{terrain}__s{seed}__{method}", terrain=terrain, seed=seed, method=method, status="ok",
             end_reason="GOAL_REACHED" if reached else "STUCK", end="goal" if reached else "stuck",
             reached_goal=reached, success=reached and not entered, stuck=not reached, tipped=False,
             time_to_goal_s=50.0 + seed if reached else None, time_limit_s=150.0,
             hazards_met=met, hazards_entered=entered, hazards_on_route=met, hazards_on_route_entered=entered,
             hazards_beyond_reach=0, hazards_entered_off_route=0, hazards_entered_events=entered,
             avoidance_rate=(1 - entered / met) if met else None, average_slope_deg=1.0 + seed,
             max_slope_deg=5.0, deviation_mean_m=0.1, deviation_max_m=0.5, path_length_m=40.0,
             reference_length_m=40.0, route_covered_m=40.0, route_covered_share=1.0,
             min_clearance_m=0.3 if not entered else 0.0, max_tilt_deg=3.0, override_share=0.1,
             metrics_version=2, wall_time_s=10.0)
    r.update(kw)
    return r


def test_wilson_matches_the_closed_form():
    f = wilson(19, 20)
    assert f.value == pytest.approx(0.95)
    # Wilson score interval for 19/20 (published value: 0.7639 .. 0.9911)
    assert f.low == pytest.approx(0.7639, abs=1e-3) and f.high == pytest.approx(0.9911, abs=1e-3)
    assert wilson(0, 0).value is None


def test_mean_ci_is_a_bounded_bootstrap():
    # Slopes near zero with one outlier: Student t would reach below 0 (0.39 [-0.05, 0.84] in the issue).
    v = [0.0] * 17 + [2.0, 2.5, 3.3]
    t_low = np.mean(v) - stats.t.ppf(0.975, len(v) - 1) * stats.sem(v)
    assert t_low < 0
    f = mean_ci(v)
    assert f.value == pytest.approx(np.mean(v)) and f.n == 20
    assert 0.0 <= f.low < f.value < f.high <= max(v)
    # On well-behaved data the bootstrap agrees with Student t to within a few per cent of the width.
    g = np.random.default_rng(3).normal(10.0, 2.0, 400)
    lo, hi = stats.t.interval(0.95, len(g) - 1, loc=g.mean(), scale=stats.sem(g))
    b = mean_ci(g.tolist())
    assert b.low == pytest.approx(lo, abs=0.05 * (hi - lo)) and b.high == pytest.approx(hi, abs=0.05 * (hi - lo))
    assert mean_ci([None, float("nan")]).value is None
    assert mean_ci(v).low == f.low   # seeded: the same rows give the same report
    # Few samples: Student t (the bootstrap would give the data's range), clipped at the bound 0.
    few = [0.0, 0.1, 2.0]
    lo, hi = stats.t.interval(0.95, 2, loc=np.mean(few), scale=stats.sem(few))
    assert lo < 0 and mean_ci(few).low == 0.0 and mean_ci(few).high == pytest.approx(hi)
    assert mean_ci([0.2, 0.9, 1.0], bounds=(0.0, 1.0)).high == 1.0


def test_bootstrap_without_scipy_bootstrap_gives_scipys_interval(monkeypatch):
    # scipy < 1.7 (Ubuntu 20.04: 1.3) has no stats.bootstrap: the numpy fallback must give the same numbers.
    g = np.random.default_rng(5)
    v = g.gamma(2.0, 1.5, 60).tolist()
    num, den = g.integers(0, 4, 25), g.integers(4, 8, 25)
    with_scipy = (mean_ci(v), pooled_ratio_ci(num, den))
    monkeypatch.delattr(stats, "bootstrap")
    without = (mean_ci(v), pooled_ratio_ci(num, den))
    for a, b in zip(with_scipy, without):
        assert (b.value, b.n) == (a.value, a.n)
        assert b.low == pytest.approx(a.low, rel=1e-12) and b.high == pytest.approx(a.high, rel=1e-12)
        assert b.low < b.value < b.high


def test_clustered_interval_is_wider_than_the_naive_one_on_correlated_trials():
    # 10 trials of 10 hazards: five avoided all, five entered all (hazards of a trial move together).
    avoided, met = [10] * 5 + [0] * 5, [10] * 10
    naive = wilson(50, 100)
    clustered = pooled_ratio_ci(avoided, met)
    assert clustered.value == 0.5 and (clustered.n, clustered.trials) == (100, 10)
    assert clustered.high - clustered.low > 2 * (naive.high - naive.low)
    assert 0.0 <= clustered.low and clustered.high <= 1.0
    # Independent hazards: the clustered interval is about as wide as Wilson's.
    rng = np.random.default_rng(5)
    avoided = rng.binomial(10, 0.7, 40)
    ind = pooled_ratio_ci(avoided, [10] * 40)
    w = wilson(int(avoided.sum()), 400)
    assert 0.7 < (ind.high - ind.low) / (w.high - w.low) < 1.4


def test_pooled_ratio_when_every_trial_avoided_everything():
    f = pooled_ratio_ci([3, 2, 4, 0], [3, 2, 4, 0])   # the trial with nothing met does not count
    assert (f.value, f.n, f.trials) == (1.0, 9, 3)
    assert f.high == 1.0 and f.low == pytest.approx(wilson(3, 3).low)   # one observation per trial
    # Fewer than 10 trials: the same cautious reading (a bootstrap over 3 trials is far too narrow).
    g = pooled_ratio_ci([3, 1, 2], [3, 3, 3])
    w = wilson(g.value * 3, 3)
    assert (g.value, g.low, g.high) == pytest.approx((2 / 3, w.low, w.high))


def test_censored_median():
    f = censored_median([50.0, 60.0, None, 70.0, None], 150.0)     # 50, 60, 70, 150, 150
    assert f.value == 70.0 and f.n == 5 and 50.0 <= f.low <= 70.0 <= f.high <= 150.0
    g = censored_median([50.0, None, None, 70.0], 150.0)            # half did not arrive
    assert g.value is None and g.high == 150.0


def test_avoidance_is_pooled_over_hazards_met_and_groups_split_flat():
    rows = [row("paper", "pits", 0, 3, 0), row("paper", "pits", 1, 3, 1), row("paper", "flat", 0, 0, 0),
            row("baseline", "pits", 0, 1, 1, reached=False), row("baseline", "flat", 0, 0, 0),
            {"key": "x", "terrain": "pits", "seed": 9, "method": "paper", "status": "error", "error": "boom"}]
    agg = aggregate(rows)
    assert agg["failed_trials"] == 1
    ours = agg["by_group"]["paper/obstacle"]
    assert ours["trials"] == 2
    assert ours["avoidance_rate"]["value"] == pytest.approx(5 / 6)
    assert ours["hazards_entered_per_trial"]["value"] == pytest.approx(0.5)
    assert ours["time_to_goal_s"]["value"] == pytest.approx(50.5)
    base = agg["by_group"]["baseline/obstacle"]
    assert base["avoidance_rate"]["value"] == 0.0 and base["time_to_goal_s"]["value"] is None
    assert agg["by_group"]["paper/non_rough"]["avoidance_rate"]["value"] is None

    md = table_markdown(agg, with_paper=True)
    header = md.splitlines()[0]
    assert header.startswith("| Metric | Our approach — Non-rough | Our approach — Obstacle | Baseline — Non-rough")
    assert "| Avoidance rate (%) | * | 83 [" in md            # the paper's "*" on non-rough
    assert "(n=6, 2 trials)" in md                            # hazards and the trials they came from
    lo, hi = stats.t.interval(0.95, 1, loc=50.5, scale=stats.sem([50.0, 51.0]))
    assert f"50.5 [{lo:.1f}, {hi:.1f}] (n=2); 2/2 arrived" in md   # time to goal with the arrival share
    assert "not reached (0/1)" in md and "> 150 (n=1)" in md   # the baseline's time to goal, censored
    assert "| 95 | " in md.split("The paper's Table II")[1]    # the paper's own figures beside


def test_partial_route_is_flagged():
    rows = [row("baseline", "pits", s, 1, 1, reached=False, route_covered_share=0.25) for s in range(3)]
    md = table_markdown(aggregate(rows))
    assert "† over 25% of the route" in md.split("| Average slope (°) |")[1].splitlines()[0]


def test_fused_method_and_odometry_columns():
    rows = [row(m, "pits", 0, 2, 0) for m in ("baseline", "fused", "paper")]
    header = table_markdown(aggregate(rows)).splitlines()[0]
    assert header == "| Metric | Our approach — Obstacle | Fused — Obstacle | Baseline — Obstacle |"
    rows = [row("paper", "pits", 0, 2, 0, odometry="realistic"), row("paper", "pits", 1, 2, 1, odometry="perfect")]
    agg = aggregate(rows)
    assert set(agg["by_group"]) == {"paper@realistic/obstacle", "paper@perfect/obstacle"}
    assert "Our approach (perfect odometry) — Obstacle" in table_markdown(agg)
    one = aggregate([row("paper", "pits", 0, 2, 0, odometry="realistic")])   # one source: no split
    assert set(one["by_group"]) == {"paper/obstacle"}


def test_rows_of_the_old_metrics_are_refused_with_the_fix():
    old = row("paper", "pits", 0, 2, 0)
    del old["metrics_version"]
    with pytest.raises(ValueError, match="--rescore"):
        aggregate([old])


def test_before_after(tmp_path, capsys):
    # Before: a swerve into an off-route hazard was invisible (on-route only); after: it is counted.
    before = [row("paper", "pits", s, 2, 0, hazards_entered=1, metrics_version=1) for s in range(4)]
    after = [row("paper", "pits", s, 3, 1, hazards_on_route=2, hazards_on_route_entered=0,
                 hazards_entered_off_route=1, success=False) for s in range(4)]
    md = compare_markdown(before, after)
    lines = md.splitlines()
    assert lines[0] == "| Metric | Our approach — Obstacle: before | Our approach — Obstacle: after |"
    avoid = next(x for x in lines if x.startswith("| Avoidance rate"))
    assert avoid.split("|")[2].strip().startswith("100 [") and avoid.split("|")[3].strip().startswith("67 [")
    assert "| Trials | 4 | 4 |" in md
    for name, rs in (("before.jsonl", before), ("after.jsonl", after)):
        (tmp_path / name).write_text("".join(json.dumps(r) + "\n" for r in rs))
    assert main(["compare", str(tmp_path / "before.jsonl"), str(tmp_path / "after.jsonl")]) == 0
    assert capsys.readouterr().out.strip() == md
    assert main(["table", str(tmp_path / "before.jsonl")]) == 2          # old scores: asks for --rescore
    assert "--rescore" in capsys.readouterr().err


def test_rerun_counts_the_trials_that_ended_the_same_way(tmp_path, capsys):
    # Run 1: holes 0-3 all goal; run 2: holes 1 entered a hole on its way (a goal, but not the same ending),
    # holes 2 no route, holes 3 not run; steps 0 in both alike.
    first = [row("fused", "holes", s, 3, 0) for s in range(4)] + [row("fused", "steps", 0, 1, 0)]
    second = [row("fused", "holes", 0, 3, 0), row("fused", "holes", 1, 3, 1),
              row("fused", "holes", 2, 3, 0, reached=False, end="no_route"), row("fused", "steps", 0, 1, 0)]
    md = rerun_markdown(first, second)
    assert "| holes | fused | 3 | 1 | 2 |" in md and "| steps | fused | 1 | 1 | 0 |" in md
    assert "Same ending in 2 of 4 trials; only in one run: 1." in md
    assert "- holes__s1__fused: goal (0 entered) then hazard_entered (1 entered)" in md
    assert "- holes__s2__fused: goal (0 entered) then no_route (0 entered)" in md
    with pytest.raises(ValueError, match="no scored trial in common"):
        rerun_markdown(first, [row("fused", "pits", 9, 1, 0)])
    for name, rs in (("a.jsonl", first), ("b.jsonl", second)):
        (tmp_path / name).write_text("".join(json.dumps(r) + "\n" for r in rs))
    assert main(["rerun", str(tmp_path / "a.jsonl"), str(tmp_path / "b.jsonl")]) == 0
    assert capsys.readouterr().out.strip() == md


def test_entered_lists_each_hazard_the_simulator_saw_entered_with_its_size(tmp_path, capsys):
    from nanuk_sim.geotiff import write_terrain_tif
    from nanuk_sim.terrain import Terrain

    t = Terrain(height=np.zeros((100, 500), np.float32), hazard=np.zeros((100, 500), bool), resolution=0.1,
                x_west=-5.0, y_north=5.0, start=(0.0, 0.0, 0.0), goal=(40.0, 0.0))
    t.hazard[45:49, 245:250] = True                  # hazard 1: x 19.5 .. 20.0, y 0.1 .. 0.5, 0.4 m deep
    t.height[45:49, 245:250] = -0.4
    t.hazard[50:52, 100:130] = True                  # hazard 2, never entered
    d = tmp_path / "trials" / "holes__s3__fused"
    d.mkdir(parents=True)
    write_terrain_tif(t, d / "terrain.tif")
    events = [{"t": 0.0, "type": "RESET", "detail": ""},
              {"t": 20.5, "type": "HAZARD_ENTERED", "detail": "hazard 1", "x": 19.2, "y": 0.3},
              {"t": 21.0, "type": "HAZARD_EXITED", "detail": "hazard 1", "x": 20.4, "y": 0.3},
              {"t": 21.5, "type": "HAZARD_ENTERED", "detail": "hazard 1", "x": 20.5, "y": 0.3}]
    np.savez_compressed(d / "recording.npz", events=np.array(json.dumps(events)))
    rows = [row("fused", "holes", 3, 2, 1), row("fused", "holes", 4, 2, 0)]
    md = entered_markdown(tmp_path, rows)
    assert md.splitlines()[2:] == ["| holes__s3__fused | 20.5 | (19.20, 0.30) | 1 | 20 | 0.5 × 0.4 | -0.40 / -0.40 |"]
    assert entered_markdown(tmp_path, [row("fused", "holes", 4, 2, 0)]) == ""
    missing = entered_markdown(tmp_path, [row("fused", "holes", 5, 2, 1)])
    assert "holes__s5__fused | * | * | (no recording.npz and terrain.tif" in missing
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert main(["entered", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == md


def test_the_required_passage_is_the_narrowest_spanning_walls_widest_passage():
    walls = [dict(type="wall", full_span=True, passages=[dict(width=0.80), dict(width=0.95)]),
             dict(type="wall", full_span=True, passages=[dict(width=0.85)]),
             dict(type="wall", full_span=False, passages=[dict(width=0.70)]),   # a way round its end
             dict(type="pit")]
    assert required_passage_m(walls) == pytest.approx(0.85)
    assert math.isinf(required_passage_m(walls[2:]))


def test_passages_lists_each_trials_walls_and_tallies_endings_by_the_collision_width(tmp_path, capsys):
    from nanuk_description.dimensions import vehicle_dimensions
    from nanuk_sim.procedural import generate

    rows = [row("fused", "narrow", 3, 1, 0), row("fused", "narrow", 5, 1, 0, reached=False, end="no_route"),
            row("fused", "pits", 3, 2, 0)]                       # no wall: not listed
    md = passages_markdown([("run", rows)])
    need = {s: required_passage_m(generate("narrow", s).info["hazards"]) for s in (3, 5)}
    width = vehicle_dimensions().width_m
    assert "| run | narrow__s3__fused | " in md and f"| {need[3]:.3f} | {need[3] / width:.2f} | goal |" in md
    assert f"| {need[5]:.3f} | {need[5] / width:.2f} | no_route |" in md
    assert "pits__s3" not in md
    # 0.841 and 0.743 m here: at least the tyres' 0.669 m (narrower than the 0.885 m of the former wheel spheres)
    assert all(need[s] >= vehicle_dimensions().collision_width_m for s in (3, 5))
    assert "| run | at least the collision width | 2 | goal 1, no_route 1 |" in md
    assert passages_markdown([("run", [row("fused", "pits", 3, 2, 0)])]) == ""
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert main(["passages", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == passages_markdown([(str(tmp_path), rows)])


def test_write_report_files(tmp_path):
    rows = [row("paper", "pits", s, 2, 0) for s in range(3)] + [row("baseline", "pits", s, 2, 2) for s in range(3)]
    write_report(rows, tmp_path, "scripts/evaluate --seeds 3", {"x": 1})
    md = (tmp_path / "report.md").read_text()
    assert md.count("| Metric |") == 3   # Table II, the paper's, Table II of the one terrain (pits)
    assert "## Endings per terrain and method" in md and "| pits | Baseline | 3 | 0 | 3 | 0 | 0 | 0 | 0 | 0 | 3 |" in md
    lines = (tmp_path / "trials.csv").read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith("key,terrain,seed,method,odometry,status")
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["endings"]["pits"]["paper"]["goal"] == 3
    assert summary["by_group"]["paper/obstacle"]["success_rate"]["value"] == 1.0
    assert math.isclose(summary["by_group"]["baseline/obstacle"]["success_rate"]["value"], 0.0)


def test_rescore_cli_scores_real_recordings_again(tmp_path, capsys):
    """A recording whose trajectory grazes a hazard by 5 cm on its left: the old row (version 1, sampled
    footprint) said nothing was entered; rescoring the real files says one was, and trials.jsonl stays."""
    from nanuk_sim.geotiff import write_terrain_tif
    from nanuk_description.dimensions import vehicle_footprint_m
    from nanuk_sim.terrain import Terrain

    t = Terrain(height=np.zeros((100, 500), np.float32), hazard=np.zeros((100, 500), bool), resolution=0.1,
                x_west=-5.0, y_north=5.0, start=(0.0, 0.0, 0.0), goal=(40.0, 0.0))
    t.hazard[42:47, 245:255] = True                  # y 0.3 .. 0.8, x 19.5 .. 20.5
    y = 0.3 - vehicle_footprint_m()[1] / 2 + 0.05   # the left edge 5 cm inside the hazard
    d = tmp_path / "trials" / "pits__s0__paper"
    d.mkdir(parents=True)
    write_terrain_tif(t, d / "terrain.tif")
    n = 391
    poses = np.stack([np.arange(n) * 0.1, np.linspace(0, 39, n), np.full(n, y), np.zeros(n), np.zeros(n)], axis=1)
    events = [{"t": 0.0, "type": "RESET", "detail": ""}, {"t": 39.0, "type": "GOAL_REACHED", "detail": ""}]
    np.savez_compressed(d / "recording.npz", poses=poses, path=np.array([[0.0, 0.0], [40.0, 0.0]]),
                        states=np.zeros((0, 5)), heights=np.zeros(0, np.float32),
                        events=np.array(json.dumps(events)), end_reason=np.array("GOAL_REACHED"))
    old = row("paper", "pits", 0, 1, 0, metrics_version=1)
    (tmp_path / "trials.jsonl").write_text(json.dumps(old) + "\n")
    assert main(["rescore", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| Hazards entered per trial | 0.00 (n=1) | 1.00 (n=1) |" in out
    assert "| Success rate (%) | 100 [21, 100] (n=1) | 0 [0, 79] (n=1) |" in out
    new = [json.loads(x) for x in (tmp_path / "trials_rescored.jsonl").read_text().splitlines()]
    assert new[0]["hazards_entered"] == 1 and new[0]["metrics_version"] == 2 and new[0]["time_to_goal_s"] == 39.0
    assert json.loads((tmp_path / "trials.jsonl").read_text()) == old


def ended(method: str, terrain: str, seed: int, end: str, entered: int = 0) -> dict:
    """A row that ended as `end` (metrics' end value), having entered `entered` hazards."""
    reached = end == "goal"
    return row(method, terrain, seed, max(1, entered), entered, reached=reached, end=end,
               stuck=end == "stuck", tipped=end == "tipped", success=reached and not entered,
               end_reason={"goal": "GOAL_REACHED", "stuck": "STUCK", "tipped": "TIPPED_OVER", "no_route": "NO_ROUTE",
                           "time_limit": "TIME_LIMIT", "missed_goal": "GOAL_DECLARED"}.get(end, end.upper()))


def test_endings_per_family_and_method():
    rows = [ended("fused", "pits", 0, "goal"), {**ended("fused", "pits", 1, "goal", entered=1), "side_swings": 2},
            {**ended("fused", "pits", 2, "tipped", entered=1), "side_swings": 0}, ended("fused", "pits", 3, "time_limit"),
            ended("fused", "dead_end", 0, "no_route"), ended("fused", "dead_end", 1, "goal"),
            ended("fused", "dead_end", 2, "time_limit", entered=2), ended("baseline", "dead_end", 0, "stuck", entered=1),
            ended("paper", "trench", 0, "blocked"),                 # an end value the table does not know yet
            {"key": "x", "terrain": "pits", "seed": 9, "method": "fused", "status": "error", "error": "boom"}]
    e = endings(rows)
    assert list(e) == ["pits", "trench", "dead_end"]          # the generator's order (kinds, then families)
    assert list(e["dead_end"]) == ["fused", "baseline"]        # the paper's column order
    pits = e["pits"]["fused"]
    assert {k: pits[k] for k, _ in ENDINGS} == {"goal": 1, "hazard_entered": 1, "tipped": 1, "stuck": 0,
                                                "time_limit": 1, "no_route": 0, "missed_goal": 0}
    assert pits["trials"] == 4 and pits["any_hazard_entered"] == 2    # the failed-to-run trial is not counted
    de = e["dead_end"]["fused"]
    assert (de["no_route"], de["goal"], de["time_limit"], de["any_hazard_entered"]) == (1, 1, 1, 1)
    assert e["dead_end"]["baseline"]["stuck"] == 1
    for vs in e.values():                                      # one ending per trial
        for c in vs.values():
            assert sum(v for k, v in c.items() if k not in TALLIES) == c["trials"]
    assert (pits["swing_scored"], pits["any_side_swing"]) == (2, 1)   # rows without the metric are not counted
    md = endings_markdown(e)
    header = md.splitlines()[0]
    assert header == ("| Terrain | Method | Trials | Goal | Hazard entered | Tipped | Stuck | Time limit | No route | "
                      "Missed goal | Blocked | Entered a hazard (any ending) | Changed sides of a hazard |")
    assert "| pits | Fused | 4 | 1 | 1 | 1 | 0 | 1 | 0 | 0 | 0 | 2 | 1 |" in md
    assert "| dead_end | Fused | 3 | 1 | 0 | 0 | 0 | 1 | 1 | 0 | 0 | 1 | * |" in md
    assert "| trench | Our approach | 1 | 0 | 0 | 0 | 0 | 0 | 0 | 0 | 1 | 0 | * |" in md


def test_endings_table_has_a_no_route_column_without_such_trials():
    md = endings_markdown(endings([ended("fused", "flat", 0, "goal")]))
    assert md.splitlines()[0].split(" | ")[8] == "No route"
    assert md.splitlines()[2] == "| flat | Fused | 1 | 1 | 0 | 0 | 0 | 0 | 0 | 0 | 0 | * |"
    # rows scored before `end` existed: the ending from the flags
    old = ended("paper", "pits", 0, "stuck")
    del old["end"]
    assert ending(old) == "stuck"
    # tipped on the way, yet arrived: tipped (it is not a success)
    assert ending({**ended("paper", "pits", 1, "goal"), "tipped": True}) == "tipped"


def test_table_ii_per_family():
    rows = ([ended("fused", k, s, "goal") for k in ("dead_end", "pits", "steps") for s in range(2)]
            + [ended("baseline", "steps", 0, "stuck", entered=1)])
    md = per_family_tables_markdown(aggregate(rows))
    heads = [x for x in md.splitlines() if x.startswith("### ")]
    assert heads == ["### pits", "### steps", "### dead_end"]
    steps = md.split("### steps")[1].split("###")[0]
    assert "| Metric | Fused | Baseline |" in steps
    assert "| Success rate (%) | 100 [" in steps and "| Trials | 2 | 1 |" in steps
    assert "not reached (0/1)" in steps                         # the baseline's time to goal
    assert all(label in steps for label in ("Avoidance rate (%)", "Time to goal (s)", "Path deviation, mean (m)"))


def test_ghosts_lists_each_trials_worst_sample_with_the_bodies_and_distances(tmp_path, capsys):
    from nanuk_sim.geotiff import write_terrain_tif
    from nanuk_sim.terrain import Terrain

    t = Terrain(height=np.zeros((100, 300), np.float32), hazard=np.zeros((100, 300), bool), resolution=0.1,
                x_west=-5.0, y_north=5.0, start=(0.0, 0.0, 0.0), goal=(20.0, 0.0))
    d = tmp_path / "trials" / "dynamic__s3__fused"
    d.mkdir(parents=True)
    write_terrain_tif(t, d / "terrain.tif")
    # the vehicle stands at x = 5 from t = 10 s; a walker crosses y = 0 at x = 9 from 8 to 14 s (as
    # test_metrics_movers) and leaves a lethal cell on the route, 4 m ahead
    ts = np.arange(0.0, 40.0, 0.1)
    x = np.minimum(ts, 10.0) * 0.5
    poses = np.stack([ts, x, np.zeros_like(ts), np.zeros_like(ts), np.zeros_like(ts)], axis=1)
    movers = np.stack([ts, np.zeros_like(ts), np.full_like(ts, 9.0), np.clip(-3.0 + (ts - 8.0), -3.0, 3.0),
                       np.full_like(ts, np.pi / 2), np.full_like(ts, 0.5), np.full_like(ts, 0.5)], axis=1)
    cell = np.array([[9.05, 0.05]], np.float32)
    np.savez_compressed(d / "recording.npz", poses=poses, movers=movers, lethal_t=np.array([13.5]),
                        lethal_n=np.array([1]), lethal_xy=cell)
    rows = [{**row("fused", "dynamic", 3, 0, 0), "ghost_cells": 1}, {**row("fused", "dynamic", 4, 0, 0), "ghost_cells": 0}]
    md = ghosts_markdown(tmp_path, rows)
    assert md.splitlines()[2:] == ["| dynamic__s3__fused | 1 | 13.5 | (5.0, 0.0) | 4.1 / 4.1 / 4.1 | 0: 0.50 × 0.50, 1 | "
                                   "1.5 |"]
    assert ghosts_markdown(tmp_path, rows[1:]) == ""
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert main(["ghosts", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == md
