"""Path files: GeoJSON and GPX in WGS84, CSV in map metres."""
from __future__ import annotations

import csv
import json
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from .planning import PlanResult


def _cumulative_m(xy: np.ndarray) -> np.ndarray:
    d = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(d)])


def write_geojson(path: str | Path, plan: PlanResult, properties: dict) -> None:
    """RFC 7946 FeatureCollection with one LineString [lon, lat, elevation_m]."""
    coords = [[round(float(lo), 8), round(float(la), 8), round(float(e), 2)]
              for la, lo, e in zip(plan.lat, plan.lon, plan.elevation_m)]
    if len(coords) == 1:  # start == goal: a LineString needs two positions
        coords = coords * 2
    feature = {"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
               "properties": properties}
    with open(path, "w") as f:
        json.dump({"type": "FeatureCollection", "features": [feature]}, f, indent=1)


def write_gpx(path: str | Path, plan: PlanResult, name: str) -> None:
    """GPX 1.1 track, one segment, with elevation."""
    points = "\n".join(f'      <trkpt lat="{la:.8f}" lon="{lo:.8f}"><ele>{e:.2f}</ele></trkpt>'
                       for la, lo, e in zip(plan.lat, plan.lon, plan.elevation_m))
    with open(path, "w") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n'
                '<gpx version="1.1" creator="dem_global_planner" xmlns="http://www.topografix.com/GPX/1/1">\n'
                f"  <trk>\n    <name>{escape(name)}</name>\n    <trkseg>\n{points}\n    </trkseg>\n  </trk>\n</gpx>\n")


def write_csv(path: str | Path, plan: PlanResult, cost: np.ndarray) -> None:
    """One row per path cell: map metres (cell centres), distance along, elevation, cell cost."""
    along = _cumulative_m(plan.path_xy)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", "x_m", "y_m", "distance_m", "elevation_m", "cost", "row", "col"])
        for i, ((x, y), d, e, (r, c)) in enumerate(zip(plan.path_xy, along, plan.elevation_m, plan.path_rc)):
            w.writerow([i, f"{x:.3f}", f"{y:.3f}", f"{d:.3f}", f"{e:.3f}", f"{cost[r, c]:.6f}", r, c])
