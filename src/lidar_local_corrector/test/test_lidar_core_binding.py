"""The pybind11 module lidar_local_corrector.core against known planes and hand-computed steering values."""
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from lidar_local_corrector import core


def plane_scan(a: float, b: float, c: float, n_rings: int = 40, per_ring: int = 720, seed: int = 0):
    """Ring-pattern scan of z = a x + b y + c (radii 3..23 m) with 5 mm noise."""
    rng = np.random.default_rng(seed)
    r = np.repeat(np.linspace(3.0, 23.0, n_rings), per_ring)
    t = np.tile(np.linspace(0, 2 * np.pi, per_ring, endpoint=False), n_rings)
    x, y = r * np.cos(t), r * np.sin(t)
    return np.c_[x, y, a * x + b * y + c + rng.normal(0, 0.005, len(x))].astype(np.float32)


@pytest.mark.parametrize("mode", ["paper", "robust"])
@pytest.mark.parametrize("a,b,c", [(0.0, 0.0, -1.73), (0.05, 0.0, -1.5), (0.03, -0.06, 0.2)])
def test_known_planes(mode, a, b, c):
    pts = plane_scan(a, b, c)
    blocks = np.c_[np.random.default_rng(1).uniform(5, 8, (2000, 2)), np.full(2000, 0.0)]
    blocks[:, 2] = a * blocks[:, 0] + b * blocks[:, 1] + c + np.random.default_rng(2).uniform(0.5, 2.0, 2000)
    cloud = np.vstack([pts, blocks.astype(np.float32)])
    mask, plane = core.segment(cloud, mode=mode)
    assert plane["ok"], plane["reason"]
    expected = np.array([-a, -b, 1.0]) / math.sqrt(a * a + b * b + 1)
    np.testing.assert_allclose(plane["normal"], expected, atol=2e-3)
    assert plane["offset"] == pytest.approx(-c / math.sqrt(a * a + b * b + 1), abs=0.02)
    assert mask[:len(pts)].mean() > 0.98
    assert not mask[len(pts):].any()
    assert mask.dtype == np.bool_ and mask.shape == (len(cloud),)


def test_layouts_and_dtypes_give_the_same_mask():
    pts = plane_scan(0.02, 0.01, -1.0)
    ref, _ = core.segment(pts, mode="robust")
    wide = np.c_[pts, np.ones(len(pts), np.float32), np.arange(len(pts), dtype=np.float32)]
    np.testing.assert_array_equal(core.segment(wide, mode="robust")[0], ref)
    np.testing.assert_array_equal(core.segment(pts.astype(np.float64), mode="robust")[0], ref)
    np.testing.assert_array_equal(core.segment(np.asfortranarray(pts), mode="robust")[0], ref)


def test_nan_points_are_not_ground_and_keep_their_place():
    pts = plane_scan(0.0, 0.0, -1.7)
    pts[::97] = np.nan
    mask, plane = core.segment(pts, mode="paper")
    assert plane["num_invalid"] == len(pts[::97])
    assert not mask[::97].any()
    assert mask.sum() > 0.95 * (len(pts) - len(pts[::97]))


def test_bad_arguments_raise_clear_errors():
    pts = plane_scan(0.0, 0.0, -1.7)
    with pytest.raises(TypeError, match="unknown parameter 'nlpr'"):
        core.segment(pts, mode="paper", nlpr=3)
    with pytest.raises(ValueError, match="'paper' or 'robust'"):
        core.segment(pts, mode="fast")
    with pytest.raises(ValueError, match=r"\[n, k >= 3\]"):
        core.segment(pts[:, :2])
    with pytest.raises(ValueError, match="num_lpr"):
        core.segment(pts, num_lpr=0)
    mask, plane = core.segment(np.zeros((0, 3), np.float32))
    assert mask.shape == (0,) and not plane["ok"] and "min_points" in plane["reason"]


def test_params_reach_the_core():
    pts = plane_scan(0.0, 0.0, -1.7)
    pts[:, 2] += np.random.default_rng(5).uniform(-0.08, 0.08, len(pts))
    tight, _ = core.segment(pts, mode="paper", distance_threshold=0.02)
    loose, _ = core.segment(pts, mode="paper", distance_threshold=0.1)
    assert tight.mean() < 0.4 < 0.99 < loose.mean()


def test_the_sensor_origin_is_an_argument_of_each_call():
    """A scan of a sensor at (25, -10): robust centres its zones where segment() is told the sensor was,
    call by call on one segmenter; it is no parameter any more."""
    pts = plane_scan(0.0, 0.0, 0.0)
    blocks = np.c_[np.random.default_rng(3).uniform(5, 8, (2000, 2)), np.random.default_rng(4).uniform(0.5, 2, 2000)]
    t = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    body = np.c_[1.5 * np.cos(t), 1.5 * np.sin(t), np.zeros(500)]  # ground under the vehicle: within min_range
    cloud = np.vstack([pts, blocks, body]).astype(np.float32)
    moved = cloud + np.array([25.0, -10.0, 0.0], np.float32)
    seg = core.GroundSegmenter("robust", auto_origin=False)
    mask, plane = seg.segment(moved, sensor_origin=(25.0, -10.0))
    assert plane["ok"] and plane["origin"] == pytest.approx((25.0, -10.0))
    assert mask[:len(pts)].mean() > 0.98 and not mask[len(pts):].any()
    other_mask, other = seg.segment(moved)  # default: the sensor at the frame's origin, 27 m away
    assert other["origin"] == (0.0, 0.0) and other_mask[-500:].all()  # the vehicle's ring is ground there
    np.testing.assert_array_equal(seg.segment(moved, sensor_origin=np.array([25.0, -10.0]))[0], mask)
    np.testing.assert_array_equal(core.segment(moved, mode="robust", sensor_origin=(25.0, -10.0),
                                               auto_origin=False)[0], mask)
    with pytest.raises(TypeError, match="unknown parameter 'origin_x'"):
        core.GroundSegmenter("robust", origin_x=25.0)


def test_slope_monitor_binding():
    mon = core.SlopeMonitor(window_size=4, min_samples=1, min_warn_margin=0.0, min_crit_margin=0.0, max_slope=0.0)
    for theta in (0.1, 0.2, 0.3, 0.4, 0.5):
        r = mon.update(np.array([math.sin(theta), 0.0, math.cos(theta)]))
    assert r.mean == pytest.approx(0.35) and r.std == pytest.approx(math.sqrt(0.0125))
    assert r.state == core.SlopeState.WARN
    assert core.SlopeMonitor.slope_of(np.array([0.0, -math.sin(0.2), math.cos(0.2)])) == pytest.approx(0.2)


def test_steering_binding_turns_left_for_a_right_skewed_pit():
    h = np.r_[np.full(40, -0.5), [0.25, 0.3, 0.4, 0.5, 0.6]]
    pts = np.c_[np.full(len(h), 2.0), np.linspace(-0.5, 0.5, len(h)), h]
    d = core.ObstacleSteering(omega_base=0.5, omega_max=1.0).decide(pts, core.SlopeReading(), 0.0)
    s_oracle = 3 * (h.mean() - np.median(h)) / h.std()
    assert d.S == pytest.approx(s_oracle, rel=1e-4) and d.S > 0.2
    assert d.side == 1 and d.omega == pytest.approx(0.5 * math.atan(1.0 / 2.0))
    assert d.action == core.Action.AVOID


def test_refuses_an_interpreter_with_numpy_2():
    """pybind11 < 2.12 returns arrays with wrong strides under NumPy 2: the module must not load there."""
    others = {shutil.which(name) for name in ("python3", "python3.11", "python")} - {None, sys.executable}
    probe = "import numpy; print(numpy.__version__)"
    for exe in sorted(others):  # with this environment (devel/setup.bash's PYTHONPATH), as a user runs them
        version = subprocess.run([exe, "-c", probe], capture_output=True, text=True).stdout.strip()
        if not version.startswith("2"):
            continue
        tag = subprocess.run([exe, "-c", "import sys; print(sys.implementation.cache_tag)"],
                             capture_output=True, text=True).stdout.strip()
        if tag != sys.implementation.cache_tag:
            continue  # another Python version cannot load this build at all
        run = subprocess.run([exe, "-c", "from lidar_local_corrector import core"], capture_output=True, text=True)
        assert run.returncode != 0 and "does not support NumPy" in run.stderr, run.stderr[-500:]
        return
    pytest.skip("no other interpreter with NumPy 2 on this machine")


def test_nodelet_params_build_the_nodelets_segmenter():
    """segmenter_params() holds exactly GroundSegmenterParams fields (the binding rejects any other name)
    with the YAML's values; segment_times() times each call."""
    from lidar_local_corrector import param_sets
    from lidar_local_corrector.nodelet_params import WRAPPER_KEYS, segment_times, segmenter_params

    for name in param_sets.SETS:
        params = segmenter_params(param_set=name)
        raw = param_sets.load("ground_segmentation", name)
        assert set(params) == set(raw) - WRAPPER_KEYS and params["min_range"] == raw["min_range"]
        seg = core.GroundSegmenter(raw["mode"], auto_origin=False, **params)  # TypeError on a wrapper key
    waits = []
    times = segment_times(lambda: seg.segment(plane_scan(0.0, 0.0, 0.0)), 3, lambda: waits.append(1))
    assert len(times) == 3 and all(t > 0 for t in times) and len(waits) == 4
