"""scripts/demo --quick end to end (synthetic tile, then the simulated comparison), in the devel space
this test runs in; the real-tile case runs the DEM stage only (--no-sim)."""
import os
import subprocess
from pathlib import Path

import pytest

from dem_testlib import REPO


def _devel_of_binding() -> Path:
    astar = pytest.importorskip("dem_global_planner.astar", reason="A* binding dem_global_planner.astar not built")
    devel = Path(astar.__file__).resolve().parents[4]  # <devel>/lib/python3/dist-packages/dem_global_planner/
    if not (devel / "setup.bash").is_file():
        pytest.skip(f"no setup.bash in {devel} (binding not in a catkin devel space)")
    return devel


def test_demo_quick_runs_the_pipeline(tmp_path):
    env = dict(os.environ, DEMO_DEVEL=str(_devel_of_binding()))
    # six 20 m trials and a 200 m mission: 592 s at load 8-17 (scripts/demo --quick, issue 20 item 6)
    r = subprocess.run([str(REPO / "scripts" / "demo"), "--quick", "--out", str(tmp_path / "demo")],
                       capture_output=True, text=True, env=env, timeout=1500)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "SYNTHESISING" in r.stdout and "NOT real terrain" in r.stdout
    for f in ("dem/N47W053.tif", "costmap/costmap.tif", "costmap/costmap.yaml", "costmap/quicklook.png",
              "path/path.geojson", "path/path.gpx", "path/path.csv", "path/path.png"):
        assert (tmp_path / "demo" / f).is_file(), f
    assert str(tmp_path / "demo") in r.stdout
    # the simulated comparison ran and printed its Table II beside the paper's
    assert (tmp_path / "demo" / "eval" / "report.md").is_file()
    assert "The paper's Table II" in r.stdout and "| Avoidance rate (%) |" in r.stdout
    assert "| Our approach — Non-rough | Our approach — Obstacle | Fused — Non-rough | Fused — Obstacle |" in r.stdout
    # the mission over the demo DEM: its report, and its plot written and named
    plots = list((tmp_path / "demo" / "mission" / "plots").glob("*.png"))
    assert len(plots) == 1 and f"mission plot (the driven track over the DEM's hillshade): {plots[0]}" in r.stdout
    assert "missions run: 1 of 1" in r.stdout


def test_demo_uses_the_tile_centre_when_the_paper_region_is_outside(tmp_path, real_dem_dir):
    env = dict(os.environ, DEMO_DEVEL=str(_devel_of_binding()))
    r = subprocess.run([str(REPO / "scripts" / "demo"), "--quick", "--no-sim", "--dem", str(real_dem_dir / "N52E021.hgt"),
                        "--out", str(tmp_path / "demo")], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "the centre of N52E021.hgt, because the paper's centre" in r.stdout
    assert (tmp_path / "demo" / "path" / "path.png").is_file()
