"""Command-line front ends of preprocess_dem and plan_path (the scripts call main_*)."""
from __future__ import annotations

import argparse
import logging
import re
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from .errors import DemError, NoPathError, OutputError, PlanError
from .dem_io import DEFAULT_MAX_VOID_SHARE
from .planning import DEFAULT_COST_WEIGHT, DEFAULT_FILLED_COST_PENALTY
from .region import DEFAULT_CENTER_LAT, DEFAULT_CENTER_LON, DEFAULT_RADIUS_M, Region, parse_lat_lon

# The workspace's exit-code convention (every command-line tool): 0 ok, 2 bad input or arguments (the
# message names the problem and the fix), 1 an internal failure (a bug: the message says so). plan_path
# adds 3: a valid request on which no traversable path exists (a result, not an error of the input).
EXIT_INTERNAL = 1
EXIT_ERROR = 2  # bad input, bad arguments, unusable output directory
EXIT_NO_PATH = 3  # a valid request with no traversable path

NEGATIVE_NOTE = ("Coordinates starting with '-' may be written --center -35.5,149.1 or --center=-35.5,149.1.")
POINT_OPTIONS = ("--center", "--start", "--goal")
_NEGATIVE_PAIR = re.compile(r"^-\d[\d.eE+-]*,")


def attach_negative_values(argv: Sequence[str]) -> list[str]:
    """Join '--center -35.5,149.1' into '--center=-35.5,149.1' (argparse would take it for an option)."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] in POINT_OPTIONS and _NEGATIVE_PAIR.match(arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Show defaults only where there is one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.required or action.default in (None, False) or action.default is argparse.SUPPRESS:
            return action.help or ""
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse exits 2 as well; keep its usage line
        self.print_usage(sys.stderr)
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def _fail(prog: str, message: str, code: int = EXIT_ERROR) -> int:
    print(f"{prog}: error: {message}", file=sys.stderr)
    return code


def _internal(prog: str, exc: BaseException) -> int:
    """An unexpected exception: a bug, not the user's input. Log the traceback, exit 1."""
    logging.getLogger(prog).exception("internal failure")
    return _fail(prog, f"internal failure ({type(exc).__name__}: {exc}); this is a bug, please report it with "
                       "the command line and the traceback above", EXIT_INTERNAL)


def _share(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a share in [0, 1], got {text!r}")
    return v


def _non_negative(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v >= 0.0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return v


def _lat_lon_arg(text: str) -> tuple[float, float]:
    try:
        return parse_lat_lon(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0.0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def preprocess_parser() -> argparse.ArgumentParser:
    from .costmap import DEFAULT_RESOLUTION_M, CostParams  # rasterio: imported only for this tool
    cost = CostParams()  # the defaults of the cost parameters (one definition: the dataclass)
    p = _Parser(prog="preprocess_dem", formatter_class=_Formatter,
                description="Turn DEM tiles into a cost-map bundle (costmap.tif, costmap.yaml, quicklook.png) "
                            "over a circular region, per section III.A of the paper. " + NEGATIVE_NOTE,
                epilog="Exit codes: 0 ok; 2 bad arguments, unreadable/non-DEM file, region outside the "
                       "DEM coverage, entirely void or with more void than --max-void-share, unusable --out "
                       "(nothing is written into DIR then); 1 internal failure (a bug).")
    p.add_argument("--dem", nargs="+", required=True, metavar="FILE",
                   help="SRTM .hgt (1\" or 3\", void -32768) or GeoTIFF DEM(s) in any CRS; several are mosaicked")
    p.add_argument("--center", type=_lat_lon_arg, default=(DEFAULT_CENTER_LAT, DEFAULT_CENTER_LON),
                   metavar="LAT,LON", help="region centre, degrees WGS84")
    p.add_argument("--radius", type=_positive, default=DEFAULT_RADIUS_M, metavar="M", help="region radius, metres")
    p.add_argument("--resolution", type=_positive, default=DEFAULT_RESOLUTION_M, metavar="M",
                   help="output cell size, metres")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="bundle directory (new, empty, or a previous bundle)")
    p.add_argument("--w-s", type=float, default=cost.w_s, help="slope weight w_s, dimensionless (eq. 2)")
    p.add_argument("--w-z", type=float, default=cost.w_z, help="elevation weight w_z, dimensionless (eq. 2)")
    p.add_argument("--penalty", type=float, default=cost.penalty,
                   help="penalty P added where z > z_H or z < z_L, dimensionless")
    p.add_argument("--z-high", type=float, default=cost.z_high, help="z_H, normalised elevation [0,1]")
    p.add_argument("--z-low", type=float, default=cost.z_low, help="z_L, normalised elevation [0,1]")
    p.add_argument("--max-slope-deg", type=float, default=cost.max_slope_deg,
                   help="vehicle slope limit, degrees; steeper cells are not traversable (default: no limit)")
    p.add_argument("--interpolation", choices=("cubic", "bilinear"), default=cost.interpolation,
                   help="resampling to the local grid (cubic: smooth slope field)")
    p.add_argument("--max-void-share", type=_share, default=DEFAULT_MAX_VOID_SHARE, metavar="SHARE",
                   help="largest share [0,1] of void (nodata) DEM samples inside the region circle that is "
                        "filled; above it nothing is written and the exit code is 2 (a region entirely void is "
                        "always refused). Why 0.2: filling interpolates from the edges of each hole, so above "
                        "a fifth of the region the holes are hundreds of metres across and the terrain the "
                        "planner would route over is invented. Filled cells are marked in the band 'filled' "
                        "and the quick-look")
    p.add_argument("--no-quicklook", action="store_true", help="skip quicklook.png")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress")
    return p


def main_preprocess(argv: Optional[Sequence[str]] = None) -> int:
    args = preprocess_parser().parse_args(attach_negative_values(sys.argv[1:] if argv is None else argv))
    try:
        return _run_preprocess(args)
    except Exception as exc:  # noqa: BLE001 -- anything not a DemError/OutputError is a bug: exit 1
        return _internal("preprocess_dem", exc)


def _run_preprocess(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(message)s")
    from .costmap import CostParams
    from .preprocess import preprocess
    params = CostParams(args.w_s, args.w_z, args.penalty, args.z_high, args.z_low, args.max_slope_deg,
                        args.interpolation)
    t0 = time.perf_counter()
    try:
        region = Region(args.center[0], args.center[1], args.radius)
        cm = preprocess(args.dem, region, args.out, args.resolution, params, quicklook=not args.no_quicklook,
                        max_void_share=args.max_void_share)
    except (DemError, OutputError) as exc:
        return _fail("preprocess_dem", str(exc))
    import numpy as np
    n_trav = int(np.isfinite(cm.cost).sum())
    print(f"bundle: {Path(args.out).absolute()}")
    print(f"grid: {cm.grid.size}x{cm.grid.size} cells of {cm.grid.resolution_m:g} m; "
          f"traversable cells: {n_trav}")
    print(f"elevation in the circle: {cm.elevation_range_m[0]:.1f}..{cm.elevation_range_m[1]:.1f} m; "
          f"slope median {float(np.median(cm.slope_deg[np.isfinite(cm.cost)])):.2f} deg")
    if cm.filled.any():
        print(f"void: {100 * cm.void_share:.2f} % of the DEM samples in the circle were void and filled "
              f"({cm.fill_method}); {int(cm.filled.sum())} cells marked in the band 'filled'")
    print(f"time: {time.perf_counter() - t0:.2f} s")
    return 0


def plan_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="plan_path", formatter_class=_Formatter,
                description="Plan an A* path on a cost-map bundle and export it (path.geojson, path.gpx in "
                            "WGS84; path.csv in map metres; path.png). Points are LAT,LON in degrees WGS84, "
                            "or map:X,Y in metres of the map frame (origin at the region centre, x east, "
                            "y north). " + NEGATIVE_NOTE,
                epilog="Exit codes: 0 ok; 2 bad arguments, unreadable bundle, start/goal outside the map or "
                       "not traversable (try --snap), unusable --out; 3 no path exists; 1 internal failure "
                       "(a bug). Nothing is written into DIR on error.")
    p.add_argument("--costmap", required=True, metavar="DIR", help="bundle directory made by preprocess_dem")
    p.add_argument("--start", required=True, metavar="LAT,LON|map:X,Y",
                   help="start: LAT,LON in degrees WGS84, or map:X,Y in metres")
    p.add_argument("--goal", required=True, metavar="LAT,LON|map:X,Y",
                   help="goal: LAT,LON in degrees WGS84, or map:X,Y in metres")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (new, empty, or a previous output)")
    p.add_argument("--cost-weight", type=float, default=DEFAULT_COST_WEIGHT,
                   help="k in the step cost step_length_m * (1 + k (C_a + C_b)/2), dimensionless")
    p.add_argument("--snap", action="store_true",
                   help="move a non-traversable start/goal to the nearest traversable cell")
    p.add_argument("--filled-cost-penalty", type=_non_negative, default=DEFAULT_FILLED_COST_PENALTY,
                   metavar="C", help="added to the [0,1] cost of cells interpolated over DEM voids (the bundle's "
                                     "band 'filled'), cost units; 1 = one whole cost range")
    p.add_argument("--filled-not-traversable", action="store_true",
                   help="treat cells interpolated over DEM voids as not traversable")
    p.add_argument("--straighten", action="store_true",
                   help="any-angle post-pass: replace runs of the 8-connected A* path by straight segments, each "
                        "costed exactly over the cells it crosses, never crossing or touching an untraversable "
                        "cell, never costlier than the run it replaces (the total stays <= the A* optimum); the "
                        "outputs then hold the segments' vertices (path.csv: one row per vertex)")
    return p


def main_plan(argv: Optional[Sequence[str]] = None) -> int:
    args = plan_parser().parse_args(attach_negative_values(sys.argv[1:] if argv is None else argv))
    try:
        return _run_plan(args)
    except Exception as exc:  # noqa: BLE001 -- anything not a DemError/PlanError/OutputError is a bug: exit 1
        return _internal("plan_path", exc)


def _run_plan(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(message)s")
    from .planning import parse_point
    try:
        start, goal = parse_point(args.start), parse_point(args.goal)
    except ValueError as exc:
        return _fail("plan_path", str(exc))
    try:
        result = _plan_and_export(args, start, goal)
    except NoPathError as exc:
        return _fail("plan_path", str(exc), EXIT_NO_PATH)
    except (DemError, PlanError, OutputError) as exc:
        return _fail("plan_path", str(exc))
    print(f"path: {len(result.grid_path_rc)} cells, length {result.grid_length_m:.1f} m, cost {result.grid_cost:.3f} "
          f"(k = {result.cost_weight:g}), time {result.time_s * 1000:.1f} ms, {result.expansions} expansions")
    if result.straightened:
        print(f"straightened: {len(result.path_rc) - 1} segments, length {result.length_m:.1f} m, cost "
              f"{result.total_cost:.3f} ({result.total_cost / max(result.grid_cost, 1e-300):.4f} of the 8-connected "
              f"optimum), time {result.straighten_time_s * 1000:.1f} ms")
    print(f"outputs: {Path(args.out).absolute()}/path.geojson path.gpx path.csv path.png")
    return 0


def _plan_and_export(args: argparse.Namespace, start, goal):
    from .bundle import load_bundle
    from .fsutil import atomic_output_dir, check_output_dir
    from .path_export import write_csv, write_geojson, write_gpx
    from .planning import crossed_cells, plan_on_bundle
    from .quicklook import render_quicklook
    check_output_dir(Path(args.out).absolute(), "path.geojson")
    bundle = load_bundle(args.costmap)
    result = plan_on_bundle(bundle, start, goal, cost_weight=args.cost_weight, snap=args.snap,
                            filled_cost_penalty=args.filled_cost_penalty,
                            filled_traversable=not args.filled_not_traversable, straighten=args.straighten)
    on_path = crossed_cells(result.path_rc) if result.straightened else result.path_rc
    props = {"length_m": result.length_m, "total_cost": result.total_cost, "cost_weight": result.cost_weight,
             "cells": int(len(result.path_rc)), "planning_time_s": result.time_s,
             "costmap": str(Path(args.costmap).absolute()), "start": args.start, "goal": args.goal,
             "filled_cells_on_path": int(bundle.filled[on_path[:, 0], on_path[:, 1]].sum()),
             "filled_cost_penalty": None if args.filled_not_traversable else args.filled_cost_penalty,
             "straightened": result.straightened, "grid_length_m": result.grid_length_m,
             "grid_total_cost": result.grid_cost, "grid_cells": int(len(result.grid_path_rc))}
    with atomic_output_dir(args.out, marker="path.geojson") as tmp:
        write_geojson(tmp / "path.geojson", result, props)
        write_gpx(tmp / "path.gpx", result, f"dem_global_planner path {args.start} -> {args.goal}")
        write_csv(tmp / "path.csv", result, bundle.cost)
        half = float(bundle.bounds["xmax"])
        render_quicklook(tmp / "path.png", bundle.elevation_m, bundle.cost, bundle.resolution_m, half,
                         path_xy=result.path_xy, filled=bundle.filled,
                         title=f"path {result.length_m:.0f} m, cost {result.total_cost:.1f}")
    return result
