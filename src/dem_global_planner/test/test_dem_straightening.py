"""The any-angle post-pass (path_straightening.h) through the binding, planning.py and plan_path, on a real
SRTM tile of ../shared/data/dem (skipped with a message when the folder is absent).

Oracles independent of the planner: scikit-image's MCP_Geometric for the 8-connected optimum, and a dense
numpy sampling of each straight segment (1000 points per cell) for the cells it crosses and its cost.
"""
import json

import numpy as np
import pytest

from dem_testlib import REAL_DEM, run_script
from dem_global_planner.bundle import load_bundle
from dem_global_planner.planning import Point, crossed_cells, plan_on_bundle

pytest.importorskip("dem_global_planner.astar", reason="A* binding dem_global_planner.astar not built")
from dem_global_planner import astar  # noqa: E402

K = 1.0  # the default cost weight
# The White Mountains tile with an 8 deg slope limit: about 5 % of the region is not traversable.
TILE, CENTER, MAX_SLOPE_DEG = "N44W072.hgt", "44.5,-71.5", "8"


@pytest.fixture(scope="module")
def bundle_dir(tmp_path_factory):
    if not REAL_DEM.is_dir():  # conftest's real_dem_dir, for a module-scoped fixture
        pytest.skip(f"real DEM tiles not available: {REAL_DEM} is absent (see shared/data/README.md)")
    out = tmp_path_factory.mktemp("straighten") / "bundle"
    r = run_script("preprocess_dem", "--dem", str(REAL_DEM / TILE), f"--center={CENTER}", "--radius", "1000",
                   "--resolution", "2", "--max-slope-deg", MAX_SLOPE_DEG, "--no-quicklook", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def bundle(bundle_dir):
    return load_bundle(bundle_dir)


def search_cost(b) -> np.ndarray:
    cost = np.array(b.cost, dtype=np.float32, order="C")
    cost[b.filled] += np.float32(1.0)  # the default filled-cell penalty
    return cost


def sampled_segment(cost: np.ndarray, a, b, res: float, k: float):
    """(crosses an untraversable cell, cost by the midpoint rule) of the segment between cell centres."""
    (r0, c0), (r1, c1) = a, b
    n = 1000 * (abs(r1 - r0) + abs(c1 - c0) + 1)
    t = (np.arange(n) + 0.5) / n
    rows = np.floor(r0 + 0.5 + t * (r1 - r0)).astype(int)
    cols = np.floor(c0 + 0.5 + t * (c1 - c0)).astype(int)
    inside = (rows >= 0) & (rows < cost.shape[0]) & (cols >= 0) & (cols < cost.shape[1])
    values = cost[rows.clip(0, cost.shape[0] - 1), cols.clip(0, cost.shape[1] - 1)].astype(np.float64)
    blocked = bool((~inside).any() or (~np.isfinite(values)).any())
    length = res * float(np.hypot(r1 - r0, c1 - c0))
    return blocked, float((length / n * (1.0 + k * values)).sum())


def oracle_optimum(cost: np.ndarray, s, g, res: float, k: float) -> float:
    from skimage.graph import MCP_Geometric
    c = np.where(np.isfinite(cost), 1.0 + k * cost.astype(np.float64), np.inf)
    cum, _ = MCP_Geometric(c, fully_connected=True).find_costs([tuple(s)], [tuple(g)])
    return float(cum[tuple(g)] * res)


def test_plan_path_straighten_on_a_real_tile(bundle_dir, bundle, tmp_path):
    out = tmp_path / "path"
    r = run_script("plan_path", "--costmap", str(bundle_dir), "--start", "map:-640,-640", "--goal", "map:700,560",
                   "--snap", "--straighten", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "straightened:" in r.stdout
    props = json.load(open(out / "path.geojson"))["features"][0]["properties"]
    assert props["straightened"] is True
    csv = np.genfromtxt(out / "path.csv", delimiter=",", names=True)
    vertices = np.column_stack([csv["row"], csv["col"]]).astype(int)
    cost, res = search_cost(bundle), bundle.resolution_m
    # The A*'s figures are the 8-connected optimum; the straightened route costs no more and is no shorter
    # than the straight line between its ends.
    optimum = oracle_optimum(cost, vertices[0], vertices[-1], res, K)
    assert props["grid_total_cost"] == pytest.approx(optimum, rel=1e-6)
    assert props["total_cost"] <= props["grid_total_cost"] * (1 + 1e-9)
    line = res * float(np.hypot(*(vertices[-1] - vertices[0])))
    assert line - 1e-6 <= props["length_m"] < props["grid_length_m"]
    assert props["cells"] == len(vertices) < props["grid_cells"] / 10  # a few long segments, not a staircase
    # Every segment, sampled densely, stays on traversable cells and adds up to the reported cost.
    total = 0.0
    for a, b in zip(vertices[:-1], vertices[1:]):
        blocked, c = sampled_segment(cost, a, b, res, K)
        assert not blocked, f"segment {a} -> {b} crosses an untraversable cell"
        total += c
    assert total == pytest.approx(props["total_cost"], rel=1e-3)
    # The slope limit blocks cells inside the circle round the route (the post-pass had something to keep clear of).
    lo, hi = vertices.min(axis=0), vertices.max(axis=0) + 1
    box = cost[lo[0]:hi[0], lo[1]:hi[1]]
    assert (bundle.slope_deg[lo[0]:hi[0], lo[1]:hi[1]] > 8.0).any() and np.isnan(box).any()
    assert props["filled_cells_on_path"] == int(bundle.filled[tuple(crossed_cells(vertices).T)].sum())


def test_plan_on_bundle_straighten_keeps_the_a_star_figures(bundle):
    s, g = Point("map", -900.0, 100.0), Point("map", 850.0, -300.0)
    grid = plan_on_bundle(bundle, s, g, snap=True)
    straight = plan_on_bundle(bundle, s, g, snap=True, straighten=True)
    assert not grid.straightened and straight.straightened
    # The same optimum (the two-thread search may pick another path of equal cost, summed in another order).
    assert straight.grid_cost == pytest.approx(grid.total_cost, rel=1e-12)
    assert straight.total_cost <= straight.grid_cost * (1 + 1e-9)
    assert straight.length_m < straight.grid_length_m
    # The vertices are cells of the A* path, in its order, ends included.
    index = {tuple(c): i for i, c in enumerate(straight.grid_path_rc)}
    at = [index[tuple(v)] for v in straight.path_rc]
    assert at[0] == 0 and at[-1] == len(straight.grid_path_rc) - 1 and at == sorted(at)
    assert straight.straighten_time_s > 0.0 and len(straight.lat) == len(straight.path_rc)


def test_binding_segment_cost_and_cells_agree_with_sampling(bundle):
    cost, res = search_cost(bundle), bundle.resolution_m
    rng = np.random.default_rng(20)
    n, checked, blocked_seen = cost.shape[0], 0, 0
    yy, xx = np.mgrid[0:n, 0:n]
    blocked_cells = np.argwhere(~np.isfinite(cost) & (np.hypot(yy - n / 2, xx - n / 2) < 0.9 * n / 2))
    while checked < 60:
        if checked % 2:  # random segments
            a, b = tuple(int(v) for v in rng.integers(0, n, 2)), tuple(int(v) for v in rng.integers(0, n, 2))
        else:  # through or past a slope-blocked cell
            p = blocked_cells[rng.integers(len(blocked_cells))]
            d = rng.integers(-40, 41, 2)
            a, b = tuple(int(v) for v in p + d), tuple(int(v) for v in p - d + rng.integers(-2, 3, 2))
        far = max(abs(a[0] - b[0]), abs(a[1] - b[1])) > 120
        if a == b or far or not (np.isfinite(cost[a]) and np.isfinite(cost[b])):
            continue
        passable, c, length = astar.segment_cost(cost, a, b, resolution_m=res, cost_weight=3.0)
        blocked, sampled = sampled_segment(cost, a, b, res, 3.0)
        assert length == pytest.approx(res * np.hypot(b[0] - a[0], b[1] - a[1]))
        if blocked:
            assert not passable and c == np.inf
            blocked_seen += 1
        elif passable:
            assert c == pytest.approx(sampled, rel=1e-3)
        cells = np.asarray(astar.segment_cells(a, b))
        assert tuple(cells[0]) == a and tuple(cells[-1]) == b
        assert len(cells) == len({tuple(x) for x in cells}) <= abs(b[0] - a[0]) + abs(b[1] - a[1]) + 1
        checked += 1
    assert blocked_seen > 0


def test_binding_straighten_refuses_bad_paths(bundle):
    cost = search_cost(bundle)
    with pytest.raises(ValueError, match="not 8-neighbours"):
        astar.straighten(cost, np.array([[500, 500], [500, 503]]))
    with pytest.raises(TypeError, match="integer array"):
        astar.straighten(cost, np.array([[500.0, 500.0], [500.0, 501.0]]))
    with pytest.raises(ValueError, match="patience_cells"):
        astar.straighten(cost, np.array([[500, 500]]), patience_cells=-1)
    one = astar.straighten(cost, np.array([[500, 500]]))
    assert one.path.tolist() == [[500, 500]] and one.total_cost == 0.0
