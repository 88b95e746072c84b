"""Track export: the files read back (json, ElementTree, csv) hold the track and the waypoints, in WGS84 when
georeferenced (checked against pyproj's Geod: distance and azimuth from the origin), in map metres otherwise."""
from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET

import pytest
from pyproj import Geod

from nanuk_mission.georef import Georef
from nanuk_mission.mission_core import TrackPoint
from nanuk_mission.track import write_track

TRACK = [TrackPoint(0.0, 0.0, 0.0, 0), TrackPoint(5.0, 3.0, 4.0, 0), TrackPoint(9.0, 6.0, 8.0, 1)]
WPS = [(3.0, 4.0), (6.0, 8.0)]
NS = {"g": "http://www.topografix.com/GPX/1/1"}


def test_georeferenced_track(tmp_path):
    lat0, lon0 = 47.4870, -52.8629
    files = write_track(tmp_path / "t", "m1", TRACK, WPS, ["A", ""], [5.0, math.nan], Georef.from_origin(lat0, lon0),
                        {"outcome": "stuck", "driven_m": 10.0})
    assert [f.rsplit("/", 1)[-1] for f in files] == ["m1.geojson", "m1.gpx", "m1.csv"]
    doc = json.loads((tmp_path / "t" / "m1.geojson").read_text())
    line = doc["features"][0]
    assert line["geometry"]["type"] == "LineString" and line["properties"]["outcome"] == "stuck"
    geod = Geod(ellps="WGS84")
    for (lon, lat), p in zip(line["geometry"]["coordinates"], TRACK):
        az, _, dist = geod.inv(lon0, lat0, lon, lat)
        assert dist == pytest.approx(math.hypot(p.x, p.y), abs=1e-3)
        if dist > 0:
            assert az == pytest.approx(math.degrees(math.atan2(p.x, p.y)), abs=0.01)   # 9 decimals: 0.1 mm
    w0, w1 = doc["features"][1]["properties"], doc["features"][2]["properties"]
    assert (w0["name"], w0["arrival_s"], w0["reached"]) == ("A", 5.0, True)
    assert (w1["arrival_s"], w1["reached"]) == (None, False)
    gpx = ET.parse(tmp_path / "t" / "m1.gpx").getroot()
    trkpts = gpx.findall(".//g:trkpt", NS)
    assert len(trkpts) == 3 and len(gpx.findall("g:wpt", NS)) == 2
    assert float(trkpts[2].get("lat")) == pytest.approx(line["geometry"]["coordinates"][2][1], abs=1e-8)
    rows = list(csv.DictReader(open(tmp_path / "t" / "m1.csv")))
    assert [(float(r["x_m"]), float(r["y_m"]), int(r["leg"])) for r in rows] == [(0, 0, 0), (3, 4, 0), (6, 8, 1)]
    assert float(rows[1]["lat"]) == pytest.approx(line["geometry"]["coordinates"][1][1], abs=1e-8)


def test_map_frame_track_without_georeference(tmp_path):
    files = write_track(tmp_path, "m2", TRACK[:1], WPS, [], [math.nan, math.nan], None, {})
    assert [f.rsplit("/", 1)[-1] for f in files] == ["m2.geojson", "m2.csv"]   # no GPX without lat/lon
    doc = json.loads((tmp_path / "m2.geojson").read_text())
    assert doc["frame"] == "map"
    assert doc["features"][0]["geometry"]["coordinates"] == [[0.0, 0.0], [0.0, 0.0]]   # one point, twice
    assert doc["features"][2]["geometry"]["coordinates"] == [6.0, 8.0]
