"""The controller: eq. 13 with the dead band, eq. 14's clamp, the heading term, speed and goal."""
import math

import pytest

from path_adjuster.control import (ControllerParams, PathFollower, clamp, cross_track_omega,
                                   goal_speed)
from nav_geometry.polyline import Polyline


def follower(**overrides) -> PathFollower:
    f = PathFollower(ControllerParams(**overrides))
    f.set_path(Polyline([(0, 0), (40, 0)]))
    return f


def test_dead_band_and_eq13():
    assert cross_track_omega(0.04, k_p=1.0, dead_band=0.05) == 0.0
    assert cross_track_omega(-0.04, k_p=1.0, dead_band=0.05) == 0.0
    assert cross_track_omega(0.06, k_p=2.0, dead_band=0.05) == pytest.approx(2.0 * math.atan(0.06))
    assert cross_track_omega(-3.0, k_p=0.5, dead_band=0.05) == pytest.approx(0.5 * math.atan(-3.0))


def test_clamp_eq14():
    assert clamp(3.0, 0.8) == 0.8
    assert clamp(-3.0, 0.8) == -0.8
    assert clamp(0.3, 0.8) == 0.3


def test_unclamped_step_by_hand():
    cmd, state = follower().update(0.0, -0.1, 0.0)
    w_cross = 0.8 * math.atan(0.1)
    w_heading = 1.5 * math.atan2(0.1, 2.0)       # look-ahead point (2, 0)
    assert state.cross_track == pytest.approx(0.1)
    assert state.omega_cross == pytest.approx(w_cross)
    assert state.omega_heading == pytest.approx(w_heading)
    assert cmd.angular == pytest.approx(w_cross + w_heading)
    assert cmd.linear == pytest.approx(0.8)


def test_large_error_clamped_both_sides():
    assert follower().update(5.0, -3.0, 0.0)[0].angular == pytest.approx(0.8)
    assert follower().update(5.0, 3.0, 0.0)[0].angular == pytest.approx(-0.8)


def test_lookahead_clamped_at_path_end():
    _, state = follower(lookahead=5.0).update(38.0, 1.0, 0.0)
    assert state.heading_error == pytest.approx(math.atan2(-1.0, 2.0))


def test_turn_in_place_when_facing_away():
    cmd, state = follower().update(1.0, 0.0, math.pi * 0.9)
    assert cmd.linear == 0.0 and abs(state.heading_error) > 1.2
    assert cmd.angular == pytest.approx(-0.8)   # shortest way round: clockwise


def test_slow_down_and_goal_latch():
    p = ControllerParams()
    assert goal_speed(10.0, p) == pytest.approx(0.8)
    assert goal_speed(1.5, p) == pytest.approx(0.4)
    assert goal_speed(0.1, p) == pytest.approx(0.8 * 0.2)
    f = follower()
    assert not f.update(39.7, 0.0, 0.0)[1].goal_reached     # 0.3 m short: outside the 0.25 m radius
    cmd, state = f.update(39.8, 0.0, 0.0)
    assert state.goal_reached and cmd.linear == 0.0 and cmd.angular == 0.0
    cmd, state = f.update(37.0, 1.0, 0.0)        # pushed away afterwards: stays stopped
    assert state.goal_reached and cmd.linear == 0.0
    f.set_path(Polyline([(0, 0), (80, 0)]))      # a new path clears the latch
    assert not f.update(37.0, 0.0, 0.0)[1].goal_reached


def test_goal_passed_beside_counts_within_pass_tolerance():
    # a vehicle that passes the goal 0.4 m to its side never comes within 0.25 m; having passed it latches
    f = follower()
    assert not f.update(39.9, 0.4, 0.0)[1].goal_reached     # not yet past the end
    assert f.update(40.05, 0.4, 0.0)[1].goal_reached
    far = follower()                                         # passed 0.7 m beside: not reached, turns back
    cmd, state = far.update(40.05, 0.7, 0.0)
    assert not state.goal_reached and cmd.angular < 0.0
    assert follower().update(40.3, 0.0, math.pi)[1].goal_reached     # 0.3 m beyond the end, on the line


def test_closed_path_does_not_latch_at_its_start():
    # out and back: the end lies 0.3 m from the start, "beyond" it along the last segment; the vehicle at the
    # start has not driven the path, so only the radius (0.25 m) could end it
    f = PathFollower(ControllerParams())
    f.set_path(Polyline([(0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (0.0, 0.3)]))
    assert not f.update(0.0, 0.0, 0.0)[1].goal_reached


def test_single_point_path_reached_by_radius_only():
    f = PathFollower(ControllerParams())
    f.set_path(Polyline([(3.0, 0.0)]))
    assert not f.update(3.3, 0.0, 0.0)[1].goal_reached
    assert f.update(3.2, 0.0, 0.0)[1].goal_reached


def unicycle(f: PathFollower, y0: float, distance: float, dt: float = 0.05):
    """Integrate x' = v cos(psi), y' = v sin(psi), psi' = omega; returns the y history."""
    x, y, psi, ys = 0.0, y0, 0.0, []
    while x < distance:
        cmd, _ = f.update(x, y, psi)
        x += cmd.linear * math.cos(psi) * dt
        y += cmd.linear * math.sin(psi) * dt
        psi += cmd.angular * dt
        ys.append(y)
    return ys


def test_heading_term_converges_from_one_metre_off():
    ys = unicycle(follower(), y0=1.0, distance=30.0)
    assert abs(ys[-1]) < 0.05
    assert min(ys) > -0.3                         # overshoot below 30 % of the initial offset


def test_eq13_alone_oscillates():
    # the reason for the heading term: with k_heading = 0 the vehicle keeps crossing the path
    ys = unicycle(follower(k_heading=0.0, dead_band=0.0), y0=1.0, distance=30.0)
    tail = ys[len(ys) // 2:]
    assert max(tail) > 0.5 and min(tail) < -0.5


def test_bad_params_rejected_by_name():
    with pytest.raises(ValueError, match="linear_speed"):
        ControllerParams(linear_speed=0.0).validate()
    with pytest.raises(ValueError, match="min_speed_fraction"):
        ControllerParams(min_speed_fraction=1.5).validate()
    with pytest.raises(RuntimeError, match="set_path"):
        PathFollower(ControllerParams()).update(0, 0, 0)
