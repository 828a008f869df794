# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Message <-> number conversions of the nodes, the player and the report.

Plain functions of message objects: importable and usable without ``rclpy.init()`` or a
ROS graph (the message classes are plain Python), so that they are tested directly.
"""

import math

from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message

from ..bag.cdr import odometry_from_cdr
from ..core.frames import yaw_to_quaternion
from ..core.stamps import split_ns, to_ns


def stamp_ns(stamp):
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return to_ns(stamp.sec, stamp.nanosec)


def ns_to_stamp(ns):
    """Return integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = split_ns(ns)
    return Time(sec=sec, nanosec=nanosec)


def set_stamp(stamp, ns):
    """Set a ``builtin_interfaces/Time`` in place to integer nanoseconds; return it."""
    stamp.sec, stamp.nanosec = split_ns(ns)
    return stamp


def finite(*values):
    """Whether every value is a finite float."""
    return all(math.isfinite(v) for v in values)


def odom_to_tuple(msg):
    """
    Return ``((x, y, yaw), (v, w))`` of a ``nav_msgs/Odometry``.

    Through its CDR bytes and :class:`~..bag.cdr.OdometryView` (``pose2d``, ``twist``), the
    one reading of an odometry the nodes use.
    """
    view = odometry_from_cdr(serialize_message(msg))
    return view.pose2d, view.twist


def fill_odom(msg, stamp, pose, twist, frame_id, child_frame_id):
    """
    Fill a ``nav_msgs/Odometry`` with a planar pose ``(x, y, yaw)`` and twist ``(v, w)``.

    ``stamp`` is a ``builtin_interfaces/Time`` or integer nanoseconds (set in place: a node
    fills one message it keeps, rather than building one each step).
    """
    if isinstance(stamp, int):
        set_stamp(msg.header.stamp, stamp)
    else:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    p = msg.pose.pose.position
    p.x, p.y, p.z = float(pose[0]), float(pose[1]), 0.0
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = yaw_to_quaternion(pose[2])
    t = msg.twist.twist
    t.linear.x, t.angular.z = float(twist[0]), float(twist[1])
    return msg
