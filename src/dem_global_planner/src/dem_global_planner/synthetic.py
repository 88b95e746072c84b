"""A realistic synthetic DEM tile: fractal (spectral synthesis) relief written as an SRTM-like tile."""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import rasterio
from affine import Affine

from .dem_io import SRTM_VOID

LOG = logging.getLogger(__name__)


def fractal_surface(rows: int, cols: int, seed: int, hurst: float = 0.75, smooth_px: float = 0.0) -> np.ndarray:
    """Fractional-Brownian surface by spectral synthesis, scaled to [0,1].

    Amplitude ~ k^-(H+1) (power spectrum k^-(2H+2)); H ~ 0.7-0.8 is typical of natural terrain.
    smooth_px > 0 tapers the amplitude by exp(-(k smooth_px)^2) (k in cycles/pixel), like the few-pixel
    effective resolution of SRTM, so the surface is not noisy at the pixel scale.
    """
    rng = np.random.default_rng(seed)
    spectrum = np.fft.rfft2(rng.standard_normal((rows, cols)))
    ky = np.fft.fftfreq(rows)[:, None]
    kx = np.fft.rfftfreq(cols)[None, :]
    k = np.hypot(kx, ky)
    taper = np.exp(-(k * smooth_px) ** 2)
    k[0, 0] = np.inf  # no mean component
    surface = np.fft.irfft2(spectrum * k ** -(hurst + 1.0) * taper, s=(rows, cols))
    surface -= surface.min()
    return surface / surface.max()


def srtm_tile_name(lat_sw: int, lon_sw: int) -> str:
    return f"{'N' if lat_sw >= 0 else 'S'}{abs(lat_sw):02d}{'E' if lon_sw >= 0 else 'W'}{abs(lon_sw):03d}"


def synthetic_tile(lat_sw: int = 47, lon_sw: int = -53, arcsec: int = 1, seed: int = 0,
                   relief_m: float = 900.0, hurst: float = 0.75, sea_level_fraction: float = 0.25,
                   center_lat: float = 47.4870, center_lon: float = -52.8629,
                   center_elevation_m: float = 140.0, smooth_px: float = 2.0) -> tuple[np.ndarray, Affine]:
    """int16 elevation of a 1x1 degree tile (SRTM sample layout, pixel centres on whole seconds).

    relief_m is the tile-wide relief before the sea cut; the lowest sea_level_fraction of it becomes
    sea (0 m, like SRTM over water); the surface is shifted so (center_lat, center_lon) lies at
    center_elevation_m, so the default region is land with St. John's-like hills (tens of metres of
    relief over 2 km, slopes of a few degrees).
    """
    n = 3600 // arcsec + 1
    step = arcsec / 3600.0
    elevation = fractal_surface(n, n, seed, hurst, smooth_px) * relief_m
    transform = Affine(step, 0.0, lon_sw - step / 2, 0.0, -step, lat_sw + 1 + step / 2)
    col, row = ~transform * (center_lon, center_lat)
    if 0 <= row < n and 0 <= col < n:
        elevation += center_elevation_m - elevation[int(row), int(col)]
    else:
        elevation -= sea_level_fraction * relief_m
    elevation = np.clip(elevation, 0.0, 32000.0)
    return np.round(elevation).astype(np.int16), transform


def punch_voids(elevation: np.ndarray, count: int, max_radius: int, seed: int) -> np.ndarray:
    """Set `count` round patches to the SRTM void value (for tests of void filling)."""
    rng = np.random.default_rng(seed)
    out = elevation.copy()
    rr, cc = np.ogrid[:out.shape[0], :out.shape[1]]
    for _ in range(count):
        r0, c0 = rng.integers(0, out.shape[0]), rng.integers(0, out.shape[1])
        radius = rng.integers(1, max_radius + 1)
        out[(rr - r0) ** 2 + (cc - c0) ** 2 <= radius ** 2] = SRTM_VOID
    return out


def write_geotiff_epsg4326(path: str | Path, elevation: np.ndarray, transform: Affine,
                           nodata: float | None = SRTM_VOID) -> Path:
    profile = {"driver": "GTiff", "width": elevation.shape[1], "height": elevation.shape[0], "count": 1,
               "dtype": elevation.dtype.name, "crs": "EPSG:4326", "transform": transform,
               "nodata": nodata, "compress": "deflate"}
    with rasterio.open(path, "w", **profile) as ds:
        ds.write(elevation, 1)
    return Path(path)


def write_hgt(path: str | Path, elevation: np.ndarray) -> Path:
    """Raw SRTM .hgt: big-endian int16, row 0 north; the file name must be the SW corner (N47W053.hgt)."""
    if elevation.shape not in ((1201, 1201), (3601, 3601)):
        raise ValueError(f".hgt tiles are 1201x1201 or 3601x3601, got {elevation.shape}")
    elevation.astype(">i2").tofile(path)
    return Path(path)


def write_synthetic_tile(out_dir: str | Path, fmt: str = "tif", **kwargs) -> Path:
    """Synthesise a tile and write it as <SRTM name>.tif (EPSG:4326) or .hgt into out_dir."""
    lat_sw, lon_sw = kwargs.get("lat_sw", 47), kwargs.get("lon_sw", -53)
    elevation, transform = synthetic_tile(**kwargs)
    out = Path(out_dir) / f"{srtm_tile_name(lat_sw, lon_sw)}.{fmt}"
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "hgt":
        write_hgt(out, elevation)
    else:
        write_geotiff_epsg4326(out, elevation, transform)
    LOG.info("wrote synthetic tile %s (%dx%d, %d..%d m)", out, *elevation.shape, elevation.min(), elevation.max())
    return out
