"""TerrainMap.cleared_near through the Python binding (what replay_terrain_map --cleared-within counts), on the
real core: the cells rays cleared since a stamp, within a radius, apart from obstacle returns."""
from __future__ import annotations

import numpy as np
import pytest

core = pytest.importorskip("terrain_local_planner.core", reason="build the workspace (terrain_local_planner_py)")


def test_cleared_near_counts_the_cells_rays_cleared_within_the_radius_and_apart_from_obstacles():
    m = core.TerrainMap()
    sensor = [0.0, 0.0, 0.7]
    m.move_to(0.0, 0.0)
    ground = np.array([[x, y, 0.0] for y in (-0.95, 1.05) for x in np.arange(0.55, 3.9, 0.1)], np.float32)
    wall = np.array([[3.95, -0.75, 0.1], [3.95, -0.75, 0.6]], np.float32)   # hit in every scan: stays
    gone = np.array([[3.95, -0.95, 0.1], [3.95, -0.95, 0.6], [3.95, 1.05, 0.1], [3.95, 1.05, 0.6]], np.float32)
    m.update(ground, np.vstack([gone, wall]), sensor, 0.0)
    beyond = np.array([[4.05, -0.95, 0.0], [4.05, 1.05, 0.0]], np.float32)   # the ground beyond: they have gone
    counts = []
    for k in range(1, 4):   # clear_after_scans (3) updates
        m.update(beyond, wall, sensor, 0.1 * k)
        counts.append(m.cleared_near(0.0, 0.0, 6.0, 0.1 * k))
    assert counts == [0, 0, 2]                                   # both cleared on the third update, 4.1 m away
    assert m.cleared_near(0.0, 0.0, 3.0, 0.3) == 0               # not within 3 m
    assert m.cleared_near(0.0, 0.0, 6.0, 0.35) == 0              # nothing since
    assert m.cleared_near(0.0, 0.0, 6.0, 0.3, apart_m=0.3) == 1  # the one 0.2 m from the wall's returns is no motion
    assert m.cleared_near(0.0, 0.0, 6.0, 0.3, min_rise_m=0.6) == 2   # they rose 0.6 m above the rays' ends
    assert m.cleared_near(0.0, 0.0, 6.0, 0.3, min_rise_m=0.61) == 0


def _replay_module() -> dict:
    import runpy
    from pathlib import Path
    return runpy.run_path(str(Path(__file__).resolve().parents[1] / "scripts" / "replay_terrain_map"),
                          run_name="replay_terrain_map_test")


def test_config_gives_the_cores_the_fields_the_planners_yaml_sets_and_nothing_else():
    from pathlib import Path
    mod = _replay_module()
    config = mod["read_config"](str(Path(__file__).resolve().parents[1] / "config" / "local_planner.yaml"))
    assert "map_rate_hz" in config and "odom_frame" not in config   # scalars only; names are no scalars
    map_fields = mod["fields_of"](core.TerrainMap, config)
    trav_fields = mod["fields_of"](core.Traversability, config)
    assert "resolution_m" in map_fields and "max_step_m" in trav_fields and "hole_island_max_m2" in trav_fields
    assert "map_rate_hz" not in map_fields and "map_rate_hz" not in trav_fields   # the wrapper's, not a core's
    core.TerrainMap(**map_fields)
    core.Traversability(**trav_fields)
    with pytest.raises(ValueError, match="--config /no/such.yaml"):
        mod["read_config"]("/no/such.yaml")
