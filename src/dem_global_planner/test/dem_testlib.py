"""Helpers for the dem_global_planner tests: small real GeoTIFF DEMs, script runner, paths."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

import numpy as np
import rasterio
from affine import Affine
from pyproj import Transformer

PKG = Path(__file__).resolve().parents[1]
REPO = PKG.parents[1]
SCRIPTS = PKG / "scripts"
REAL_DEM = REPO.parent / "shared" / "data" / "dem"

try:
    import dem_global_planner  # noqa: F401
except ImportError:  # source tree without devel/setup.bash
    sys.path.insert(0, str(PKG / "src"))

CENTER = (47.4870, -52.8629)  # the paper's region


def aeqd(lat: float, lon: float) -> str:
    return f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs"


def write_dem(path: Path, func: Callable[[np.ndarray, np.ndarray], np.ndarray], center=CENTER,
              west: float | None = None, east: float | None = None, south: float | None = None,
              north: float | None = None, step_deg: float = 1 / 3600, dtype: str = "float32",
              nodata: float | None = None, crs: str = "EPSG:4326", step_m: float = 30.0,
              half_m: float = 2500.0) -> Path:
    """A north-up DEM whose elevation is func(x, y), x/y metres in the AEQD frame of `center`.

    EPSG:4326 grids span [west, east] x [south, north] (default +-0.03 deg) with pixel centres on whole
    multiples of step_deg (like SRTM); projected CRSs get a square of +-half_m around the centre.
    """
    lat0, lon0 = center
    to_local = Transformer.from_crs(crs, aeqd(lat0, lon0), always_xy=True)
    if crs == "EPSG:4326":
        west = lon0 - 0.03 if west is None else west
        east = lon0 + 0.03 if east is None else east
        south = lat0 - 0.03 if south is None else south
        north = lat0 + 0.03 if north is None else north
        c0, c1 = round(west / step_deg), round(east / step_deg)
        r0, r1 = round(south / step_deg), round(north / step_deg)
        xs = np.arange(c0, c1 + 1) * step_deg
        ys = np.arange(r1, r0 - 1, -1) * step_deg
        transform = Affine(step_deg, 0, xs[0] - step_deg / 2, 0, -step_deg, ys[0] + step_deg / 2)
    else:
        cx, cy = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon0, lat0)
        n = int(half_m / step_m)
        xs = cx + np.arange(-n, n + 1) * step_m
        ys = cy + np.arange(n, -n - 1, -1) * step_m
        transform = Affine(step_m, 0, xs[0] - step_m / 2, 0, -step_m, ys[0] + step_m / 2)
    gx, gy = np.meshgrid(xs, ys)
    lx, ly = to_local.transform(gx, gy)
    elev = np.asarray(func(lx, ly), dtype=np.float64)
    if np.dtype(dtype).kind == "i":
        elev = np.round(elev)
    with rasterio.open(path, "w", driver="GTiff", width=len(xs), height=len(ys), count=1, dtype=dtype,
                       crs=crs, transform=transform, nodata=nodata) as ds:
        ds.write(elev.astype(dtype), 1)
    return path


def plane(angle_deg: float, azimuth_deg: float = 30.0, base: float = 200.0):
    """Plane rising at angle_deg towards azimuth_deg (clockwise from north)."""
    g = np.tan(np.radians(angle_deg))
    ux, uy = np.sin(np.radians(azimuth_deg)), np.cos(np.radians(azimuth_deg))
    return lambda x, y: base + g * (ux * x + uy * y)


def hills(x, y):
    """A smooth, non-trivial surface (metres)."""
    return 150 + 40 * np.sin(x / 310.0) * np.cos(y / 270.0) + 0.02 * x + 15 * np.cos((x + y) / 530.0)


def run_script(name: str, *args: str, cwd: Path | None = None):
    """Run one of the package's scripts with Debian's Python (the scripts fall back to ../src)."""
    import subprocess
    return subprocess.run(["/usr/bin/python3", str(SCRIPTS / name), *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)
