"""Export of a driven track (ROS-free): GeoJSON and GPX for QGIS, CSV in map metres.

- `<stem>.geojson`: with a georeference, RFC 7946 (WGS84 [lon, lat]): a LineString feature "track" (properties:
  outcome, driven_m, duration_s, frame) and one Point feature per waypoint (index, name, arrival_s, reached).
  Without one, the same features in map metres [x, y] and a top-level "frame": "map" member (QGIS then needs the
  layer's CRS set by hand; RFC 7946 readers will misplace it: set ~origin_lat/~origin_lon to georeference it);
- `<stem>.gpx` (only with a georeference: GPX is WGS84): GPX 1.1, one `trk` of `trkpt` (with `time` when the
  stamps are wall-clock-like) and one `wpt` per waypoint;
- `<stem>.csv`: t_s, x_m, y_m, lat, lon, leg per track point (lat/lon empty without a georeference).
"""
from __future__ import annotations

import csv
import datetime as _dt
import json
import math
from pathlib import Path
from typing import List, Optional, Sequence, Tuple
from xml.sax.saxutils import escape

from .georef import Georef
from .mission_core import TrackPoint


def _iso(t: float) -> Optional[str]:
    """ISO 8601 UTC of a ROS stamp that looks like wall time (after 2000); sim time starts near 0: None."""
    if not math.isfinite(t) or t < 946684800.0:
        return None
    return _dt.datetime.fromtimestamp(t, _dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def write_track(directory: str | Path, stem: str, track: Sequence[TrackPoint],
                waypoints_xy: Sequence[Tuple[float, float]], names: Sequence[str],
                arrival_times: Sequence[float], georef: Optional[Georef], summary: dict) -> List[str]:
    """Write the track files; returns their absolute paths (GeoJSON, [GPX], CSV)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    pts = list(track)
    if len(pts) == 1:
        pts = pts * 2   # a LineString needs two positions
    ll = [georef.to_wgs84(p.x, p.y) for p in pts] if georef else None
    wll = [georef.to_wgs84(x, y) for x, y in waypoints_xy] if georef else None

    def pos(i: int) -> list:
        if ll:
            return [round(ll[i][1], 9), round(ll[i][0], 9)]
        return [round(pts[i].x, 3), round(pts[i].y, 3)]

    features = [{"type": "Feature", "geometry": {"type": "LineString", "coordinates": [pos(i) for i in range(len(pts))]},
                 "properties": {"kind": "track", "frame": "wgs84" if georef else "map", **summary,
                                "t_start_s": pts[0].t if pts else None, "t_end_s": pts[-1].t if pts else None}}]
    for i, (x, y) in enumerate(waypoints_xy):
        coords = [round(wll[i][1], 9), round(wll[i][0], 9)] if wll else [round(x, 3), round(y, 3)]
        arr = arrival_times[i]
        features.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": coords},
                         "properties": {"kind": "waypoint", "index": i, "name": names[i] if i < len(names) else "",
                                        "x_m": round(x, 3), "y_m": round(y, 3),
                                        "arrival_s": None if math.isnan(arr) else round(arr, 3),
                                        "reached": not math.isnan(arr)}})
    doc = {"type": "FeatureCollection", "features": features}
    if not georef:
        doc["frame"] = "map"
    else:
        doc["georeference"] = georef.source
    out = []
    gj = d / f"{stem}.geojson"
    gj.write_text(json.dumps(doc, indent=1))
    out.append(str(gj.absolute()))
    if georef:
        trkpts = []
        for p, (la, lo) in zip(pts, ll):
            iso = _iso(p.t)
            time_el = f"<time>{iso}</time>" if iso else ""
            trkpts.append(f'      <trkpt lat="{la:.9f}" lon="{lo:.9f}">{time_el}</trkpt>')
        wpts = []
        for i, (la, lo) in enumerate(wll):
            nm = names[i] if i < len(names) and names[i] else f"waypoint {i}"
            wpts.append(f'  <wpt lat="{la:.9f}" lon="{lo:.9f}"><name>{escape(nm)}</name></wpt>')
        gpx = d / f"{stem}.gpx"
        gpx.write_text('<?xml version="1.0" encoding="UTF-8"?>\n'
                       '<gpx version="1.1" creator="nanuk_mission" xmlns="http://www.topografix.com/GPX/1/1">\n'
                       + "\n".join(wpts) + ("\n" if wpts else "")
                       + f"  <trk>\n    <name>{escape(stem)}</name>\n    <trkseg>\n"
                       + "\n".join(trkpts) + "\n    </trkseg>\n  </trk>\n</gpx>\n")
        out.append(str(gpx.absolute()))
    cp = d / f"{stem}.csv"
    with open(cp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "x_m", "y_m", "lat", "lon", "leg"])
        for i, p in enumerate(track):
            la, lo = (georef.to_wgs84(p.x, p.y) if georef else ("", ""))
            w.writerow([f"{p.t:.3f}", f"{p.x:.3f}", f"{p.y:.3f}", f"{la:.9f}" if georef else "",
                        f"{lo:.9f}" if georef else "", p.leg])
    out.append(str(cp.absolute()))
    return out
