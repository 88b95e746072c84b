"""score_recording refuses a recording that missed the start of the drive (the recorder joined late on a
loaded machine): scored, its metrics would leave out the hazards entered before it listened."""
from __future__ import annotations

import json

import numpy as np

from nanuk_evaluation.evaluation import RunParams, score_recording
from nanuk_sim.sources import make_terrain


def write_recording(path, t0: float, terrain) -> None:
    """A straight drive from the start towards the goal at 0.8 m/s, 50 Hz, recorded from sim time t0."""
    t = np.arange(t0, 40.0, 0.02)
    sx, sy, _ = terrain.start
    x = sx + 0.8 * t
    poses = np.column_stack([t, x, np.full_like(t, sy), np.zeros_like(t), np.zeros_like(t)])
    np.savez_compressed(path, poses=poses, path=np.array([terrain.start[:2], terrain.goal]),
                        events=json.dumps([]), states=np.zeros((0, 2)), end_reason="TIME_LIMIT")


def test_a_recording_from_the_start_is_scored_and_a_late_one_is_an_error(tmp_path):
    rp = RunParams()
    terrain = make_terrain("flat", 0, rp.course)
    write_recording(tmp_path / "ok.npz", 0.0, terrain)
    assert score_recording(tmp_path / "ok.npz", terrain, rp)["status"] == "ok"
    write_recording(tmp_path / "late.npz", 12.0, terrain)
    row = score_recording(tmp_path / "late.npz", terrain, rp)
    assert row["status"] == "error"
    assert "12.0 s" in row["error"] and "rerun" in row["error"]
