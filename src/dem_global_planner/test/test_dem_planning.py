"""Planning through the C++ A* binding, checked against scikit-image's MCP_Geometric as an oracle."""
import numpy as np
import pytest
from scipy.ndimage import gaussian_filter
from skimage.graph import MCP_Geometric

from dem_testlib import CENTER, run_script, write_dem
from dem_global_planner.bundle import load_bundle
from dem_global_planner.costmap import CostParams
from dem_global_planner.errors import NoPathError, PlanError
from dem_global_planner.planning import Point, path_length_m, plan_on_bundle
from dem_global_planner.preprocess import preprocess
from dem_global_planner.region import Region

astar = pytest.importorskip("dem_global_planner.astar",
                            reason="A* binding dem_global_planner.astar not built (catkin_make first)")


def oracle_cost(cost, start, goal, res, k):
    """MCP_Geometric on 1 + k C: step = distance (1 or sqrt 2) x mean of the two cells = our step cost / res."""
    c = np.where(np.isfinite(cost), 1.0 + k * cost.astype(np.float64), np.inf)
    cum, _ = MCP_Geometric(c, fully_connected=True).find_costs([start], [goal])
    return cum[goal] * res


def step_costs(cost, path, res, k):
    d = np.abs(np.diff(path, axis=0))
    length = np.where(d.sum(axis=1) == 2, np.sqrt(2.0), 1.0) * res
    ca, cb = cost[path[:-1, 0], path[:-1, 1]], cost[path[1:, 0], path[1:, 1]]
    return float((length * (1 + k * (ca + cb) / 2)).sum())


def random_grid(rng, rows, cols, holes):
    c = gaussian_filter(rng.random((rows, cols)), 3)
    c = ((c - c.min()) / (c.max() - c.min())).astype(np.float32)
    if holes:
        c[gaussian_filter(rng.random((rows, cols)), 2) > 0.55] = np.nan
    return c


@pytest.mark.parametrize("seed", range(12))
def test_total_cost_equals_the_oracle(seed):
    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(20, 90, size=2)
    cost = random_grid(rng, rows, cols, holes=seed % 2 == 1)
    free = np.argwhere(np.isfinite(cost))
    s, g = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
    res, k = float(rng.uniform(0.5, 30)), float(rng.uniform(0, 20))
    path, total = astar.plan(cost, s, g, resolution_m=res, cost_weight=k)
    expected = oracle_cost(cost, s, g, res, k)
    if not np.isfinite(expected):
        assert path.shape == (0, 2) and np.isinf(total)
        return
    assert total == pytest.approx(expected, rel=1e-6)
    assert tuple(path[0]) == s and tuple(path[-1]) == g
    assert np.abs(np.diff(path, axis=0)).max() == 1 and np.isfinite(cost[path[:, 0], path[:, 1]]).all()
    assert step_costs(cost, path, res, k) == pytest.approx(total, rel=1e-6)


def ridge(x, y):
    """A 60 m north-south ridge along x = 0 with a pass at y = +150 m, on gentle ground."""
    wall = 60.0 * np.exp(-(x / 25.0) ** 2) * (1 - np.exp(-((y - 150.0) / 40.0) ** 2))
    return 100.0 + 0.01 * y + wall


@pytest.fixture(scope="module")
def ridge_bundle(tmp_path_factory):
    d = tmp_path_factory.mktemp("ridge")
    dem = write_dem(d / "ridge.tif", ridge)
    preprocess([dem], Region(CENTER[0], CENTER[1], 300.0), d / "bundle", resolution_m=3.0, quicklook=False)
    return load_bundle(d / "bundle")


def test_path_goes_around_the_ridge_through_the_pass(ridge_bundle):
    b = ridge_bundle
    k = 10.0
    res = plan_on_bundle(b, Point("map", -200.0, 60.0), Point("map", 200.0, 60.0), cost_weight=k)
    crossing = res.path_xy[np.argmin(np.abs(res.path_xy[:, 0]))]
    assert abs(crossing[1] - 150.0) < 20.0  # through the pass, not straight over the crest at y = 60
    assert res.elevation_m.max() < 100 + 0.01 * 300 + 10  # never climbs the 60 m ridge
    assert res.length_m > 400.0 + 20
    assert res.total_cost == pytest.approx(oracle_cost(b.cost, tuple(res.path_rc[0]), tuple(res.path_rc[-1]),
                                                       b.resolution_m, k), rel=1e-6)
    assert res.length_m == pytest.approx(path_length_m(res.path_rc, b.resolution_m))


def test_higher_cost_weight_trades_length_for_cost(ridge_bundle):
    b = ridge_bundle
    a = plan_on_bundle(b, Point("map", -200.0, 50.0), Point("map", 200.0, 50.0), cost_weight=0.0)
    c = plan_on_bundle(b, Point("map", -200.0, 50.0), Point("map", 200.0, 50.0), cost_weight=50.0)
    assert a.length_m == pytest.approx(400.0, abs=b.resolution_m * 2)
    assert c.length_m > a.length_m
    mean_cost = lambda r: float(np.mean(b.cost[r.path_rc[:, 0], r.path_rc[:, 1]]))  # noqa: E731
    assert mean_cost(c) < mean_cost(a)


def cliff(x, y):
    return np.where(x > 0, 400.0, 100.0) + 0.0 * y


def test_no_path_across_an_impassable_cliff(tmp_path):
    dem = write_dem(tmp_path / "cliff.tif", cliff)
    preprocess([dem], Region(CENTER[0], CENTER[1], 300.0), tmp_path / "b", resolution_m=3.0,
               params=CostParams(max_slope_deg=30.0), quicklook=False)
    b = load_bundle(tmp_path / "b")
    with pytest.raises(NoPathError, match="no traversable path"):
        plan_on_bundle(b, Point("map", -200.0, 0.0), Point("map", 200.0, 0.0))
    r = run_script("plan_path", "--costmap", str(tmp_path / "b"), "--start", "map:-200,0", "--goal", "map:200,0",
                   "--out", str(tmp_path / "p"))
    assert r.returncode == 3 and "no traversable path" in r.stderr and not (tmp_path / "p").exists()


def test_start_goal_checks(ridge_bundle):
    b = ridge_bundle
    with pytest.raises(PlanError, match="outside the map"):
        plan_on_bundle(b, Point("map", -400.0, 0.0), Point("map", 0.0, 0.0))
    with pytest.raises(PlanError, match="--snap"):
        plan_on_bundle(b, Point("map", -290.0, -290.0), Point("map", 0.0, 0.0))
    snapped = plan_on_bundle(b, Point("map", -290.0, -290.0), Point("map", 0.0, 0.0), snap=True)
    assert np.isfinite(b.cost[tuple(snapped.path_rc[0])])
    one = plan_on_bundle(b, Point("map", 10.0, 10.0), Point("map", 10.0, 10.0))
    assert len(one.path_rc) == 1 and one.length_m == 0.0 and one.total_cost == 0.0
