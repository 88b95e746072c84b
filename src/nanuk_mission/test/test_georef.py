"""Lat/lon <-> map: against pyproj directly (the geodesic of an azimuthal equidistant frame) and the bundle's own
conversion (dem_global_planner.bundle) on a bundle written by dem_global_planner."""
from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod

from nanuk_mission.georef import Georef, make_georef

GEOD = Geod(ellps="WGS84")


@pytest.mark.parametrize("lat0, lon0", [(47.4870, -52.8629), (0.0, 0.0), (-33.9, 151.2), (69.6, 18.9)])
def test_origin_frame_is_azimuthal_equidistant(lat0, lon0):
    """x, y of a point = its geodesic distance from the origin along its azimuth (x east, y north): pyproj's
    Geod, an independent computation from the projection's."""
    g = Georef.from_origin(lat0, lon0)
    assert g.to_map(lat0, lon0) == pytest.approx((0.0, 0.0), abs=1e-6)
    rng = np.random.default_rng(3)
    for az, dist in zip(rng.uniform(-180, 180, 20), rng.uniform(1, 3000, 20)):
        lon, lat, _ = GEOD.fwd(lon0, lat0, az, dist)
        x, y = g.to_map(lat, lon)
        assert math.hypot(x, y) == pytest.approx(dist, abs=1e-3)
        assert math.degrees(math.atan2(x, y)) == pytest.approx(az, abs=1e-6)
        la, lo = g.to_wgs84(x, y)
        assert (la, lo) == pytest.approx((lat, lon), abs=1e-9)


def test_bundle_georeference_is_the_bundles_own(tmp_path):
    from dem_global_planner.bundle import load_bundle

    bundle_dir = _synthetic_bundle(tmp_path)
    b = load_bundle(bundle_dir)
    g = Georef.from_bundle(bundle_dir)
    for x, y in [(0.0, 0.0), (120.5, -80.25), (-300.0, 250.0)]:
        la, lo = g.to_wgs84(x, y)
        assert (la, lo) == pytest.approx(tuple(float(v) for v in b.map_to_wgs84(x, y)), abs=1e-12)
        assert g.to_map(la, lo) == pytest.approx((x, y), abs=1e-6)
    lon, lat, _ = GEOD.fwd(b.center_lon, b.center_lat, 90.0, 200.0)   # 200 m due east of the centre
    assert g.to_map(lat, lon) == pytest.approx((200.0, 0.0), abs=1e-3)


def _synthetic_bundle(tmp_path):
    """A small bundle made by dem_global_planner's own pipeline: its synthetic tile, then preprocess_dem."""
    import subprocess
    from pathlib import Path

    from dem_global_planner.synthetic import write_synthetic_tile

    dem = write_synthetic_tile(tmp_path / "dem", arcsec=3)
    out = tmp_path / "bundle"
    script = Path(__file__).resolve().parents[2] / "dem_global_planner" / "scripts" / "preprocess_dem"
    r = subprocess.run(["/usr/bin/python3", str(script), "--dem", str(dem), "--center", "47.4870,-52.8629",
                        "--radius", "400", "--resolution", "10", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


def test_make_georef_rules(tmp_path):
    assert make_georef("", None, None) is None
    assert make_georef("", 47.0, -52.0).to_map(47.0, -52.0) == pytest.approx((0.0, 0.0), abs=1e-6)
    with pytest.raises(ValueError, match="set both ~origin_lat and ~origin_lon"):
        make_georef("", 47.0, None)
    with pytest.raises(ValueError, match="not a WGS84 position"):
        make_georef("", 95.0, 0.0)
    from dem_global_planner.errors import DemError
    with pytest.raises(DemError, match="is not a cost-map bundle"):
        make_georef(str(tmp_path), None, None)
