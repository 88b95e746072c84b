"""Plots of the evaluation report (PNG, matplotlib Agg): trajectories over the terrain with hazards,
slope along the route, the obstacle-height histogram (the paper's Fig. 3), per-terrain bars."""
from __future__ import annotations

import json
import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
import numpy as np  # noqa: E402

from nanuk_evaluation.evaluation import terrain_label  # noqa: E402
from nanuk_evaluation.metrics import MetricParams, Trajectory, evaluate_trial  # noqa: E402
from nanuk_evaluation.report import (ENDINGS, METHOD_TITLES, TALLIES, Figure, group_key, terrain_order,  # noqa: E402
                                     variant_title)
from nanuk_sim.geotiff import read_terrain_tif  # noqa: E402

LOG = logging.getLogger(__name__)
COLOURS = {"paper": "tab:blue", "fused": "tab:green", "baseline": "tab:orange"}


def _recording(trial_dir: Path):
    f = trial_dir / "recording.npz"
    return np.load(f) if f.exists() else None


def _showcase(rows: list[dict]) -> list[tuple[str, int]]:
    """(terrain, seed) pairs to draw: the lowest seed of each terrain that two methods ran (or, when the
    evaluation ran one method only, that it ran)."""
    by: dict[tuple[str, int], set[str]] = {}
    for r in rows:
        if r.get("status") == "ok":
            by.setdefault((r["terrain"], r["seed"]), set()).add(r["method"])
    need = min(2, len({m for ms in by.values() for m in ms}))
    picks: dict[str, int] = {}
    for (terrain, seed), methods in sorted(by.items(), key=lambda kv: kv[0][1]):
        if need and len(methods) >= need and terrain not in picks:
            picks[terrain] = seed
    return sorted(picks.items(), key=lambda kv: terrain_order(terrain_label(kv[0])))


def plot_trajectories(rows: list[dict], trial_dirs: dict[str, Path], out: Path) -> None:
    picks = _showcase(rows)
    if not picks:
        return
    terrains = {}   # each pick's terrain, read once: its shape sets the panel's height
    for terrain, seed in picks:
        r = next(r for r in rows if r["terrain"] == terrain and r["seed"] == seed and r.get("status") == "ok")
        terrains[(terrain, seed)] = read_terrain_tif(trial_dirs[r["key"]] / "terrain.tif")
    # a panel as tall as the terrain is at 7.5 in wide (wide terrains, e.g. dead_end's, get a square panel)
    heights = [min(8.0, max(2.5, 7.5 * t.rows / t.cols)) + 1.0 for t in terrains.values()]
    fig, axes = plt.subplots(len(picks), 1, figsize=(9, sum(heights)), squeeze=False,
                             gridspec_kw={"height_ratios": heights},
                             constrained_layout=True)  # matplotlib < 3.5 has no layout=
    for ax, (terrain, seed) in zip(axes[:, 0], picks):
        drawn = path_drawn = False
        for r in rows:
            if r["terrain"] != terrain or r["seed"] != seed or r.get("status") != "ok":
                continue
            d = trial_dirs[r["key"]]
            if not drawn:
                t = terrains[(terrain, seed)]
                ext = (t.x_west, t.x_east, t.y_south, t.y_north)
                lo, hi = float(t.height.min()), float(t.height.max())
                if hi - lo < 0.5:   # flat: keep the grey scale from exaggerating millimetres
                    lo, hi = (lo + hi) / 2 - 0.5, (lo + hi) / 2 + 0.5
                im = ax.imshow(t.height, extent=ext, cmap="terrain", origin="upper", vmin=lo, vmax=hi)
                fig.colorbar(im, ax=ax, fraction=0.025, label="height (m)")
                haz = np.ma.masked_where(~t.hazard, np.ones(t.hazard.shape))
                ax.imshow(haz, extent=ext, cmap=ListedColormap(["red"]), alpha=0.75, origin="upper")
                drawn = True
            rec = _recording(d)
            if rec is None:
                continue
            if len(rec["path"]) >= 2 and not path_drawn:   # the same global path for every method
                ax.plot(rec["path"][:, 0], rec["path"][:, 1], "k--", lw=1, label="global path")
                path_drawn = True
            p = rec["poses"]
            ax.plot(p[:, 1], p[:, 2], color=COLOURS.get(r["method"], "k"), lw=1.6,
                    label=f"{METHOD_TITLES.get(r['method'], r['method'])} "
                          f"({'goal' if r['reached_goal'] else r['end_reason']})")
        ax.set_title(f"{terrain_label(terrain)}, seed {seed} (hazards in red)")
        ax.set_xlabel("x (m, east)")
        ax.set_ylabel("y (m, north)")
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=7)
    fig.savefig(out / "trajectories.png", dpi=110)
    plt.close(fig)


def plot_slope_profile(rows: list[dict], trial_dirs: dict[str, Path], out: Path, params: MetricParams) -> None:
    picks = [p for p in _showcase(rows) if p[0] != "flat"] or _showcase(rows)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    if picks:
        terrain, seed = picks[0]
        for r in rows:
            if r["terrain"] != terrain or r["seed"] != seed or r.get("status") != "ok":
                continue
            d = trial_dirs[r["key"]]
            rec = _recording(d)
            if rec is None:
                continue
            t = read_terrain_tif(d / "terrain.tif")
            p = rec["poses"]
            ref = rec["path"] if len(rec["path"]) >= 2 else np.array([t.start[:2], t.goal])
            events = json.loads(str(rec["events"]))
            m = evaluate_trial(t, Trajectory(p[:, 0], p[:, 1], p[:, 2], p[:, 3]), ref, events, 1e9, params)
            s, slope = np.array(m.slope_profile).T
            ax.plot(s, slope, color=COLOURS.get(r["method"], "k"),
                    label=f"{METHOD_TITLES.get(r['method'], r['method'])} (mean {m.average_slope_deg:.2f}°)")
        ax.set_title(f"Terrain slope under the vehicle along its route: {terrain}, seed {seed}")
    ax.set_xlabel("distance travelled (m)")
    ax.set_ylabel("slope (°)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "slope_profile.png", dpi=110)
    plt.close(fig)


def plot_obstacle_heights(rows: list[dict], trial_dirs: dict[str, Path], out: Path) -> None:
    hs = []
    for r in rows:
        if r.get("status") == "ok" and r["method"] == "paper" and r["terrain"] != "flat":
            rec = _recording(trial_dirs[r["key"]])
            if rec is not None and len(rec["heights"]):
                hs.append(rec["heights"])
    fig, ax = plt.subplots(figsize=(7, 4))
    if hs:
        h = np.concatenate(hs)
        ax.hist(h, bins=80, color="tab:blue", alpha=0.8)
        mean, med = float(np.mean(h)), float(np.median(h))
        ax.axvline(mean, color="red", ls="--", label=f"mean {mean:.2f} m")
        ax.axvline(med, color="green", ls="--", label=f"median {med:.2f} m")
        sd = float(np.std(h))
        skew = 3 * (mean - med) / sd if sd > 0 else 0.0
        ax.set_title(f"Obstacle point heights seen by the corrector (n={len(h)}, S={skew:.2f})")
        ax.legend()
    else:
        ax.set_title("Obstacle point heights: none recorded")
    ax.set_xlabel("height relative to the ground plane (m)")
    ax.set_ylabel("points")
    fig.tight_layout()
    fig.savefig(out / "obstacle_heights.png", dpi=110)
    plt.close(fig)


HATCHES = ["", "//", "..", "xx"]   # odometry variants of one method: same colour, hatched apart


def same_method(v: str, variants: list[str]) -> int:
    """Index of variant v among the variants of its method (method@odometry)."""
    method = v.partition("@")[0]
    return [w for w in variants if w.partition("@")[0] == method].index(v)


def plot_per_terrain(agg: dict, out: Path) -> None:
    keys = sorted(agg["by_terrain"])
    terrains = sorted({k.split("/", 1)[1] for k in keys}, key=terrain_order)
    methods = sorted({k.split("/", 1)[0] for k in keys}, key=group_key)   # method[@odometry]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, (metric, label, scale) in zip(axes, (("success_rate", "success (%)", 100),
                                                 ("avoidance_rate", "avoidance (%)", 100),
                                                 ("average_slope_deg", "average slope (°)", 1))):
        w = 0.8 / max(1, len(methods))
        for i, m in enumerate(methods):
            vals, errs = [], [[], []]
            for t in terrains:
                s = agg["by_terrain"].get(f"{m}/{t}")
                f = Figure(**s[metric]) if s else Figure(None, None, None, 0)
                v = (f.value or 0.0) * scale
                vals.append(v)
                errs[0].append(max(0.0, v - (f.low if f.low is not None else f.value or 0.0) * scale))
                errs[1].append(max(0.0, (f.high if f.high is not None else f.value or 0.0) * scale - v))
            ax.bar(np.arange(len(terrains)) + i * w, vals, w, yerr=errs, capsize=3,
                   color=COLOURS.get(m.partition("@")[0]), hatch=HATCHES[same_method(m, methods) % len(HATCHES)],
                   label=variant_title(m))
        ax.set_xticks(np.arange(len(terrains)) + w * (len(methods) - 1) / 2)
        ax.set_xticklabels(terrains, rotation=20)
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    fig.suptitle("Per terrain (95 % intervals)")
    fig.tight_layout()
    fig.savefig(out / "per_terrain.png", dpi=110)
    plt.close(fig)


ENDING_COLOURS = {"goal": "tab:green", "hazard_entered": "tab:orange", "tipped": "tab:red", "stuck": "tab:purple",
                  "time_limit": "tab:gray", "no_route": "tab:blue", "missed_goal": "tab:brown"}


def plot_endings(agg: dict, out: Path) -> None:
    """endings.png: one stacked bar per terrain and method, the share of its trials per ending."""
    ends = agg.get("endings") or {}
    bars = [(t, v, c) for t, vs in ends.items() for v, c in vs.items()]
    if not bars:
        return
    names = [k for k, _ in ENDINGS] + sorted({k for _, _, c in bars for k in c}
                                            - {k for k, _ in ENDINGS} - set(TALLIES))
    fig, ax = plt.subplots(figsize=(9, 0.9 + 0.32 * len(bars)))
    left = np.zeros(len(bars))
    for k in names:
        share = np.array([c.get(k, 0) / max(1, c["trials"]) for _, _, c in bars])
        ax.barh(np.arange(len(bars)), 100 * share, left=100 * left, color=ENDING_COLOURS.get(k),
                label=dict(ENDINGS).get(k, k.replace("_", " ")))
        left += share
    ax.set_yticks(np.arange(len(bars)))
    ax.set_yticklabels([f"{t} — {variant_title(v)} (n={c['trials']})" for t, v, c in bars], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("trials (%)")
    ax.set_xlim(0, 100)
    ax.legend(fontsize=7, ncol=len(names), loc="lower center", bbox_to_anchor=(0.5, 1.0))
    fig.tight_layout()
    fig.savefig(out / "endings.png", dpi=110)
    plt.close(fig)


def plot_all(rows: list[dict], trial_dirs: dict[str, Path], agg: dict, out: Path, params: MetricParams) -> None:
    for fn, args in ((plot_trajectories, (rows, trial_dirs, out)), (plot_slope_profile, (rows, trial_dirs, out, params)),
                     (plot_obstacle_heights, (rows, trial_dirs, out)), (plot_per_terrain, (agg, out)),
                     (plot_endings, (agg, out))):
        try:
            fn(*args)
        except Exception:   # a plot must never lose the report
            LOG.exception("plot %s failed", fn.__name__)
