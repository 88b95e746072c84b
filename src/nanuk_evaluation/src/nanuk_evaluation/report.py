"""The evaluation report: Table II of the paper from many trials, with 95 % intervals, CSV, JSON, plots;
Table II again for each terrain (kind, family, file), the endings of the trials per terrain and method
(goal, hazard entered, tipped, stuck, time limit, no route); a before/after table of two scorings of
the same trials; and how many trials two runs of the same trials ended the same way (issue 19's rerun target).

Intervals (every one seeded, so a report is repeatable):
- rates over trials (success, reached, stuck, tipped): Wilson (trials are independent);
- the avoidance rate, pooled over the hazards of many trials: a percentile bootstrap clustered by trial
  (resample trials, recompute the pooled ratio), since hazards of one trial are not independent (below
  SMALL_N trials: Wilson with one observation per trial);
- means (slope, deviation, time to goal over arrivals, ...): percentile bootstrap of the mean, which stays
  inside the data's range (no negative slope or deviation); below SMALL_N samples, Student t clipped to
  the metric's bounds (the percentile bootstrap is too narrow there);
- time to goal also as a censored median over all trials, non-arrivals counted at the time limit.

    python3 -m nanuk_evaluation.report table OUT/trials.jsonl
    python3 -m nanuk_evaluation.report rescore OUT            # OUT/trials_rescored.jsonl + the before/after table
    python3 -m nanuk_evaluation.report compare OLD/trials.jsonl NEW/trials.jsonl   # before / after a rescoring
    python3 -m nanuk_evaluation.report rerun RUN1/trials.jsonl RUN2/trials.jsonl   # same endings, trial by trial
    python3 -m nanuk_evaluation.report entered OUT            # each hazard the simulator saw entered, and its size
    python3 -m nanuk_evaluation.report passages OUT...        # the passages each trial had to take, and its ending
    python3 -m nanuk_evaluation.report ghosts OUT             # each trial's worst sample of ghost cells, and the bodies
"""
from __future__ import annotations

import argparse
import csv
import json
import logging
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from nanuk_evaluation.evaluation import RunParams, load_rows, score_recording, terrain_label
from nanuk_evaluation.metrics import MetricParams, Trajectory, mover_inputs, worst_ghosts
from nanuk_sim.geotiff import read_terrain_tif
from nanuk_sim.outcomes import entered_hazard_id
from nanuk_description.dimensions import vehicle_dimensions
from nanuk_sim.procedural import KINDS, CourseParams, generate

LOG = logging.getLogger(__name__)

# The paper's Table II (Singh et al.), for the side-by-side printout. None = not applicable / stuck.
PAPER_TABLE = {
    ("paper", "non_rough"): {"avoidance_rate": None, "average_slope_deg": 0.7, "time_to_goal_s": 43, "deviation_max_m": 0.0},
    ("paper", "obstacle"): {"avoidance_rate": 95, "average_slope_deg": 2.7, "time_to_goal_s": 77, "deviation_max_m": 4.25},
    ("baseline", "non_rough"): {"avoidance_rate": None, "average_slope_deg": 0.7, "time_to_goal_s": 43,
                                "deviation_max_m": 0.0},
    ("baseline", "obstacle"): {"avoidance_rate": 0, "average_slope_deg": 8.0, "time_to_goal_s": "Stuck",
                               "deviation_max_m": "Stuck"},
}
PAPER_COLUMNS = [("paper", "non_rough"), ("paper", "obstacle"), ("baseline", "non_rough"), ("baseline", "obstacle")]
METHOD_TITLES = {"paper": "Our approach", "fused": "Fused", "baseline": "Baseline"}
METHOD_ORDER = ["paper", "fused", "baseline"]   # column order; other methods follow, sorted
GROUP_TITLES = {"non_rough": "Non-rough", "obstacle": "Obstacle"}
GROUP_ORDER = ["non_rough", "obstacle"]

BOOTSTRAP_RESAMPLES = 4999     # resamples per interval (count)
BOOTSTRAP_SEED = 20261216      # seed of every bootstrap: the same rows give the same report
SMALL_N = 10                   # fewer samples (or trials) than this: no bootstrap (it is too narrow there)
PARTIAL_ROUTE_SHARE = 0.95     # slope / deviation cells get a dagger when the mean route covered is below this
DEFAULT_TIME_LIMIT_S = 150.0   # censoring value for rows scored before rows carried their time limit (s)


@dataclass
class Figure:
    """An aggregated figure: value, 95 % interval, number of samples behind it (and of trials, when the
    samples are hazards pooled over trials)."""

    value: float | None
    low: float | None
    high: float | None
    n: int
    trials: int | None = None

    def text(self, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
        if self.value is None:
            return "*"
        s = fmt.format(self.value * scale)
        if self.low is not None and self.high is not None and (self.n > 1 or self.low != self.high):
            s += f" [{fmt.format(self.low * scale)}, {fmt.format(self.high * scale)}]"
        if self.trials is None:
            return s + f" (n={self.n})"
        return s + f" (n={self.n}, {self.trials} trial{'s' if self.trials != 1 else ''})"


NONE = Figure(None, None, None, 0)


def _rng() -> np.random.Generator:
    return np.random.default_rng(BOOTSTRAP_SEED)


def _percentile_bootstrap(data: tuple[np.ndarray, ...], statistic) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of statistic(*data, axis) over resampled rows (paired)."""
    if not hasattr(stats, "bootstrap"):  # scipy < 1.7 (Ubuntu 20.04 has 1.3)
        return _numpy_percentile_bootstrap(data, statistic)
    res = stats.bootstrap(data, statistic, n_resamples=BOOTSTRAP_RESAMPLES, vectorized=True, paired=len(data) > 1,
                          method="percentile", random_state=_rng())
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _numpy_percentile_bootstrap(data: tuple[np.ndarray, ...], statistic) -> tuple[float, float]:
    """The interval of _percentile_bootstrap without scipy.stats.bootstrap: the same resampling (one draw of
    BOOTSTRAP_RESAMPLES x n row indices from the same seeded generator, shared by the samples: paired) and the
    same percentiles, so it gives scipy's numbers (test_report.py compares them)."""
    n = data[0].shape[-1]
    rows = _rng().integers(0, n, (BOOTSTRAP_RESAMPLES, n))
    theta = statistic(*(d[..., rows] for d in data), axis=-1)
    alpha = (1 - 0.95) / 2
    return float(np.percentile(theta, alpha * 100, axis=-1)), float(np.percentile(theta, (1 - alpha) * 100, axis=-1))


def _finite(values) -> np.ndarray:
    return np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)


def mean_ci(values, bounds: tuple[float, float] = (0.0, math.inf)) -> Figure:
    """Mean with a 95 % interval inside the metric's bounds (every mean here is of a quantity >= 0):
    a percentile bootstrap (inside the data's range) from SMALL_N samples on; below that, where the
    percentile bootstrap is known to be too narrow (with 2 samples it is their range), Student t
    clipped to the bounds."""
    v = _finite(values)
    if len(v) == 0:
        return NONE
    if len(v) == 1 or np.ptp(v) == 0:
        return Figure(float(v.mean()), float(v.mean()), float(v.mean()), len(v))
    if len(v) < SMALL_N:
        t = student_t_ci(v)
        return Figure(t.value, max(bounds[0], t.low), min(bounds[1], t.high), len(v))
    lo, hi = _percentile_bootstrap((v,), np.mean)
    return Figure(float(v.mean()), lo, hi, len(v))


def student_t_ci(values) -> Figure:
    """Mean with a Student-t 95 % interval (the previous report's; kept for the before/after table)."""
    v = _finite(values)
    if len(v) == 0:
        return NONE
    if len(v) == 1 or np.std(v) == 0:
        return Figure(float(v.mean()), float(v.mean()), float(v.mean()), len(v))
    half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v))
    return Figure(float(v.mean()), float(v.mean() - half), float(v.mean() + half), len(v))


def wilson(successes: float, n: int) -> Figure:
    """A proportion with its Wilson 95 % interval."""
    if n == 0:
        return NONE
    z = 1.959963984540054
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return Figure(p, max(0.0, centre - half), min(1.0, centre + half), n)


def pooled_ratio_ci(numerators, denominators) -> Figure:
    """sum(num) / sum(den) over trials with a 95 % percentile bootstrap clustered by trial: trials (with
    den > 0) are resampled whole, so hazards of one trial move together. When every trial has the same
    ratio (e.g. all hazards avoided) the bootstrap cannot vary; then the Wilson interval of that ratio
    over the number of trials stands in (each trial one observation: the cautious reading); so it does
    with fewer than SMALL_N trials, where the bootstrap is too narrow."""
    num, den = np.asarray(numerators, dtype=np.float64), np.asarray(denominators, dtype=np.float64)
    keep = den > 0
    num, den = num[keep], den[keep]
    if den.sum() == 0:
        return NONE
    value = float(num.sum() / den.sum())
    n, k = int(den.sum()), len(den)
    ratios = num / den
    if k < SMALL_N or np.ptp(ratios) == 0:
        w = wilson(value * k, k)
        return Figure(value, w.low, w.high, n, k)
    lo, hi = _percentile_bootstrap((num, den), lambda a, b, axis: a.sum(axis) / b.sum(axis))
    return Figure(value, lo, hi, n, k)


def censored_median(times, limit_s: float) -> Figure:
    """Median time to goal over all trials, a non-arrival (None) counted as limit_s (right-censored);
    a percentile-bootstrap interval. Value None when half or more of the trials did not arrive."""
    t = np.asarray([limit_s if x is None else min(float(x), limit_s) for x in times], dtype=np.float64)
    if len(t) == 0:
        return NONE
    arrived = sum(x is not None for x in times)
    med = float(np.median(t))
    if 2 * arrived <= len(t):   # the median is at (or beyond) the limit: only "not reached by half" is known
        return Figure(None, None, limit_s, len(t))
    if np.ptp(t) == 0:
        return Figure(med, med, med, len(t))
    lo, hi = _percentile_bootstrap((t,), np.median)
    return Figure(med, lo, hi, len(t))


def terrain_group(row: dict) -> str:
    """Non-rough = the flat kind (no hazard); every other terrain is an obstacle terrain."""
    return "non_rough" if row["terrain"] == "flat" else "obstacle"


def terrain_name(row: dict) -> str:
    return terrain_label(row["terrain"])


def split_by_odometry(rows: list[dict]) -> bool:
    """True when the rows used more than one odometry source: each is then a column of its own."""
    return len({r.get("odometry") or "default" for r in rows}) > 1


def variant(row: dict, by_odometry: bool) -> str:
    """The column a row belongs to: its method, and its odometry source when those differ."""
    return f"{row['method']}@{row.get('odometry') or 'default'}" if by_odometry else row["method"]


def variant_title(v: str) -> str:
    method, _, odometry = v.partition("@")
    title = METHOD_TITLES.get(method, method)
    return f"{title} ({odometry} odometry)" if odometry else title


def _check_version(rows: list[dict]) -> None:
    old = [r["key"] for r in rows if r.get("metrics_version", 1) < 2]
    if old:
        raise ValueError(f"{len(old)} trial rows (e.g. {old[0]}) were scored by an older metrics version; "
                         "recompute them from their recordings with `scripts/evaluate ... --rescore` "
                         "(copy trials.jsonl first to keep the old scores for `python3 -m nanuk_evaluation.report compare`)")


def _cells(rows: list[dict], by_odometry: bool) -> dict[str, dict[tuple[str, str], list[dict]]]:
    ok = [r for r in rows if r.get("status") == "ok"]
    out: dict[str, dict[tuple[str, str], list[dict]]] = {"by_group": {}, "by_terrain": {}}
    for key_fn, slot in ((terrain_group, "by_group"), (terrain_name, "by_terrain")):
        for r in ok:
            out[slot].setdefault((variant(r, by_odometry), key_fn(r)), []).append(r)
    return out


def aggregate(rows: list[dict], summary=None) -> dict:
    """Figures per (method [@odometry], group) and per (method [@odometry], terrain name)."""
    summary = summary or summarise
    ok = [r for r in rows if r.get("status") == "ok"]
    if summary is summarise:
        _check_version(ok)
    by_odo = split_by_odometry(ok)
    out: dict = {"by_group": {}, "by_terrain": {}, "failed_trials": sum(r.get("status") != "ok" for r in rows),
                 "by_odometry": by_odo}
    for slot, cells in _cells(rows, by_odo).items():
        for (v, name), rs in sorted(cells.items()):
            out[slot][f"{v}/{name}"] = summary(rs)
    return out


def summarise(rs: list[dict]) -> dict:
    """The figures of one column (current definitions, metrics.py version 2)."""
    met = [r["hazards_met"] for r in rs]
    entered = [r["hazards_entered"] for r in rs]
    reached = [r for r in rs if r["reached_goal"]]
    limit = max(float(r.get("time_limit_s") or DEFAULT_TIME_LIMIT_S) for r in rs)
    f = {
        "trials": len(rs),
        # pooled over every hazard met in every trial, interval clustered by trial
        "avoidance_rate": pooled_ratio_ci([m - e for m, e in zip(met, entered)], met),
        "hazards_met_per_trial": mean_ci(met),
        "hazards_entered_per_trial": mean_ci(entered),
        "success_rate": wilson(sum(r["success"] for r in rs), len(rs)),
        "reached_rate": wilson(len(reached), len(rs)),
        "stuck_rate": wilson(sum(r["stuck"] for r in rs), len(rs)),
        "tipped_rate": wilson(sum(r["tipped"] for r in rs), len(rs)),
        "average_slope_deg": mean_ci([r["average_slope_deg"] for r in rs]),
        "time_to_goal_s": mean_ci([r["time_to_goal_s"] for r in reached]),
        "time_to_goal_median_s": censored_median([r["time_to_goal_s"] if r["reached_goal"] else None for r in rs], limit),
        "deviation_mean_m": mean_ci([r["deviation_mean_m"] for r in rs]),
        "deviation_max_m": mean_ci([r["deviation_max_m"] for r in rs]),
        "route_covered_share": mean_ci([r["route_covered_share"] for r in rs], (0.0, 1.0)),
        "path_length_m": mean_ci([r["path_length_m"] for r in rs]),
        "min_clearance_m": mean_ci([r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None]),
    }
    return {**{k: (v.__dict__ if isinstance(v, Figure) else v) for k, v in f.items()}, "time_limit_s": limit}


def summarise_legacy(rs: list[dict]) -> dict:
    """The figures as the previous report computed them from the same rows (metrics.py version 1 fields:
    avoidance over on-route hazards only, pooled as if independent; Student-t means), for before/after."""
    on_route = sum(r["hazards_on_route"] for r in rs)
    avoided = on_route - sum(r["hazards_on_route_entered"] for r in rs)
    reached = [r for r in rs if r["reached_goal"]]
    f = {
        "trials": len(rs),
        "avoidance_rate": wilson(avoided, on_route) if on_route else NONE,
        "hazards_entered_per_trial": student_t_ci([r["hazards_entered"] for r in rs]),
        "success_rate": wilson(sum(r["success"] for r in rs), len(rs)),
        "reached_rate": wilson(len(reached), len(rs)),
        "stuck_rate": wilson(sum(r["stuck"] for r in rs), len(rs)),
        "tipped_rate": wilson(sum(r["tipped"] for r in rs), len(rs)),
        "average_slope_deg": student_t_ci([r["average_slope_deg"] for r in rs]),
        "time_to_goal_s": student_t_ci([r["time_to_goal_s"] for r in reached]),
        "deviation_max_m": student_t_ci([r["deviation_max_m"] for r in rs]),
        "deviation_mean_m": student_t_ci([r["deviation_mean_m"] for r in rs]),
    }
    return {k: (v.__dict__ if isinstance(v, Figure) else v) for k, v in f.items()}


# ---- tables -------------------------------------------------------------------------------------
TABLE_ROWS = [  # (label, key, format, scale)
    ("Avoidance rate (%)", "avoidance_rate", "{:.0f}", 100.0),
    ("Hazards entered per trial", "hazards_entered_per_trial", "{:.2f}", 1.0),
    ("Hazards met per trial", "hazards_met_per_trial", "{:.2f}", 1.0),
    ("Average slope (°)", "average_slope_deg", "{:.2f}", 1.0),
    ("Time to goal (s)", "time_to_goal_s", "{:.1f}", 1.0),                       # mean of the arrivals
    ("Time to goal, median of all trials (s)", "time_to_goal_median_s", "{:.1f}", 1.0),
    ("Path deviation, max (m)", "deviation_max_m", "{:.2f}", 1.0),
    ("Path deviation, mean (m)", "deviation_mean_m", "{:.2f}", 1.0),
    ("Route covered (%)", "route_covered_share", "{:.0f}", 100.0),
    ("Success rate (%)", "success_rate", "{:.0f}", 100.0),
    ("Reached goal (%)", "reached_rate", "{:.0f}", 100.0),
    ("Stuck (%)", "stuck_rate", "{:.0f}", 100.0),
    ("Tipped over (%)", "tipped_rate", "{:.0f}", 100.0),
    ("Path length (m)", "path_length_m", "{:.1f}", 1.0),
    ("Min. clearance (m)", "min_clearance_m", "{:.2f}", 1.0),
]
PARTIAL_ROUTE_KEYS = {"average_slope_deg", "deviation_max_m", "deviation_mean_m"}
NOTES = [
    "Avoidance: of the hazards met (on the route as far as the vehicle got, or entered anywhere), the share "
    "not entered; pooled over hazards, n = hazards, interval a bootstrap clustered by trial.",
    "Time to goal: the mean over the trials that reached the goal only, their share beside it. Median of "
    "all trials: a non-arrival counted at the time limit; \"> limit\" when half or more did not arrive.",
    f"† Slope and deviation are measured over the part of the route the vehicle covered (mean route covered "
    f"below {PARTIAL_ROUTE_SHARE:.0%}): a vehicle stopped early was measured over a few metres only.",
]


def cell(summary: dict | None, key: str, fmt: str, scale: float) -> str:
    if summary is None:
        return "—"
    if key not in summary:
        return "n/a"
    f = Figure(**summary[key])
    if key == "time_to_goal_s":
        reached = Figure(**summary["reached_rate"])
        share = f"{round(reached.value * reached.n)}/{reached.n} arrived"
        return f"{f.text(fmt, scale)}; {share}" if f.value is not None else f"not reached (0/{reached.n})"
    if key == "time_to_goal_median_s" and f.value is None and f.n:
        return f"> {summary['time_limit_s']:.0f} (n={f.n})"
    text = f.text(fmt, scale)
    if key in PARTIAL_ROUTE_KEYS and "route_covered_share" in summary:
        covered = Figure(**summary["route_covered_share"]).value
        if covered is not None and covered < PARTIAL_ROUTE_SHARE:
            text += f" † over {covered:.0%} of the route"
    return text


def group_key(v: str) -> tuple:
    method = v.partition("@")[0]
    return (METHOD_ORDER.index(method) if method in METHOD_ORDER else len(METHOD_ORDER), v)


def columns_of(agg: dict) -> list[tuple[str, str]]:
    """(variant, group) columns in the paper's order: methods (paper, fused, baseline, others), then groups."""
    cols = {tuple(k.split("/", 1)) for k in agg["by_group"]}
    return sorted(cols, key=lambda c: (group_key(c[0]), GROUP_ORDER.index(c[1]) if c[1] in GROUP_ORDER else 9))


def _header(columns) -> list[str]:
    return ["| Metric | " + " | ".join(f"{variant_title(m)} — {GROUP_TITLES.get(g, g)}" for m, g in columns) + " |",
            "|" + "---|" * (len(columns) + 1)]


def table_markdown(agg: dict, columns=None, with_paper: bool = False) -> str:
    columns = columns or columns_of(agg)
    lines = _header(columns)
    for label, key, fmt, scale in TABLE_ROWS:
        vals = [cell(agg["by_group"].get(f"{m}/{g}"), key, fmt, scale) for m, g in columns]
        lines.append(f"| {label} | " + " | ".join(vals) + " |")
    lines.append("| Trials | " + " | ".join(str(agg["by_group"].get(f"{m}/{g}", {}).get("trials", 0))
                                           for m, g in columns) + " |")
    lines += [""] + NOTES
    if with_paper:
        lines += ["", "The paper's Table II (Gazebo, a handful of runs):", ""]
        lines += _header(PAPER_COLUMNS)
        for label, key in (("Avoidance rate (%)", "avoidance_rate"), ("Average slope (°)", "average_slope_deg"),
                           ("Time to goal (s)", "time_to_goal_s"), ("Path deviation (m)", "deviation_max_m")):
            vals = ["*" if PAPER_TABLE[c][key] is None else str(PAPER_TABLE[c][key]) for c in PAPER_COLUMNS]
            lines.append(f"| {label} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def per_terrain_markdown(agg: dict) -> str:
    lines = ["| Terrain | Method | Trials | Avoidance (%) | Entered / trial | Success (%) | Avg slope (°) | "
             "Time to goal (s) | Dev. max (m) |", "|---|---|---|---|---|---|---|---|---|"]
    for key, s in sorted(agg["by_terrain"].items(), key=lambda kv: (group_key(kv[0].split("/", 1)[0]), kv[0])):
        v, name = key.split("/", 1)
        lines.append(f"| {name} | {variant_title(v)} | {s['trials']} | {cell(s, 'avoidance_rate', '{:.0f}', 100)} | "
                     f"{cell(s, 'hazards_entered_per_trial', '{:.2f}', 1)} | "
                     f"{cell(s, 'success_rate', '{:.0f}', 100)} | {cell(s, 'average_slope_deg', '{:.2f}', 1)} | "
                     f"{cell(s, 'time_to_goal_s', '{:.1f}', 1)} | {cell(s, 'deviation_max_m', '{:.2f}', 1)} |")
    return "\n".join(lines)


def terrain_order(name: str) -> tuple:
    """Terrains in the generator's order (kinds, then families), then files and bundles by name."""
    return (KINDS.index(name) if name in KINDS else len(KINDS), name)


def _terrain_variants(cells: dict) -> dict[str, list[str]]:
    """terrain name -> its variants (columns) in the paper's order, from 'variant/terrain' keys."""
    out: dict[str, list[str]] = {}
    for key in cells:
        v, name = key.split("/", 1)
        out.setdefault(name, []).append(v)
    return {name: sorted(vs, key=group_key) for name, vs in sorted(out.items(), key=lambda kv: terrain_order(kv[0]))}


def per_family_tables_markdown(agg: dict) -> str:
    """Table II (every row of the main table) for each terrain (kind, family, file), methods as columns."""
    out: list[str] = []
    for name, variants in _terrain_variants(agg["by_terrain"]).items():
        out += [f"### {name}", "",
                "| Metric | " + " | ".join(variant_title(v) for v in variants) + " |",
                "|" + "---|" * (len(variants) + 1)]
        for label, key, fmt, scale in TABLE_ROWS:
            vals = [cell(agg["by_terrain"].get(f"{v}/{name}"), key, fmt, scale) for v in variants]
            out.append(f"| {label} | " + " | ".join(vals) + " |")
        out += ["| Trials | " + " | ".join(str(agg["by_terrain"][f"{v}/{name}"]["trials"]) for v in variants) + " |", ""]
    return "\n".join(out).rstrip()


# How a trial ended, one ending per trial (the columns of the endings table, in this order). Goal and
# hazard_entered split the arrivals (reached the goal without / after entering a hazard: goal = success);
# the others are metrics' `end` of a trial that did not arrive (tipped also when it tipped and arrived).
ENDINGS = [("goal", "Goal"), ("hazard_entered", "Hazard entered"), ("tipped", "Tipped"), ("stuck", "Stuck"),
           ("time_limit", "Time limit"), ("no_route", "No route"), ("missed_goal", "Missed goal")]
TALLIES = ("trials", "any_hazard_entered", "any_side_swing", "swing_scored")   # endings' counts that are not endings


def ending(row: dict) -> str:
    """The ending of one scored trial (ENDINGS' names; another `end` value is returned as it is)."""
    end = row.get("end")
    if end is None:   # rows without `end`: from the flags
        end = "goal" if row["reached_goal"] else "tipped" if row["tipped"] else "stuck" if row["stuck"] else "time_limit"
    if row.get("tipped") or end == "tipped":
        return "tipped"
    if end == "goal":
        return "hazard_entered" if row.get("hazards_entered", 0) > 0 else "goal"
    return str(end)


def endings(rows: list[dict]) -> dict[str, dict[str, dict[str, int]]]:
    """{terrain: {variant: {ending: count, ..., "trials": n, "any_hazard_entered": n}}} over the scored
    (status ok) trials; every ENDINGS name is present (0 when no trial ended so), other `end` values too;
    "any_side_swing" (trials with a side swing) and "swing_scored" (trials with the metric) where rows have it."""
    ok = [r for r in rows if r.get("status") == "ok"]
    by_odo = split_by_odometry(ok)
    out: dict[str, dict[str, dict[str, int]]] = {}
    for r in ok:
        c = out.setdefault(terrain_name(r), {}).setdefault(variant(r, by_odo), {k: 0 for k, _ in ENDINGS})
        e = ending(r)
        c[e] = c.get(e, 0) + 1
        c["trials"] = c.get("trials", 0) + 1
        c["any_hazard_entered"] = c.get("any_hazard_entered", 0) + int(r.get("hazards_entered", 0) > 0)
        if r.get("side_swings") is not None:   # rows scored before the metric have none
            c["swing_scored"] = c.get("swing_scored", 0) + 1
            c["any_side_swing"] = c.get("any_side_swing", 0) + int(r["side_swings"] > 0)
    return {t: dict(sorted(vs.items(), key=lambda kv: group_key(kv[0])))
            for t, vs in sorted(out.items(), key=lambda kv: terrain_order(kv[0]))}


def endings_markdown(ends: dict[str, dict[str, dict[str, int]]]) -> str:
    """The endings table: one row per terrain and method, a column per ending (counts of trials)."""
    known = [k for k, _ in ENDINGS]
    others = sorted({k for vs in ends.values() for c in vs.values() for k in c} - set(known) - set(TALLIES))
    titles = [t for _, t in ENDINGS] + [o.replace("_", " ").capitalize() for o in others]
    lines = ["| Terrain | Method | Trials | " + " | ".join(titles)
             + " | Entered a hazard (any ending) | Changed sides of a hazard |",
             "|" + "---|" * (len(titles) + 5)]
    for name, vs in ends.items():
        for v, c in vs.items():
            swung = c.get("any_side_swing", 0) if c.get("swing_scored") else "*"
            lines.append(f"| {name} | {variant_title(v)} | {c['trials']} | "
                         + " | ".join(str(c.get(k, 0)) for k in known + others)
                         + f" | {c['any_hazard_entered']} | {swung} |")
    return "\n".join(lines)


ENDINGS_NOTE = ("One ending per trial: Goal = reached the goal without entering a hazard (a success); Hazard "
                "entered = reached it after entering one; Tipped; Stuck (the simulator's stuck rule); Time limit "
                "(not arrived by the limit); No route (the stack declared NO_ROUTE); Missed goal (the stack stopped at its "
                "own estimate of the goal, farther than the goal tolerance in ground truth: localisation). Entered a "
                "hazard counts the trials that entered one whatever their ending; Changed sides, the trials that "
                "changed sides of a hazard while approaching it (metrics.side_swings; * when the rows predate it).")


COMPARE_ROWS = [  # (label, key, format, scale): figures both scorings have
    ("Avoidance rate (%)", "avoidance_rate", "{:.0f}", 100.0),
    ("Hazards entered per trial", "hazards_entered_per_trial", "{:.2f}", 1.0),
    ("Success rate (%)", "success_rate", "{:.0f}", 100.0),
    ("Reached goal (%)", "reached_rate", "{:.0f}", 100.0),
    ("Stuck (%)", "stuck_rate", "{:.0f}", 100.0),
    ("Tipped over (%)", "tipped_rate", "{:.0f}", 100.0),
    ("Average slope (°)", "average_slope_deg", "{:.2f}", 1.0),
    ("Time to goal (s)", "time_to_goal_s", "{:.1f}", 1.0),
    ("Path deviation, max (m)", "deviation_max_m", "{:.2f}", 1.0),
]


def compare_markdown(before_rows: list[dict], after_rows: list[dict]) -> str:
    """Before / after: the old rows with the previous report's aggregation (summarise_legacy), the
    rescored rows with the current one, per column of the paper's table."""
    before, after = aggregate(before_rows, summarise_legacy), aggregate(after_rows)
    columns = sorted({tuple(k.split("/", 1)) for k in list(before["by_group"]) + list(after["by_group"])},
                     key=lambda c: (group_key(c[0]), GROUP_ORDER.index(c[1]) if c[1] in GROUP_ORDER else 9))
    lines = ["| Metric | " + " | ".join(f"{variant_title(m)} — {GROUP_TITLES.get(g, g)}: {w}"
                                        for m, g in columns for w in ("before", "after")) + " |",
             "|" + "---|" * (2 * len(columns) + 1)]
    cells = [(before["by_group"].get(f"{m}/{g}"), after["by_group"].get(f"{m}/{g}")) for m, g in columns]
    for label, key, fmt, scale in COMPARE_ROWS:
        vals = [cell(s, key, fmt, scale) for pair in cells for s in pair]
        lines.append(f"| {label} | " + " | ".join(vals) + " |")
    lines.append("| Trials | " + " | ".join(str((s or {}).get("trials", 0)) for pair in cells for s in pair) + " |")
    return "\n".join(lines)


def seed_order(row: dict) -> str:
    """Sort key of a row's seed: numeric order for the integer seeds of a run (2 before 10)."""
    return str(row.get("seed")).zfill(9)


def rerun_markdown(first_rows: list[dict], second_rows: list[dict]) -> str:
    """Two runs of the same trials (same keys: terrain, seed, method): per terrain and method, how many of the
    trials both ran (status ok) ended the same way (`ending`, so a goal after entering a hazard is not a goal),
    and the trials that did not, with both endings and hazards entered. Raises ValueError when no trial is in both."""
    first = {r["key"]: r for r in first_rows if r.get("status") == "ok"}
    second = {r["key"]: r for r in second_rows if r.get("status") == "ok"}
    both = sorted(first.keys() & second.keys(), key=lambda k: (seed_order(first[k]), k))
    if not both:
        raise ValueError("the two runs have no scored trial in common: pass two trials.jsonl of the same "
                         "terrains, seeds and methods")
    cells: dict[tuple[str, str], list[str]] = {}
    for k in both:
        cells.setdefault((terrain_name(first[k]), first[k]["method"]), []).append(k)
    lines = ["| Terrain | Method | Trials in both | Same ending | Different |", "|---|---|---|---|---|"]
    changed = []
    for (name, method), keys in sorted(cells.items(), key=lambda kv: (terrain_order(kv[0][0]), kv[0][1])):
        diff = [k for k in keys if ending(first[k]) != ending(second[k])]
        lines.append(f"| {name} | {method} | {len(keys)} | {len(keys) - len(diff)} | {len(diff)} |")
        changed += diff
    same = len(both) - len(changed)
    lines += ["", f"Same ending in {same} of {len(both)} trials; only in one run: "
              f"{len(first.keys() ^ second.keys())}."]
    for k in changed:
        a, b = first[k], second[k]
        lines.append(f"- {k}: {ending(a)} ({a.get('hazards_entered', 0)} entered) then {ending(b)} "
                     f"({b.get('hazards_entered', 0)} entered)")
    return "\n".join(lines)


def ghosts_markdown(out: Path, rows: list[dict], p: MetricParams | None = None) -> str:
    """Each trial's worst local_map sample of ghost cells (metrics.worst_ghosts, from its recording.npz and
    terrain.tif): when, how many, how far from the vehicle (its ground-truth pose then), which moving bodies
    had covered them (id: size, cells) and how long before. What a ghost count is made of: a walker's trail
    beside the vehicle or a body's 10 m away. '' when no trial had ghost cells."""
    p = p or MetricParams()
    lines = ["| Trial | Ghost cells | t (s) | Vehicle at (m) | From the vehicle, min / median / max (m) | "
             "Bodies that covered them (id: size m, cells) | Since covered, median (s) |", "|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r.get("status") == "ok" and (r.get("ghost_cells") or 0) > 0),
                    key=lambda r: (terrain_order(terrain_name(r)), seed_order(r), r["key"])):
        d = out / "trials" / r["key"]
        if not (d / "recording.npz").is_file() or not (d / "terrain.tif").is_file():
            lines.append(f"| {r['key']} | {r['ghost_cells']} | * | (no recording.npz and terrain.tif in {d}) | | | |")
            continue
        rec = np.load(d / "recording.npz", allow_pickle=False)
        poses = rec["poses"]
        traj = Trajectory(t=poses[:, 0], x=poses[:, 1], y=poses[:, 2], yaw=poses[:, 3], tilt=poses[:, 4])
        inputs = mover_inputs(rec)
        g = worst_ghosts(read_terrain_tif(d / "terrain.tif"), inputs["movers"], inputs["lethal"], p, traj)
        if not len(g.xy):
            continue
        j = int(np.clip(np.searchsorted(traj.t, g.t), 0, len(traj.t) - 1))
        dist = np.hypot(g.xy[:, 0] - traj.x[j], g.xy[:, 1] - traj.y[j])
        sizes = {int(m[1]): (m[5], m[6]) for m in inputs["movers"]}
        ids, counts = np.unique(g.body, return_counts=True)
        bodies = ", ".join(f"{b}: {sizes[b][0]:.2f} × {sizes[b][1]:.2f}, {n}" for b, n in zip(ids, counts) if b in sizes)
        lines.append(f"| {r['key']} | {len(g.xy)} | {g.t:.1f} | ({traj.x[j]:.1f}, {traj.y[j]:.1f}) | {dist.min():.1f} / "
                     f"{np.median(dist):.1f} / {dist.max():.1f} | {bodies} | {np.median(g.since_s):.1f} |")
    return "\n".join(lines) if len(lines) > 2 else ""


def entered_markdown(out: Path, rows: list[dict]) -> str:
    """Each hazard the simulator saw entered (its first HAZARD_ENTERED event per trial), from the trials' own
    recording.npz and terrain.tif: when, where the body centre was, and the hazard (its label in the terrain's
    8-connected hazard regions, cells, extent in x and y, lowest and highest ground under it). '' when none."""
    lines = ["| Trial | t (s) | Vehicle at (m) | Hazard | Cells | Extent x × y (m) | Ground, lowest / highest (m) |",
             "|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r.get("status") == "ok" and r.get("hazards_entered", 0) > 0),
                    key=lambda r: (terrain_order(terrain_name(r)), seed_order(r), r["key"])):
        d = out / "trials" / r["key"]
        if not (d / "recording.npz").is_file() or not (d / "terrain.tif").is_file():
            lines.append(f"| {r['key']} | * | * | (no recording.npz and terrain.tif in {d}) | | | |")
            continue
        events = json.loads(str(np.load(d / "recording.npz", allow_pickle=False)["events"]))
        terrain = read_terrain_tif(d / "terrain.tif")
        labels, _ = terrain.hazard_labels()
        xs, ys = terrain.cell_centres()
        seen: set[int] = set()
        for e in events:
            h = entered_hazard_id(e)
            if h is None or h in seen:
                continue
            seen.add(h)
            rr, cc = np.nonzero(labels == h)
            if not len(rr):
                lines.append(f"| {r['key']} | {e['t']:.1f} | ({e['x']:.2f}, {e['y']:.2f}) | {h} (not in the terrain's "
                             "hazards) | | | |")
                continue
            ex = xs[cc].max() - xs[cc].min() + terrain.resolution
            ey = ys[rr].max() - ys[rr].min() + terrain.resolution
            z = terrain.height[rr, cc]
            lines.append(f"| {r['key']} | {e['t']:.1f} | ({e['x']:.2f}, {e['y']:.2f}) | {h} | {len(rr)} | "
                         f"{ex:.1f} × {ey:.1f} | {z.min():.2f} / {z.max():.2f} |")
    return "\n".join(lines) if len(lines) > 2 else ""


def required_passage_m(hazards: list[dict]) -> float:
    """The widest passage of the narrowest wall a route must pass: over the walls that span the whole terrain
    (`full_span`: no way round), the least of each one's widest passage (m); inf when no wall spans it."""
    widths = [max(q["width"] for q in h["passages"]) for h in hazards
              if h.get("type") == "wall" and h.get("full_span") and h.get("passages")]
    return min(widths) if widths else math.inf


def passages_markdown(runs: list[tuple[str, list[dict]]]) -> str:
    """The passages of the walls each procedural trial of the runs had to pass, as this commit's generator draws
    its terrain with the default course (`generate(kind, seed)`), against how it ended; then the endings by
    whether that passage is narrower than the vehicle's collision width as this commit's URDF holds it (the
    footprint since the tyres' collision shapes are cut spheres; whole spheres made it 0.885 m before, and a
    narrower passage could only be squeezed through). '' when no trial had a wall spanning it."""
    dims = vehicle_dimensions()
    course = CourseParams()
    lines = ["| Run | Trial | Walls spanning the terrain: passages (m) | Required (m) | Vehicle widths | Ending |",
             "|---|---|---|---|---|---|"]
    tally: dict[tuple[str, bool], dict[str, int]] = {}
    for name, rows in runs:
        for r in sorted((r for r in rows if r.get("status") == "ok" and r["terrain"] in KINDS),
                        key=lambda r: (terrain_order(terrain_name(r)), seed_order(r), r["key"])):
            hazards = generate(r["terrain"], int(r["seed"]), course).info.get("hazards", [])
            need = required_passage_m(hazards)
            if not math.isfinite(need):
                continue
            walls = "; ".join(f"x {h['x']:.1f}: " + ", ".join(f"{q['width']:.3f}" for q in h["passages"])
                              for h in hazards if h.get("type") == "wall" and h.get("full_span"))
            end = ending(r)
            lines.append(f"| {name} | {r['key']} | {walls} | {need:.3f} | {need / dims.width_m:.2f} | {end} |")
            cell = tally.setdefault((name, need < dims.collision_width_m), {})
            cell[end] = cell.get(end, 0) + 1
    if len(lines) == 2:
        return ""
    lines += ["", f"Endings by the required passage against the collision width ({dims.collision_width_m:.3f} m; "
              f"footprint {dims.width_m:.3f} m):", "", "| Run | Required passage | Trials | Endings |", "|---|---|---|---|"]
    for (name, narrower), cell in sorted(tally.items(), key=lambda kv: (kv[0][0], not kv[0][1])):
        side = "narrower than the collision width" if narrower else "at least the collision width"
        ends = ", ".join(f"{k} {v}" for k, v in sorted(cell.items(), key=lambda kv: -kv[1]))
        lines.append(f"| {name} | {side} | {sum(cell.values())} | {ends} |")
    return "\n".join(lines)


CSV_FIELDS = ["key", "terrain", "seed", "method", "odometry", "status", "end_reason", "end", "reached_goal", "success",
              "stuck", "tipped", "time_to_goal_s", "time_limit_s", "hazards_met", "hazards_entered", "hazards_on_route",
              "hazards_beyond_reach", "hazards_on_route_entered", "hazards_entered_off_route", "hazards_entered_events",
              "avoidance_rate", "average_slope_deg", "max_slope_deg", "deviation_mean_m", "deviation_max_m",
              "path_length_m", "reference_length_m", "route_covered_m", "route_covered_share", "min_clearance_m",
              "max_tilt_deg", "override_share", "metrics_version", "wall_time_s", "error",
              "collisions", "ghost_cells", "time_lost_s", "side_swings",
              "gnss_preset", "loc_error_m_median", "loc_error_m_p95", "loc_error_m_max", "loc_error_samples"]


def localisation_markdown(rows: list[dict]) -> str:
    """Map-frame localisation error per terrain and method (issue 20; metrics.localisation_error): the median
    over trials of each trial's median and 95th percentile, the largest maximum; '' when no trial has samples."""
    cells: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        if r.get("status") == "ok" and r.get("loc_error_samples"):
            v = r["method"] + (f" @{r['odometry']}" if r.get("odometry", "realistic") != "realistic" else "")
            v += f" (GNSS {r['gnss_preset']})" if r.get("gnss_preset") else ""
            cells.setdefault((terrain_name(r), v), []).append(r)
    if not cells:
        return ""
    lines = ["| Terrain | Method | Trials | Median error (m) | p95 error (m) | Max error (m) |", "|---|---|---|---|---|---|"]
    for (name, v), rs in sorted(cells.items(), key=lambda kv: (terrain_order(kv[0][0]), kv[0][1])):
        med = float(np.median([r["loc_error_m_median"] for r in rs]))
        p95 = float(np.median([r["loc_error_m_p95"] for r in rs]))
        worst = max(r["loc_error_m_max"] for r in rs)
        lines.append(f"| {name} | {v} | {len(rs)} | {med:.2f} | {p95:.2f} | {worst:.2f} |")
    return "\n".join(lines + ["", "The localised pose is the stack's TF map->base_link against ground truth at the "
                              "same stamp, sampled every 0.5 s of sim time by trial_recorder; median and p95 are "
                              "the median over trials of each trial's figure, max the largest of any trial."])


def movers_markdown(rows: list[dict]) -> str:
    """Moving bodies (issue 22; metrics.py): per terrain and method, the trials with movers, collisions (the
    trials with any fail), ghost cells (each trial's most at once: median and largest) and time lost standing
    near a body (median, 95 % interval); '' when no trial had movers."""
    cells: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        if r.get("status") == "ok" and r.get("time_lost_s") is not None:
            cells.setdefault((terrain_name(r), r["method"]), []).append(r)
    if not cells:
        return ""
    lines = ["| Terrain | Method | Trials | Success (%) | Trials with a collision (%) | Collisions per trial | "
             "Ghost cells, median [max] | Time lost (s), median | Time lost (s), mean |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (name, method), rs in sorted(cells.items(), key=lambda kv: (terrain_order(kv[0][0]), kv[0][1])):
        ghosts = [r["ghost_cells"] for r in rs if r.get("ghost_cells") is not None]
        ghost = f"{np.median(ghosts):.0f} [{max(ghosts)}]" if ghosts else "*"
        lost = [r["time_lost_s"] for r in rs]
        success = wilson(sum(r["success"] for r in rs), len(rs)).text("{:.0f}", 100.0)
        hit = wilson(sum(r.get("collisions", 0) > 0 for r in rs), len(rs)).text("{:.0f}", 100.0)
        lines.append(f"| {name} | {method} | {len(rs)} | {success} | {hit} | "
                     f"{mean_ci([r.get('collisions', 0) for r in rs]).text()} | {ghost} | {np.median(lost):.1f} | "
                     f"{mean_ci(lost).text('{:.1f}')} |")
    return "\n".join(lines + ["", "Ghost cells: lethal cells of local_map that a moving body covered (its box grown by "
                              "0.75 m) and left more than 1 s before, away from static hazards; a trial's figure is "
                              "its largest count in one local_map (sampled at 2 Hz). Time lost: sim s standing "
                              "(< 0.1 m/s) after the first motion and before the goal with a body within 8 m."])


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)


def write_report(rows: list[dict], out: Path, command: str, params: dict) -> dict:
    """report.md, trials.csv, summary.json; returns the aggregate."""
    agg = aggregate(rows)
    agg["endings"] = endings(rows)
    write_csv(rows, out / "trials.csv")
    (out / "summary.json").write_text(json.dumps({"command": command, "parameters": params, **agg}, indent=2,
                                                 default=float))
    md = [
        "# Evaluation report: Table II of the paper, made repeatable", "",
        f"Command: `{command}`", "",
        f"Trials: {len(rows)} ({agg['failed_trials']} failed to run; see trials.csv and the trial logs).", "",
        "Each figure is the mean (rates: the pooled proportion) with its 95 % interval in brackets and the "
        "number of samples: Wilson for rates over trials; for means a percentile bootstrap, Student t clipped "
        f"to the metric's bounds below {SMALL_N} samples; for the pooled avoidance rate a bootstrap clustered by "
        f"trial, Wilson over the trials below {SMALL_N} trials ({BOOTSTRAP_RESAMPLES} resamples, seed "
        f"{BOOTSTRAP_SEED}). Non-rough = the `flat` terrain; Obstacle = every other terrain. Definitions: "
        "README, section Evaluation metrics (code: nanuk_evaluation/metrics.py, nanuk_sim/outcomes.py).", "",
        table_markdown(agg, with_paper=True), "",
        "## Per terrain", "", per_terrain_markdown(agg), "",
        "## Endings per terrain and method", "", endings_markdown(agg["endings"]), "", ENDINGS_NOTE, "",
        "## Table II per terrain", "", per_family_tables_markdown(agg), "",
        *(["## Localisation (map-frame error)", "", localisation_markdown(rows), ""] if localisation_markdown(rows)
          else []),
        *(["## Moving bodies", "", movers_markdown(rows), ""] if movers_markdown(rows) else []),
        "## Plots", "",
        "![trajectories](trajectories.png)", "", "![slope along the route](slope_profile.png)", "",
        "![obstacle heights](obstacle_heights.png)", "", "![per terrain](per_terrain.png)", "",
        "![endings](endings.png)", "",
    ]
    (out / "report.md").write_text("\n".join(md))
    return agg


def trial_rows(jsonl: Path) -> list[dict]:
    """Per trial key: the first successful row, else the latest failure (as scripts/evaluate reports)."""
    if not jsonl.is_file():
        raise FileNotFoundError(f"{jsonl} does not exist: pass an evaluation's OUT/trials.jsonl")
    latest: dict[str, dict] = {}
    for r in load_rows(jsonl):
        prev = latest.get(r["key"])
        if prev is None or prev.get("status") != "ok":
            latest[r["key"]] = r
    return list(latest.values())


KEEP_FIELDS = ("key", "terrain", "seed", "method", "odometry", "host", "wall_time_s")   # what a rescoring keeps


def rescore_rows(out: Path, rows: list[dict], time_limit_s: float) -> list[dict]:
    """Rows recomputed from each ok trial's OUT/trials/KEY/recording.npz and terrain.tif (others as they
    were); the rows given are not changed."""
    rp = RunParams(time_limit_s=time_limit_s)
    new = []
    for r in rows:
        d = out / "trials" / r["key"]
        if r.get("status") != "ok" or not (d / "recording.npz").is_file():
            new.append(r)
            continue
        keep = {k: r[k] for k in KEEP_FIELDS if k in r}
        new.append({**keep, **score_recording(d / "recording.npz", read_terrain_tif(d / "terrain.tif"), rp)})
    return new


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    t = sub.add_parser("table", help="the report's table of one trials.jsonl (current definitions)")
    t.add_argument("trials", type=Path, help="OUT/trials.jsonl of an evaluation")
    c = sub.add_parser("compare", help="before / after table of two scorings of the same trials")
    c.add_argument("before", type=Path, help="trials.jsonl as first scored (e.g. a copy taken before --rescore)")
    c.add_argument("after", type=Path, help="trials.jsonl after `scripts/evaluate ... --rescore`")
    r = sub.add_parser("rescore", help="score an evaluation's recordings again into a new file (trials.jsonl "
                       "untouched) and print the before/after table")
    r.add_argument("out", type=Path, help="the evaluation's output folder (trials.jsonl, trials/KEY/)")
    r.add_argument("--to", type=Path, help="rescored rows (default OUT/trials_rescored.jsonl)")
    r.add_argument("--time-limit", type=float, default=RunParams.time_limit_s,
                   help="the run's --time-limit (sim s): arrivals later than this are not reached")
    e = sub.add_parser("rerun", help="two runs of the same trials (e.g. the same seeds and commit): how many "
                       "ended the same way, and which did not")
    e.add_argument("first", type=Path, help="trials.jsonl of the first run")
    e.add_argument("second", type=Path, help="trials.jsonl of the second run")
    h = sub.add_parser("entered", help="each hazard the simulator saw entered: trial, sim time (s), where, the "
                       "hazard's cells, extent (m) and ground heights (m)")
    h.add_argument("out", type=Path, help="the evaluation's output folder (trials.jsonl, trials/KEY/)")
    gh = sub.add_parser("ghosts", help="each trial's worst sample of ghost cells (lethal local_map cells moving bodies "
                        "left): when, how many, how far from the vehicle, which bodies, how long since")
    gh.add_argument("out", type=Path, help="the evaluation's output folder (trials.jsonl, trials/KEY/)")
    g = sub.add_parser("passages", help="the passages (m) of the walls each trial had to pass (walls spanning its "
                       "terrain), the one it needed, and its ending; endings by that passage against the vehicle's "
                       "collision width")
    g.add_argument("outs", type=Path, nargs="+", help="evaluation output folders (each with trials.jsonl)")
    a = ap.parse_args(argv)
    try:
        if a.command == "table":
            rows = trial_rows(a.trials)
            print(table_markdown(aggregate(rows), with_paper=True))
            print("\nEndings per terrain and method:\n")
            print(endings_markdown(endings(rows)))
        elif a.command == "rescore":
            before = trial_rows(a.out / "trials.jsonl")
            after = rescore_rows(a.out, before, a.time_limit)
            to = a.to or a.out / "trials_rescored.jsonl"
            to.write_text("".join(json.dumps(x, default=float) + "\n" for x in after))
            print(compare_markdown(before, after))
            print(f"\nrescored rows: {to}")
        elif a.command == "rerun":
            print(rerun_markdown(trial_rows(a.first), trial_rows(a.second)))
        elif a.command == "passages":
            runs = [(str(o), trial_rows(o / "trials.jsonl")) for o in a.outs]
            print(passages_markdown(runs) or "no trial had a wall spanning its terrain")
        elif a.command == "ghosts":
            print(ghosts_markdown(a.out, trial_rows(a.out / "trials.jsonl")) or "no trial had ghost cells")
        elif a.command == "entered":
            print(entered_markdown(a.out, trial_rows(a.out / "trials.jsonl")) or "no hazard was entered")
        else:
            print(compare_markdown(trial_rows(a.before), trial_rows(a.after)))
    except (FileNotFoundError, ValueError) as exc:
        print(f"report: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
