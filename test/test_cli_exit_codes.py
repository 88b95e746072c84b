"""One exit-code convention for every command-line tool (issue 12 section 2).

0 ok, 2 bad input or arguments (the message names the problem and the fix), 1 an internal failure.
Each row runs a real tool as a process on one bad input and checks exit code 2, a message naming the
problem, and no Python traceback (a traceback would be exit 1, an internal failure).
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PY = "/usr/bin/python3"  # Debian's Python: the one the ROS modules and the bindings are built for
TOOLS = {
    "preprocess_dem": ROOT / "src/dem_global_planner/scripts/preprocess_dem",
    "plan_path": ROOT / "src/dem_global_planner/scripts/plan_path",
    "segment_cloud": ROOT / "src/lidar_local_corrector/scripts/segment_cloud",
    "evaluate": ROOT / "scripts/evaluate",
    "bench_planner": ROOT / "scripts/bench_planner",
    "bench_segmentation": ROOT / "scripts/bench_segmentation",
    "bench_latency": ROOT / "scripts/bench_latency",
    "bench_idle_wakeup": ROOT / "scripts/bench_idle_wakeup",
    "bench_sim": ROOT / "scripts/bench_sim",
    "bench_local_planner": ROOT / "scripts/bench_local_planner",
    "run_mission": ROOT / "src/nanuk_mission/scripts/run_mission",
    "replay_terrain_map": ROOT / "src/terrain_local_planner/scripts/replay_terrain_map",
}
CENTER = (47.4870, -52.8629)  # degrees


def void_region_dem(path: Path) -> Path:
    """The issue's DEM: int16, every sample within 1 km of CENTER void (-32767), the box corners valid."""
    import rasterio
    from affine import Affine
    from pyproj import Geod
    step = 1 / 3600
    n = 150  # +-75" around the centre: the 1 km region box plus a margin
    west, north = CENTER[1] - n / 2 * step, CENTER[0] + n / 2 * step
    lon = west + (np.arange(n) + 0.5) * step
    lat = north - (np.arange(n) + 0.5) * step
    glon, glat = np.meshgrid(lon, lat)
    _, _, dist = Geod(ellps="WGS84").inv(np.full(glon.size, CENTER[1]), np.full(glon.size, CENTER[0]),
                                         glon.ravel(), glat.ravel())
    elev = np.where(dist.reshape(glon.shape) <= 1045.0, -32767, 2300 + (glon - west) * 3e5).astype(np.int16)
    with rasterio.open(path, "w", driver="GTiff", width=n, height=n, count=1, dtype="int16", crs="EPSG:4326",
                       transform=Affine(step, 0, west, 0, -step, north), nodata=-32767) as ds:
        ds.write(elev, 1)
    return path


def bad_cloud_files(tmp: Path) -> dict:
    (tmp / "bad.bin").write_bytes(b"1234567")
    np.save(tmp / "two.npy", np.zeros((100, 2), np.float32))
    (tmp / "noz.pcd").write_text("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\n"
                                 "POINTS 1\nDATA ascii\n1 2\n")
    (tmp / "notes.tif").write_text("not a raster\n")
    return {"bin": tmp / "bad.bin", "npy": tmp / "two.npy", "pcd": tmp / "noz.pcd", "text": tmp / "notes.tif"}


# (id, tool, arguments: {tmp} = the folder of bad inputs, {out} = a fresh folder for outputs,
#  fragment of stderr, xfail reason or None)
ROWS = [
    ("preprocess-missing-dem", "preprocess_dem", ["--dem", "{tmp}/absent.tif", "--out", "{out}/o"],
     "does not exist", None),
    ("preprocess-not-a-raster", "preprocess_dem", ["--dem", "{tmp}/notes.tif", "--out", "{out}/o"],
     "cannot read", None),
    ("preprocess-region-entirely-void", "preprocess_dem",
     ["--dem", "{tmp}/void.tif", f"--center={CENTER[0]},{CENTER[1]}", "--radius", "1000", "--resolution", "10",
      "--out", "{out}/o"], "entirely void", None),
    ("preprocess-negative-radius", "preprocess_dem", ["--dem", "{tmp}/void.tif", "--radius", "-5", "--out", "{out}/o"],
     "positive number", None),
    ("preprocess-bad-void-share", "preprocess_dem",
     ["--dem", "{tmp}/void.tif", "--max-void-share", "2", "--out", "{out}/o"], "[0, 1]", None),
    ("plan-not-a-bundle", "plan_path", ["--costmap", "{tmp}", "--start", "map:0,0", "--goal", "map:10,0",
                                        "--out", "{out}/p"], "is not a cost-map bundle", None),
    ("plan-bad-point", "plan_path", ["--costmap", "{tmp}", "--start", "north", "--goal", "map:10,0",
                                     "--out", "{out}/p"], "expected LAT,LON", None),
    ("plan-negative-penalty", "plan_path", ["--costmap", "{tmp}", "--start", "map:0,0", "--goal", "map:1,0",
                                            "--out", "{out}/p", "--filled-cost-penalty", "-1"], ">= 0", None),
    ("segment-missing-file", "segment_cloud", ["--input", "{tmp}/absent.bin", "--out", "{out}/l.npy"],
     "no such file", None),
    ("segment-bin-size", "segment_cloud", ["--input", "{tmp}/bad.bin", "--out", "{out}/l.npy"],
     "multiple of 16", None),
    ("segment-pcd-without-z", "segment_cloud", ["--input", "{tmp}/noz.pcd", "--out", "{out}/l.npy"],
     "no z field", None),
    ("segment-npy-two-columns", "segment_cloud", ["--input", "{tmp}/two.npy", "--out", "{out}/l.npy"],
     "[n, 3]", None),
    ("bench-planner-sizes", "bench_planner", ["--sizes", "0"], "at least 2", None),
    ("bench-segmentation-no-data", "bench_segmentation", ["--data", "{tmp}/absent"], "no data folder", None),
    ("bench-latency-missing-cloud", "bench_latency", ["--cloud", "{tmp}/absent.bin"], "does not exist", None),
    ("bench-idle-wakeup-missing-cloud", "bench_idle_wakeup", ["--cloud", "{tmp}/absent.bin"], "no such file", None),
    ("evaluate-unknown-terrain", "evaluate", ["--terrains", "moon", "--out", "{out}/e"], "unknown terrain", None),
    ("evaluate-missing-terrain-file", "evaluate", ["--terrain-file", "{tmp}/absent.tif", "--out", "{out}/e"],
     "does not exist", None),
    ("bench-sim-unknown-terrain", "bench_sim", ["--terrain", "moon", "--no-node"], "moon", None),
    ("bench-sim-no-runs", "bench_sim", ["--runs", "0", "--no-node"], "--runs", None),
    ("bench-sim-unknown-wheel-collision", "bench_sim", ["--wheel-collision", "cylinder", "--no-node"], "--wheel-collision",
     None),
    ("bench-local-planner-no-runs", "bench_local_planner", ["--runs", "0"], "--runs", None),
    ("bench-local-planner-unknown-set", "bench_local_planner", ["--sets", "moon"], "unknown data set", None),
    ("replay-terrain-map-missing-bag", "replay_terrain_map", ["{tmp}/absent.bag"], "absent.bag", None),
    ("run-mission-bad-csv", "run_mission", ["--waypoints", "{tmp}/bad_waypoints.csv"], "line 3: lat 'abc'", None),
]


@pytest.fixture(scope="module")
def tmp(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("bad_inputs")
    bad_cloud_files(d)
    void_region_dem(d / "void.tif")
    (d / "bad_waypoints.csv").write_text("lat,lon\n47.1,-52.0\nabc,-52.1\n")
    return d


def _param(row):
    name, tool, args, fragment, xfail = row
    marks = [pytest.mark.xfail(strict=False, reason=xfail)] if xfail else []
    return pytest.param(tool, args, fragment, id=name, marks=marks)


@pytest.mark.parametrize("tool,args,fragment", [_param(r) for r in ROWS])
def test_bad_input_exits_2_with_a_message(tmp, tmp_path, tool, args, fragment):
    argv = [a.replace("{tmp}", str(tmp)).replace("{out}", str(tmp_path)) for a in args]
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:1")  # no tool may reach another helper's master
    try:
        r = subprocess.run([PY, str(TOOLS[tool]), *argv], capture_output=True, text=True, timeout=120, env=env,
                           cwd=tmp_path)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{tool} {' '.join(argv)} ran for 120 s instead of refusing the bad input")
    assert r.returncode == 2, f"{tool} exited {r.returncode}\nstdout: {r.stdout}\nstderr: {r.stderr}"
    assert fragment in r.stderr, f"{tool}: {fragment!r} not in the message:\n{r.stderr}"
    assert "Traceback" not in r.stderr, r.stderr
    assert os.listdir(tmp_path) == [], f"{tool} wrote {os.listdir(tmp_path)} despite the bad input"


def test_every_tool_has_a_row():
    assert {r[1] for r in ROWS} == set(TOOLS)
