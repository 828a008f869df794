# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Input hygiene of the loop's subscriptions: which messages a node uses, and when.

:class:`DropCounter` applies the rules every subscription shares (docs/interfaces.md, "Bad
input") and counts what it accepted and what it dropped, and why; :class:`StampSync` pairs
the inputs of one lockstep step by stamp. Plain Python: tested without ``rclpy.init()``.
"""

import math

from .conversions import stamp_ns

_isfinite = math.isfinite

# Magnitudes beyond these are not a robot's: such a message is dropped as absurd.
MAX_POSITION_M = 1e6
MAX_SPEED = 100.0          # m/s and rad/s
MAX_ACCEL = 1e4            # m/s^2 and rad/s^2
MAX_WRENCH = 1e6           # N and N m
MAX_FUTURE_S = 1.0         # realtime: a stamp further ahead of the node's clock is dropped


def odom_groups(msg):
    """Return the numbers of an Odometry we use, grouped with their magnitude limits."""
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    return [((p.x, p.y, p.z), MAX_POSITION_M), ((q.x, q.y, q.z, q.w), 1.0 + 1e-6),
            ((t.linear.x, t.linear.y, t.angular.z), MAX_SPEED)]


def view_groups(view):
    """:func:`odom_groups` of a :class:`~.cdr.OdometryView` (an Odometry read from CDR)."""
    return [(view.position, MAX_POSITION_M), (view.orientation, 1.0 + 1e-6),
            ((view.linear[0], view.linear[1], view.angular[2]), MAX_SPEED)]


class DropCounter:
    """
    Counts the inputs a node accepted, by topic, and those it dropped, by topic and reason.

    :meth:`accept` applies the input rules every subscription shares (docs/interfaces.md,
    "Bad input"): non-finite or absurd values, a wrong frame, a zero stamp (real time), a
    stamp from the future (real time) or going backwards are dropped and counted; anything
    else is accepted and counted too, so that a node can show what it used (``/diagnostics``).

    :param now_ns: returns the node's clock in ns (for the real-time future-stamp rule).
    :param warn: called with the text of each drop (a node passes its throttled logger).
    """

    def __init__(self, now_ns=None, warn=None):
        self.counts = {}      # 'topic: reason' -> dropped messages
        self.accepted = {}    # topic -> accepted messages
        self.last_stamp = {}  # topic -> newest accepted stamp [ns]
        self.now_ns = now_ns
        self.warn = warn

    @classmethod
    def for_node(cls, node):
        """Return a counter with ``node``'s clock and warnings throttled to one per 5 s."""
        logger = node.get_logger()
        now_ns = getattr(node, 'now_ns', None) or (lambda: node.get_clock().now().nanoseconds)
        return cls(now_ns=now_ns,
                   warn=lambda text: logger.warning(text, throttle_duration_sec=5.0))

    def accept(self, topic, header, groups, frames=None, realtime=False):
        """
        Return whether a message may be used; count it as accepted or dropped.

        ``groups`` is a list of ``(values, limit)``: the numbers the node uses, each bounded
        in magnitude by its limit; ``frames`` the accepted ``header.frame_id`` values (None:
        any).
        """
        stamp = stamp_ns(header.stamp)
        return self.accept_stamped(topic, stamp, header.frame_id, groups, frames, realtime)

    def accept_stamped(self, topic, stamp, frame_id, groups, frames=None, realtime=False):
        """:meth:`accept` of a message's stamp [ns] and ``frame_id`` (one read from CDR)."""
        reason = self._check(topic, stamp, frame_id, groups, frames, realtime)
        if reason is not None:
            self.drop(topic, reason)
            return False
        self.last_stamp[topic] = stamp
        self.accepted[topic] = self.accepted.get(topic, 0) + 1
        return True

    def drop_reason(self, topic, header, groups, frames=None, realtime=False):
        """Return why :meth:`accept` would drop a message, or ``None``; count nothing."""
        stamp = stamp_ns(header.stamp)
        return self._check(topic, stamp, header.frame_id, groups, frames, realtime)

    def _check(self, topic, stamp, frame_id, groups, frames, realtime):
        """Return why a message is dropped, or ``None`` (map over the values: no generators)."""
        for values, limit in groups:
            if not all(map(_isfinite, values)):
                return 'non-finite value'
        for values, limit in groups:
            if values and max(map(abs, values)) > limit:
                return f'absurd magnitude (> {limit:g})'
        if frames is not None and frame_id not in frames:
            allowed = ' or '.join(repr(f) for f in frames)
            return f'frame_id {frame_id!r} is not {allowed}'
        if realtime:
            if stamp == 0:
                return 'zero stamp'
            if self.now_ns is not None and stamp > self.now_ns() + MAX_FUTURE_S * 1e9:
                return 'stamp from the future'
        last = self.last_stamp.get(topic)
        if last is not None and stamp < last:
            return 'stamp went backwards'
        return None

    def drop(self, topic, reason):
        """Count one dropped message."""
        key = f'{topic}: {reason}'
        self.counts[key] = self.counts.get(key, 0) + 1
        if self.warn is not None:
            self.warn(f'dropped a message on {topic}: {reason} ({self.counts[key]} so far)')

    @property
    def total(self):
        """Total number of dropped messages."""
        return sum(self.counts.values())

    @property
    def accepted_total(self):
        """Total number of accepted messages."""
        return sum(self.accepted.values())


class StampSync:
    """
    Lockstep input synchroniser: fires when every required input has the same stamp.

    ``add(name, stamp_ns, value)`` stores a message; ``ready()`` returns ``(stamp, values)``
    for the newest stamp that every required input has reached exactly, else ``None``.
    Optional inputs are given their message of that stamp when present.
    """

    DEPTH = 256  # as deep as a replayed burst can run ahead on one input

    def __init__(self, required, optional=()):
        self.required = tuple(required)
        self.optional = tuple(optional)
        self.buffers = {n: {} for n in self.required + self.optional}

    def add(self, name, stamp, value):
        """Store ``value`` for ``name`` at ``stamp``; keep the last ``DEPTH`` stamps per input."""
        buf = self.buffers[name]
        buf[stamp] = value
        if len(buf) > self.DEPTH:
            for s in sorted(buf)[:-self.DEPTH]:
                del buf[s]

    def ready(self):
        """Return ``(stamp, {name: value})`` for the newest common stamp, or ``None``."""
        common = None
        for n in self.required:
            keys = set(self.buffers[n])
            common = keys if common is None else common & keys
            if not common:
                return None
        stamp = max(common)
        values = {n: self.buffers[n][stamp] for n in self.required}
        for n in self.optional:
            if stamp in self.buffers[n]:
                values[n] = self.buffers[n][stamp]
        for buf in self.buffers.values():
            for s in [s for s in buf if s <= stamp]:
                del buf[s]
        return stamp, values
