"""Real SRTM tiles from ../shared/data/dem (skipped with a message when the folder is absent)."""
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from dem_testlib import run_script
from dem_global_planner.bundle import load_bundle
from dem_global_planner.dem_io import load_region
from dem_global_planner.region import Region

# tile, centre, elevation range of the tile (data README)
TILES = [
    ("S36E149.tif", (-35.5, 149.5), (7, 1604)),
    ("N44W072.hgt", (44.5, -71.5), (115, 1908)),
    ("N52E021.hgt", (52.645833, 21.099167), (63, 224)),  # centred on the tile's one void cell
]


@pytest.mark.parametrize("name,center,erange", TILES, ids=[t[0] for t in TILES])
def test_each_real_tile_preprocesses(real_dem_dir, tmp_path, name, center, erange):
    out = tmp_path / "bundle"
    r = run_script("preprocess_dem", "--dem", str(real_dem_dir / name), f"--center={center[0]},{center[1]}",
                   "--radius", "1000", "--resolution", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    b = load_bundle(out)
    assert b.cost.shape == (1000, 1000)
    assert np.isfinite(b.elevation_m).all() and np.isfinite(b.slope_deg).all()
    assert erange[0] - 5 <= b.elevation_m.min() and b.elevation_m.max() <= erange[1] + 5
    assert np.nanmin(b.cost) == 0.0 and np.nanmax(b.cost) == pytest.approx(1.0)
    assert 0.77 < np.isfinite(b.cost).mean() < 0.80  # pi/4 of the square


def test_the_void_in_n52e021_is_filled(real_dem_dir):
    src = load_region([real_dem_dir / "N52E021.hgt"], Region(52.645833, 21.099167, 1000.0))
    assert src.void_cells_filled == 1 and np.isfinite(src.elevation).all()
    assert 63 <= src.elevation.min() and src.elevation.max() <= 224


def test_path_over_s36e149_is_planned_and_exported(real_dem_dir, tmp_path):
    pytest.importorskip("dem_global_planner.astar", reason="A* binding dem_global_planner.astar not built")
    from skimage.graph import MCP_Geometric
    bundle = tmp_path / "bundle"
    r = run_script("preprocess_dem", "--dem", str(real_dem_dir / "S36E149.tif"), "--center=-35.5,149.5",
                   "--radius", "1000", "--resolution", "2", "--out", str(bundle))
    assert r.returncode == 0, r.stderr
    out = tmp_path / "path"
    r = run_script("plan_path", "--costmap", str(bundle), "--start", "map:-980,0", "--goal", "map:980,0",
                   "--snap", "--out", str(out))
    assert r.returncode == 0, r.stderr
    gj = json.load(open(out / "path.geojson"))
    coords = np.array(gj["features"][0]["geometry"]["coordinates"])
    assert (149.48 < coords[:, 0]).all() and (coords[:, 0] < 149.52).all()
    assert (-35.51 < coords[:, 1]).all() and (coords[:, 1] < -35.49).all()
    gpx = ET.parse(out / "path.gpx").getroot()
    pts = gpx.findall(".//{http://www.topografix.com/GPX/1/1}trkpt")
    assert len(pts) == len(coords)
    csv = np.genfromtxt(out / "path.csv", delimiter=",", names=True)
    assert csv["x_m"][0] < -950 and csv["x_m"][-1] > 950
    b = load_bundle(bundle)
    rows, cols = csv["row"].astype(int), csv["col"].astype(int)
    c = np.where(np.isfinite(b.cost), 1.0 + b.cost.astype(np.float64), np.inf)
    cum, _ = MCP_Geometric(c).find_costs([(rows[0], cols[0])], [(rows[-1], cols[-1])])
    props = gj["features"][0]["properties"]
    assert props["total_cost"] == pytest.approx(cum[rows[-1], cols[-1]] * 2.0, rel=1e-6)
    assert props["length_m"] >= 1960 - 4
