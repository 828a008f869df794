# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Time stamps as integer nanoseconds, and as ROS's ``(sec, nanosec)`` pair.

Every stamp the package computes with is an ``int`` of nanoseconds (exact, and what rclpy's
clocks give); messages and bags carry the pair. The two conversions live here once, for the
nodes (``builtin_interfaces/Time``), the CDR codec, the bag reader and writer, and the
Foxglove viewer.

>>> split_ns(to_ns(12, 5))
(12, 5)
"""

NS_PER_S = 1_000_000_000


def to_ns(sec, nanosec):
    """Return ``sec`` s plus ``nanosec`` ns as integer nanoseconds."""
    return int(sec) * NS_PER_S + int(nanosec)


def split_ns(ns):
    """Return integer nanoseconds as ``(sec, nanosec)``, ``0 <= nanosec < 1e9``."""
    return divmod(int(ns), NS_PER_S)
