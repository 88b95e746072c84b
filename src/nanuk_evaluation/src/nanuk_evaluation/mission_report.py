"""The report of `scripts/evaluate --missions`: report.md, missions.csv, summary.json, and one PNG per mission (its
driven track over the DEM's hillshade, with the route, the waypoints and the hazards met). Figures are defined
in nanuk_evaluation.missions (mission_figures) and docs/evaluation.md, Missions.
"""
from __future__ import annotations

import csv
import json
import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402

LOG = logging.getLogger(__name__)

CSV_FIELDS = ["key", "name", "bundle", "seed", "method", "odometry", "gnss_preset", "status", "outcome", "completed",
              "reason", "legs", "waypoints_reached", "route_m", "driven_m", "distance_ratio", "duration_s",
              "time_ratio", "hazards_met", "hazards_entered", "hazards_per_km", "tipped", "stuck", "blocked_episodes",
              "blocked_legs", "replans", "waypoint_loc_error_m", "loc_error_m_median", "loc_error_m_max",
              "wall_time_s", "real_time_factor", "sim_rss_mb_start", "sim_rss_mb_end", "sim_rss_mb_max",
              "sim_rss_growth_mb_per_km", "error"]
MARGIN_M = 60.0     # the plot shows the route's box plus this (m)


def _fmt(v, spec: str = "{:.2f}") -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "–"
    return spec.format(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _errors(r: dict) -> str:
    errs = r.get("waypoint_loc_error_m") or []
    return " ".join(_fmt(e) for e in errs) or "–"


def mission_table(rows: list[dict]) -> str:
    lines = ["| mission | bundle | outcome | route (m) | driven / route | time / route at cruise | hazards entered "
             "(per km) | tipped | BLOCKED legs | replans | error at waypoints (m) | wall (s) | sim RSS max (MB), growth "
             "(MB/km) |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: r["key"]):
        if r.get("status") != "ok":
            lines.append(f"| {r.get('name', r['key'])} | {Path(r.get('bundle', '?')).name} | not run: "
                         f"{r.get('error', '?')[:80]} |" + " |" * 10)
            continue
        lines.append(
            f"| {r['name']} | {Path(r['bundle']).name} | {r['outcome']} | {r['route_m']:.0f} | "
            f"{_fmt(r['distance_ratio'])} | {_fmt(r['time_ratio'])} | {r['hazards_entered']} "
            f"({_fmt(r['hazards_per_km'])}) | {'yes' if r['tipped'] else 'no'} | {_fmt(r['blocked_legs'], '{}')} | "
            f"{r['replans']} | {_errors(r)} | {r['wall_time_s']:.0f} | {_fmt(r.get('sim_rss_mb_max'), '{:.0f}')}, "
            f"{_fmt(r.get('sim_rss_growth_mb_per_km'), '{:.1f}')} |")
    return "\n".join(lines)


def summarise(rows: list[dict]) -> dict:
    """Totals over the missions that ran: the issue's targets (completion, hazards, tip-overs, waypoint error)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    driven_km = sum(r["driven_m"] for r in ok) / 1000.0
    errs = [e for r in ok for e in (r.get("waypoint_loc_error_m") or []) if e is not None]
    sim_s, wall_s = sum(r["duration_s"] or 0.0 for r in ok), sum(r["wall_time_s"] for r in ok)
    growth = [r["sim_rss_growth_mb_per_km"] for r in ok if r.get("sim_rss_growth_mb_per_km") is not None]
    return {"missions": len(rows), "ran": len(ok), "completed": sum(bool(r["completed"]) for r in ok),
            "completed_share": sum(bool(r["completed"]) for r in ok) / len(ok) if ok else None,
            "driven_km": driven_km, "hazards_entered": sum(r["hazards_entered"] for r in ok),
            "hazards_per_km": sum(r["hazards_entered"] for r in ok) / driven_km if driven_km > 0 else None,
            "tip_overs": sum(bool(r["tipped"]) for r in ok), "blocked_legs": sum(r["blocked_legs"] or 0 for r in ok),
            "replans": sum(r["replans"] for r in ok),
            "waypoint_error_m_median": float(np.median(errs)) if errs else None,
            "waypoint_error_m_max": float(np.max(errs)) if errs else None,
            "distance_ratio_median": _median([r["distance_ratio"] for r in ok]),
            "time_ratio_median": _median([r["time_ratio"] for r in ok]),
            "real_time_factor": sim_s / wall_s if wall_s > 0 else None,
            "sim_rss_mb_max": max((r["sim_rss_mb_max"] for r in ok if r.get("sim_rss_mb_max")), default=None),
            "sim_rss_growth_mb_per_km_max": max(growth) if growth else None}


def _median(values) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.median(v)) if v else None


def summary_markdown(s: dict) -> str:
    return "\n".join([
        f"- missions run: {s['ran']} of {s['missions']}; completed (reached every waypoint): {s['completed']}"
        f" ({_fmt(100 * s['completed_share'] if s['completed_share'] is not None else None, '{:.0f}')} %)",
        f"- driven: {s['driven_km']:.2f} km; hazards entered: {s['hazards_entered']} "
        f"({_fmt(s['hazards_per_km'])} per km); tip-overs: {s['tip_overs']}",
        f"- interventions: {s['blocked_legs']} BLOCKED legs, {s['replans']} replans",
        f"- map-frame error at the waypoints: median {_fmt(s['waypoint_error_m_median'])} m, max "
        f"{_fmt(s['waypoint_error_m_max'])} m",
        f"- driven / DEM route distance: median {_fmt(s['distance_ratio_median'])}; mission time / route at cruise "
        f"speed: median {_fmt(s['time_ratio_median'])}",
        f"- simulated time over wall time: {_fmt(s['real_time_factor'])}x; simulator RSS max "
        f"{_fmt(s['sim_rss_mb_max'], '{:.0f}')} MB, growth per km driven (after the first 100 m) max "
        f"{_fmt(s['sim_rss_growth_mb_per_km_max'], '{:.1f}')} MB/km"])


def write_mission_report(rows: list[dict], out: Path, command: str, trial_dirs: dict[str, Path]) -> dict:
    """report.md, missions.csv, summary.json and plots/KEY.png in OUT; returns the summary."""
    s = summarise(rows)
    with open(out / "missions.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    (out / "summary.json").write_text(json.dumps({"command": command, **s}, indent=2, default=float))
    (out / "plots").mkdir(exist_ok=True)
    plots = []
    for r in sorted(rows, key=lambda r: r["key"]):
        png = out / "plots" / f"{r['key']}.png"
        if r.get("status") == "ok" and plot_mission(r, trial_dirs[r["key"]], png):
            plots.append(f"![{r['name']}](plots/{png.name})")
    md = ["# Missions on DEM bundles", "", f"Command: `{command}`", "", summary_markdown(s), "",
          mission_table(rows), "", NOTES, "", "## Tracks", "", *[p + "\n" for p in plots]]
    (out / "report.md").write_text("\n".join(md))
    return s


NOTES = ("Outcome: the mission's result (nanuk_mission), or the simulator's TIPPED_OVER / STUCK when it ended the "
         "run first. Route: the DEM planner's straightened A* through the waypoints from the start, what the tiled "
         "world follows. Driven / route below 1 is the waypoint tolerance cut at each corner. Time / route at "
         "cruise: the mission's duration over the route's length at the cruise speed. Error at waypoints: the "
         "map-frame localisation error (localised minus true) the mission logged at each arrival.")


def plot_mission(row: dict, trial_dir: Path, png: Path) -> bool:
    """The mission's driven track over the bundle's hillshade, with the route, waypoints and hazards; False when
    its files are missing."""
    try:
        rec = np.load(trial_dir / "recording.npz", allow_pickle=False)
        route = np.loadtxt(trial_dir / "route.csv", delimiter=",", skiprows=1).reshape(-1, 2)
        wps = np.loadtxt(trial_dir / "waypoints.csv", delimiter=",", skiprows=1, usecols=(0, 1)).reshape(-1, 2)
        hazards = json.loads((trial_dir / "hazards.json").read_text())
        from dem_global_planner.bundle import load_bundle
        bundle = load_bundle(row["bundle"])
    except (OSError, ValueError, KeyError) as exc:
        LOG.warning("no plot of %s: %s", row["key"], exc)
        return False
    poses = rec["poses"]
    fig, ax = plt.subplots(figsize=(8, 8), constrained_layout=True)
    box = _box(np.vstack([route, poses[:, 1:3]]))
    _hillshade(ax, bundle, box)
    ax.plot(route[:, 0], route[:, 1], "--", color="black", lw=1.2, label="DEM route")
    ax.plot(poses[:, 1], poses[:, 2], color="tab:red", lw=1.6, alpha=0.85, label="driven (ground truth)")
    _hazards(ax, hazards, row.get("hazard_events") or [])
    ax.plot(*route[0], "o", color="white", mec="black", ms=8, label="start")
    ax.plot(wps[:, 0], wps[:, 1], "*", color="yellow", mec="black", ms=12, label="waypoints")
    for i, (x, y) in enumerate(wps):
        ax.annotate(str(i), (x, y), xytext=(4, 4), textcoords="offset points", color="black", fontsize=10, fontweight="bold")
    ax.set(xlim=box[:2], ylim=box[2:], xlabel="x east (m)", ylabel="y north (m)", aspect="equal",
           title=f"{row['name']} on {Path(row['bundle']).name}: {row['outcome']}, {row['driven_m']:.0f} m driven "
                 f"of a {row['route_m']:.0f} m route, {row['hazards_entered']} hazards entered")
    ax.legend(loc="best", fontsize=8)
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return True


def _box(xy: np.ndarray) -> tuple[float, float, float, float]:
    (x0, y0), (x1, y1) = xy.min(axis=0) - MARGIN_M, xy.max(axis=0) + MARGIN_M
    half = max(x1 - x0, y1 - y0) / 2
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return cx - half, cx + half, cy - half, cy + half


def _hillshade(ax, bundle, box) -> None:
    """The bundle's elevation inside box (map m), hill-shaded (rows north first, as the bundle)."""
    r0, c0 = (int(v) for v in bundle.map_to_pixel(box[0], box[3]))
    r1, c1 = (int(v) + 1 for v in bundle.map_to_pixel(box[1], box[2]))
    rows, cols = bundle.shape
    r0, c0, r1, c1 = max(r0, 0), max(c0, 0), min(r1, rows), min(c1, cols)
    elev = np.asarray(bundle.elevation_m[r0:r1, c0:c1], dtype=np.float64)
    res = bundle.resolution_m
    relief = max(float(np.ptp(elev)), 1e-6)
    exaggeration = float(np.clip(0.3 * (box[1] - box[0]) / 2 / relief, 1.0, 10.0))
    shade = LightSource(azdeg=315, altdeg=45).shade(elev, cmap=plt.get_cmap("terrain"), blend_mode="soft",
                                                    vert_exag=exaggeration, dx=res, dy=res)
    x_w, y_n = bundle.pixel_to_map(r0, c0)
    extent = (x_w - res / 2, x_w - res / 2 + (c1 - c0) * res, y_n + res / 2 - (r1 - r0) * res, y_n + res / 2)
    ax.imshow(shade, extent=extent, origin="upper", interpolation="bilinear")
    sm = plt.cm.ScalarMappable(cmap="terrain", norm=plt.Normalize(float(elev.min()), float(elev.max())))
    ax.figure.colorbar(sm, ax=ax, shrink=0.7, label=f"elevation (m), hill-shaded (vertical exaggeration "
                                                     f"{exaggeration:.1f}x)")


def _hazards(ax, hazards: list[dict], entered_events: list[dict]) -> None:
    if hazards:
        h = np.array([[s["x"], s["y"]] for s in hazards])
        ax.plot(h[:, 0], h[:, 1], "o", mfc="none", mec="black", ms=5, label="sub-DEM hazards placed")
    if entered_events:
        e = np.array([[ev["x"], ev["y"]] for ev in entered_events])
        ax.plot(e[:, 0], e[:, 1], "x", color="red", ms=9, mew=2, label="hazard entered")
