"""Cost map of the paper (section III.A.2) on the local azimuthal-equidistant grid."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np
from affine import Affine
from rasterio.crs import CRS
from rasterio.warp import Resampling, reproject

from .dem_io import SourceDem
from .errors import DemError
from .region import Region

# Cubic convolution (GDAL "cubic", Keys a = -0.5) by default: the source DEM (30-90 m) is upsampled
# 30-90x, and the cost is built from the gradient. Bilinear gives a piecewise-planar surface whose
# slope is constant within each source cell and jumps at its edges, so A* would follow facet seams;
# cubic has a continuous first derivative (smooth slope field) at a small, bounded overshoot.
INTERPOLATIONS = {"cubic": Resampling.cubic, "bilinear": Resampling.bilinear}


@dataclass
class CostParams:
    """Parameters of the cost map; defaults are the paper's values where it gives them."""

    w_s: float = 1.0  # slope weight, dimensionless (paper eq. 2)
    w_z: float = 0.5  # elevation weight, dimensionless (paper eq. 2)
    penalty: float = 10.0  # P, dimensionless, added to C where z > z_high or z < z_low (paper: P = 10)
    # z_high, z_low: normalised elevation thresholds (z in [0,1]). The paper names z_H, z_L without
    # values; the top and bottom 5 % of the region's relief mark summits/ridge tops and the low-lying,
    # flood-prone ground the paper wants to bias against, while leaving 90 % of the relief unpenalised.
    z_high: float = 0.95
    z_low: float = 0.05
    max_slope_deg: Optional[float] = None  # vehicle limit, degrees; steeper cells not traversable; None = off
    interpolation: str = "cubic"  # resampling to the local grid: "cubic" or "bilinear" (see above)

    def validate(self) -> None:
        if self.interpolation not in INTERPOLATIONS:
            raise DemError(f"interpolation must be one of {sorted(INTERPOLATIONS)}, got {self.interpolation!r}")
        for name in ("w_s", "w_z", "penalty"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise DemError(f"{name} must be a finite number >= 0, got {value}")
        if not 0.0 <= self.z_low <= self.z_high <= 1.0:
            raise DemError(f"need 0 <= z_low <= z_high <= 1, got z_low={self.z_low}, z_high={self.z_high}")
        if self.max_slope_deg is not None and not 0.0 < self.max_slope_deg < 90.0:
            raise DemError(f"max slope must be in (0, 90) degrees, got {self.max_slope_deg}")

    def units(self) -> dict:
        """Every parameter with its value and unit, as written in the bundle's YAML."""
        unit = {"w_s": "dimensionless", "w_z": "dimensionless", "penalty": "dimensionless (cost units)",
                "z_high": "normalised elevation [0,1]", "z_low": "normalised elevation [0,1]",
                "max_slope_deg": "degrees (null = no limit)", "interpolation": "resampling method"}
        return {k: {"value": v, "unit": unit[k]} for k, v in asdict(self).items()}


DEFAULT_RESOLUTION_M = 1.0  # output cell size, metres: the paper's "finer resolution" (2000^2 cells for r = 1 km)


@dataclass
class Grid:
    """The local square grid: [-n*res, n*res]^2 in map metres, row 0 north."""

    half_cells: int
    resolution_m: float

    @classmethod
    def for_region(cls, radius_m: float, resolution_m: float) -> "Grid":
        if not (math.isfinite(resolution_m) and resolution_m > 0.0):
            raise DemError(f"resolution must be a positive number of metres, got {resolution_m}")
        n = math.ceil(radius_m / resolution_m - 1e-9)  # round the square [-r, r]^2 out to whole cells
        if 2 * n > 20000:
            raise DemError(f"grid of {2 * n}x{2 * n} cells is too large; use a coarser --resolution")
        return cls(n, resolution_m)

    @property
    def size(self) -> int:
        return 2 * self.half_cells

    @property
    def transform(self) -> Affine:
        edge = self.half_cells * self.resolution_m
        return Affine(self.resolution_m, 0.0, -edge, 0.0, -self.resolution_m, edge)

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x of each column and y of each row (map metres)."""
        c = (np.arange(self.size) + 0.5 - self.half_cells) * self.resolution_m
        return c, -c


@dataclass
class CostMap:
    """The three bands of the bundle plus what produced them."""

    elevation_m: np.ndarray  # float32, metres, finite
    slope_deg: np.ndarray  # float32, degrees, finite
    cost: np.ndarray  # float32, [0,1], NaN = not traversable
    grid: Grid
    region: Region
    params: CostParams
    elevation_range_m: tuple[float, float]
    filled: np.ndarray | None = None  # bool, True where the elevation rests on filled (void) DEM samples
    void_share: float = 0.0  # share of void DEM samples inside the region circle, [0, 1]
    fill_method: str = "none"

    def __post_init__(self) -> None:
        if self.filled is None:
            self.filled = np.zeros(self.cost.shape, dtype=bool)


def reproject_to_grid(src: SourceDem, region: Region, grid: Grid, interpolation: str) -> np.ndarray:
    """Warp the source elevation straight from memory into the local AEQD grid."""
    out = np.full((grid.size, grid.size), np.nan, dtype=np.float32)  # cells the warp does not reach stay NaN
    # The source is void-free, so no nodata is declared: GDAL then skips its masking (about 3x faster).
    reproject(src.elevation, out, src_transform=src.transform, src_crs=src.crs, init_dest_nodata=False,
              dst_transform=grid.transform, dst_crs=CRS.from_proj4(region.aeqd_proj4()),
              resampling=INTERPOLATIONS[interpolation], num_threads=2)
    if not np.isfinite(out).all():
        raise DemError(f"{int((~np.isfinite(out)).sum())} cells of the local grid got no elevation; "
                       "the DEM does not cover the whole square around the region")
    return out


def filled_cells(src: SourceDem, region: Region, grid: Grid) -> np.ndarray:
    """Cells whose elevation draws on a filled sample: the bilinear warp of the void mask is > 0.

    Bilinear reaches the 2x2 source samples around each cell centre, so a cell is marked when any of them
    was void (cubic draws on 4x4; the mark covers the samples that dominate it).
    """
    if src.void is None or not src.void.any():
        return np.zeros((grid.size, grid.size), dtype=bool)
    out = np.zeros((grid.size, grid.size), dtype=np.float32)
    reproject(src.void.astype(np.float32), out, src_transform=src.transform, src_crs=src.crs,
              init_dest_nodata=False, dst_transform=grid.transform, dst_crs=CRS.from_proj4(region.aeqd_proj4()),
              resampling=Resampling.bilinear, num_threads=2)
    return out > 1e-6


def inside_circle(grid: Grid, radius_m: float) -> np.ndarray:
    xs, ys = grid.cell_centres()
    return (xs[None, :] ** 2 + ys[:, None] ** 2) <= radius_m ** 2


def normalise_to_unit(values: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(values - min) / (max - min) with min, max over mask; all zeros when constant. float32."""
    v_min, v_max = float(values[mask].min()), float(values[mask].max())
    span = v_max - v_min
    out = (values - np.float32(v_min)) * np.float32(1.0 / span if span > 0.0 else 0.0)
    return out.astype(np.float32, copy=False), v_min, v_max


def paper_cost(z: np.ndarray, grad: np.ndarray, relief_m: float, radius_m: float, p: CostParams) -> np.ndarray:
    """C = w_s s + w_z z, plus P where z > z_H or z < z_L (eq. 1, 2), before normalisation.

    s = |grad z| with z in [0,1] and the horizontal coordinates normalised by the region's diameter 2r:
    dimensionless and of the same order as z (a plane rising by the whole relief across the region has
    s = 1), independent of the grid resolution. grad is |grad E| in metres per metre.
    """
    s = grad * np.float32(2.0 * radius_m / relief_m if relief_m > 0.0 else 0.0)  # eq. 1
    c = np.float32(p.w_s) * s + np.float32(p.w_z) * z  # eq. 2
    c[(z > p.z_high) | (z < p.z_low)] += np.float32(p.penalty)
    return c


def compute_costmap(src: SourceDem, region: Region, resolution_m: float, params: CostParams) -> CostMap:
    """Reproject, normalise, and build the paper's cost normalised to [0,1]; NaN = not traversable."""
    params.validate()
    grid = Grid.for_region(region.radius_m, resolution_m)
    elevation = reproject_to_grid(src, region, grid, params.interpolation)
    inside = inside_circle(grid, region.radius_m)
    z, e_min, e_max = normalise_to_unit(elevation, inside)  # z in [0,1] inside the circle
    gy, gx = np.gradient(elevation, resolution_m)  # metres per metre
    grad = np.hypot(gx, gy)
    slope_deg = np.degrees(np.arctan(grad)).astype(np.float32)
    traversable = inside
    if params.max_slope_deg is not None:
        traversable = inside & (slope_deg <= params.max_slope_deg)
    if not traversable.any():
        raise DemError(f"no cell of the region is traversable (every slope exceeds max slope "
                       f"{params.max_slope_deg} degrees)")
    c = paper_cost(z, grad, e_max - e_min, region.radius_m, params)
    cost, _, _ = normalise_to_unit(c, traversable)
    np.clip(cost, 0.0, 1.0, out=cost)
    cost[~traversable] = np.nan
    return CostMap(elevation, slope_deg, cost, grid, region, params, (e_min, e_max),
                   filled_cells(src, region, grid), src.void_share, src.fill_method)
