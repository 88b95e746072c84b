"""core.LocalCorrector, the LocalCorrector nodelet's pipeline through the binding: the same decisions as
its parts chained by hand, the nodelet's parameter names, BLIND on inputs it cannot decide on, and the
obstacle memory driven by the pose given with each cloud."""
import math

import numpy as np
import pytest

from lidar_local_corrector import core, param_sets

FLAT = {"normal": (0.0, 0.0, 1.0), "offset": 0.0}


def pit_cloud(x: float, n: int = 12, depth: float = -0.4) -> np.ndarray:
    """n pit-floor points across the corridor at x, 'depth' below the plane z = 0, xyz [n, 3]."""
    return np.c_[np.full(n, x), np.linspace(-0.3, 0.3, n), np.full(n, depth)].astype(np.float32)


def core_params(param_set: str) -> dict:
    accepted = set(core.LocalCorrector().params())
    return {k: v for k, v in param_sets.load("local_corrector", param_set).items() if k in accepted}


@pytest.mark.parametrize("param_set", param_sets.SETS)
def test_decides_as_the_parts_chained_by_hand(param_set):
    params = core_params(param_set)
    corrector = core.LocalCorrector(**params)
    slope_keys = {"window_size", "k_warn", "k_crit", "min_warn_margin", "min_crit_margin", "min_samples",
                  "max_slope"}
    slope = core.SlopeMonitor(**{k: v for k, v in params.items() if k in slope_keys})
    steering = core.ObstacleSteering(**{k: v for k, v in params.items()
                                        if k not in slope_keys and not k.startswith("memory_")})
    memory = core.ObstacleMemory(duration=params["memory_duration_s"], radius=params["memory_radius_m"],
                                 resolution=params["memory_resolution_m"], min_height=params["min_obstacle_height"])
    rng = np.random.default_rng(0)
    for k in range(30):
        # A pit 0.1 m closer every cloud, on a plane 0.2 m below base_link tilted by a few mrad.
        xyz = pit_cloud(4.0 - 0.1 * k) + rng.normal(0.0, 0.01, (12, 3)).astype(np.float32)
        normal = np.array([0.003 * math.sin(k), 0.0, 1.0])
        plane = {"normal": tuple(normal), "offset": 0.2}
        pose = core.Pose2D(0.1 * k, 0.0, 0.0)
        got = corrector.decide(xyz, plane, pose, stamp=0.1 * k)
        unit = normal / np.linalg.norm(normal)
        xyh = np.c_[xyz[:, :2], xyz @ unit + 0.2 / np.linalg.norm(normal)].astype(np.float32)
        reading = slope.update(normal)
        expected = steering.decide(memory.update(xyh, pose, 0.1 * k), reading, 0.1 * k)
        assert got.status == core.CorrectorStatus.DECIDED and not got.blind
        assert got.slope.theta == pytest.approx(reading.theta, abs=1e-7)
        assert got.steering.action == expected.action and got.steering.side == expected.side, k
        assert got.steering.num_points == expected.num_points
        assert got.steering.omega == pytest.approx(expected.omega, abs=1e-5)
        assert got.steering.v == pytest.approx(expected.v)
        assert got.steering.D == pytest.approx(expected.D, abs=1e-5)
        np.testing.assert_allclose(corrector.points()[:12], xyh, atol=1e-5)


def test_takes_the_nodelets_parameter_names_and_refuses_others():
    corrector = core.LocalCorrector(memory_duration_s=5.0, memory_resolution_m=0.2, window_size=20)
    params = corrector.params()
    assert params["memory_duration_s"] == 5.0 and params["memory_resolution_m"] == 0.2
    assert params["window_size"] == 20 and params["lookahead_distance"] == 4.0
    with pytest.raises(TypeError, match="unknown parameter 'memory_duration'.*memory_duration_s"):
        core.LocalCorrector(memory_duration=5.0)
    with pytest.raises(ValueError, match="k_crit"):
        core.LocalCorrector(k_crit=0.5)   # < k_warn
    with pytest.raises(ValueError, match="resolution"):
        core.LocalCorrector(memory_resolution_m=0.0)


def test_inputs_it_cannot_decide_on_are_blind_with_the_reason():
    corrector = core.LocalCorrector()
    assert not corrector.decide(pit_cloud(2.0), FLAT).blind
    d = corrector.decide(pit_cloud(2.0), {"normal": (0.0, 0.0, 1.0), "offset": 0.0, "valid": False,
                                          "reason": "only 12 finite points"})
    assert d.blind and d.status == core.CorrectorStatus.NO_PLANE
    assert d.blind_reason == "no ground plane: only 12 finite points"
    assert d.slope.window_size == 1   # the last reading: the window did not change
    d = corrector.decide(np.zeros((0, 3), np.float32), {"normal": (0.0, 0.0, 0.0), "offset": 0.0})
    assert d.status == core.CorrectorStatus.BAD_NORMAL and "normal is zero" in d.blind_reason
    with pytest.raises(ValueError, match="'normal'.*'offset'"):
        corrector.decide(pit_cloud(2.0), {"normal": (0.0, 0.0, 1.0)})
    with pytest.raises(ValueError, match="2-D array"):
        corrector.decide(np.zeros(3, np.float32), FLAT)


def test_the_memory_needs_the_pose_of_each_cloud():
    corrector = core.LocalCorrector(memory_duration_s=2.0)
    assert corrector.decide(pit_cloud(1.5), FLAT, core.Pose2D(0.0, 0.0, 0.0), stamp=0.0).steering.obstacle
    empty = np.zeros((0, 3), np.float32)
    d = corrector.decide(empty, FLAT, core.Pose2D(0.5, 0.0, 0.0), stamp=0.1)   # left the cloud: remembered
    assert d.steering.obstacle and d.steering.D == pytest.approx(1.0, abs=0.06)
    assert corrector.points().shape[1] == 3 and len(corrector.points()) > 0
    assert not corrector.decide(empty, FLAT, None, stamp=0.2).steering.obstacle   # no pose: forgotten
    assert len(corrector.points()) == 0


def test_the_emergency_runs_on_the_decision_clock_not_the_stamp():
    corrector = core.LocalCorrector()
    steep = {"normal": (math.sin(0.6), 0.0, math.cos(0.6)), "offset": 0.0}
    empty = np.zeros((0, 3), np.float32)
    assert corrector.decide(empty, steep, stamp=50.0, now=1.0).steering.action == core.Action.EMERGENCY_HALT
    d = corrector.decide(empty, FLAT, stamp=0.0, now=2.5)
    assert d.steering.action == core.Action.EMERGENCY_BACKUP and d.steering.v == pytest.approx(-0.3)
    corrector.reset()
    assert corrector.decide(empty, FLAT, stamp=0.0, now=2.6).steering.action == core.Action.NONE
