"""The DEM pipeline end to end on one region (what `make demo` runs until the evaluation lands).

DEM (given, or a synthetic fractal tile over the paper's region) -> preprocess_dem -> plan_path from the
west to the east edge of the circle -> GeoJSON/GPX/CSV + quick-look with the path.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Optional, Sequence

from .cli import main_plan, main_preprocess
from .errors import DemError
from .region import DEFAULT_CENTER_LAT, DEFAULT_CENTER_LON, DEFAULT_RADIUS_M


def choose_center(dem_paths: Sequence[str]) -> tuple[float, float, str]:
    """The paper's centre when the DEM covers its region, else the centre of the first tile."""
    from .dem_io import check_coverage, coverage_of, open_dem
    from .region import Region
    coverages = []
    for p in dem_paths:
        with open_dem(p) as ds:
            coverages.append(coverage_of(ds))
    try:
        check_coverage(Region(DEFAULT_CENTER_LAT, DEFAULT_CENTER_LON, DEFAULT_RADIUS_M).limits(), coverages)
        return DEFAULT_CENTER_LAT, DEFAULT_CENTER_LON, "the paper's centre"
    except DemError:
        c = coverages[0]
        lat, lon = (c.south + c.north) / 2, (c.west + c.east) / 2
        return lat, lon, (f"the centre of {Path(c.path).name}, because the paper's centre "
                          f"{DEFAULT_CENTER_LAT},{DEFAULT_CENTER_LON} is not inside the given DEM")


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dem", nargs="+", metavar="FILE", help="DEM tile(s); default: synthesise a fractal tile")
    p.add_argument("--quick", action="store_true", help="3\" synthetic tile and 2 m cells instead of 1\" and 1 m")
    default_out = Path(os.environ.get("DEM_DEMO_ROOT", ".")) / "out" / "demo"
    p.add_argument("--out", default=str(default_out), metavar="DIR", help="output directory")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic tile")
    # k = 10: with C in [0,1] a step costs 1-11x its length, so the path visibly trades length for cost
    # (at k = 1 the factor is only 1-2 and paths over gentle terrain stay nearly straight).
    p.add_argument("--cost-weight", type=float, default=10.0,
                   help="k of the A* step cost, dimensionless (larger: more detour to avoid cost)")
    args = p.parse_args(argv)
    out = Path(args.out).absolute()
    resolution = "2" if args.quick else "1"
    if args.dem:
        dem = [str(Path(d).absolute()) for d in args.dem]
        print(f"demo: DEM given: {' '.join(dem)}")
    else:
        from .synthetic import write_synthetic_tile
        arcsec = 3 if args.quick else 1
        print(f"demo: no DEM given, so SYNTHESISING a fractal SRTM-like tile ({arcsec}\" spectral synthesis, "
              f"seed {args.seed}) georeferenced over the paper's region N47W053. This is NOT real terrain; "
              "give --dem FILE (e.g. N47W053.hgt from USGS EarthExplorer) for real data.")
        dem = [str(write_synthetic_tile(out / "dem", arcsec=arcsec, seed=args.seed))]
        print(f"demo: synthetic tile written to {dem[0]}")
    try:
        lat, lon, why = choose_center(dem)
    except DemError as exc:
        print(f"demo: error: {exc}", file=sys.stderr)
        return 2
    print(f"demo: region centre {lat:.6f},{lon:.6f} ({why}), radius {DEFAULT_RADIUS_M:g} m, {resolution} m cells")
    bundle, path = out / "costmap", out / "path"
    code = main_preprocess(["--dem", *dem, f"--center={lat},{lon}", "--radius", str(DEFAULT_RADIUS_M),
                            "--resolution", resolution, "--out", str(bundle)])
    if code:
        return code
    edge = 0.95 * DEFAULT_RADIUS_M
    print(f"demo: planning from the west edge (map x = -{edge:g} m) to the east edge (x = +{edge:g} m), "
          f"snapped to traversable cells, cost weight k = {args.cost_weight:g}")
    code = main_plan(["--costmap", str(bundle), "--start", f"map:-{edge},0", "--goal", f"map:{edge},0",
                      "--snap", "--cost-weight", str(args.cost_weight), "--out", str(path)])
    if code:
        return code
    print("demo: outputs")
    print(f"  cost-map bundle : {bundle}/costmap.tif, costmap.yaml, quicklook.png")
    print(f"  path            : {path}/path.geojson, path.gpx (WGS84), path.csv (map metres)")
    print(f"  quick-look+path : {path}/path.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
