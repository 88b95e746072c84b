"""Terrain GeoTIFF read/write (docs/frames_and_formats.md): band 1 height (m), pixel size = resolution,
optional band 2 hazard mask (non-zero = hazard). Without band 2 hazards are derived from the heights.

CRS: the map frame is a local metric frame (x east, y north, metres), written as an azimuthal equidistant
CRS so that GIS tools (QGIS) place the file: a bundle crop keeps its bundle's CRS (the region centre), a
terrain read from a georeferenced file keeps that file's CRS, and a procedural terrain, which has no
geographic anchor, is centred on DEFAULT_ORIGIN_LAT_LON (the paper's region, a parameter) -- its place
on the globe is nominal. Files written before (no CRS) still read."""
from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import rasterio
from rasterio.transform import from_origin

from .terrain import HazardThresholds, Terrain, derive_hazards

LOG = logging.getLogger(__name__)

# Nominal anchor of procedural terrains: the paper's region centre, St. John's NL (degrees WGS84).
DEFAULT_ORIGIN_LAT_LON = (47.4870, -52.8629)


def local_aeqd(lat: float, lon: float) -> str:
    """PROJ string of the local metric frame centred on (lat, lon) degrees: x east, y north, metres."""
    return f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs"


def terrain_crs(terrain: Terrain, origin_lat_lon: tuple[float, float] = DEFAULT_ORIGIN_LAT_LON) -> tuple[str, str]:
    """(CRS, where it came from) of a terrain's map frame: its bundle's, its file's, else the nominal origin's."""
    if terrain.info.get("crs"):
        return str(terrain.info["crs"]), "the source file"
    bundle = terrain.info.get("bundle")
    if bundle:
        crs = _bundle_crs(Path(bundle))
        if crs:
            return crs, f"bundle {bundle}"
    lat, lon = origin_lat_lon
    return local_aeqd(lat, lon), f"nominal origin {lat:.4f}, {lon:.4f} (procedural terrain, no geographic anchor)"


def _bundle_crs(directory: Path) -> str | None:
    """The bundle's CRS from costmap.yaml, else from costmap.tif; None when neither says."""
    import yaml
    try:
        meta = yaml.safe_load((directory / "costmap.yaml").read_text())
        if isinstance(meta, dict) and meta.get("crs"):
            return str(meta["crs"])
    except (OSError, yaml.YAMLError):
        pass
    try:
        with rasterio.open(directory / "costmap.tif") as ds:
            return ds.crs.to_wkt() if ds.crs else None
    except rasterio.errors.RasterioIOError:
        return None


class TerrainFileError(Exception):
    """The terrain file cannot be used (missing, not a raster, non-square pixels, all void)."""


def write_terrain_tif(terrain: Terrain, path: str | Path, crs: str | None = None,
                      origin_lat_lon: tuple[float, float] = DEFAULT_ORIGIN_LAT_LON) -> Path:
    """Write height (band 1, float32 m) and hazard mask (band 2, 0/1) with the map-frame transform.

    crs: the map frame's CRS; None = terrain_crs(terrain, origin_lat_lon) (see the module docstring).
    origin_lat_lon: degrees WGS84, the nominal centre of a procedural terrain's local frame.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    transform = from_origin(terrain.x_west, terrain.y_north, terrain.resolution, terrain.resolution)
    profile = dict(driver="GTiff", width=terrain.cols, height=terrain.rows, count=2, dtype="float32",
                   transform=transform, compress="deflate")
    crs_from = "the caller"
    if not crs:
        crs, crs_from = terrain_crs(terrain, origin_lat_lon)
    profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(terrain.height.astype(np.float32), 1)
        dst.write(terrain.hazard.astype(np.float32), 2)
        dst.set_band_description(1, "height_m")
        dst.set_band_description(2, "hazard")
        dst.update_tags(nanuk_start=json.dumps(list(terrain.start)), nanuk_goal=json.dumps(list(terrain.goal)),
                        nanuk_source=terrain.source, nanuk_crs_from=crs_from)
        if terrain.info.get("movers"):   # moving bodies (movers.py specs) travel with the terrain
            dst.update_tags(nanuk_movers=json.dumps(terrain.info["movers"]))
    return path


def read_terrain_tif(path: str | Path, thresholds: HazardThresholds | None = None,
                     margin_m: float = 5.0) -> Terrain:
    """Read a terrain GeoTIFF. Start/goal: the file's tags if it has them, else `margin_m` in from the
    west and east edges on the middle row (facing east)."""
    path = Path(path)
    if not path.is_file():
        raise TerrainFileError(f"terrain file {path} does not exist; give file:/absolute/path/to/terrain.tif")
    try:
        src = rasterio.open(path)
    except rasterio.errors.RasterioIOError as exc:
        raise TerrainFileError(f"{path} is not a raster GDAL can read ({exc}); expected a GeoTIFF") from None
    with src:
        t = src.transform
        if abs(t.b) > 1e-12 or abs(t.d) > 1e-12:
            raise TerrainFileError(f"{path} is rotated (transform {tuple(t)[:6]}); write it north-up")
        if not np.isclose(t.a, -t.e, rtol=1e-6) or t.a <= 0:
            raise TerrainFileError(f"{path} pixels must be square and north-up (pixel size {t.a} x {t.e})")
        height = src.read(1, masked=True).astype(np.float64)
        hazard_band = src.read(2) if src.count >= 2 else None
        tags = src.tags()
        crs = src.crs.to_wkt() if src.crs else None  # files written before the CRS was added have none
    if height.mask.all():
        raise TerrainFileError(f"{path} band 1 is entirely nodata")
    void = np.ma.getmaskarray(height) | ~np.isfinite(height.filled(np.nan))
    h = height.filled(np.nan)
    if void.any():
        LOG.warning("%s: %d nodata cells filled with the nearest valid height", path, int(void.sum()))
        from scipy import ndimage
        idx = ndimage.distance_transform_edt(void, return_distances=False, return_indices=True)
        h = h[tuple(idx)]
    res = float(t.a)
    if hazard_band is not None:
        hazard = np.asarray(hazard_band) != 0
    else:
        hazard = derive_hazards(h, res, thresholds or HazardThresholds())
    hazard |= void   # unknown ground is not safe ground
    rows, cols = h.shape
    xw, yn = float(t.c), float(t.f)
    ymid = yn - rows * res / 2
    start = (xw + margin_m, ymid, 0.0)
    goal = (xw + cols * res - margin_m, ymid)
    if "nanuk_start" in tags and "nanuk_goal" in tags:
        start = tuple(float(v) for v in json.loads(tags["nanuk_start"]))
        goal = tuple(float(v) for v in json.loads(tags["nanuk_goal"]))
    info = {"hazards_from": "band 2" if hazard_band is not None else "derived", "crs": crs}
    if "nanuk_movers" in tags:
        info["movers"] = json.loads(tags["nanuk_movers"])
    return Terrain(h.astype(np.float32), hazard, res, xw, yn, start=start, goal=goal,
                   source=f"file:{path}", info=info)
