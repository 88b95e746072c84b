"""Map-frame localisation error of a trial (issue 20): metrics.localisation_error against a direct computation,
score_recording putting it in the row (and None figures for recordings without `loc`, made before it existed),
and the report's Localisation section."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from nanuk_evaluation.evaluation import RunParams, score_recording
from nanuk_evaluation.metrics import LOC_ERROR_KEYS, localisation_error
from nanuk_evaluation.report import CSV_FIELDS, localisation_markdown
from nanuk_sim.sources import make_terrain


def loc_rows(errors, angle=0.7):
    """loc rows (t, true x, y, localised x, y) whose localised pose is `errors` m off along `angle`."""
    t = np.arange(len(errors)) * 0.5
    tx, ty = 0.8 * t, np.full_like(t, 2.0)
    e = np.asarray(errors, dtype=float)
    return np.column_stack([t, tx, ty, tx + e * math.cos(angle), ty + e * math.sin(angle)])


def test_figures_against_a_direct_computation():
    errors = np.concatenate([np.linspace(0.1, 0.4, 150), np.linspace(0.4, 3.0, 40), np.linspace(3.0, 0.2, 30)])
    m = localisation_error(loc_rows(errors))
    ordered = np.sort(errors)
    assert m["loc_error_m_median"] == pytest.approx(0.5 * (ordered[109] + ordered[110]))   # 220 samples
    assert m["loc_error_m_max"] == pytest.approx(3.0)
    # numpy's default percentile: linear between the order statistics at 0.95 * (n - 1)
    k = 0.95 * (len(errors) - 1)
    lo = int(math.floor(k))
    assert m["loc_error_m_p95"] == pytest.approx(ordered[lo] + (k - lo) * (ordered[lo + 1] - ordered[lo]))
    assert m["loc_error_samples"] == 220
    empty = localisation_error(np.zeros((0, 5)))
    assert empty == {"loc_error_m_median": None, "loc_error_m_p95": None, "loc_error_m_max": None,
                     "loc_error_samples": 0}
    assert set(LOC_ERROR_KEYS) <= set(CSV_FIELDS)


def write_recording(path, terrain, loc=None) -> None:
    t = np.arange(0.0, 20.0, 0.02)
    sx, sy, _ = terrain.start
    poses = np.column_stack([t, sx + 0.8 * t, np.full_like(t, sy), np.zeros_like(t), np.zeros_like(t)])
    extra = {} if loc is None else {"loc": loc}
    np.savez_compressed(path, poses=poses, path=np.array([terrain.start[:2], terrain.goal]),
                        events=json.dumps([]), states=np.zeros((0, 2)), end_reason="TIME_LIMIT", **extra)


def test_score_recording_adds_the_figures_and_old_recordings_score_without_them(tmp_path):
    rp = RunParams()
    terrain = make_terrain("flat", 0, rp.course)
    write_recording(tmp_path / "new.npz", terrain, loc_rows([0.2, 0.3, 0.25, 1.0]))
    row = score_recording(tmp_path / "new.npz", terrain, rp)
    assert row["status"] == "ok" and row["loc_error_m_median"] == pytest.approx(0.275)
    assert row["loc_error_m_max"] == pytest.approx(1.0) and row["loc_error_samples"] == 4
    write_recording(tmp_path / "old.npz", terrain)
    old = score_recording(tmp_path / "old.npz", terrain, rp)
    assert old["status"] == "ok" and old["loc_error_m_median"] is None and old["loc_error_samples"] == 0


def test_report_section(tmp_path):
    base = dict(status="ok", terrain="flat", method="fused", odometry="realistic", loc_error_samples=10)
    rows = [dict(base, seed=s, key=f"flat__s{s}__fused", gnss_preset="outage", loc_error_m_median=med,
                 loc_error_m_p95=p95, loc_error_m_max=mx)
            for s, med, p95, mx in ((0, 0.3, 1.0, 2.0), (1, 0.5, 1.4, 3.5), (2, 0.4, 1.2, 2.5))]
    md = localisation_markdown(rows)
    assert "| flat | fused (GNSS outage) | 3 | 0.40 | 1.20 | 3.50 |" in md
    assert localisation_markdown([dict(r, loc_error_samples=0) for r in rows]) == ""
