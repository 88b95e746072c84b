"""replay_terrain_map's count of the cells the map's ray clearing forgets (cleared_near), on the real core."""
from __future__ import annotations

import importlib.machinery
import importlib.util
from pathlib import Path

import numpy as np
import pytest

core = pytest.importorskip("terrain_local_planner.core", reason="build the workspace (terrain_local_planner_py)")
SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "replay_terrain_map"


def load_script():
    loader = importlib.machinery.SourceFileLoader("replay_terrain_map", str(SCRIPT))
    spec = importlib.util.spec_from_loader("replay_terrain_map", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def test_cleared_near_counts_the_cells_whose_obstacle_returns_rays_cleared_within_the_radius():
    tool = load_script()
    m = core.TerrainMap()
    sensor = [0.0, 0.0, 0.7]
    m.move_to(0.0, 0.0)
    ground = np.array([[x, -0.95, 0.0] for x in np.arange(0.55, 3.9, 0.1)], np.float32)
    m.update(ground, np.array([[3.95, -0.95, 0.1], [3.95, -0.95, 0.6]], np.float32), sensor, 0.0)
    feet = np.array([[4.05, -0.95, 0.0]], np.float32)   # later scans see the ground beyond: it has gone
    counts = []
    for k in range(1, 4):   # clear_after_scans (3) updates
        before = tool.obstacle_cells(m)
        m.update(feet, np.zeros((0, 3), np.float32), sensor, 0.1 * k)
        counts.append((tool.cleared_near(m, before, np.array([0.0, 0.0]), 6.0),
                       tool.cleared_near(m, before, np.array([0.0, 0.0]), 3.0)))
    assert counts == [(0, 0), (0, 0), (1, 0)]   # cleared on the third, 4.1 m away: within 6 m, not 3 m
