# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The few numbers an observer needs from a serialized ``nav_msgs/Odometry``, without rclpy.

A node that only watches the loop (path_visualizer, viewer) subscribes with ``raw=True`` and
reads the stamp, the frames, the pose and the planar twist straight from the CDR bytes:
rclpy's full deserialisation of an Odometry (two 36-element covariances) costs about 15
times as much (measured: 200-300 us against 14-17 us), and in an in-process bringup every
microsecond of a callback is a microsecond of each control step.

The layout is the OMG CDR (XCDR1) one that ROS 2's rmw implementations write: a 4-byte
encapsulation header (its second byte says the byte order), then the fields in order, each
aligned to its own size relative to the end of that header; strings are a ``uint32`` length
(with the terminating NUL) and the bytes. ``test_path_visualizer.py`` checks the parser
against ``rclpy.serialization.serialize_message``.
"""

import struct
from typing import NamedTuple


class OdometryView(NamedTuple):
    """What :func:`odometry_from_cdr` reads: stamp [ns], frames, pose, planar twist."""

    stamp_ns: int
    frame_id: str
    child_frame_id: str
    position: tuple     # (x, y, z) [m]
    orientation: tuple  # quaternion (x, y, z, w)
    twist: tuple        # (v, w): twist.linear.x [m/s], twist.angular.z [rad/s]


class _Cursor:
    def __init__(self, data):
        if len(data) < 4:
            raise ValueError('no CDR encapsulation header')
        self.data = data
        self.order = '<' if data[1] & 1 else '>'
        self.pos = 4

    def align(self, n):
        rel = self.pos - 4
        self.pos += (-rel) % n

    def unpack(self, fmt, size, align):
        self.align(align)
        end = self.pos + size
        if end > len(self.data):
            raise ValueError('CDR data ends inside a field')
        values = struct.unpack_from(self.order + fmt, self.data, self.pos)
        self.pos = end
        return values

    def string(self):
        (length,) = self.unpack('I', 4, 4)
        end = self.pos + length
        if length == 0 or end > len(self.data):
            raise ValueError('CDR string runs past the data')
        text = bytes(self.data[self.pos:end - 1]).decode('utf-8')
        self.pos = end
        return text


def odometry_from_cdr(data):
    """
    Return the :class:`OdometryView` of the CDR bytes of a ``nav_msgs/Odometry``.

    :raises ValueError: the bytes are too short or a string is malformed.
    """
    c = _Cursor(data)
    sec, nanosec = c.unpack('iI', 8, 4)
    frame_id = c.string()
    child_frame_id = c.string()
    pose = c.unpack('7d', 56, 8)
    c.pos += 36 * 8  # pose.covariance (aligned: 7 doubles follow an aligned start)
    twist = c.unpack('6d', 48, 8)
    return OdometryView(sec * 1_000_000_000 + nanosec, frame_id, child_frame_id, pose[:3],
                        pose[3:], (twist[0], twist[5]))
