"""The synthetic SRTM-like tile: georeferenced over the paper's region, seeded, plausible relief."""
import numpy as np
import rasterio

from dem_global_planner.preprocess import build_costmap
from dem_global_planner.region import Region
from dem_global_planner.synthetic import fractal_surface, write_synthetic_tile


def test_spectrum_is_fractal():
    """Radially averaged power falls as k^-(2H+2) (log-log slope fitted on mid frequencies)."""
    z = fractal_surface(512, 512, seed=2, hurst=0.75)
    p = np.abs(np.fft.fft2(z - z.mean())) ** 2
    k = np.hypot(*np.meshgrid(np.fft.fftfreq(512), np.fft.fftfreq(512)))
    bins = np.logspace(np.log10(4 / 512), np.log10(0.2), 12)
    idx = np.digitize(k.ravel(), bins)
    kk = [k.ravel()[idx == i].mean() for i in range(1, len(bins))]
    pp = [p.ravel()[idx == i].mean() for i in range(1, len(bins))]
    slope = np.polyfit(np.log(kk), np.log(pp), 1)[0]
    assert abs(slope - (-(2 * 0.75 + 2))) < 0.3


def test_tile_is_srtm_like_and_seeded(tmp_path):
    a = write_synthetic_tile(tmp_path / "a", arcsec=3, seed=7)
    b = write_synthetic_tile(tmp_path / "b", arcsec=3, seed=7)
    c = write_synthetic_tile(tmp_path / "c", arcsec=3, seed=8)
    assert a.name == "N47W053.tif"
    with rasterio.open(a) as ds:
        assert ds.crs.to_epsg() == 4326 and (ds.width, ds.height) == (1201, 1201) and ds.dtypes[0] == "int16"
        assert ds.nodata == -32768
        west, south, east, north = ds.bounds
        assert abs(west + 53 + 1 / 2400) < 1e-9 and abs(north - 48 - 1 / 2400) < 1e-9
        ea = ds.read(1)
    with rasterio.open(b) as ds:
        assert (ds.read(1) == ea).all()
    with rasterio.open(c) as ds:
        assert (ds.read(1) != ea).any()
    assert ea.min() >= 0 and 200 < ea.max() < 2000


def test_default_region_is_hilly_land(tmp_path):
    tile = write_synthetic_tile(tmp_path, arcsec=3, seed=0)
    cm = build_costmap([tile], Region(47.4870, -52.8629, 1000.0), 10.0)
    inside = np.isfinite(cm.cost)
    relief = cm.elevation_range_m[1] - cm.elevation_range_m[0]
    assert cm.elevation_m[inside].min() > 0 and 20 < relief < 400
    assert 0.5 < np.median(cm.slope_deg[inside]) < 15


def test_hgt_output_is_read_by_gdal(tmp_path):
    hgt = write_synthetic_tile(tmp_path, fmt="hgt", arcsec=3, seed=1)
    with rasterio.open(hgt) as ds:
        assert ds.driver == "SRTMHGT" and ds.nodata == -32768 and ds.crs.to_epsg() == 4326
