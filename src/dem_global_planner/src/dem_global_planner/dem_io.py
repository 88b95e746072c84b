"""Reading DEM tiles (SRTM .hgt, GeoTIFF in any CRS), mosaicking, cropping to the ROI, filling voids."""
from __future__ import annotations

import logging
import math
import warnings
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import rasterio
from affine import Affine
from rasterio.crs import CRS
from rasterio.errors import NotGeoreferencedWarning, RasterioIOError
from rasterio.fill import fillnodata
from rasterio.merge import merge
from rasterio.vrt import WarpedVRT
from rasterio.warp import Resampling, transform_bounds

from .errors import DemError
from .region import Region, RegionLimits

LOG = logging.getLogger(__name__)

# SRTM void value; also treated as void in int16 GeoTIFFs that declare no nodata (SRTM convention).
SRTM_VOID = -32768
WGS84 = CRS.from_epsg(4326)


@dataclass
class Coverage:
    """Geographic extent of one DEM file in degrees (WGS84)."""

    path: str
    west: float
    south: float
    east: float
    north: float

    def contains(self, lon: float, lat: float, tol: float = 1e-9) -> bool:
        return (self.west - tol <= lon <= self.east + tol) and (self.south - tol <= lat <= self.north + tol)

    def describe(self) -> str:
        return (f"{self.path} covers lat [{self.south:.5f}, {self.north:.5f}], "
                f"lon [{self.west:.5f}, {self.east:.5f}]")


@dataclass
class SourceDem:
    """The cropped, void-filled source elevation in its native CRS."""

    elevation: np.ndarray  # float32 [rows, cols], metres, finite everywhere
    transform: Affine
    crs: CRS
    coverages: list[Coverage]
    void_cells_filled: int


def open_dem(path: str | Path) -> rasterio.io.DatasetReader:
    """Open one DEM file and check that it is a georeferenced single-band elevation raster."""
    p = Path(path)
    if not p.is_file():
        raise DemError(f"DEM file {p} does not exist (give an SRTM .hgt or a GeoTIFF DEM)")
    try:
        with warnings.catch_warnings():  # a missing georeference is reported below as a DemError
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            ds = rasterio.open(p)
    except RasterioIOError as exc:
        hint = ""
        if p.suffix.lower() == ".hgt":
            hint = (" (an SRTM .hgt must keep its tile name, e.g. N47W053.hgt, and hold 1201x1201 (3\") "
                    "or 3601x3601 (1\") big-endian int16 samples)")
        raise DemError(f"cannot read {p} as a raster DEM: {exc}{hint}") from None
    problem = _dem_problem(ds)
    if problem:
        ds.close()
        raise DemError(f"{p} is not a usable DEM: {problem}")
    return ds


def _dem_problem(ds: rasterio.io.DatasetReader) -> str:
    if ds.crs is None:
        return "it has no coordinate reference system (not georeferenced)"
    if ds.transform.is_identity:
        return "it has no geotransform (not georeferenced)"
    if not ds.transform.is_rectilinear:
        return "its geotransform is rotated; warp it north-up first (gdalwarp)"
    dtype = np.dtype(ds.dtypes[0])
    if dtype.kind not in "iuf":
        return f"band 1 has data type {dtype}, not a numeric elevation"
    if ds.count >= 3 and dtype == np.uint8:
        return f"it has {ds.count} bands of uint8, which is an image, not an elevation model"
    return ""


def coverage_of(ds: rasterio.io.DatasetReader) -> Coverage:
    west, south, east, north = transform_bounds(ds.crs, WGS84, *ds.bounds, densify_pts=21)
    return Coverage(str(ds.name), west, south, east, north)


def check_coverage(limits: RegionLimits, coverages: Sequence[Coverage], samples: int = 11) -> None:
    """Every sample point of the ROI box must lie in some file's coverage; else a DemError naming both."""
    lats = np.linspace(limits.lat_min, limits.lat_max, samples)
    lons = np.linspace(limits.lon_min, limits.lon_max, samples)
    uncovered = [(lat, lon) for lat in lats for lon in lons
                 if not any(c.contains(lon, lat) for c in coverages)]
    if uncovered:
        raise DemError(
            f"region lat [{limits.lat_min:.5f}, {limits.lat_max:.5f}], lon [{limits.lon_min:.5f}, "
            f"{limits.lon_max:.5f}] is not inside the DEM coverage ({len(uncovered)} of {samples**2} "
            f"sample points uncovered, e.g. lat {uncovered[0][0]:.5f}, lon {uncovered[0][1]:.5f}); "
            "coverage: " + "; ".join(c.describe() for c in coverages)
            + ". Give the tile(s) that cover the region or move --center.")


def _aligned_bounds(ref: rasterio.io.DatasetReader, bounds: tuple[float, float, float, float],
                    margin_px: int) -> tuple[float, float, float, float]:
    """Grow bounds by margin_px source pixels and snap them to ref's pixel grid (merge then copies exactly)."""
    t = ref.transform
    res_x, res_y = t.a, -t.e
    west, south, east, north = bounds
    c0 = math.floor((west - t.c) / res_x) - margin_px
    c1 = math.ceil((east - t.c) / res_x) + margin_px
    r0 = math.floor((t.f - north) / res_y) - margin_px
    r1 = math.ceil((t.f - south) / res_y) + margin_px
    return (t.c + c0 * res_x, t.f - r1 * res_y, t.c + c1 * res_x, t.f - r0 * res_y)


def _void_mask(arr: np.ndarray, source_dtype: np.dtype, declared_nodata: bool) -> np.ndarray:
    void = ~np.isfinite(arr)
    if source_dtype == np.int16 and not declared_nodata:
        void |= arr == SRTM_VOID
    return void


def fill_voids(elevation: np.ndarray, void: np.ndarray) -> np.ndarray:
    """Fill void cells by inverse-distance interpolation from the valid ones (rasterio.fill.fillnodata)."""
    if not void.any():
        return elevation
    image = np.where(void, 0.0, elevation).astype(np.float32)
    search = float(2 * max(elevation.shape))  # reach every void, however large
    filled = fillnodata(image, mask=(~void).astype(np.uint8), max_search_distance=search,
                        smoothing_iterations=0)
    return filled.astype(np.float32)


def load_region(paths: Sequence[str | Path], region: Region, margin_px: int = 3) -> SourceDem:
    """Open, mosaic and crop the DEM files to the ROI limits (plus a margin), and fill voids."""
    if not paths:
        raise DemError("no DEM file given (--dem FILE [FILE...])")
    with ExitStack() as stack:
        datasets = [stack.enter_context(open_dem(p)) for p in paths]
        coverages = [coverage_of(ds) for ds in datasets]
        limits = region.limits()
        check_coverage(limits, coverages)
        ref = datasets[0]
        sources = [ds if ds.crs == ref.crs else stack.enter_context(
            WarpedVRT(ds, crs=ref.crs, resampling=Resampling.bilinear)) for ds in datasets]
        roi = transform_bounds(WGS84, ref.crs, limits.lon_min, limits.lat_min, limits.lon_max,
                               limits.lat_max, densify_pts=21)
        bounds = _aligned_bounds(ref, roi, margin_px)
        declared = all(ds.nodata is not None for ds in datasets)
        mosaic, transform = merge(sources, bounds=bounds, res=(ref.transform.a, -ref.transform.e),
                                  nodata=np.nan, dtype="float32", indexes=[1])
        arr = mosaic[0]
        void = _void_mask(arr, np.dtype(ref.dtypes[0]), declared)
        if void.all():
            raise DemError(
                f"region lat [{limits.lat_min:.5f}, {limits.lat_max:.5f}], lon [{limits.lon_min:.5f}, "
                f"{limits.lon_max:.5f}] is entirely void (no valid elevation) in "
                + ", ".join(str(p) for p in paths) + "; use another tile or region")
        n_void = int(void.sum())
        if n_void:
            LOG.info("filling %d void cells of %d in the cropped DEM", n_void, void.size)
        elevation = fill_voids(arr, void)
        return SourceDem(elevation, transform, ref.crs, coverages, n_void)
