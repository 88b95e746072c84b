"""A world at DEM scale: the terrain of a bundle route in square tiles, computed on demand (ROS-free).

One raster of a route's bounding box at 0.1 m does not fit in memory beyond about 200 m (a 2 km diagonal
is 14 000 x 14 000 cells). TiledTerrain is the same terrain as sources.crop_bundle makes, as a pure function
of the global cell index, cut into tiles of `tile_m` along the route's corridor: heights (the DEM's cubic
spline + fine roughness + the sub-DEM hazards), the hazard mask and the hazard labels of a tile are computed
when first asked for and kept in a small LRU cache. TileStreamer (world.py) loads the tiles near the vehicle
into the physics world (one heightfield body per tile) and the LiDAR's ray world (one mesh of the loaded
tiles), and drops them behind it: memory is bounded by the load radius, not by the route's length.

Seams: a tile of N cells holds the heights of N + 1 cell centres per side (its first row and column of its
east and south neighbours), so adjacent heightfields and ray meshes share their edge samples exactly and
the surface is continuous; the triangulation is the single raster's (Terrain.mesh), so a ray cast across a
seam hits what it would hit on one big raster. Every layer needing neighbours (the roughness filter, the
slope smoothing of the mask) is computed on the tile plus a halo, so the mask has no seam either.

Hazards (HAZARD_FAMILIES) are drawn per 100 m of route: segment k's from SeedSequence([seed, 2020, k]),
`hazards_per_100m` of them, so a segment's hazards do not depend on the course length or on other segments.
Their labels are global: 1 + the spec's index in the route list (the same on every tile it overlaps);
hazard cells of the DEM's own slopes (dem_slope_hazard) get DEM_LABEL_BASE + tile index (row-major) * 10^5 + their
8-connected component in that tile (a slope crossing a seam counts once per tile).
"""
from __future__ import annotations

import logging
import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from nav_geometry.polyline import arc_lengths
from scipy import ndimage

from . import procedural
from .procedural import CourseParams, _Grid

LOG = logging.getLogger(__name__)

HAZARD_FAMILIES = ("pit", "bump", "trench", "side_slope")
DEM_LABEL_BASE = 10 ** 9            # labels of DEM-slope hazard cells start here (stamped hazards are below)
_NOISE_KEY, _HAZARD_KEY = 99, 2020  # SeedSequence keys of the roughness and of the hazards
_TILE_KEY_OFFSET = 1 << 20          # tile indices are offset by this in seeds (they may be negative in halos)
SEGMENT_M = 100.0                   # hazards are drawn per this much route (m)


@dataclass
class TileSettings:
    """How the tiled world is cut, streamed and populated (sources.BundleCropParams carries these)."""

    tile_m: float = 25.6            # tile side (m); rounded to whole cells
    load_radius_m: float = 40.0     # tiles whose square comes this close (m) to the vehicle are loaded
    cache_tiles: int = 32           # computed tiles kept in memory (LRU), loaded ones included
    hazards_per_100m: float = 4.0   # sub-DEM hazards drawn per 100 m of route
    on_route_share: float = 0.5     # share of them centred on the route (within +-0.3 m), the rest beside it
    families: str = ",".join(HAZARD_FAMILIES)   # comma-separated subset of HAZARD_FAMILIES
    apart_m: float = 3.0            # a hazard's reach keeps this far (m) from an earlier one's: a way between
    physics_cells: int = 257        # side of the physics heightfield window (cells, odd; 25.6 m at 0.1 m)
    keep_clear: str = ""            # "x,y;x,y..." map points (m) hazards keep clear of, as of the start and goal


@dataclass
class Tile:
    """One tile: the heights of its (N+1) x (N+1) cell centres, the hazard mask and labels of its N x N cells."""

    ti: int
    tj: int
    r0: int                # global row of its first cell
    c0: int                # global column of its first cell
    height: np.ndarray     # float32 [N+1, N+1], row 0 north (the last row / column are its neighbours' first)
    hazard: np.ndarray     # bool [N, N]
    labels: np.ndarray     # int64 [N, N], 0 = none


def keep_clear_points(text: str) -> list[tuple[float, float]]:
    """TileSettings.keep_clear "x,y;x,y..." (map m) as points; ValueError naming a malformed one."""
    points = []
    for part in filter(None, (p.strip() for p in text.split(";"))):
        try:
            x, y = (float(v) for v in part.split(","))
        except ValueError:
            raise ValueError(f"keep_clear point {part!r} is not X,Y in metres") from None
        points.append((x, y))
    return points


class TiledTerrain:
    """A bundle route's terrain as tiles on a global lattice (row 0 north, the Terrain conventions)."""

    tiled = True

    def __init__(self, elev: np.ndarray, dem_x_west: float, dem_y_north: float, dem_res: float,
                 route: np.ndarray, seed: int, course: CourseParams, roughness_m: float, dem_slope_hazard: bool,
                 settings: TileSettings, source: str, info: dict, whole_path: np.ndarray | None = None) -> None:
        res = course.resolution_m
        if not settings.tile_m >= 10 * res:
            raise ValueError(f"tile_m {settings.tile_m} m must be at least 10 cells of {res} m")
        if not settings.load_radius_m > 0:
            raise ValueError(f"load_radius_m must be > 0 m, got {settings.load_radius_m}")
        self.resolution, self.seed, self.course, self.settings = res, int(seed), course, settings
        self.roughness_m, self.dem_slope_hazard = float(roughness_m), bool(dem_slope_hazard)
        self.route = np.asarray(route, np.float64)
        pad = course.width_m / 2
        self.x_west = float(np.floor((self.route[:, 0].min() - pad) / res) * res)
        self.y_north = float(np.ceil((self.route[:, 1].max() + pad) / res) * res)
        self.cols = int(np.ceil((self.route[:, 0].max() + pad - self.x_west) / res))
        self.rows = int(np.ceil((self.y_north - (self.route[:, 1].min() - pad)) / res))
        self.n = int(round(settings.tile_m / res))
        self.tile_rows, self.tile_cols = -(-self.rows // self.n), -(-self.cols // self.n)
        self._dem(elev, dem_x_west, dem_y_north, dem_res)
        heading = float(np.arctan2(self.route[1, 1] - self.route[0, 1], self.route[1, 0] - self.route[0, 0]))
        self.start = (float(self.route[0, 0]), float(self.route[0, 1]), heading)
        self.goal = (float(self.route[-1, 0]), float(self.route[-1, 1]))
        self.source = source
        self.corridor = self.tiles_near(self.route, pad)
        # drawn along the bundle's whole path, kept where the course's corridor is (clear of its ends): the
        # hazards of a place do not depend on the course's offset or length
        whole = self.route if whole_path is None else np.asarray(whole_path, np.float64)
        self._clear_of = (self.start[:2], self.goal, *keep_clear_points(settings.keep_clear))
        self.specs = [h for h in route_hazards(whole, self.seed, course, settings) if self._keep(h)]
        self._spec_reach = np.array([spec_reach(s) for s in self.specs]).reshape(-1)
        self._spec_xy = np.array([[s["x"], s["y"]] for s in self.specs], np.float64).reshape(-1, 2)
        self.info = {**info, "kind": "bundle", "tiled": True, "tile_m": self.n * res, "hazards": self.specs,
                     "hazards_per_100m_placed": len(self.specs) / max(float(arc_lengths(self.route)[-1]) / SEGMENT_M, 1e-9),
                     "path": self.route.tolist()}
        self._cache: OrderedDict[tuple[int, int], Tile] = OrderedDict()
        sigma = 0.3 / res
        self._noise_sigma = sigma
        k = ndimage.gaussian_filter1d(np.eye(1, 2 * int(4 * sigma + 0.5) + 1, int(4 * sigma + 0.5)).ravel(), sigma,
                                      mode="constant")
        self._noise_std = float((k ** 2).sum())   # std of the 2-D filtered unit white noise (separable kernel)
        LOG.info("tiled terrain: %d x %d cells (%d x %d tiles of %d cells), %d corridor tiles, %d hazards",
                 self.rows, self.cols, self.tile_rows, self.tile_cols, self.n, len(self.corridor), len(self.specs))

    def _keep(self, spec: dict) -> bool:
        reach = spec_reach(spec)
        if min(math.hypot(spec["x"] - e[0], spec["y"] - e[1]) for e in self._clear_of) < self.course.clear_radius_m + reach:
            return False
        r, c, inside = self.to_cell(spec["x"], spec["y"])
        return bool(inside) and (int(r) // self.n, int(c) // self.n) in self.corridor

    # ---- lattice ----------------------------------------------------------------------------------
    @property
    def x_east(self) -> float:
        return self.x_west + self.cols * self.resolution

    @property
    def y_south(self) -> float:
        return self.y_north - self.rows * self.resolution

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        xs = self.x_west + (np.arange(self.cols) + 0.5) * self.resolution
        ys = self.y_north - (np.arange(self.rows) + 0.5) * self.resolution
        return xs, ys

    def to_cell(self, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = np.floor((np.asarray(x) - self.x_west) / self.resolution).astype(np.int64)
        r = np.floor((self.y_north - np.asarray(y)) / self.resolution).astype(np.int64)
        inside = (r >= 0) & (r < self.rows) & (c >= 0) & (c < self.cols)
        return np.clip(r, 0, self.rows - 1), np.clip(c, 0, self.cols - 1), inside

    def tile_box(self, ti: int, tj: int) -> tuple[float, float, float, float]:
        """x_west, y_south, x_east, y_north (m) of the tile's cells."""
        s = self.n * self.resolution
        return (self.x_west + tj * s, self.y_north - (ti + 1) * s, self.x_west + (tj + 1) * s, self.y_north - ti * s)

    def tiles_near(self, line: np.ndarray, dist_m: float) -> set[tuple[int, int]]:
        """Tiles of the lattice whose square comes within dist_m of the polyline `line` [n, 2] (m)."""
        line = np.asarray(line, np.float64).reshape(-1, 2)
        s = self.n * self.resolution
        step = min(s, dist_m if dist_m > 0 else s) / 4
        along = arc_lengths(line) if len(line) > 1 else np.zeros(1)
        u = np.linspace(0.0, along[-1], max(2, int(np.ceil(along[-1] / step)) + 1))
        pts = np.stack([np.interp(u, along, line[:, 0]), np.interp(u, along, line[:, 1])], axis=1)
        out: set[tuple[int, int]] = set()
        reach = dist_m + step   # a point between two samples is within step/2 of one
        for x, y in pts:
            out |= self._tiles_within(x, y, reach)
        return {k for k in out if 0 <= k[0] < self.tile_rows and 0 <= k[1] < self.tile_cols}

    def _tiles_within(self, x: float, y: float, radius: float) -> set[tuple[int, int]]:
        s = self.n * self.resolution
        j0, j1 = int(np.floor((x - radius - self.x_west) / s)), int(np.floor((x + radius - self.x_west) / s))
        i0, i1 = int(np.floor((self.y_north - y - radius) / s)), int(np.floor((self.y_north - y + radius) / s))
        out = set()
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                xw, ys, xe, yn = self.tile_box(i, j)
                if math.hypot(max(xw - x, 0.0, x - xe), max(ys - y, 0.0, y - yn)) <= radius:
                    out.add((i, j))
        return out

    def tiles_around(self, x: float, y: float, radius: float) -> set[tuple[int, int]]:
        """Corridor tiles whose square comes within radius (m) of (x, y)."""
        return self._tiles_within(x, y, radius) & self.corridor

    def in_world(self, x: float, y: float) -> bool:
        r, c, inside = self.to_cell(x, y)
        return bool(inside) and (int(r) // self.n, int(c) // self.n) in self.corridor

    # ---- the layers as functions of the global cell index ----------------------------------------------
    def _dem(self, elev: np.ndarray, x_west: float, y_north: float, res: float) -> None:
        """The DEM's cubic spline coefficients, over the route's box plus 40 DEM cells (the prefilter's reach
        beyond that is < 1e-20 of a sample: the same values as a prefilter of the whole DEM)."""
        m = 40
        r0 = max(0, int(np.floor((y_north - self.y_north) / res)) - m)
        c0 = max(0, int(np.floor((self.x_west - x_west) / res)) - m)
        r1 = min(elev.shape[0], int(np.ceil((y_north - self.y_south) / res)) + m)
        c1 = min(elev.shape[1], int(np.ceil((self.x_east - x_west) / res)) + m)
        if r1 <= r0 or c1 <= c0:
            raise ValueError("the route lies outside the bundle's DEM")
        crop = np.asarray(elev[r0:r1, c0:c1], np.float64)
        self._dem_min, self._dem_max = float(crop.min()), float(crop.max())
        self._coef = ndimage.spline_filter(crop, order=3, mode="nearest")
        self._dem_r0, self._dem_c0 = r0, c0
        self._dem_x_west, self._dem_y_north, self._dem_res = x_west, y_north, res

    def _base(self, r: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Upsampled DEM at global cells (r [nr], c [nc]) as an [nr, nc] grid (metres)."""
        res = self.resolution
        x = self.x_west + (c + 0.5) * res
        y = self.y_north - (r + 0.5) * res
        fr = (self._dem_y_north - y) / self._dem_res - 0.5 - self._dem_r0
        fc = (x - self._dem_x_west) / self._dem_res - 0.5 - self._dem_c0
        gr, gc = np.meshgrid(fr, fc, indexing="ij")
        return ndimage.map_coordinates(self._coef, [gr, gc], order=3, mode="nearest", prefilter=False)

    def _white(self, ti: int, tj: int) -> np.ndarray:
        ss = np.random.SeedSequence([self.seed, _NOISE_KEY, ti + _TILE_KEY_OFFSET, tj + _TILE_KEY_OFFSET])
        return np.random.default_rng(ss).standard_normal((self.n, self.n))

    def _roughness(self, r0: int, c0: int, nr: int, nc: int) -> np.ndarray:
        """Fine roughness (std roughness_m) of the global window: per-tile white noise, Gaussian-filtered
        over the window plus the filter's reach (so the same value whichever window a cell is computed in)."""
        halo = int(4 * self._noise_sigma + 0.5) + 1
        R0, C0, R1, C1 = r0 - halo, c0 - halo, r0 + nr + halo, c0 + nc + halo
        n = self.n
        white = np.empty((R1 - R0, C1 - C0))
        for ti in range(R0 // n, (R1 - 1) // n + 1):
            for tj in range(C0 // n, (C1 - 1) // n + 1):
                a, b = max(R0, ti * n), min(R1, (ti + 1) * n)
                e, f = max(C0, tj * n), min(C1, (tj + 1) * n)
                white[a - R0:b - R0, e - C0:f - C0] = self._white(ti, tj)[a - ti * n:b - ti * n, e - tj * n:f - tj * n]
        fine = ndimage.gaussian_filter(white, self._noise_sigma, mode="nearest")
        return fine[halo:halo + nr, halo:halo + nc] * (self.roughness_m / self._noise_std)

    def _grid(self, r0: int, c0: int, nr: int, nc: int) -> _Grid:
        res = self.resolution
        g = _Grid(self.x_west + c0 * res, self.y_north - r0 * res, nr, nc, res)
        g.x = self.x_west + (c0 + np.arange(nc) + 0.5) * res    # exactly the global cell centres
        g.y = self.y_north - (r0 + np.arange(nr) + 0.5) * res
        return g

    def _specs_near(self, g: _Grid) -> list[int]:
        if not len(self.specs):
            return []
        x0, x1 = g.x[0], g.x[-1]
        y1, y0 = g.y[0], g.y[-1]
        sx, sy = self._spec_xy[:, 0], self._spec_xy[:, 1]
        near = ((sx + self._spec_reach >= x0) & (sx - self._spec_reach <= x1)
                & (sy + self._spec_reach >= y0) & (sy - self._spec_reach <= y1))
        return np.nonzero(near)[0].tolist()

    def block(self, r0: int, c0: int, nr: int, nc: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Heights (float64), hazard mask and stamped-hazard labels (-1 = a DEM-slope hazard cell) of the global
        cell window [r0, r0+nr) x [c0, c0+nc): the same values for a cell whatever window it is computed in."""
        th = self.course.thresholds
        halo = int(4 * th.slope_smooth_m / self.resolution + 0.5) + 3
        R0, C0, NR, NC = r0 - halo, c0 - halo, nr + 2 * halo, nc + 2 * halo
        g = self._grid(R0, C0, NR, NC)
        base = self._base(np.arange(R0, R0 + NR), np.arange(C0, C0 + NC))
        if self.roughness_m > 0:
            base += self._roughness(R0, C0, NR, NC)
        depth, bump = np.zeros(g.shape), np.zeros(g.shape)
        near = self._specs_near(g)
        for i in near:
            _stamp(g, self.specs[i], base, depth, bump)
        if self.dem_slope_hazard:
            hazard = procedural.hazard_mask(base, depth, bump, self.resolution, th)
        else:
            hazard = (depth >= th.depth_m) | (bump >= th.height_m) | (
                procedural.hazard_mask(base - self._dem_free_base(R0, C0, NR, NC), depth, bump, self.resolution, th)
                if near else False)
        labels = np.where(hazard, -1, 0).astype(np.int64)
        for i in near:   # each spec's own cells (what it alone changes by >= 5 mm), in route order
            alone = [np.zeros(g.shape) for _ in range(3)]
            _stamp(g, self.specs[i], *alone)
            own = hazard & (labels == -1) & ((alone[0] + alone[1] + alone[2]) >= 0.005)
            labels[own] = i + 1
        crop = (slice(halo, halo + nr), slice(halo, halo + nc))
        return (base - depth + bump)[crop], hazard[crop], labels[crop]

    def _dem_free_base(self, r0: int, c0: int, nr: int, nc: int) -> np.ndarray:
        """The base without stamped features (DEM + roughness): without dem_slope_hazard only the features'
        own slopes (mounds, banks) count, as crop_bundle's mask of depth and bump alone does not see them."""
        base = self._base(np.arange(r0, r0 + nr), np.arange(c0, c0 + nc))
        if self.roughness_m > 0:
            base += self._roughness(r0, c0, nr, nc)
        return base

    # ---- tiles ----------------------------------------------------------------------------------------
    def tile(self, ti: int, tj: int) -> Tile:
        """Tile (ti, tj), from the cache or computed now."""
        key = (int(ti), int(tj))
        t = self._cache.get(key)
        if t is not None:
            self._cache.move_to_end(key)
            return t
        n = self.n
        h, hz, lab = self.block(key[0] * n, key[1] * n, n + 1, n + 1)
        hz, lab = hz[:n, :n].copy(), lab[:n, :n].copy()
        dem = lab == -1
        if dem.any():
            comp, _ = ndimage.label(dem, structure=np.ones((3, 3), bool))
            index = key[0] * (self.tile_cols + 1) + key[1]
            lab[dem] = DEM_LABEL_BASE + index * 10 ** 5 + comp[dem]
        t = Tile(key[0], key[1], key[0] * n, key[1] * n, h.astype(np.float32), hz, lab)
        self._cache[key] = t
        while len(self._cache) > max(1, self.settings.cache_tiles):
            self._cache.popitem(last=False)
        return t

    def cached_tiles(self) -> int:
        return len(self._cache)

    def _gather(self, r: np.ndarray, c: np.ndarray, what: str) -> np.ndarray:
        """Values of layer `what` (height | hazard | labels) at global cells (r, c), any shape."""
        r, c = np.asarray(r, np.int64), np.asarray(c, np.int64)
        shape = np.broadcast(r, c).shape
        r, c = np.broadcast_to(r, shape).ravel(), np.broadcast_to(c, shape).ravel()
        n = self.n
        dtype = {"height": np.float64, "hazard": bool, "labels": np.int64}[what]
        out = np.zeros(len(r), dtype)
        if not len(r):
            return out.reshape(shape)
        key = (r // n) * (self.tile_cols + 2) + (c // n)   # one integer per tile (grouped by a sort, not a mask per tile)
        order = np.argsort(key, kind="stable")
        bounds = np.flatnonzero(np.diff(key[order])) + 1
        for sel in np.split(order, bounds):
            i, j = int(r[sel[0]] // n), int(c[sel[0]] // n)
            t = self.tile(i, j)
            out[sel] = getattr(t, what)[r[sel] - t.r0, c[sel] - t.c0]
        return out.reshape(shape)

    def height_at(self, x, y) -> np.ndarray:
        """Bilinear height between cell centres (m), clamped at the lattice's border (Terrain.height_at)."""
        fc = np.atleast_1d((np.asarray(x, np.float64) - self.x_west) / self.resolution - 0.5)
        fr = np.atleast_1d((self.y_north - np.asarray(y, np.float64)) / self.resolution - 0.5)
        fc, fr = np.clip(fc, 0, self.cols - 1), np.clip(fr, 0, self.rows - 1)
        r0, c0 = np.floor(fr).astype(np.int64), np.floor(fc).astype(np.int64)
        r1, c1 = np.minimum(r0 + 1, self.rows - 1), np.minimum(c0 + 1, self.cols - 1)
        wr, wc = fr - r0, fc - c0
        h = self._gather(np.stack([r0, r0, r1, r1]), np.stack([c0, c1, c0, c1]), "height")
        return ((1 - wr) * ((1 - wc) * h[0] + wc * h[1]) + wr * ((1 - wc) * h[2] + wc * h[3]))

    def heights_window(self, r0: int, c0: int, nr: int, nc: int) -> np.ndarray:
        """Heights (float32 [nr, nc]) of the global cells [r0, r0+nr) x [c0, c0+nc), from the tiles."""
        n = self.n
        out = np.empty((nr, nc), np.float32)
        for ti in range(r0 // n, (r0 + nr - 1) // n + 1):
            for tj in range(c0 // n, (c0 + nc - 1) // n + 1):
                a, b = max(r0, ti * n), min(r0 + nr, (ti + 1) * n)
                e, f = max(c0, tj * n), min(c0 + nc, (tj + 1) * n)
                t = self.tile(ti, tj)
                out[a - r0:b - r0, e - c0:f - c0] = t.height[a - t.r0:b - t.r0, e - t.c0:f - t.c0]
        return out

    def height_bounds(self, margin_m: float = 1.0) -> tuple[float, float]:
        """Heights (m) no cell of the world goes below / above: the DEM's range over the route's box, less the
        deepest stamped feature, plus the tallest, roughness (8 std) and the spline's overshoot, with margin_m."""
        low, high = float(self._dem_min), float(self._dem_max)
        down = max([s.get("depth", 0.0) for s in _leaves(self.specs)] + [0.0])
        up = max([s.get("height", 0.0) for s in _leaves(self.specs)] + [0.0])
        span = high - low
        extra = 8 * self.roughness_m + 0.25 * span + margin_m
        return low - down - extra, high + up + extra

    def hazard_at(self, x, y) -> np.ndarray:
        r, c, inside = self.to_cell(x, y)
        return self._gather(r, c, "hazard") & inside

    def hazard_labels(self) -> tuple["LabelView", int]:
        """A label lookup (labels[r, c] with global row/column arrays) and the number of stamped hazards."""
        return LabelView(self), len(self.specs)

    def hazard_cells_near(self, tiles: set[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
        """Global rows, columns of the hazard cells of the given tiles."""
        rs, cs = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        for i, j in sorted(tiles):
            t = self.tile(i, j)
            r, c = np.nonzero(t.hazard)
            rs.append(r + t.r0)
            cs.append(c + t.c0)
        return np.concatenate(rs), np.concatenate(cs)

    def tile_mesh(self, t: Tile) -> tuple[np.ndarray, np.ndarray]:
        """Vertices [(N+1)^2, 3] at the tile's cell centres (map frame) and triangles (Terrain.mesh's)."""
        res, m = self.resolution, self.n + 1
        xs = self.x_west + (t.c0 + np.arange(m) + 0.5) * res
        ys = self.y_north - (t.r0 + np.arange(m) + 0.5) * res
        gx, gy = np.meshgrid(xs, ys)
        verts = np.stack([gx.ravel(), gy.ravel(), t.height.astype(np.float64).ravel()], axis=1)
        idx = np.arange(m * m).reshape(m, m)
        a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
        return verts, np.concatenate([np.stack([a, c, b], axis=1), np.stack([a, d, c], axis=1)])

    def tile_heightfield(self, t: Tile) -> tuple[np.ndarray, int, int, tuple[float, float, float]]:
        """p.GEOM_HEIGHTFIELD data of the tile (Terrain.bullet_heightfield's convention)."""
        res, m = self.resolution, self.n + 1
        data = np.ascontiguousarray(np.flipud(t.height)).ravel()
        x0 = self.x_west + (t.c0 + 0.5) * res
        y0 = self.y_north - (t.r0 + 0.5) * res
        centre = (float(x0 + (m - 1) * res / 2), float(y0 - (m - 1) * res / 2),
                  float((t.height.min() + t.height.max()) / 2))
        return data, m, m, centre

    def blind_prior(self, resolution_m: float, edge_margin_m: float, anchor=None, max_cells: float = 4e6
                    ) -> tuple[np.ndarray, float, float, float]:
        """terrain.blind_prior of the lattice, with every cell off the corridor's tiles (no world there)
        lethal too; the resolution is coarsened (doubled) until the grid has at most max_cells cells.
        Returns (grid, x_west, y_south, resolution)."""
        from .terrain import blind_prior
        res = resolution_m
        while (self.x_east - self.x_west) * (self.y_north - self.y_south) / res ** 2 > max_cells:
            res *= 2
        grid, x0, y0 = blind_prior(self, res, edge_margin_m, anchor)
        xc = x0 + (np.arange(grid.shape[1]) + 0.5) * res
        yc = y0 + (np.arange(grid.shape[0]) + 0.5) * res
        s = self.n * self.resolution
        tj = np.floor((xc - self.x_west) / s).astype(np.int64)
        ti = np.floor((self.y_north - yc) / s).astype(np.int64)
        on = np.zeros((self.tile_rows + 1, self.tile_cols + 1), bool)
        for i, j in self.corridor:
            on[i, j] = True
        off = ~on[np.clip(ti, 0, self.tile_rows)[:, None], np.clip(tj, 0, self.tile_cols)[None, :]]
        if edge_margin_m > 0:
            off = ndimage.binary_dilation(off, iterations=max(1, int(np.ceil(edge_margin_m / res))))
        grid[off] = 100
        return grid, x0, y0, res


class LabelView:
    """labels[r, c] of a TiledTerrain for global row / column arrays (what world.py and outcomes index)."""

    def __init__(self, terrain: TiledTerrain) -> None:
        self.terrain = terrain

    def __getitem__(self, rc) -> np.ndarray:
        r, c = rc
        return self.terrain._gather(r, c, "labels")

    def any(self) -> bool:
        return bool(self.terrain.specs) or self.terrain.dem_slope_hazard


# ---- hazards along the route ------------------------------------------------------------------------
def _leaves(specs: list[dict]) -> list[dict]:
    out = []
    for s in specs:
        out += _leaves(s["parts"]) if "parts" in s else [s]
    return out


def _stamp(g: _Grid, spec: dict, base: np.ndarray, depth: np.ndarray, bump: np.ndarray) -> None:
    """Stamp one spec (the procedural generators' stamps) into the base, depth and bump layers."""
    if spec["type"] in ("pit", "mound", "bump"):
        procedural._apply(g, spec, base, depth, bump)
    else:
        procedural._stamp(g, spec, procedural._Layers(base, depth, bump, np.zeros(g.shape)))


def spec_reach(spec: dict) -> float:
    """Distance (m) from a spec's centre beyond which its stamp changes nothing (its stamp window)."""
    t = spec["type"]
    if "parts" in spec:
        return max(math.hypot(p["x"] - spec["x"], p["y"] - spec["y"]) + spec_reach(p) for p in spec["parts"])
    if t in ("pit", "hole"):
        return 1.5 * max(spec["a"], spec["b"]) + 0.5
    if t == "bump":
        return 3 * spec["sigma"] + 0.5
    if t == "mound":
        return spec["radius"] + 1.0
    if t in ("trench", "ditch", "step", "wall"):
        hw = spec.get("half_width", spec.get("thickness", 0.0) / 2)
        return math.hypot(spec["half_length"], hw) + 0.5
    if t == "bank":
        run = spec["height"] / math.tan(spec["side"])
        return math.hypot(spec["half_length"] + run, spec["top"] / 2 + run) + 0.5
    raise ValueError(f"unknown hazard type {t!r}")


def _make(family: str, rng: np.random.Generator, p: CourseParams, x: float, y: float, heading: float) -> dict:
    """A hazard of `family` centred at (x, y) on a route heading `heading` (rad)."""
    if family == "pit":
        spec = procedural._pit(None, rng, p, x, y, None)
        if spec["shape"] == "ramp":
            spec["theta"] = heading + spec["theta"]
        return spec
    if family == "bump":
        return procedural._mound_or_bump(None, rng, p, x, y, None)
    if family == "trench":   # open at both ends (the trench family's open ditches)
        f = p.trench
        return dict(type="trench", x=x, y=y, theta=heading + math.radians(float(rng.uniform(*f.angle_deg))),
                    half_length=float(rng.uniform(*f.length_m)) / 2, half_width=float(rng.uniform(*f.ditch_width_m)) / 2,
                    depth=float(rng.uniform(*f.depth_m)), open_ends=[True, True])
    if family == "side_slope":   # an embankment along the route whose flanks are steeper than slope_deg
        return dict(type="bank", x=x, y=y, theta=heading + float(rng.uniform(-0.3, 0.3)),
                    half_length=float(rng.uniform(3.0, 8.0)), top=float(rng.uniform(0.5, 1.5)),
                    height=float(rng.uniform(0.5, 1.2)), side=math.radians(float(rng.uniform(32.0, 50.0))))
    raise ValueError(f"unknown hazard family {family!r}: use {', '.join(HAZARD_FAMILIES)}")


def route_hazards(route: np.ndarray, seed: int, p: CourseParams, s: TileSettings) -> list[dict]:
    """The sub-DEM hazards along `route` [n, 2] (m): per 100 m segment k, hazards_per_100m of them (the
    fraction drawn as one more with that probability) from SeedSequence([seed, 2020, k]), each a family of
    `s.families`, on the route (on_route_share, within 0.3 m) or beside it (1.5 m to the corridor's edge less
    2 m). Dropped (their draws still made): closer than apart_m to an earlier hazard's reach. (TiledTerrain
    keeps those in its corridor and clear_radius_m plus their reach away from the course's start and goal.)"""
    fams = [f.strip() for f in s.families.split(",") if f.strip()]
    for f in fams:
        if f not in HAZARD_FAMILIES:
            raise ValueError(f"unknown hazard family {f!r} in {s.families!r}: use {', '.join(HAZARD_FAMILIES)}")
    if s.hazards_per_100m < 0:
        raise ValueError(f"hazards_per_100m must be >= 0, got {s.hazards_per_100m}")
    route = np.asarray(route, np.float64)
    along = arc_lengths(route)
    total = float(along[-1])
    seg = np.diff(route, axis=0)
    specs: list[dict] = []
    if not fams:
        return specs
    lateral_max = max(1.5, p.width_m / 2 - 2.0)
    for k in range(int(np.ceil(total / SEGMENT_M))):
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), _HAZARD_KEY, k]))
        count = int(s.hazards_per_100m) + int(rng.random() < s.hazards_per_100m % 1)
        for _ in range(count):
            sk = float(rng.uniform(k * SEGMENT_M, (k + 1) * SEGMENT_M))
            fam = fams[int(rng.integers(len(fams)))]
            on_line = bool(rng.random() < s.on_route_share)
            side = float(rng.choice([-1.0, 1.0]))
            off = float(rng.uniform(-0.3, 0.3)) if on_line else side * float(rng.uniform(1.5, lateral_max))
            i = min(int(np.searchsorted(along, min(sk, total), side="right")) - 1, len(seg) - 1)
            heading = float(np.arctan2(seg[i, 1], seg[i, 0]))
            pt = route[i] + seg[i] * (min(sk, total) - along[i]) / max(along[i + 1] - along[i], 1e-9)
            x, y = float(pt[0] - off * np.sin(heading)), float(pt[1] + off * np.cos(heading))
            spec = _make(fam, rng, p, x, y, heading)
            if sk > total:
                continue
            reach = spec_reach(spec)
            if any(math.hypot(x - o["x"], y - o["y"]) < reach + spec_reach(o) + s.apart_m for o in specs[-12:]):
                continue
            spec.update(family=fam, on_line=on_line, s_m=sk, segment=k)
            specs.append(spec)
    return specs
