"""The steering parameters and decision fields added after the paper (side kept, flank, clearance width,
v_avoid, obstacle memory) through the Python binding: the scenarios of test_obstacle_steering.cpp, with
the values the C++ gtests assert, and each parameter shown to change the decision."""
import math

import numpy as np
import pytest

from lidar_local_corrector import core


def row(x: float, half: float, heights) -> np.ndarray:
    """Points on a row across the corridor at x (y from -half to +half) with the given heights [n, 3]."""
    h = np.asarray(heights, np.float32)
    y = np.zeros(1, np.float32) if len(h) == 1 else np.linspace(-half, half, len(h), dtype=np.float32)
    return np.c_[np.full(len(h), x, np.float32), y, h].astype(np.float32)


RIGHT_SKEWED = [-0.5] * 40 + [-0.2, 0.3, 0.4, 0.5, 0.6]  # S > 0: the paper turns left
LEFT_SKEWED = [0.5] * 40 + [0.2, -0.3, -0.4, -0.5, -0.6]   # S < 0: the paper turns right
NO_POINTS = np.zeros((0, 3), np.float32)
FLAT = core.SlopeReading()


def test_new_parameters_are_accepted_and_validated():
    core.ObstacleSteering(side_reset_time=2.0, avoid_corridor_margin=0.5, clearance_width=True, v_avoid=0.35)
    with pytest.raises(TypeError, match="accepted: .*avoid_corridor_margin.*clearance_width.*side_reset_time"):
        core.ObstacleSteering(side_reset=1.0)
    with pytest.raises(TypeError, match="wrong type"):
        core.ObstacleSteering(clearance_width="yes")


def test_side_reset_time_keeps_the_side_while_the_obstacle_persists():
    # As gtest KeptSideDoesNotFlipWhileTheObstaclePersists.
    kept = core.ObstacleSteering(side_reset_time=2.0)
    d = kept.decide(row(3.0, 0.5, RIGHT_SKEWED), FLAT, 10.0)
    assert d.side == 1 and not d.side_kept
    d = kept.decide(row(3.0, 0.5, LEFT_SKEWED), FLAT, 10.1)  # S flips sign on the next cloud
    assert d.S < -0.2 and d.skewed
    assert d.side == 1 and d.side_kept and d.omega > 0.0
    kept.decide(NO_POINTS, FLAT, 11.5)  # clear for 1.4 s < 2 s: still the same obstacle
    assert kept.decide(row(3.0, 0.5, LEFT_SKEWED), FLAT, 11.6).side == 1
    kept.decide(NO_POINTS, FLAT, 14.0)  # clear for 2.4 s > 2 s: a new obstacle next
    d = kept.decide(row(3.0, 0.5, LEFT_SKEWED), FLAT, 14.1)
    assert d.side == -1 and not d.side_kept
    # The paper's per-cloud rule (side_reset_time 0, the default) follows S at once.
    paper = core.ObstacleSteering()
    assert paper.decide(row(3.0, 0.5, RIGHT_SKEWED), FLAT, 10.0).side == 1
    d = paper.decide(row(3.0, 0.5, LEFT_SKEWED), FLAT, 10.1)
    assert d.side == -1 and not d.side_kept and d.omega < 0.0
    # reset() forgets the kept side.
    kept.decide(row(3.0, 0.5, RIGHT_SKEWED), FLAT, 20.0)
    kept.reset()
    assert kept.decide(row(3.0, 0.5, LEFT_SKEWED), FLAT, 20.1).side == -1


FLANK = np.array([[2.0, 1.0, -0.5], [2.1, 1.1, -0.5], [2.2, 1.0, -0.4],
                  [0.3, 1.1, -0.5], [0.2, 1.0, -0.6], [2.5, 1.1, -0.5]], np.float32)


def test_avoid_corridor_margin_holds_the_heading_beside_the_obstacle():
    # As gtest TheFlankKeepsTheOverrideWhileASideIsKept.
    s = core.ObstacleSteering(side_reset_time=2.0, avoid_corridor_margin=0.5, v_avoid=0.3)
    d = s.decide(FLANK, FLAT, 0.0)  # no side kept: the flank is ignored
    assert not d.obstacle and d.action == core.Action.NONE and d.half_width == pytest.approx(0.75)
    d = s.decide(row(3.0, 0.5, [-0.5] * 10), FLAT, 0.1)
    assert d.action == core.Action.AVOID and d.side == 1  # symmetric, equal sides: tie_side
    d = s.decide(FLANK, FLAT, 0.2)  # beside the vehicle now: hold heading, keep the override
    assert not d.obstacle and d.flank_points == 6 and d.half_width == pytest.approx(1.25)
    assert d.action == core.Action.AVOID and d.side == 1 and d.side_kept  # not ESCAPE at 0.2 m
    assert d.omega == 0.0 and d.v == pytest.approx(0.3)
    assert s.decide(NO_POINTS, FLAT, 2.1).action == core.Action.NONE
    assert s.decide(FLANK, FLAT, 4.5).action == core.Action.NONE  # clear 4.3 s > 2 s
    # Without the margin the same sequence hands control back as soon as the corridor is clear.
    s = core.ObstacleSteering(side_reset_time=2.0)
    s.decide(row(3.0, 0.5, [-0.5] * 10), FLAT, 0.1)
    d = s.decide(FLANK, FLAT, 0.2)
    assert d.action == core.Action.NONE and d.flank_points == 0 and d.half_width == pytest.approx(0.75)


def test_clearance_width_turns_hard_for_a_sliver_dead_ahead():
    # As gtest ClearanceWidthTurnsHardForASliverDeadAhead: 11 points at y in [-0.05, 0.05], 2 m ahead.
    i = np.arange(11)
    sliver = np.c_[np.full(11, 2.0), -0.05 + 0.01 * i, -0.5 + 0.02 * (i % 3)].astype(np.float32)
    d = core.ObstacleSteering(omega_base=1.0, omega_max=10.0).decide(sliver, FLAT, 0.0)
    assert d.y_min == pytest.approx(-0.05, abs=1e-6) and d.y_max == pytest.approx(0.05, abs=1e-6)
    assert d.W == pytest.approx(0.1, abs=1e-6) and d.W_turn == pytest.approx(d.W)
    assert d.theta_turn == pytest.approx(math.atan(0.1 / 2.0), abs=1e-5)
    d = core.ObstacleSteering(omega_base=1.0, omega_max=10.0, clearance_width=True).decide(sliver, FLAT, 0.0)
    # Hand-computed: either side must shift the vehicle edge past the sliver: 0.05 + 0.75 = 0.8 m.
    assert d.W == pytest.approx(0.1, abs=1e-6)
    assert d.W_turn == pytest.approx(0.8, abs=1e-5)
    assert d.theta_turn == pytest.approx(math.atan(0.8 / 2.0), abs=1e-5)
    assert abs(d.omega) == pytest.approx(math.atan(0.8 / 2.0), abs=1e-5)


@pytest.mark.parametrize("v_avoid", [0.2, 0.35])
def test_v_avoid_is_the_speed_while_avoiding(v_avoid):
    d = core.ObstacleSteering(v_avoid=v_avoid, v_nominal=0.5).decide(row(3.0, 0.5, RIGHT_SKEWED), FLAT, 0.0)
    assert d.action == core.Action.AVOID and d.v == pytest.approx(v_avoid)
    d = core.ObstacleSteering(v_avoid=v_avoid, v_nominal=0.5).decide(NO_POINTS, FLAT, 0.0)
    assert d.action == core.Action.NONE and d.v == pytest.approx(0.5)


def test_obstacle_memory_matches_the_cpp_test():
    # As gtest RemembersAPitAfterItLeavesTheCloud.
    memory = core.ObstacleMemory(duration=5.0, resolution=0.1)
    merged = memory.update(np.array([[3.04, -0.26, -0.4], [2.0, 0.0, 0.05]], np.float32), core.Pose2D(0, 0, 0), 0.0)
    assert merged.shape == (2, 3) and merged.dtype == np.float32  # the current points only
    assert memory.size(0.0) == 1  # |h| = 0.05 < min_height is not remembered
    merged = memory.update(NO_POINTS, core.Pose2D(2.0, 0.0, math.pi / 2), 1.0)
    assert merged.shape == (1, 3)
    np.testing.assert_allclose(merged[0], [-0.25, -1.05, -0.4], atol=1e-4)
    assert memory.update(NO_POINTS, core.Pose2D(2.0, 0.0, math.pi / 2), 5.5).shape == (0, 3)  # forgotten
    assert core.ObstacleMemory().update(FLANK, core.Pose2D(), 0.0).shape == FLANK.shape  # off by default
    with pytest.raises(ValueError, match="resolution"):
        core.ObstacleMemory(resolution=0.0)
    with pytest.raises(TypeError, match="unknown parameter 'seconds'"):
        core.ObstacleMemory(seconds=1.0)


def test_memory_keeps_a_pit_in_the_corridor_as_the_nodelet_does():
    """decide(memory.update(...)) is the nodelet's chain: a pit 1 m ahead that has left the cloud (the
    LiDAR's blind zone) still holds the avoidance with the memory, and is gone without it."""
    pit = np.c_[np.full(12, 1.5), np.linspace(-0.3, 0.3, 12), np.full(12, -0.4)].astype(np.float32)
    steering = {m: core.ObstacleSteering(side_reset_time=2.0) for m in ("memory", "none")}
    memory = core.ObstacleMemory(duration=2.0, radius=8.0, resolution=0.1, min_height=0.15)
    decisions = {}
    for t, (x, pts) in enumerate([(0.0, pit), (0.5, NO_POINTS)]):  # 0.5 m further on, the cloud is empty
        pose = core.Pose2D(x, 0.0, 0.0)
        decisions["memory"] = steering["memory"].decide(memory.update(pts, pose, 0.1 * t), FLAT, 0.1 * t)
        decisions["none"] = steering["none"].decide(pts, FLAT, 0.1 * t)
    assert decisions["memory"].obstacle and decisions["memory"].action != core.Action.NONE
    assert decisions["memory"].D == pytest.approx(1.0, abs=0.06)  # the remembered cell, 0.5 m closer
    assert not decisions["none"].obstacle and decisions["none"].action == core.Action.NONE
