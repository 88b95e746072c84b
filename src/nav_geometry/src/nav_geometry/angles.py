"""Angles (ROS-free): wrapping, and the yaw and tilt of a unit quaternion (x, y, z, w; ROS order).

The one quaternion-to-yaw of the Python packages: the controller's node (path_adjuster), the simulator
(nanuk_sim) and the trial recorder (nanuk_evaluation) all read a heading from a quaternion here.
"""
from __future__ import annotations

import math


def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi) (rad)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, about world z, in (-pi, pi]) of the unit quaternion (x, y, z, w): the heading of the
    body x axis projected on the horizontal plane (the z-y-x Euler yaw)."""
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def tilt_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Angle (rad, in [0, pi]) between the body z axis of the unit quaternion (x, y, z, w) and world z."""
    return math.acos(min(1.0, max(-1.0, 1 - 2 * (x * x + y * y))))
