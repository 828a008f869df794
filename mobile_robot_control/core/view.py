# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
What a viewer draws: the path so far of a pose stream, and the robot and the reference cart.

:class:`Trail` keeps the planar poses ``(x, y, yaw)`` offered to it, each as an opaque item
made only when the pose is kept (the node keeps the message it will publish, so that a path
is not rebuilt pose by pose):
a pose is kept when it lies at least ``min_distance`` from the last kept one (0 keeps every
new pose), and only the newest ``max_poses`` are kept. A pose offered again with the stamp of
the last one (a lockstep plant re-sent its state) is not kept twice; a stamp older than the
last one (a new run, a bag played again) starts the trail afresh.

:func:`robot_shapes` and :func:`cart_shapes` give the boxes, cylinders and arrows that show
the robot (its size from the wheel radius ``r`` and the half axle ``R`` of eq. 12's ``Bbar``)
and the reference cart, as plain numbers: the nodes turn them into
``visualization_msgs/Marker`` or Foxglove scene primitives.
"""

from collections import deque
import math
from typing import NamedTuple

from .frames import yaw_to_quaternion

ROBOT_COLOR = (0.15, 0.35, 0.85, 0.9)
WHEEL_COLOR = (0.1, 0.1, 0.1, 1.0)
HEADING_COLOR = (0.9, 0.9, 0.9, 1.0)
CART_COLOR = (1.0, 0.55, 0.0, 0.9)


class Trail:
    """
    A bounded, distance-thinned list of poses: ``items`` in the order they were kept.

    :param min_distance: least distance [m] between two kept poses (0: every pose).
    :param max_poses: the number of newest poses kept (older ones are dropped).
    """

    def __init__(self, min_distance=0.0, max_poses=10000):
        if not min_distance >= 0.0 or not math.isfinite(min_distance):
            raise ValueError(f'min_distance must be finite and >= 0, got {min_distance}')
        if int(max_poses) < 1:
            raise ValueError(f'max_poses must be >= 1, got {max_poses}')
        self.min_distance = float(min_distance)
        self.items = deque(maxlen=int(max_poses))
        self.last = None          # (x, y, yaw) of the last pose offered
        self.last_kept = None     # (x, y) of the last pose kept
        self._last_stamp = None
        self.offered = 0
        self.version = 0          # grows with every change of ``items``

    @property
    def max_poses(self):
        """Return the number of newest poses kept."""
        return self.items.maxlen

    def set_limits(self, min_distance, max_poses):
        """Change the thinning distance and the bound; the newest poses are kept."""
        if int(max_poses) != self.items.maxlen:
            self.items = deque(self.items, maxlen=int(max_poses))
            self.version += 1
        self.min_distance = float(min_distance)

    def offer(self, stamp_ns, pose, make_item):
        """
        Offer the pose ``(x, y, yaw)`` stamped ``stamp_ns``; ``make_item()`` makes its item.

        Return whether it was kept (only then is ``make_item`` called). Every offer updates
        :attr:`last` (the newest pose, which a marker shows), kept or not.
        """
        self.offered += 1
        if self._last_stamp is not None and stamp_ns < self._last_stamp:
            self.clear()
        self.last = tuple(float(v) for v in pose)
        if stamp_ns == self._last_stamp:
            return False
        self._last_stamp = stamp_ns
        x, y = self.last[0], self.last[1]
        if self.last_kept is not None and self.min_distance > 0.0 and \
                math.hypot(x - self.last_kept[0], y - self.last_kept[1]) < self.min_distance:
            return False
        self.items.append(make_item())
        self.last_kept = (x, y)
        self.version += 1
        return True

    def clear(self):
        """Forget every pose (a new run, or time jumped back)."""
        self.items.clear()
        self.last = self.last_kept = self._last_stamp = None
        self.version += 1


class Shape(NamedTuple):
    """
    One primitive of a drawing.

    ``kind`` (``'cube'``, ``'cylinder'`` or ``'arrow'``), centre ``position``
    ``(x, y, z)`` [m] (an arrow's tail), ``orientation`` quaternion ``(x, y, z, w)``, ``size``
    ``(x, y, z)`` [m] (a cylinder's axis is its z; an arrow points along its x, its length),
    ``color`` ``(r, g, b, a)`` in [0, 1].
    """

    kind: str
    position: tuple
    orientation: tuple
    size: tuple
    color: tuple


def _wheel_orientation(yaw):
    """Return the quaternion of a wheel: yaw about z, then its axis (z) turned onto y."""
    sz, cz = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    s, c = math.sin(math.pi / 4.0), math.cos(math.pi / 4.0)  # roll by pi/2
    return (cz * s, sz * s, sz * c, cz * c)


def robot_shapes(pose, wheel_radius, half_axle_length):
    """
    Return the shapes of the robot at the ``base_link`` pose ``(x, y, yaw)``.

    A body box ``2R`` long and ``1.6R`` wide, the two wheels (radius ``r``) at ``+-R`` from
    the axle midpoint, and an arrow along the heading; ``r, R`` as in eq. 12's ``Bbar``.
    """
    x, y, yaw = (float(v) for v in pose)
    r, R = float(wheel_radius), float(half_axle_length)
    q = yaw_to_quaternion(yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    shapes = [Shape('cube', (x, y, r), q, (2.0 * R, 1.6 * R, r), ROBOT_COLOR)]
    for side in (-1.0, 1.0):  # right, left
        shapes.append(Shape('cylinder', (x - side * R * s, y + side * R * c, r),
                            _wheel_orientation(yaw), (2.0 * r, 2.0 * r, 0.25 * R),
                            WHEEL_COLOR))
    shapes.append(Shape('arrow', (x, y, 1.6 * r), q, (1.5 * R, 0.15 * R, 0.15 * R),
                        HEADING_COLOR))
    return shapes


def cart_shapes(pose, half_axle_length):
    """Return the shapes of the reference cart at ``(x, y, yaw)``: an arrow on a small box."""
    x, y, yaw = (float(v) for v in pose)
    R = float(half_axle_length)
    q = yaw_to_quaternion(yaw)
    return [Shape('arrow', (x, y, 0.1 * R), q, (2.0 * R, 0.3 * R, 0.3 * R), CART_COLOR),
            Shape('cube', (x, y, 0.1 * R), q, (0.5 * R, 0.5 * R, 0.2 * R), CART_COLOR)]
