"""Cost map: known slopes, bounds, circle, slope limit, and the paper's formula checked from the bands."""
import numpy as np
import pytest

from dem_testlib import CENTER, hills, plane, write_dem
from dem_global_planner.costmap import CostParams, Grid, inside_circle
from dem_global_planner.errors import DemError
from dem_global_planner.preprocess import build_costmap
from dem_global_planner.region import Region

REGION = Region(CENTER[0], CENTER[1], 400.0)


def _inner(cm, border_cells=3):
    """Inside the circle and away from the array edges (one-sided gradients there)."""
    mask = inside_circle(cm.grid, cm.region.radius_m)
    mask[:border_cells], mask[-border_cells:], mask[:, :border_cells], mask[:, -border_cells:] = (False,) * 4
    return mask


@pytest.mark.parametrize("interpolation", ["cubic", "bilinear"])
@pytest.mark.parametrize("angle", [2.0, 10.0, 25.0])
def test_tilted_plane_in_wgs84_gives_its_slope(tmp_path, angle, interpolation):
    dem = write_dem(tmp_path / "plane.tif", plane(angle, azimuth_deg=30.0))
    cm = build_costmap([dem], REGION, 4.0, CostParams(interpolation=interpolation))
    s = cm.slope_deg[_inner(cm)]
    assert np.median(s) == pytest.approx(angle, abs=0.02)
    assert np.abs(s - angle).max() < 0.1


def test_tilted_plane_in_utm_gives_its_slope(tmp_path):
    """Any CRS: a plane given in UTM zone 22N (scale factor ~0.9996 only)."""
    dem = write_dem(tmp_path / "plane_utm.tif", plane(12.0, azimuth_deg=200.0), crs="EPSG:32622")
    cm = build_costmap([dem], REGION, 5.0)
    s = cm.slope_deg[_inner(cm)]
    assert np.median(s) == pytest.approx(12.0, abs=0.03)
    # elevation reproduced: the plane evaluated at the output cell centres (map frame = AEQD)
    xs, ys = cm.grid.cell_centres()
    truth = plane(12.0, azimuth_deg=200.0)(xs[None, :], ys[:, None])
    assert np.abs(cm.elevation_m - truth)[_inner(cm)].max() < 0.5


def test_grid_is_the_square_rounded_out_to_whole_cells():
    g = Grid.for_region(1000.0, 1.0)
    assert (g.size, g.transform.c, g.transform.f) == (2000, -1000.0, 1000.0)
    g = Grid.for_region(1000.0, 3.0)
    assert g.size == 2 * 334 and g.transform.c == -1002.0 and g.transform.a == 3.0 and g.transform.e == -3.0


def test_cost_bounds_and_circle(tmp_path):
    dem = write_dem(tmp_path / "hills.tif", hills)
    cm = build_costmap([dem], REGION, 4.0)
    inside = inside_circle(cm.grid, REGION.radius_m)
    assert np.isfinite(cm.cost[inside]).all()
    assert np.isnan(cm.cost[~inside]).all()
    assert np.nanmin(cm.cost) == 0.0 and np.nanmax(cm.cost) == pytest.approx(1.0)
    assert np.isfinite(cm.elevation_m).all() and np.isfinite(cm.slope_deg).all()
    xs, ys = cm.grid.cell_centres()
    r = np.hypot(xs[None, :], ys[:, None])
    assert np.isnan(cm.cost[r > REGION.radius_m + 1e-6]).all()


def test_cost_follows_the_papers_formula(tmp_path):
    """Recompute C = w_s s + w_z z + P[z extreme] from the elevation band with an independent gradient."""
    dem = write_dem(tmp_path / "hills.tif", hills)
    p = CostParams(w_s=1.0, w_z=0.5, penalty=10.0, z_high=0.9, z_low=0.1)
    cm = build_costmap([dem], REGION, 4.0, p)
    inside = inside_circle(cm.grid, REGION.radius_m)
    e = cm.elevation_m.astype(np.float64)
    lo, hi = e[inside].min(), e[inside].max()
    z = (e - lo) / (hi - lo)
    # differences by hand: central inside, one-sided on the array edges
    h = 4.0
    dzdx = np.empty_like(z)
    dzdy = np.empty_like(z)
    dzdx[:, 1:-1] = (z[:, 2:] - z[:, :-2]) / (2 * h)
    dzdx[:, 0], dzdx[:, -1] = (z[:, 1] - z[:, 0]) / h, (z[:, -1] - z[:, -2]) / h
    dzdy[1:-1] = (z[:-2] - z[2:]) / (2 * h)  # rows run south
    dzdy[0], dzdy[-1] = (z[0] - z[1]) / h, (z[-2] - z[-1]) / h
    s = np.hypot(dzdx, dzdy) * 2 * REGION.radius_m
    extreme = (z > 0.9) | (z < 0.1)
    c = 1.0 * s + 0.5 * z + 10.0 * extreme
    expected = (c - c[inside].min()) / (c[inside].max() - c[inside].min())
    np.testing.assert_allclose(cm.cost[inside], expected[inside], atol=2e-5)
    pen, m = extreme & inside, inside
    # the penalty shows: every penalised cell costs more than every unpenalised one here
    assert pen.any() and cm.cost[pen].min() > cm.cost[m & ~pen].max()


def test_max_slope_marks_steep_cells_not_traversable(tmp_path):
    dem = write_dem(tmp_path / "hills.tif", hills)
    cm = build_costmap([dem], REGION, 4.0, CostParams(max_slope_deg=4.0))
    inside = inside_circle(cm.grid, REGION.radius_m)
    steep = cm.slope_deg > 4.0
    assert steep[inside].any() and (~steep)[inside].any()
    assert np.isnan(cm.cost[inside & steep]).all()
    assert np.isfinite(cm.cost[inside & ~steep]).all()
    assert np.nanmin(cm.cost) == 0.0 and np.nanmax(cm.cost) == pytest.approx(1.0)


def test_everything_too_steep_is_an_error(tmp_path):
    dem = write_dem(tmp_path / "plane.tif", plane(20.0))
    with pytest.raises(DemError, match="max slope"):
        build_costmap([dem], REGION, 8.0, CostParams(max_slope_deg=5.0))


def test_flat_terrain_costs_zero(tmp_path):
    dem = write_dem(tmp_path / "flat.tif", lambda x, y: np.full_like(x, 42.0))
    cm = build_costmap([dem], REGION, 8.0)
    assert np.nanmax(cm.cost) == 0.0 and np.allclose(cm.elevation_m, 42.0)


@pytest.mark.parametrize("kw", [dict(w_s=-1.0), dict(z_low=0.6, z_high=0.4), dict(max_slope_deg=95.0),
                                dict(interpolation="nearest")])
def test_bad_parameters(kw):
    with pytest.raises(DemError):
        CostParams(**kw).validate()


@pytest.mark.parametrize("step_deg", [1 / 3600, 3 / 3600])
def test_elevation_is_georeferenced_to_the_map_frame(tmp_path, step_deg):
    """elevation_m at each cell centre equals the source surface evaluated at that map x, y."""
    dem = write_dem(tmp_path / "hills.tif", hills, step_deg=step_deg)
    cm = build_costmap([dem], REGION, 4.0)
    xs, ys = cm.grid.cell_centres()
    err = np.abs(cm.elevation_m - hills(xs[None, :], ys[:, None]))
    assert np.median(err) < 0.05 * (step_deg * 3600) ** 2 and err.max() < 0.5 * (step_deg * 3600) ** 2
