"""The evaluation report: Table II of the paper from many trials, with 95 % intervals, CSV, JSON, plots."""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from nanuk_sim.evaluation import terrain_label

# The paper's Table II (Singh et al.), for the side-by-side printout. None = not applicable / stuck.
PAPER_TABLE = {
    ("paper", "non_rough"): {"avoidance_rate": None, "average_slope_deg": 0.7, "time_to_goal_s": 43, "deviation_max_m": 0.0},
    ("paper", "obstacle"): {"avoidance_rate": 95, "average_slope_deg": 2.7, "time_to_goal_s": 77, "deviation_max_m": 4.25},
    ("baseline", "non_rough"): {"avoidance_rate": None, "average_slope_deg": 0.7, "time_to_goal_s": 43, "deviation_max_m": 0.0},
    ("baseline", "obstacle"): {"avoidance_rate": 0, "average_slope_deg": 8.0, "time_to_goal_s": "Stuck", "deviation_max_m": "Stuck"},
}
METHOD_TITLES = {"paper": "Our approach", "baseline": "Baseline"}
GROUP_TITLES = {"non_rough": "Non-rough", "obstacle": "Obstacle"}


@dataclass
class Figure:
    """An aggregated figure: value, 95 % interval, number of samples behind it."""

    value: float | None
    low: float | None
    high: float | None
    n: int

    def text(self, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
        if self.value is None:
            return "*"
        s = fmt.format(self.value * scale)
        if self.low is not None and self.high is not None and self.n > 1:
            s += f" [{fmt.format(self.low * scale)}, {fmt.format(self.high * scale)}]"
        return s + f" (n={self.n})"


def mean_ci(values: list[float]) -> Figure:
    """Mean with a Student-t 95 % interval."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if len(v) == 0:
        return Figure(None, None, None, 0)
    if len(v) == 1 or np.std(v) == 0:
        return Figure(float(v.mean()), float(v.mean()), float(v.mean()), len(v))
    half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v))
    return Figure(float(v.mean()), float(v.mean() - half), float(v.mean() + half), len(v))


def wilson(successes: int, n: int) -> Figure:
    """A proportion with its Wilson 95 % interval."""
    if n == 0:
        return Figure(None, None, None, 0)
    z = 1.959963984540054
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return Figure(p, max(0.0, centre - half), min(1.0, centre + half), n)


def terrain_group(row: dict) -> str:
    """Non-rough = the flat kind (no hazard); every other terrain is an obstacle terrain."""
    return "non_rough" if row["terrain"] == "flat" else "obstacle"


def terrain_name(row: dict) -> str:
    return terrain_label(row["terrain"])


def aggregate(rows: list[dict]) -> dict:
    """Figures per (method, group) and per (method, terrain name)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    out: dict = {"by_group": {}, "by_terrain": {}, "failed_trials": sum(r.get("status") != "ok" for r in rows)}
    for key_fn, slot in ((terrain_group, "by_group"), (terrain_name, "by_terrain")):
        cells: dict[tuple[str, str], list[dict]] = {}
        for r in ok:
            cells.setdefault((r["method"], key_fn(r)), []).append(r)
        for (method, name), rs in sorted(cells.items()):
            out[slot][f"{method}/{name}"] = summarise(rs)
    return out


def summarise(rs: list[dict]) -> dict:
    on_route = sum(r["hazards_on_route"] for r in rs)
    avoided = on_route - sum(r["hazards_on_route_entered"] for r in rs)
    reached = [r for r in rs if r["reached_goal"]]
    return {
        "trials": len(rs),
        # pooled over every hazard on the route of every trial (each hazard is one Bernoulli trial)
        "avoidance_rate": wilson(avoided, on_route).__dict__ if on_route else Figure(None, None, None, 0).__dict__,
        "success_rate": wilson(sum(r["success"] for r in rs), len(rs)).__dict__,
        "reached_rate": wilson(len(reached), len(rs)).__dict__,
        "stuck_rate": wilson(sum(r["stuck"] for r in rs), len(rs)).__dict__,
        "average_slope_deg": mean_ci([r["average_slope_deg"] for r in rs]).__dict__,
        "time_to_goal_s": mean_ci([r["time_to_goal_s"] for r in reached]).__dict__,
        "deviation_mean_m": mean_ci([r["deviation_mean_m"] for r in rs]).__dict__,
        "deviation_max_m": mean_ci([r["deviation_max_m"] for r in rs]).__dict__,
        "path_length_m": mean_ci([r["path_length_m"] for r in rs]).__dict__,
        "min_clearance_m": mean_ci([r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None]).__dict__,
    }


TABLE_ROWS = [  # (label, key, format, scale)
    ("Avoidance rate (%)", "avoidance_rate", "{:.0f}", 100.0),
    ("Average slope (°)", "average_slope_deg", "{:.2f}", 1.0),
    ("Time to goal (s)", "time_to_goal_s", "{:.1f}", 1.0),
    ("Path deviation, max (m)", "deviation_max_m", "{:.2f}", 1.0),
    ("Path deviation, mean (m)", "deviation_mean_m", "{:.2f}", 1.0),
    ("Success rate (%)", "success_rate", "{:.0f}", 100.0),
    ("Stuck (%)", "stuck_rate", "{:.0f}", 100.0),
    ("Path length (m)", "path_length_m", "{:.1f}", 1.0),
    ("Min. clearance (m)", "min_clearance_m", "{:.2f}", 1.0),
]
COLUMNS = [("paper", "non_rough"), ("paper", "obstacle"), ("baseline", "non_rough"), ("baseline", "obstacle")]


def cell(summary: dict | None, key: str, fmt: str, scale: float) -> str:
    if summary is None:
        return "—"
    f = Figure(**summary[key])
    if key == "time_to_goal_s" and f.value is None and summary["trials"]:
        return "Stuck / not reached"
    return f.text(fmt, scale)


def table_markdown(agg: dict, columns=COLUMNS, with_paper: bool = False) -> str:
    head = "| Metric | " + " | ".join(f"{METHOD_TITLES.get(m, m)} — {GROUP_TITLES[g]}" for m, g in columns) + " |"
    lines = [head, "|" + "---|" * (len(columns) + 1)]
    for label, key, fmt, scale in TABLE_ROWS:
        vals = [cell(agg["by_group"].get(f"{m}/{g}"), key, fmt, scale) for m, g in columns]
        lines.append(f"| {label} | " + " | ".join(vals) + " |")
    lines.append("| Trials | " + " | ".join(str(agg["by_group"].get(f"{m}/{g}", {}).get("trials", 0))
                                           for m, g in columns) + " |")
    if with_paper:
        lines.append("")
        lines.append("The paper's Table II (Gazebo, a handful of runs):")
        lines.append("")
        lines.append("| Metric | " + " | ".join(f"{METHOD_TITLES[m]} — {GROUP_TITLES[g]}" for m, g in COLUMNS) + " |")
        lines.append("|" + "---|" * 5)
        for label, key in (("Avoidance rate (%)", "avoidance_rate"), ("Average slope (°)", "average_slope_deg"),
                           ("Time to goal (s)", "time_to_goal_s"), ("Path deviation (m)", "deviation_max_m")):
            vals = ["*" if PAPER_TABLE[c][key] is None else str(PAPER_TABLE[c][key]) for c in COLUMNS]
            lines.append(f"| {label} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def per_terrain_markdown(agg: dict) -> str:
    lines = ["| Terrain | Method | Trials | Avoidance (%) | Success (%) | Avg slope (°) | Time to goal (s) | Dev. max (m) |",
             "|---|---|---|---|---|---|---|---|"]
    for key, s in agg["by_terrain"].items():
        method, name = key.split("/", 1)
        lines.append(f"| {name} | {method} | {s['trials']} | {cell(s, 'avoidance_rate', '{:.0f}', 100)} | "
                     f"{cell(s, 'success_rate', '{:.0f}', 100)} | {cell(s, 'average_slope_deg', '{:.2f}', 1)} | "
                     f"{cell(s, 'time_to_goal_s', '{:.1f}', 1)} | {cell(s, 'deviation_max_m', '{:.2f}', 1)} |")
    return "\n".join(lines)


CSV_FIELDS = ["key", "terrain", "seed", "method", "status", "end_reason", "reached_goal", "success", "stuck", "tipped",
              "time_to_goal_s", "hazards_on_route", "hazards_beyond_reach", "hazards_on_route_entered", "hazards_entered", "avoidance_rate",
              "average_slope_deg", "max_slope_deg", "deviation_mean_m", "deviation_max_m", "path_length_m",
              "reference_length_m", "min_clearance_m", "override_share", "wall_time_s", "error"]


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)


def write_report(rows: list[dict], out: Path, command: str, params: dict) -> dict:
    """report.md, trials.csv, summary.json; returns the aggregate."""
    agg = aggregate(rows)
    write_csv(rows, out / "trials.csv")
    (out / "summary.json").write_text(json.dumps({"command": command, "parameters": params, **agg}, indent=2,
                                                 default=float))
    md = [
        "# Evaluation report: Table II of the paper, made repeatable", "",
        f"Command: `{command}`", "",
        f"Trials: {len(rows)} ({agg['failed_trials']} failed to run; see trials.csv and the trial logs).", "",
        "Each figure is the mean (rates: the pooled proportion) with its 95 % interval in brackets "
        "(Student t for means, Wilson for proportions) and the number of samples. Non-rough = the `flat` "
        "terrain; Obstacle = every other terrain. Definitions: README, section Evaluation metrics "
        "(code: nanuk_sim/metrics.py).", "",
        table_markdown(agg, with_paper=True), "",
        "## Per terrain", "", per_terrain_markdown(agg), "",
        "## Plots", "",
        "![trajectories](trajectories.png)", "", "![slope along the route](slope_profile.png)", "",
        "![obstacle heights](obstacle_heights.png)", "", "![per terrain](per_terrain.png)", "",
    ]
    (out / "report.md").write_text("\n".join(md))
    return agg
