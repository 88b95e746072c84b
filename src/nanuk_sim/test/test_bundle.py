"""bundle:DIR terrain: a crop of a DEM cost-map bundle along its path, upsampled, with sub-DEM hazards."""
import numpy as np
import pytest
import rasterio
import yaml
from rasterio.transform import from_origin

from nanuk_sim.geotiff import TerrainFileError
from nanuk_sim.procedural import CourseParams
from nanuk_sim.sources import BundleCropParams, make_terrain

AEQD = "+proj=aeqd +lat_0=47.487 +lon_0=-52.8629 +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs"


def dem_height(x, y):
    """A smooth 'DEM' surface (m) in map metres: a tilted plane with a gentle hill."""
    return 100.0 + 0.02 * x + 0.01 * y + 3.0 * np.exp(-((x - 30) ** 2 + (y - 10) ** 2) / 800.0)


def write_bundle(d, res=30.0, half=600.0, path=None):
    d.mkdir(parents=True, exist_ok=True)
    n = int(2 * half / res)
    xs = -half + (np.arange(n) + 0.5) * res
    ys = half - (np.arange(n) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys)
    elev = dem_height(gx, gy).astype(np.float32)
    with rasterio.open(d / "costmap.tif", "w", driver="GTiff", width=n, height=n, count=3, dtype="float32",
                       crs=AEQD, transform=from_origin(-half, half, res, res)) as ds:
        ds.write(elev, 1)
        ds.write(np.zeros_like(elev), 2)
        ds.write(np.zeros_like(elev), 3)
        for i, name in enumerate(("elevation_m", "slope_deg", "cost"), 1):
            ds.set_band_description(i, name)
    meta = {"format": "dem_global_planner/costmap_bundle", "version": 1, "crs": AEQD, "resolution_m": res,
            "center_lat": 47.487, "center_lon": -52.8629, "radius_m": half,
            "bounds": {"xmin": -half, "xmax": half, "ymin": -half, "ymax": half}}
    (d / "costmap.yaml").write_text(yaml.safe_dump(meta))
    if path is not None:
        rows = ["index,x_m,y_m,distance_m"] + [f"{i},{x},{y},0" for i, (x, y) in enumerate(path)]
        (d / "path.csv").write_text("\n".join(rows) + "\n")
    return d


def test_crop_along_a_bent_path(tmp_path):
    path = [(-100.0, -50.0), (-80.0, -50.0), (-60.0, -30.0), (0.0, -30.0)]
    d = write_bundle(tmp_path / "b", path=path)
    course = CourseParams(course_length_m=40.0, width_m=16.0)
    t = make_terrain(f"bundle:{d}", 3, course, BundleCropParams(offset_m=5.0))
    assert t.start[:2] == pytest.approx((-95.0, -50.0))
    # 40 m along: 15 m on the first leg, then 25 m on the 45-degree leg.
    assert t.goal == pytest.approx((-80 + 25 / np.sqrt(2), -50 + 25 / np.sqrt(2)))
    assert t.start[2] == pytest.approx(0.0)
    # Upsampled DEM: away from the added hazards the heights follow the DEM surface.
    xs, ys = t.cell_centres()
    gx, gy = np.meshgrid(xs, ys)
    far = ~np.asarray(t.hazard)
    err = np.abs(t.height - dem_height(gx, gy))
    assert np.median(err[far]) < 0.05
    # Sub-DEM hazards sit on the path piece.
    labels, n = t.hazard_labels()
    assert n >= 2
    s = np.linspace(0, 1, 400)
    on = set()
    for (x0, y0), (x1, y1) in zip(t.info["path"][:-1], t.info["path"][1:]):
        r, c, inside = t.to_cell(x0 + s * (x1 - x0), y0 + s * (y1 - y0))
        on |= set(np.unique(labels[r[inside], c[inside]])) - {0}
    assert len(on) >= 2


def test_straight_line_without_a_path_file(tmp_path):
    d = write_bundle(tmp_path / "b")
    t = make_terrain(f"bundle:{d}", 1, CourseParams(course_length_m=30.0, width_m=12.0))
    assert t.start[:2] == pytest.approx((-15.0, 0.0)) and t.goal == pytest.approx((15.0, 0.0))


def test_demo_layout_path_beside_the_bundle(tmp_path):
    write_bundle(tmp_path / "costmap")
    (tmp_path / "path").mkdir()
    (tmp_path / "path" / "path.csv").write_text("x_m,y_m\n0,100\n0,200\n")
    t = make_terrain(f"bundle:{tmp_path / 'costmap'}", 1, CourseParams(course_length_m=20.0, width_m=10.0))
    assert t.start == pytest.approx((0.0, 100.0, np.pi / 2)) and t.goal == pytest.approx((0.0, 120.0))


def test_bundle_errors(tmp_path):
    with pytest.raises(Exception, match="does not exist|missing"):
        make_terrain(f"bundle:{tmp_path / 'none'}", 0)
    with pytest.raises(ValueError, match="unknown terrain source"):
        make_terrain("volcano", 0)
    d = write_bundle(tmp_path / "b")
    with pytest.raises(TerrainFileError, match="does not exist"):
        make_terrain(f"bundle:{d}", 0, crop=BundleCropParams(path_csv=str(tmp_path / "no.csv")))
