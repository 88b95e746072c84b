"""Waypoint files: GeoJSON, GPX, CSV parsed from real files, and every malformed case names its line or feature."""
from __future__ import annotations

import json

import pytest

from nanuk_mission.waypoints import MAP, WGS84, WaypointFileError, load_waypoints


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_geojson_points_in_order_with_properties(tmp_path):
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-52.8629, 47.4870, 12.0]},
         "properties": {"name": "A", "tolerance_m": 2.5}},
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-52.86, 47.49]}, "properties": None}]}
    w = load_waypoints(write(tmp_path, "r.geojson", json.dumps(doc)))
    assert [(p.frame, p.lat, p.lon, p.tolerance_m, p.name) for p in w] == [
        (WGS84, 47.4870, -52.8629, 2.5, "A"), (WGS84, 47.49, -52.86, 0.0, "")]


def test_geojson_linestring_vertices(tmp_path):
    doc = {"type": "Feature", "properties": {"name": "route"},
           "geometry": {"type": "LineString", "coordinates": [[10.0, 50.0], [10.001, 50.002], [10.002, 50.003]]}}
    w = load_waypoints(write(tmp_path, "r.json", json.dumps(doc)))
    assert [(p.lat, p.lon) for p in w] == [(50.0, 10.0), (50.002, 10.001), (50.003, 10.002)]
    assert w[1].name == "route#1"


@pytest.mark.parametrize("doc, message", [
    ('{"type": "FeatureCollection", "features": [', "line 1, column"),
    ({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [1, 2]}, "properties": {}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": []}, "properties": {"name": "field"}}]},
     "feature 1 ('field'): geometry type Polygon"),
    ({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [47.5, -152.8]}, "properties": {}}]},
     "feature 0: latitude -152.8 is outside [-90, 90] degrees (GeoJSON positions are [lon, lat]: are they swapped?)"),
    ({"type": "Feature", "geometry": {"type": "Point", "coordinates": ["a", 2]}, "properties": {}},
     "feature 0: longitude 'a' is not a number"),
    ({"type": "Feature", "geometry": None, "properties": {}}, "feature 0: no geometry"),
    ({"type": "FeatureCollection", "features": []}, "no waypoint"),
    ({"type": "Feature", "geometry": {"type": "LineString", "coordinates": [[1, 2], [3]]}, "properties": {}},
     "feature 0, position 1: a position must be [lon, lat]"),
])
def test_geojson_errors_name_the_feature(tmp_path, doc, message):
    p = write(tmp_path, "bad.geojson", doc if isinstance(doc, str) else json.dumps(doc))
    with pytest.raises(WaypointFileError) as e:
        load_waypoints(p)
    assert message in str(e.value) and str(p) in str(e.value)


GPX = """<?xml version="1.0"?>
<gpx version="1.1" creator="t" xmlns="http://www.topografix.com/GPX/1/1">
  {body}
</gpx>
"""


def test_gpx_wpt_rtept_trkpt(tmp_path):
    wpt = GPX.format(body='<wpt lat="47.1" lon="-52.1"><name>one</name></wpt>\n<wpt lat="47.2" lon="-52.2"/>'
                          '<rte><rtept lat="1" lon="1"/></rte>')
    w = load_waypoints(write(tmp_path, "a.gpx", wpt))
    assert [(p.lat, p.lon, p.name) for p in w] == [(47.1, -52.1, "one"), (47.2, -52.2, "")]
    rte = GPX.format(body='<rte><rtept lat="1.5" lon="2.5"/><rtept lat="1.6" lon="2.6"/></rte>'
                          '<trk><trkseg><trkpt lat="9" lon="9"/></trkseg></trk>')
    assert [(p.lat, p.lon) for p in load_waypoints(write(tmp_path, "b.gpx", rte))] == [(1.5, 2.5), (1.6, 2.6)]
    trk = GPX.format(body='<trk><trkseg><trkpt lat="3" lon="4"/><trkpt lat="3.1" lon="4.1"/></trkseg></trk>')
    assert [(p.lat, p.lon) for p in load_waypoints(write(tmp_path, "c.gpx", trk))] == [(3, 4), (3.1, 4.1)]
    gpx10 = '<gpx version="1.0" xmlns="http://www.topografix.com/GPX/1/0"><wpt lat="5" lon="6"/></gpx>'
    assert load_waypoints(write(tmp_path, "d.gpx", gpx10))[0].lat == 5


def test_gpx_errors_name_the_line(tmp_path):
    p = write(tmp_path, "e.gpx", GPX.format(body='<wpt lat="47.1" lon="-52.1"/>\n  <wpt lat="x" lon="1"/>'))
    with pytest.raises(WaypointFileError, match=r"e.gpx: line 4 \(<wpt>\): lat 'x' is not a number"):
        load_waypoints(p)
    p = write(tmp_path, "f.gpx", GPX.format(body='<wpt lat="47.1"/>'))
    with pytest.raises(WaypointFileError, match=r"line 3 \(<wpt>\): needs both lat and lon"):
        load_waypoints(p)
    p = write(tmp_path, "g.gpx", GPX.format(body='<wpt lat="47.1" lon="1">\n</gpx>'))
    with pytest.raises(WaypointFileError, match=r"g.gpx: line 4, column \d+: not well-formed XML"):
        load_waypoints(p)
    p = write(tmp_path, "h.gpx", GPX.format(body=""))
    with pytest.raises(WaypointFileError, match="no <wpt>, <rtept> or <trkpt>"):
        load_waypoints(p)
    p = write(tmp_path, "i.gpx", '<kml><wpt lat="1" lon="1"/></kml>')
    with pytest.raises(WaypointFileError, match="root element is not <gpx>"):
        load_waypoints(p)


def test_csv_lat_lon_and_x_y(tmp_path):
    w = load_waypoints(write(tmp_path, "a.csv", "Latitude,Longitude,name\n47.1,-52.1,A\n\n# comment\n47.2,-52.2,\n"))
    assert [(p.frame, p.lat, p.lon, p.name) for p in w] == [(WGS84, 47.1, -52.1, "A"), (WGS84, 47.2, -52.2, "")]
    w = load_waypoints(write(tmp_path, "b.csv", "x,y,tolerance_m\n5,2,1.5\n12.5,-1,\n"))
    assert [(p.frame, p.a, p.b, p.tolerance_m) for p in w] == [(MAP, 5, 2, 1.5), (MAP, 12.5, -1, 0.0)]


@pytest.mark.parametrize("text, message", [
    ("a,b\n1,2\n", "line 1: the header ['a', 'b'] has neither lat,lon"),
    ("x,y\n1,2\n3\n", "line 3: 1 columns, the header has 2"),
    ("x,y\n1,2\n3,nan\n", "line 3: y 'nan' is not finite"),
    ("lat,lon\n1,2\n95,2\n", "line 3: latitude 95.0 is outside [-90, 90]"),
    ("x,y,tolerance_m\n1,2,-1\n", "line 2: tolerance -1.0 m is negative"),
    ("x,y\n", "a header and no waypoint row"),
    ("", "empty file"),
])
def test_csv_errors_name_the_line(tmp_path, text, message):
    with pytest.raises(WaypointFileError) as e:
        load_waypoints(write(tmp_path, "bad.csv", text))
    assert message in str(e.value)


def test_unknown_extension_and_missing_file(tmp_path):
    with pytest.raises(WaypointFileError, match="unknown extension '.kml'"):
        load_waypoints(write(tmp_path, "a.kml", "x"))
    with pytest.raises(WaypointFileError, match="no such file"):
        load_waypoints(tmp_path / "none.gpx")
