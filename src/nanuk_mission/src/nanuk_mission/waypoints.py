"""Waypoint files (ROS-free): GeoJSON, GPX and CSV to a list of WaypointSpec.

- GeoJSON (RFC 7946, WGS84 [lon, lat]): a FeatureCollection (or one Feature, or a bare geometry) of Point
  features, in order, or one LineString (its vertices); a MultiPoint is read as its points. Properties `name`
  and `tolerance_m` (or `tolerance`) of a Point feature are kept.
- GPX 1.0 / 1.1: the `wpt` elements when there are any, else the `rtept` of the routes, else the `trkpt` of
  the tracks (attributes lat, lon in degrees; child `name` kept).
- CSV with a header row: columns `lat,lon` (degrees) or `x,y` (map metres); optional `name`, `tolerance_m`.
  Column names are case-insensitive; `latitude`/`longitude` and `x_m`/`y_m` are accepted too.

Every problem raises WaypointFileError naming the file and the line (CSV, GPX) or feature (GeoJSON).
"""
from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional

MAP = "map"
WGS84 = "wgs84"


class WaypointFileError(ValueError):
    """A waypoint file that cannot be read; the message names the file and where (line, feature)."""


@dataclass(frozen=True)
class WaypointSpec:
    """One waypoint: (a, b) = (lat, lon) in degrees for WGS84, (x, y) in map metres for MAP."""

    frame: str                      # MAP or WGS84
    a: float                        # lat (deg) or x (m)
    b: float                        # lon (deg) or y (m)
    tolerance_m: float = 0.0        # arrival radius (m); 0 = the mission node's default
    name: str = ""

    @property
    def lat(self) -> float:
        return self.a

    @property
    def lon(self) -> float:
        return self.b

    def describe(self) -> str:
        label = f" '{self.name}'" if self.name else ""
        if self.frame == WGS84:
            return f"{label} at lat {self.a:.7f}, lon {self.b:.7f}".lstrip()
        return f"{label} at map ({self.a:.2f}, {self.b:.2f}) m".lstrip()


def check_lat_lon(lat: float, lon: float, where: str) -> None:
    """Raise WaypointFileError unless lat in [-90, 90] and lon in [-180, 180] (finite)."""
    if not (math.isfinite(lat) and math.isfinite(lon)):
        raise WaypointFileError(f"{where}: latitude/longitude must be finite numbers, got {lat}, {lon}")
    if not -90.0 <= lat <= 90.0:
        raise WaypointFileError(f"{where}: latitude {lat} is outside [-90, 90] degrees "
                                "(GeoJSON positions are [lon, lat]: are they swapped?)")
    if not -180.0 <= lon <= 180.0:
        raise WaypointFileError(f"{where}: longitude {lon} is outside [-180, 180] degrees")


def _number(text, where: str, what: str) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise WaypointFileError(f"{where}: {what} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise WaypointFileError(f"{where}: {what} {text!r} is not finite")
    return v


def _tolerance(value, where: str) -> float:
    if value is None or value == "":
        return 0.0
    t = _number(value, where, "tolerance")
    if t < 0:
        raise WaypointFileError(f"{where}: tolerance {t} m is negative (0 = the node's default)")
    return t


# ---- GeoJSON ----------------------------------------------------------------------------------------------------

def _position(pos, where: str) -> tuple[float, float]:
    if not isinstance(pos, (list, tuple)) or len(pos) < 2:
        raise WaypointFileError(f"{where}: a position must be [lon, lat] (2 or 3 numbers), got {pos!r}")
    lon, lat = _number(pos[0], where, "longitude"), _number(pos[1], where, "latitude")
    check_lat_lon(lat, lon, where)
    return lat, lon


def parse_geojson_text(text: str, source: str = "<geojson>") -> List[WaypointSpec]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise WaypointFileError(f"{source}: line {exc.lineno}, column {exc.colno}: not valid JSON ({exc.msg})") \
            from None
    if not isinstance(doc, dict) or "type" not in doc:
        raise WaypointFileError(f"{source}: not a GeoJSON object (no 'type' member)")
    if doc["type"] == "FeatureCollection":
        features = doc.get("features")
        if not isinstance(features, list):
            raise WaypointFileError(f"{source}: FeatureCollection without a 'features' list")
    elif doc["type"] == "Feature":
        features = [doc]
    else:  # a bare geometry
        features = [{"type": "Feature", "geometry": doc, "properties": {}}]
    points: List[WaypointSpec] = []
    lines: List[List[WaypointSpec]] = []
    for i, feat in enumerate(features):
        props = feat.get("properties") if isinstance(feat, dict) else None
        props = props if isinstance(props, dict) else {}
        label = f" ('{props['name']}')" if props.get("name") else ""
        where = f"{source}: feature {i}{label}"
        geom = feat.get("geometry") if isinstance(feat, dict) else None
        if not isinstance(geom, dict) or "type" not in geom:
            raise WaypointFileError(f"{where}: no geometry (a Point or a LineString is needed)")
        coords = geom.get("coordinates")
        kind = geom["type"]
        tol = _tolerance(props.get("tolerance_m", props.get("tolerance")), where)
        name = str(props.get("name", "") or "")
        if kind == "Point":
            lat, lon = _position(coords, where)
            points.append(WaypointSpec(WGS84, lat, lon, tol, name))
        elif kind in ("LineString", "MultiPoint"):
            if not isinstance(coords, list) or not coords:
                raise WaypointFileError(f"{where}: {kind} without coordinates")
            line = []
            for j, pos in enumerate(coords):
                lat, lon = _position(pos, f"{where}, position {j}")
                line.append(WaypointSpec(WGS84, lat, lon, tol, f"{name}#{j}" if name else ""))
            if kind == "LineString":
                lines.append(line)
            else:
                points.extend(line)
        else:
            raise WaypointFileError(f"{where}: geometry type {kind} is not a waypoint (use Point features or one "
                                    "LineString)")
    if lines and points:
        raise WaypointFileError(f"{source}: holds both Point features and a LineString; use one or the other")
    if len(lines) > 1:
        raise WaypointFileError(f"{source}: holds {len(lines)} LineStrings; one route per file")
    out = lines[0] if lines else points
    if not out:
        raise WaypointFileError(f"{source}: no Point feature and no LineString: no waypoint")
    return out


# ---- GPX --------------------------------------------------------------------------------------------------------

def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def parse_gpx_text(text: str, source: str = "<gpx>") -> List[WaypointSpec]:
    # expat reports the line of each element when parsing incrementally
    parser = ET.XMLPullParser(events=("start",))
    elements = []
    try:
        for lineno, line in enumerate(text.splitlines(keepends=True), 1):
            parser.feed(line)
            for _, el in parser.read_events():
                elements.append((el, lineno))
        parser.close()
        for _, el in parser.read_events():
            elements.append((el, lineno))
    except ET.ParseError as exc:
        line, col = exc.position
        raise WaypointFileError(f"{source}: line {line}, column {col}: not well-formed XML ({exc})") from None
    if not elements or _local(elements[0][0].tag) != "gpx":
        raise WaypointFileError(f"{source}: the root element is not <gpx>")
    by_kind = {"wpt": [], "rtept": [], "trkpt": []}
    for el, lineno in elements:
        kind = _local(el.tag)
        if kind in by_kind:
            by_kind[kind].append((el, lineno))
    for kind in ("wpt", "rtept", "trkpt"):
        if by_kind[kind]:
            break
    else:
        raise WaypointFileError(f"{source}: no <wpt>, <rtept> or <trkpt> element: no waypoint")
    out = []
    for el, lineno in by_kind[kind]:
        where = f"{source}: line {lineno} (<{kind}>)"
        if "lat" not in el.attrib or "lon" not in el.attrib:
            raise WaypointFileError(f"{where}: needs both lat and lon attributes (degrees)")
        lat, lon = _number(el.attrib["lat"], where, "lat"), _number(el.attrib["lon"], where, "lon")
        check_lat_lon(lat, lon, where)
        name = ""
        for child in el:
            if _local(child.tag) == "name" and child.text:
                name = child.text.strip()
        out.append(WaypointSpec(WGS84, lat, lon, 0.0, name))
    return out


# ---- CSV --------------------------------------------------------------------------------------------------------

LAT_NAMES, LON_NAMES = ("lat", "latitude", "lat_deg"), ("lon", "lng", "longitude", "lon_deg")
X_NAMES, Y_NAMES = ("x", "x_m"), ("y", "y_m")


def _column(header: List[str], names: tuple) -> Optional[int]:
    for n in names:
        if n in header:
            return header.index(n)
    return None


def parse_csv_text(text: str, source: str = "<csv>") -> List[WaypointSpec]:
    rows = list(csv.reader(text.splitlines()))
    first = next((i for i, r in enumerate(rows) if any(c.strip() for c in r)), None)
    if first is None:
        raise WaypointFileError(f"{source}: empty file (a header row lat,lon or x,y and one row per waypoint)")
    header = [c.strip().lower() for c in rows[first]]
    ilat, ilon, ix, iy = (_column(header, n) for n in (LAT_NAMES, LON_NAMES, X_NAMES, Y_NAMES))
    iname, itol = _column(header, ("name",)), _column(header, ("tolerance_m", "tolerance"))
    if ilat is not None and ilon is not None:
        frame, ia, ib = WGS84, ilat, ilon
    elif ix is not None and iy is not None:
        frame, ia, ib = MAP, ix, iy
    else:
        raise WaypointFileError(f"{source}: line {first + 1}: the header {rows[first]} has neither lat,lon "
                                "(degrees) nor x,y (map metres) columns; the first row must be a header")
    out = []
    for i in range(first + 1, len(rows)):
        r = rows[i]
        if not any(c.strip() for c in r) or r[0].lstrip().startswith("#"):
            continue
        where = f"{source}: line {i + 1}"
        if len(r) <= max(ia, ib):
            raise WaypointFileError(f"{where}: {len(r)} columns, the header has {len(header)}")
        a = _number(r[ia].strip(), where, header[ia])
        b = _number(r[ib].strip(), where, header[ib])
        if frame == WGS84:
            check_lat_lon(a, b, where)
        tol = _tolerance(r[itol].strip() if itol is not None and itol < len(r) else None, where)
        name = r[iname].strip() if iname is not None and iname < len(r) else ""
        out.append(WaypointSpec(frame, a, b, tol, name))
    if not out:
        raise WaypointFileError(f"{source}: a header and no waypoint row")
    return out


def load_waypoints(path: str | Path) -> List[WaypointSpec]:
    """Read a .geojson/.json, .gpx or .csv file (by its extension); raises WaypointFileError."""
    p = Path(path)
    if not p.is_file():
        raise WaypointFileError(f"{p}: no such file")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise WaypointFileError(f"{p}: not UTF-8 text ({exc})") from None
    ext = p.suffix.lower()
    if ext in (".geojson", ".json"):
        return parse_geojson_text(text, str(p))
    if ext == ".gpx":
        return parse_gpx_text(text, str(p))
    if ext == ".csv":
        return parse_csv_text(text, str(p))
    raise WaypointFileError(f"{p}: unknown extension '{ext}' (use .geojson, .json, .gpx or .csv)")
