"""Angles: wrapping, and yaw and tilt of quaternions built from known rotations (independent of the code:
quaternions composed from axis-angle pairs)."""
import math

import numpy as np
import pytest

from nav_geometry.angles import tilt_of_quaternion, wrap_angle, yaw_of_quaternion


def axis_angle(axis, angle):
    """Unit quaternion (x, y, z, w) of a rotation by angle (rad) about axis."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return (*(a * math.sin(angle / 2)), math.cos(angle / 2))


def compose(q1, q2):
    """q1 * q2 (apply q2 first)."""
    x1, y1, z1, w1 = q1
    x2, y2, z2, w2 = q2
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)


@pytest.mark.parametrize("angle, wrapped", [(0.0, 0.0), (3 * math.pi / 2, -math.pi / 2),
                                             (-3 * math.pi / 2, math.pi / 2), (2 * math.pi, 0.0)])
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, 2.9, -3.1])
def test_yaw_of_a_rotation_about_z(yaw):
    assert yaw_of_quaternion(*axis_angle((0, 0, 1), yaw)) == pytest.approx(yaw)
    assert tilt_of_quaternion(*axis_angle((0, 0, 1), yaw)) == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("yaw, pitch, roll", [(0.7, 0.2, 0.0), (-2.0, 0.0, 0.3), (1.0, -0.4, 0.25)])
def test_yaw_is_the_heading_of_the_body_x_axis_and_tilt_its_z_from_vertical(yaw, pitch, roll):
    q = compose(axis_angle((0, 0, 1), yaw), compose(axis_angle((0, 1, 0), pitch), axis_angle((1, 0, 0), roll)))
    assert yaw_of_quaternion(*q) == pytest.approx(yaw)
    # body z in the world = R[:, 2]; its angle from vertical: cos(tilt) = cos(pitch) cos(roll)
    assert tilt_of_quaternion(*q) == pytest.approx(math.acos(math.cos(pitch) * math.cos(roll)))


def test_tilt_of_upside_down_is_pi():
    assert tilt_of_quaternion(*axis_angle((1, 0, 0), math.pi)) == pytest.approx(math.pi)
