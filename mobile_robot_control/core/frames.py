# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Planar frame helpers (REP 103): yaw <-> quaternion about z."""

import math


def yaw_to_quaternion(yaw, xp=math):
    """Return ``(x, y, z, w)`` of a rotation by ``yaw`` [rad] about z."""
    return 0.0, 0.0, xp.sin(0.5 * yaw), xp.cos(0.5 * yaw)


def quaternion_to_yaw(x, y, z, w, xp=math):
    """Return the yaw [rad] in ``(-pi, pi]`` of a quaternion (its z-rotation part)."""
    return xp.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def through_quaternion(yaw, xp=math):
    """
    Return ``yaw`` after the round trip a message makes, so offline runs match ROS ones.

    With ``xp=numpy``, ``yaw`` may be an array (the batch simulator's robots).
    """
    return quaternion_to_yaw(*yaw_to_quaternion(yaw, xp), xp=xp)
