# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Message <-> number conversions of the nodes, the player and the report.

Plain functions of message objects: importable and usable without ``rclpy.init()`` or a
ROS graph (the message classes are plain Python), so that they are tested directly.
"""

import math

from builtin_interfaces.msg import Time

from ..core.frames import quaternion_to_yaw, yaw_to_quaternion

NS_PER_S = 1_000_000_000


def stamp_ns(stamp):
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns):
    """Return integer nanoseconds as a ``builtin_interfaces/Time``."""
    return Time(sec=int(ns // NS_PER_S), nanosec=int(ns % NS_PER_S))


def set_stamp(stamp, ns):
    """Set a ``builtin_interfaces/Time`` in place to integer nanoseconds; return it."""
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)
    return stamp


def finite(*values):
    """Whether every value is a finite float."""
    return all(math.isfinite(v) for v in values)


def odom_to_tuple(msg):
    """Return ``((x, y, yaw), (v, w))`` of a ``nav_msgs/Odometry``."""
    p = msg.pose.pose.position
    q = msg.pose.pose.orientation
    t = msg.twist.twist
    return (p.x, p.y, quaternion_to_yaw(q.x, q.y, q.z, q.w)), (t.linear.x, t.angular.z)


def view_to_tuple(view):
    """:func:`odom_to_tuple` of a :class:`~.cdr.OdometryView`: ``((x, y, yaw), (v, w))``."""
    p, q = view.position, view.orientation
    return (p[0], p[1], quaternion_to_yaw(q[0], q[1], q[2], q[3])), \
        (view.linear[0], view.angular[2])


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
