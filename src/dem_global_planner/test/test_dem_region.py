import math

import pytest

from dem_global_planner.errors import DemError
from dem_global_planner.region import Region, parse_lat_lon


def test_limits_equal_the_papers_formulas():
    lat, lon, r = 47.4870, -52.8629, 1000.0
    lim = Region(lat, lon, r).limits()
    d_lat = r / 111320.0
    d_lon = r / (111320.0 * math.cos(lat * math.pi / 180.0))
    assert lim.lat_min == pytest.approx(lat - d_lat, abs=1e-12)
    assert lim.lat_max == pytest.approx(lat + d_lat, abs=1e-12)
    assert lim.lon_min == pytest.approx(lon - d_lon, abs=1e-12)
    assert lim.lon_max == pytest.approx(lon + d_lon, abs=1e-12)
    # the numbers themselves, worked by hand: 1000/111320 = 0.0089831 deg; cos 47.487 = 0.67571
    assert d_lat == pytest.approx(0.0089831, abs=1e-7)
    assert d_lon == pytest.approx(0.0132943, abs=1e-6)


@pytest.mark.parametrize("lat,lon,r", [(-35.5, 149.5, 250.0), (60.0, 10.0, 5000.0), (0.0, 0.0, 1.0)])
def test_limits_other_regions(lat, lon, r):
    lim = Region(lat, lon, r).limits()
    assert lim.lat_max - lim.lat_min == pytest.approx(2 * r / 111320.0)
    assert lim.lon_max - lim.lon_min == pytest.approx(2 * r / (111320.0 * math.cos(math.radians(lat))))


def test_aeqd_string():
    assert Region(47.487, -52.8629, 1000).aeqd_proj4() == (
        "+proj=aeqd +lat_0=47.487 +lon_0=-52.8629 +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs")


@pytest.mark.parametrize("args", [(95.0, 0.0, 10.0), (0.0, 200.0, 10.0), (0.0, 0.0, 0.0), (0.0, 0.0, -5.0),
                                  (0.0, 0.0, float("nan"))])
def test_bad_regions(args):
    with pytest.raises(DemError):
        Region(*args)


def test_parse_lat_lon():
    assert parse_lat_lon("47.4870,-52.8629") == (47.487, -52.8629)
    for bad in ("47.48", "a,b", "91,0", "1,2,3"):
        with pytest.raises(ValueError):
            parse_lat_lon(bad)
