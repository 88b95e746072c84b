"""Terrain sources by name: flat|pits|slopes|rugged|mixed, file:PATH.tif, bundle:DIR (ROS-free).

bundle:DIR crops a DEM cost-map bundle (DIR/costmap.tif, bands elevation_m, slope_deg, cost, in the local
AEQD CRS whose coordinates are the map frame) along the global path, upsamples the elevation to the
simulator's resolution (cubic spline: smooth, no terraces from the coarse DEM) and adds what a 30 m DEM
cannot see: pits, bumps and mounds on and beside the path, plus fine roughness. The path is read from
(first found) the path_csv argument, DIR/path.csv, DIR/../path/path.csv (`make demo`'s layout); without
one, a straight line west to east through the bundle centre (map origin).
"""
from __future__ import annotations

import csv
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from nav_geometry.polyline import arc_lengths, drop_repeated_points
from scipy import ndimage

from . import procedural
from .geotiff import TerrainFileError, read_terrain_tif
from .procedural import CourseParams, _Grid
from .terrain import Terrain

LOG = logging.getLogger(__name__)


@dataclass
class BundleCropParams:
    """How a bundle is cropped along its path."""

    offset_m: float = 0.0          # the course starts this far (m) along the path from its first point
    path_csv: str = ""             # path CSV in map metres (columns x_m, y_m or x, y); empty = search DIR
    roughness_m: float = 0.02      # std (m) of the fine roughness added to the upsampled DEM
    dem_slope_hazard: bool = True  # also mark as hazard where the upsampled DEM is steeper than thresholds.slope_deg
    # The tiled world (tiles.py) for crops too big for one raster:
    tiled: str = "auto"            # auto: tiled above max_cells cells | on: always | off: never (too big = error)
    max_cells: float = 4e6         # largest single-raster crop (cells); above it, auto tiles
    tile_m: float = 25.6           # tile side (m)
    load_radius_m: float = 40.0    # tiles this close (m) to the vehicle are in the LiDAR's ray world
    physics_cells: int = 257       # side (cells, odd) of the physics heightfield window round the vehicle
    cache_tiles: int = 32          # computed tiles kept in memory (LRU)
    hazards_per_100m: float = 4.0  # tiled: sub-DEM hazards per 100 m of route
    on_route_share: float = 0.5    # tiled: share of them on the route (the rest beside it)
    families: str = "pit,bump,trench,side_slope"   # tiled: the hazard families drawn
    apart_m: float = 3.0           # tiled: least gap (m) between two hazards' reaches
    keep_clear: str = ""           # tiled: "x,y;x,y..." map points (m) kept clear of hazards as the start and
                                   # the goal are (clear_radius_m): a mission's waypoints


def make_terrain(source: str, seed: int, course: CourseParams | None = None,
                 crop: BundleCropParams | None = None) -> Terrain:
    """Build the terrain named by `source` (see module docstring)."""
    course = course or CourseParams()
    if source in procedural.KINDS:
        return procedural.generate(source, seed, course)
    if source.startswith("file:"):
        return read_terrain_tif(source[5:], course.thresholds)
    if source.startswith("bundle:"):
        return crop_bundle(source[7:], seed, course, crop or BundleCropParams())
    raise ValueError(f"unknown terrain source {source!r}: use one of {', '.join(procedural.KINDS)}, "
                     "file:/path/terrain.tif or bundle:/path/to/bundle_dir")


def read_path_csv(path: str | Path) -> np.ndarray:
    """[n, 2] map metres from a CSV with a header naming x_m/y_m (or x/y)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 3:
        raise TerrainFileError(f"{path}: a path needs a header and at least two points")
    head = [h.strip().lower() for h in rows[0]]
    for xn, yn in (("x_m", "y_m"), ("x", "y")):
        if xn in head and yn in head:
            ix, iy = head.index(xn), head.index(yn)
            break
    else:
        raise TerrainFileError(f"{path}: header {rows[0]} has no x_m,y_m (or x,y) columns (map metres)")
    xy = np.array([[float(r[ix]), float(r[iy])] for r in rows[1:] if r], dtype=np.float64)
    return drop_repeated_points(xy)


def _load_bundle(directory: Path):
    """elevation (rows, cols), x_west, y_north, resolution: dem_global_planner's loader when present."""
    try:
        from dem_global_planner.bundle import load_bundle
    except ImportError:
        load_bundle = None
    if load_bundle is not None:
        b = load_bundle(directory)
        return np.asarray(b.elevation_m, dtype=np.float64), b.transform.c, b.transform.f, float(b.transform.a)
    import rasterio
    tif = directory / "costmap.tif"
    if not tif.is_file():
        raise TerrainFileError(f"{directory} is not a cost-map bundle: costmap.tif is missing")
    with rasterio.open(tif) as ds:
        names = list(ds.descriptions)
        if "elevation_m" not in names:
            raise TerrainFileError(f"{tif} has bands {names}; expected elevation_m, slope_deg, cost")
        elev = ds.read(names.index("elevation_m") + 1).astype(np.float64)
        return elev, ds.transform.c, ds.transform.f, float(ds.transform.a)


def _find_path(directory: Path, crop: BundleCropParams) -> np.ndarray | None:
    for cand in ([Path(crop.path_csv)] if crop.path_csv else []) + [directory / "path.csv",
                                                                   directory.parent / "path" / "path.csv"]:
        if cand.is_file():
            LOG.info("bundle crop: path from %s", cand)
            return read_path_csv(cand)
    if crop.path_csv:
        raise TerrainFileError(f"path CSV {crop.path_csv} does not exist")
    return None


def _cut(line: np.ndarray, s0: float, s1: float) -> np.ndarray:
    """The piece of polyline `line` between arc lengths s0 and s1 (metres)."""
    along = arc_lengths(line)
    s1 = min(s1, along[-1])
    inner = line[(along > s0) & (along < s1)]
    ends = [np.array([np.interp(s, along, line[:, 0]), np.interp(s, along, line[:, 1])]) for s in (s0, s1)]
    return np.vstack([ends[0], inner, ends[1]])


TILED_MODES = ("auto", "on", "off")


def tile_settings(crop: BundleCropParams):
    """The tiles.TileSettings of a crop's parameters."""
    from .tiles import TileSettings
    return TileSettings(tile_m=crop.tile_m, load_radius_m=crop.load_radius_m, cache_tiles=int(crop.cache_tiles),
                        hazards_per_100m=crop.hazards_per_100m, on_route_share=crop.on_route_share,
                        families=crop.families, apart_m=crop.apart_m, physics_cells=int(crop.physics_cells),
                        keep_clear=crop.keep_clear)


def crop_bundle(directory: str, seed: int, course: CourseParams, crop: BundleCropParams):
    """Crop of the bundle along its path (course_length_m from offset_m), see the module docstring; a
    tiles.TiledTerrain when the crop has more than crop.max_cells cells (crop.tiled auto) or crop.tiled is on."""
    if crop.tiled not in TILED_MODES:
        raise ValueError(f"bundle tiled must be one of {', '.join(TILED_MODES)}, got {crop.tiled!r}")
    d = Path(directory)
    if not d.is_dir():
        raise TerrainFileError(f"bundle directory {d} does not exist (make one with preprocess_dem / make demo)")
    elev, bx0, by0, bres = _load_bundle(d)
    elev = np.where(np.isfinite(elev), elev, np.nanmedian(elev))
    path = _find_path(d, crop)
    if path is None:
        half = course.course_length_m / 2
        path = np.array([[-half, 0.0], [half, 0.0]])
        LOG.info("bundle crop: no path CSV, a straight line west-east through the bundle centre")
    piece = _cut(path, crop.offset_m, crop.offset_m + course.course_length_m)
    res = course.resolution_m
    pad = course.width_m / 2
    xw = np.floor((piece[:, 0].min() - pad) / res) * res
    yn = np.ceil((piece[:, 1].max() + pad) / res) * res
    cols = int(np.ceil((piece[:, 0].max() + pad - xw) / res))
    rows = int(np.ceil((yn - (piece[:, 1].min() - pad)) / res))
    if crop.tiled == "on" or (crop.tiled == "auto" and rows * cols > crop.max_cells):
        from .tiles import TiledTerrain
        return TiledTerrain(elev, bx0, by0, bres, piece, seed, course, crop.roughness_m, crop.dem_slope_hazard,
                            tile_settings(crop), source=f"bundle:{d} seed={seed} tiled",
                            info={"seed": int(seed), "bundle": str(d), "dem_resolution_m": bres}, whole_path=path)
    if rows * cols > crop.max_cells:
        raise TerrainFileError(f"bundle crop of {rows}x{cols} cells is too big; lower course_length_m, "
                               f"raise the resolution (now {res} m) or use the tiled world (tiled auto|on)")
    g = _Grid(xw, yn, rows, cols, res)
    gx, gy = np.meshgrid(g.x, g.y)
    fr = (by0 - gy) / bres - 0.5
    fc = (gx - bx0) / bres - 0.5
    base = ndimage.map_coordinates(elev, [fr, fc], order=3, mode="nearest")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 99]))
    if crop.roughness_m > 0:
        fine = ndimage.gaussian_filter(rng.standard_normal(g.shape), 0.3 / res, mode="wrap")
        base += fine * (crop.roughness_m / max(fine.std(), 1e-12))
    depth, bump = np.zeros(g.shape), np.zeros(g.shape)
    thresholds = course.thresholds
    base_for_slope = base if crop.dem_slope_hazard else np.zeros_like(base)
    specs = procedural.place_hazards(g, rng, course, base, depth, bump, course.on_line_hazards,
                                     procedural._any_hazard, piece)
    hazard = procedural.hazard_mask(base_for_slope, depth, bump, res, thresholds) if crop.dem_slope_hazard else \
        (depth >= thresholds.depth_m) | (bump >= thresholds.height_m)
    height = base - depth + bump
    heading = float(np.arctan2(piece[1, 1] - piece[0, 1], piece[1, 0] - piece[0, 0]))
    return Terrain(height.astype(np.float32), hazard, res, float(xw), float(yn),
                   start=(float(piece[0, 0]), float(piece[0, 1]), heading),
                   goal=(float(piece[-1, 0]), float(piece[-1, 1])), source=f"bundle:{d} seed={seed}",
                   info={"kind": "bundle", "seed": int(seed), "bundle": str(d), "path": piece.tolist(),
                         "dem_resolution_m": bres, "hazards": specs})
