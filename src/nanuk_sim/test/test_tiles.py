"""The tiled world (nanuk_sim.tiles, world.TileStreamer, lidar.TileCaster): a bundle route too big for one raster."""
import math

import numpy as np
import pytest
from scipy import ndimage
from test_bundle import write_bundle

from nanuk_sim import outcomes
from nanuk_sim.lidar import EmbreeCaster, LidarParams, TileCaster
from nanuk_sim.procedural import CourseParams
from nanuk_sim.sources import BundleCropParams, make_terrain
from nanuk_sim.terrain import Terrain
from nanuk_sim.tiles import TiledTerrain
from nanuk_sim.world import HAZARD_ENTERED, SimParams, Simulation

PATH = [(-250.0, -120.0), (-100.0, -40.0), (150.0, 60.0), (260.0, 200.0)]   # ~500 m, bent


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    return write_bundle(tmp_path_factory.mktemp("tiles") / "b", path=PATH)


def tiled(bundle, seed=3, length=300.0, **kw) -> TiledTerrain:
    crop = BundleCropParams(tiled="on", tile_m=12.8, load_radius_m=20.0, **kw)
    t = make_terrain(f"bundle:{bundle}", seed, CourseParams(course_length_m=length), crop)
    assert isinstance(t, TiledTerrain)
    return t


def test_small_crops_stay_one_raster(bundle):
    course = CourseParams(course_length_m=40.0)
    auto = make_terrain(f"bundle:{bundle}", 3, course)
    off = make_terrain(f"bundle:{bundle}", 3, course, BundleCropParams(tiled="off"))
    assert isinstance(auto, Terrain)
    assert auto.height.tobytes() == off.height.tobytes() and auto.hazard.tobytes() == off.hazard.tobytes()


def test_big_crops_are_tiled_and_bad_modes_refused(bundle):
    t = make_terrain(f"bundle:{bundle}", 3, CourseParams(course_length_m=400.0))
    assert isinstance(t, TiledTerrain) and t.rows * t.cols > 4e6
    with pytest.raises(Exception, match="too big"):
        make_terrain(f"bundle:{bundle}", 3, CourseParams(course_length_m=400.0), BundleCropParams(tiled="off"))
    with pytest.raises(ValueError, match="tiled must be one of"):
        make_terrain(f"bundle:{bundle}", 3, CourseParams(course_length_m=40.0), BundleCropParams(tiled="maybe"))


def test_heights_match_the_dem_spline_and_are_continuous_at_seams(bundle):
    """Without roughness and hazards a tile's heights are the DEM's cubic spline at its cell centres: the
    oracle is scipy's map_coordinates on the whole source raster; a tile's last row / column (its shared
    edge) equals its neighbour's first."""
    import rasterio
    t = tiled(bundle, roughness_m=0.0, hazards_per_100m=0.0, dem_slope_hazard=False)
    with rasterio.open(bundle / "costmap.tif") as ds:
        elev, tr = ds.read(1).astype(np.float64), ds.transform
    (i, j) = sorted(t.corridor)[len(t.corridor) // 2]
    for key in ((i, j), (i, j + 1), (i + 1, j)):
        tile = t.tile(*key)
        m = t.n + 1
        xs = t.x_west + (tile.c0 + np.arange(m) + 0.5) * t.resolution
        ys = t.y_north - (tile.r0 + np.arange(m) + 0.5) * t.resolution
        gx, gy = np.meshgrid(xs, ys)
        want = ndimage.map_coordinates(elev, [(tr.f - gy) / tr.a - 0.5, (gx - tr.c) / tr.a - 0.5], order=3,
                                       mode="nearest")
        np.testing.assert_allclose(tile.height, want, atol=2e-5)   # float32 heights of ~100 m
    a, east, south = t.tile(i, j), t.tile(i, j + 1), t.tile(i + 1, j)
    assert np.array_equal(a.height[:, -1], east.height[:, 0])
    assert np.array_equal(a.height[-1, :], south.height[0, :])


def test_tiles_equal_one_big_block_with_roughness_and_hazards(bundle):
    """Every layer of a tile (heights with roughness and stamped hazards, mask, labels) is the same as that
    part of one raster computed over 2 x 2 tiles: the tiles have no seam."""
    t = tiled(bundle, hazards_per_100m=12.0)
    n = t.n
    # a 2 x 2 block of corridor tiles holding a stamped hazard
    spec = t.specs[len(t.specs) // 2]
    r, c, _ = t.to_cell(spec["x"], spec["y"])
    i, j = int(r) // n, int(c) // n
    h, hz, lab = t.block(i * n, j * n, 2 * n + 1, 2 * n + 1)
    assert (lab > 0).any(), "the block holds a stamped hazard"
    for di in (0, 1):
        for dj in (0, 1):
            tile = t.tile(i + di, j + dj)
            np.testing.assert_array_equal(tile.height, h[di * n:di * n + n + 1, dj * n:dj * n + n + 1].astype(np.float32))
            np.testing.assert_array_equal(tile.hazard, hz[di * n:di * n + n, dj * n:dj * n + n])
            part = lab[di * n:di * n + n, dj * n:dj * n + n]
            np.testing.assert_array_equal(tile.labels[part > 0], part[part > 0])


def test_hazards_per_100m_reproducible_and_independent_of_course_length(bundle):
    a = tiled(bundle, length=300.0, hazards_per_100m=5.0)
    b = tiled(bundle, length=480.0, hazards_per_100m=5.0)
    inner = [s for s in a.specs if s["s_m"] < 250.0]
    assert inner == [s for s in b.specs if s["s_m"] < 250.0]
    assert len(b.specs) >= 0.5 * 5.0 * 4.8   # drops: too near another one's reach, or the course's ends
    assert b.info["hazards_per_100m_placed"] == pytest.approx(len(b.specs) / 4.8)
    assert {s["family"] for s in b.specs} == {"pit", "bump", "trench", "side_slope"}
    assert tiled(bundle, length=300.0, hazards_per_100m=5.0).specs == a.specs


def _rays_over_seam(t, i, j, k=400, seed=0):
    """Rays from 2 m above the ground near the corner of tiles (i, j) and (i+1, j+1), down at 5-40 deg."""
    rng = np.random.default_rng(seed)
    xw, ys, xe, yn = t.tile_box(i, j)
    corner = np.array([xe, ys])
    frm = np.column_stack([corner + rng.uniform(-4, 4, (k, 2)), np.zeros(k)])
    frm[:, 2] = t.height_at(frm[:, 0], frm[:, 1]) + 2.0
    az, el = rng.uniform(0, 2 * np.pi, k), np.radians(rng.uniform(5, 40, k))
    dirs = np.column_stack([np.cos(az) * np.cos(el), np.sin(az) * np.cos(el), -np.sin(el)])
    return frm, dirs, np.full(k, 30.0)


def test_ray_cast_across_a_seam_equals_one_raster(bundle):
    """The same rays on the 2 x 2 tiles (one Embree scene each, lidar.TileCaster) and on one mesh of the
    same cells (Terrain.mesh): the same hits, to float32 precision."""
    t = tiled(bundle, hazards_per_100m=12.0)
    n = t.n
    i, j = sorted(t.corridor)[len(t.corridor) // 2]
    h, hz, _ = t.block(i * n, j * n, 2 * n + 1, 2 * n + 1)
    big = Terrain(h.astype(np.float32), hz, t.resolution, t.x_west + j * n * t.resolution,
                  t.y_north - i * n * t.resolution)
    one = EmbreeCaster()
    one.load(*big.mesh())
    tiles = TileCaster(LidarParams(backend="embree"))
    tiles.set_tiles({(a, b): (lambda a=a, b=b: t.tile_mesh(t.tile(a, b))) for a in (i, i + 1) for b in (j, j + 1)})
    frm, dirs, length = _rays_over_seam(t, i, j)
    d1, n1 = one.cast(frm, dirs, length)
    d2, n2 = tiles.cast(frm, dirs, length)
    hit = np.isfinite(d1)
    assert hit.mean() > 0.5   # the rest leave the 2 x 2 tiles
    assert np.array_equal(hit, np.isfinite(d2))
    np.testing.assert_allclose(d2[hit], d1[hit], atol=2e-4)
    np.testing.assert_allclose(n2[hit], n1[hit], atol=2e-3)


def _expected_loaded(t, x, y):
    s = t.n * t.resolution
    out = set()
    for (i, j) in t.corridor:
        xw, ys, xe, yn = t.tile_box(i, j)
        if math.hypot(max(xw - x, 0, x - xe), max(ys - y, 0, y - yn)) <= t.settings.load_radius_m:
            out.add((i, j))
    assert s > 0
    return out


def test_streamer_loads_the_tiles_near_the_vehicle_and_drops_the_rest(bundle):
    t = tiled(bundle)
    sim = Simulation(SimParams(lidar=LidarParams(backend="embree")))
    try:
        sim.load(t, t.start, t.goal, 3)
        assert sim.tiles.loaded() == _expected_loaded(t, *t.start[:2])
        near_start = sim.tiles.loaded()
        # 150 m on: what is loaded is what is near there; the start's tiles are gone
        x, y = t.route[0] + (t.route[1] - t.route[0]) * 0.9
        sim.reset_vehicle((float(x), float(y), t.start[2]))
        sim._stream_tiles(float(x), float(y))
        want = _expected_loaded(t, x, y)
        loaded = sim.tiles.loaded()
        assert want <= loaded and not (near_start & loaded - want)
        assert set(sim.caster.tiles) == loaded
        # the physics window under the vehicle is the terrain there (ray test in the physics client)
        pb = sim.pb
        for dx, dy in ((2.5, 0.0), (5.3, -4.1), (-6.0, 6.0)):   # beside the vehicle (its body would be hit)
            hit = pb.rayTest([x + dx, y + dy, 500.0], [x + dx, y + dy, -500.0], physicsClientId=sim.phys)[0]
            assert hit[0] == sim.tiles.ground
            assert hit[3][2] == pytest.approx(float(t.height_at(x + dx, y + dy)[0]), abs=2e-3)
        # scans hit the loaded ground
        pts, _, _ = sim.scan()
        assert len(pts) > 1000
        assert t.cached_tiles() <= t.settings.cache_tiles
    finally:
        sim.close()


def test_hazard_entered_on_a_far_tile_is_reported(bundle):
    """A vehicle put on a stamped hazard 200 m along the route (another tile than the start's) reports
    HAZARD_ENTERED with that hazard's global id, and outcomes.hazards_touched finds the same label."""
    t = tiled(bundle, hazards_per_100m=6.0, families="pit")
    spec = next(s for s in t.specs if s["s_m"] > 200.0)
    r, c, _ = t.to_cell(spec["x"], spec["y"])
    assert (int(r) // t.n, int(c) // t.n) != tuple(v // t.n for v in t.to_cell(*t.start[:2])[:2])
    label = t.specs.index(spec) + 1
    sim = Simulation(SimParams(lidar=LidarParams(backend="embree")))
    try:
        sim.load(t, t.start, t.goal, 3)
        sim.reset_vehicle((spec["x"], spec["y"], 0.0))
        sim.take_events()
        for _ in range(10):
            sim.step()
        events = [e for e in sim.take_events() if e.type == HAZARD_ENTERED]
        assert f"hazard {label}" in [e.detail for e in events]
        labels, n = t.hazard_labels()
        assert n == len(t.specs)
        assert label in outcomes.hazards_touched(t, labels, [spec["x"]], [spec["y"]], [0.0], 0.98, 0.669)
    finally:
        sim.close()


def test_keep_clear_points_have_no_hazard_near_them_and_the_rest_are_the_same(bundle):
    """A mission's waypoints (~bundle/keep_clear) are kept clear as the start and goal are: the hazards within
    clear_radius_m plus their reach of a point are dropped, every other one stays (the same draws)."""
    from nanuk_sim.tiles import keep_clear_points, spec_reach
    plain = tiled(bundle, hazards_per_100m=8.0)
    near = plain.specs[len(plain.specs) // 2]
    kept = tiled(bundle, hazards_per_100m=8.0, keep_clear=f"{near['x']:.3f},{near['y']:.3f}; 1e4,1e4")
    radius = plain.course.clear_radius_m
    dropped = [s for s in plain.specs if math.hypot(s["x"] - near["x"], s["y"] - near["y"]) < radius + spec_reach(s)]
    assert near in dropped and near not in kept.specs
    assert kept.specs == [s for s in plain.specs if s not in dropped]
    assert keep_clear_points(" 1,2 ;3.5,-4;") == [(1.0, 2.0), (3.5, -4.0)]
    with pytest.raises(ValueError, match="keep_clear point '1' is not X,Y"):
        keep_clear_points("1")
