"""The two CLIs, run as real processes: outputs, exit codes, messages, nothing written on error."""
import json
import os

import numpy as np
import pytest

from dem_testlib import CENTER, hills, run_script, write_dem
from dem_global_planner.bundle import load_bundle
from dem_global_planner.dem_io import SRTM_VOID

C = f"--center={CENTER[0]},{CENTER[1]}"


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    return write_dem(tmp_path_factory.mktemp("dem") / "hills.tif", hills)


@pytest.fixture(scope="module")
def bundle(tmp_path_factory, dem):
    out = tmp_path_factory.mktemp("b") / "bundle"
    r = run_script("preprocess_dem", "--dem", str(dem), C, "--radius", "300", "--resolution", "3",
                   "--out", str(out), "--max-slope-deg", "30")
    assert r.returncode == 0, r.stderr
    return out, r


def test_preprocess_writes_a_bundle(bundle):
    out, r = bundle
    assert sorted(os.listdir(out)) == ["costmap.tif", "costmap.yaml", "quicklook.png"]
    assert "grid: 200x200 cells of 3 m" in r.stdout and "bundle:" in r.stdout
    b = load_bundle(out)
    assert b.meta["cost_parameters"]["max_slope_deg"]["value"] == 30.0


def test_help_states_units():
    for name in ("preprocess_dem", "plan_path"):
        r = run_script(name, "--help")
        assert r.returncode == 0
        assert "metres" in r.stdout and "degrees" in r.stdout and "Exit codes" in r.stdout
    assert "map:X,Y" in run_script("plan_path", "--help").stdout


def _fails(tmp_path, *args, match):
    out = tmp_path / "out"
    r = run_script("preprocess_dem", *args, "--out", str(out))
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert match in r.stderr, r.stderr
    assert not out.exists()
    assert [p for p in os.listdir(tmp_path) if p.startswith(".")] == []
    return r


def test_error_outside_coverage(tmp_path, dem):
    r = _fails(tmp_path, "--dem", str(dem), "--center=10,10", match="not inside the DEM coverage")
    assert "hills.tif covers lat [" in r.stderr


def test_error_entirely_void(tmp_path):
    void = write_dem(tmp_path / "void.tif", lambda x, y: np.full_like(x, SRTM_VOID), dtype="int16", nodata=SRTM_VOID)
    _fails(tmp_path, "--dem", str(void), C, "--radius", "300", match="entirely void")


def test_error_unreadable_and_non_dem(tmp_path):
    junk = tmp_path / "junk.hgt"
    junk.write_bytes(b"\0" * 100)
    _fails(tmp_path, "--dem", str(junk), C, match="cannot read")
    _fails(tmp_path, "--dem", str(tmp_path / "missing.tif"), C, match="does not exist")


@pytest.mark.parametrize("args,match", [
    (["--center", "abc"], "expected LAT,LON"),
    (["--center=95,0"], "out of range"),
    (["--radius", "-5"], "positive"),
    (["--radius=-5"], "positive"),
    (["--resolution", "0"], "positive"),
    (["--z-low", "0.9", "--z-high", "0.1"], "z_low <= z_high"),
    (["--interpolation", "nearest"], "invalid choice"),
])
def test_error_bad_arguments(tmp_path, dem, args, match):
    _fails(tmp_path, "--dem", str(dem), C, *args, match=match)


def test_negative_coordinates_without_equals_sign(tmp_path, dem):
    """'--center -35.5,149.1' is taken as a value, not an option (the region is then outside hills.tif)."""
    _fails(tmp_path, "--dem", str(dem), "--center", "-35.5,149.1", match="not inside the DEM coverage")


def test_error_missing_dem_argument(tmp_path):
    _fails(tmp_path, C, match="--dem")


def test_existing_foreign_out_dir_is_refused(tmp_path, dem):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    r = run_script("preprocess_dem", "--dem", str(dem), C, "--radius", "300", "--resolution", "5", "--out", str(out))
    assert r.returncode == 2 and "holds other files" in r.stderr
    assert os.listdir(out) == ["keep.txt"]


# ---- plan_path ---------------------------------------------------------------------------------


def _plan(tmp_path, bundle_dir, *args):
    out = tmp_path / "plan"
    r = run_script("plan_path", "--costmap", str(bundle_dir), "--out", str(out), *args)
    return r, out


def test_plan_path_argument_errors(tmp_path, bundle):
    b, _ = bundle
    for args, match in [(["--start", "x", "--goal", "map:0,0"], "expected LAT,LON"),
                        (["--start", "map:5000,0", "--goal", "map:0,0"], "outside the map"),
                        (["--start=10,10", "--goal", "map:0,0"], "outside the map"),
                        (["--start", "map:295,295", "--goal", "map:0,0"], "use --snap")]:
        r, out = _plan(tmp_path, b, *args)
        assert r.returncode == 2 and match in r.stderr, (args, r.stderr)
        assert not out.exists()
    r, out = _plan(tmp_path, tmp_path, "--start", "map:0,0", "--goal", "map:1,1")
    assert r.returncode == 2 and "not a cost-map bundle" in r.stderr and not out.exists()


def _astar():
    return pytest.importorskip("dem_global_planner.astar",
                               reason="A* binding dem_global_planner.astar not built (catkin_make first)")


def test_plan_path_exports(tmp_path, bundle):
    _astar()
    b, _ = bundle
    r, out = _plan(tmp_path, b, "--start", "map:-250,0", "--goal", "map:250,10")
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(out)) == ["path.csv", "path.geojson", "path.gpx", "path.png"]
    assert "length" in r.stdout and "cost" in r.stdout and "ms" in r.stdout
    gj = json.load(open(out / "path.geojson"))
    coords = np.array(gj["features"][0]["geometry"]["coordinates"])
    bl = load_bundle(b)
    lat, lon = bl.map_to_wgs84(-250.5, -1.5)  # centre of the start cell (3 m cells; y = 0 is row 100)
    assert coords[0, 1] == pytest.approx(lat, abs=1e-7) and coords[0, 0] == pytest.approx(lon, abs=1e-7)
    assert gj["features"][0]["properties"]["length_m"] >= 500.0


def test_plan_path_snap(tmp_path, bundle):
    _astar()
    b, _ = bundle
    r, out = _plan(tmp_path, b, "--start", "map:295,295", "--goal", "map:0,0", "--snap")
    assert r.returncode == 0, r.stderr
    assert (out / "path.gpx").is_file()


def test_plan_path_wgs84_points(tmp_path, bundle):
    _astar()
    b, _ = bundle
    r, out = _plan(tmp_path, b, f"--start={CENTER[0]},{CENTER[1] - 0.003}", f"--goal={CENTER[0] + 0.002},{CENTER[1]}")
    assert r.returncode == 0, r.stderr
