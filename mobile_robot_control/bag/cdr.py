# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The package's one CDR codec: the loop's messages read from and packed into bytes, no rclpy.

One codec for both sides. The offline commands (``analysis/report.py``,
``analysis/identify.py``) decode a recorded message's bytes with it, so that they need no ROS
installed. The loop nodes subscribe with ``raw=True`` and read the few numbers they use
straight from the bytes, and publish bytes they pack from a template built once for their
frames (``Publisher.publish`` takes ``bytes``): rclpy turns every message it takes into
Python objects field by field (a ``nav_msgs/Odometry`` with its two 36-element covariances
builds 17 objects and sets some 60 attributes: about 40 times the cost of reading its
numbers with ``struct``), and converts every published message back the same way; a control
step of the loop moves eight messages in and seven out, so that this conversion, not the
middleware, was most of a step's cost (``benchmarks/RESULTS.md``, lockstep).

The layout is the OMG CDR (XCDR1) one that ROS 2's rmw implementations write and read: a
4-byte encapsulation header (its second byte: 1 little-endian, 0 big-endian), then the fields
in order, each aligned to its own size relative to the end of that header; a string is a
``uint32`` length (with the terminating NUL), its bytes and the NUL. ``test_cdr.py`` checks
every reader and writer against ``rclpy.serialization`` both ways.

Readers raise ``ValueError`` for bytes too short or malformed (a node counts and drops such
a message; DDS delivers only well-formed samples of the topic's type, so that it does not
happen between ROS nodes).
"""

import struct
from typing import NamedTuple

from ..core.frames import quaternion_to_yaw
from ..core.stamps import split_ns, to_ns

_LE = b'\x00\x01\x00\x00'  # encapsulation: CDR, little-endian (what this machine writes)

_STAMP = {True: struct.Struct('<iI'), False: struct.Struct('>iI')}
_HEADER = {True: struct.Struct('<iII'), False: struct.Struct('>iII')}
_U32 = {True: struct.Struct('<I'), False: struct.Struct('>I')}
_POSE = {True: struct.Struct('<7d'), False: struct.Struct('>7d')}
_SIX = {True: struct.Struct('<6d'), False: struct.Struct('>6d')}
_COV = 36 * 8


def _pad(pos, n):
    """Return ``pos`` advanced to a multiple of ``n`` from the end of the 4-byte header."""
    return pos + (-(pos - 4)) % n


def _string_end(data, pos, le):
    """Return ``(text, position after it)`` of the CDR string at ``pos`` (aligned to 4)."""
    pos = _pad(pos, 4)
    (n,) = _U32[le].unpack_from(data, pos)
    start, end = pos + 4, pos + 4 + n
    if n == 0 or end > len(data):
        raise ValueError('CDR string runs past the data')
    return bytes(data[start:end - 1]).decode('utf-8'), end


def _header(data):
    """Return ``(little_endian, stamp_ns, frame_id, position after it)`` of a Header first."""
    if len(data) < 16:
        raise ValueError('CDR data shorter than a std_msgs/Header')
    le = bool(data[1] & 1)
    sec, nanosec, n = _HEADER[le].unpack_from(data, 4)
    end = 16 + n
    if n == 0 or end > len(data):
        raise ValueError('CDR string runs past the data')
    return le, to_ns(sec, nanosec), bytes(data[16:end - 1]).decode('utf-8'), end


class OdometryView(NamedTuple):
    """What :func:`odometry_from_cdr` reads: stamp [ns], frames, pose, twist."""

    stamp_ns: int
    frame_id: str
    child_frame_id: str
    position: tuple     # (x, y, z) [m]
    orientation: tuple  # quaternion (x, y, z, w)
    linear: tuple       # twist.twist.linear (x, y, z) [m/s]
    angular: tuple      # twist.twist.angular (x, y, z) [rad/s]

    @property
    def pose2d(self):
        """Return the planar pose ``(x, y, yaw)`` [m, m, rad], the yaw of the quaternion."""
        return self.position[0], self.position[1], quaternion_to_yaw(*self.orientation)

    @property
    def twist(self):
        """Return the planar twist ``(v, w)``: ``linear.x`` [m/s], ``angular.z`` [rad/s]."""
        return self.linear[0], self.angular[2]


def odometry_from_cdr(data):
    """Return the :class:`OdometryView` of the CDR bytes of a ``nav_msgs/Odometry``."""
    le, stamp, frame_id, pos = _header(data)
    child, pos = _string_end(data, pos, le)
    pos = _pad(pos, 8)
    if pos + 56 + _COV + 48 > len(data):
        raise ValueError('CDR data ends inside the odometry')
    pose = _POSE[le].unpack_from(data, pos)
    twist = _SIX[le].unpack_from(data, pos + 56 + _COV)
    return OdometryView(stamp, frame_id, child, pose[:3], pose[3:], twist[:3], twist[3:])


def vectors_from_cdr(data):
    """
    Return ``(stamp_ns, frame_id, (a_x, a_y, a_z), (b_x, b_y, b_z))`` of a stamped pair.

    The layout of ``geometry_msgs/TwistStamped`` (linear, angular), ``AccelStamped``
    (linear, angular) and ``WrenchStamped`` (force, torque): a Header and six doubles.
    """
    le, stamp, frame_id, pos = _header(data)
    pos = _pad(pos, 8)
    if pos + 48 > len(data):
        raise ValueError('CDR data ends inside the vectors')
    six = _SIX[le].unpack_from(data, pos)
    return stamp, frame_id, six[:3], six[3:]


def twist_from_cdr(data):
    """Return ``((linear x, y, z), (angular x, y, z))`` of a ``geometry_msgs/Twist``."""
    if len(data) < 4 + 48:
        raise ValueError('CDR data shorter than a geometry_msgs/Twist')
    six = _SIX[bool(data[1] & 1)].unpack_from(data, 4)
    return six[:3], six[3:]


class JointStateView(NamedTuple):
    """What :func:`joint_state_from_cdr` reads: stamp [ns], frame, and the four arrays."""

    stamp_ns: int
    frame_id: str
    name: tuple
    position: tuple
    velocity: tuple
    effort: tuple


def _doubles(data, pos, le):
    """Return ``(values, position after them)`` of the ``sequence<double>`` at ``pos``."""
    pos = _pad(pos, 4)
    (n,) = _U32[le].unpack_from(data, pos)
    pos = _pad(pos + 4, 8) if n else pos + 4
    if pos + 8 * n > len(data):
        raise ValueError('CDR sequence runs past the data')
    return struct.unpack_from(('<' if le else '>') + f'{n}d', data, pos), pos + 8 * n


def joint_state_from_cdr(data):
    """Return the :class:`JointStateView` of the CDR bytes of a ``sensor_msgs/JointState``."""
    le, stamp, frame_id, pos = _header(data)
    pos = _pad(pos, 4)
    (n,) = _U32[le].unpack_from(data, pos)
    pos += 4
    if 5 * n > len(data) - pos:  # a string takes 5 bytes at least
        raise ValueError('CDR sequence runs past the data')
    names = []
    for _ in range(n):
        name, pos = _string_end(data, pos, le)
        names.append(name)
    position, pos = _doubles(data, pos, le)
    velocity, pos = _doubles(data, pos, le)
    effort, _ = _doubles(data, pos, le)
    return JointStateView(stamp, frame_id, tuple(names), position, velocity, effort)


def string_from_cdr(data):
    """Return the text of the CDR bytes of a ``std_msgs/String``."""
    if len(data) < 8:
        raise ValueError('CDR data shorter than a std_msgs/String')
    return _string_end(data, 4, bool(data[1] & 1))[0]


def clock_from_cdr(data):
    """Return the time [ns] of the CDR bytes of a ``rosgraph_msgs/Clock``."""
    if len(data) < 12:
        raise ValueError('CDR data shorter than a rosgraph_msgs/Clock')
    sec, nanosec = _STAMP[bool(data[1] & 1)].unpack_from(data, 4)
    return to_ns(sec, nanosec)


def _string_bytes(pos, text):
    """Return the CDR bytes of ``text`` written at ``pos`` (its alignment padding first)."""
    raw = text.encode('utf-8') + b'\x00'
    return b'\x00' * (_pad(pos, 4) - pos) + struct.pack('<I', len(raw)) + raw


class _Template:
    """A message's bytes with its frames written once; numbers packed in place per message."""

    def __init__(self, frames, tail, prefix=b''):
        self.stamp_at = 4 + len(prefix)  # after the encapsulation and a prefix (a count)
        buf = bytearray(_LE + prefix + b'\x00' * 8)  # encapsulation, prefix, stamp
        for frame in frames:
            buf += _string_bytes(len(buf), frame)
        buf += b'\x00' * (_pad(len(buf), 8) - len(buf))
        self.body = len(buf)  # where the doubles start
        buf += tail
        self.buf = buf

    def _stamp(self, stamp_ns):
        _STAMP[True].pack_into(self.buf, self.stamp_at, *split_ns(stamp_ns))


class OdometryWriter(_Template):
    """
    Bytes of ``nav_msgs/Odometry`` for fixed frames and covariance diagonals.

    :meth:`pack` fills the stamp, the pose and the twist; the frames and the covariances
    (``pose_cov_diag``, ``twist_cov_diag``: six values each, the rest zero) are the
    template's.
    """

    def __init__(self, frame_id, child_frame_id, pose_cov_diag=(0.0,) * 6,
                 twist_cov_diag=(0.0,) * 6):
        def cov(diag):
            full = [0.0] * 36
            for i, c in enumerate(diag):
                full[7 * i] = float(c)
            return struct.pack('<36d', *full)
        super().__init__((frame_id, child_frame_id),
                         b'\x00' * 56 + cov(pose_cov_diag) + b'\x00' * 48 + cov(twist_cov_diag))
        self.key = (frame_id, child_frame_id, tuple(pose_cov_diag), tuple(twist_cov_diag))

    def pack(self, stamp_ns, pose, twist):
        """
        Return the bytes of the odometry at ``stamp_ns``.

        ``pose``: ``(x, y, z, qx, qy, qz, qw)``; ``twist``: six doubles, linear then angular.
        """
        self._stamp(stamp_ns)
        _POSE[True].pack_into(self.buf, self.body, *pose)
        _SIX[True].pack_into(self.buf, self.body + 56 + _COV, *twist)
        return bytes(self.buf)


class VectorsWriter(_Template):
    """Bytes of a stamped pair of vectors (TwistStamped, AccelStamped, WrenchStamped)."""

    def __init__(self, frame_id):
        super().__init__((frame_id,), b'\x00' * 48)
        self.key = frame_id

    def pack(self, stamp_ns, six):
        """Return the bytes at ``stamp_ns`` of the six doubles (the two vectors in order)."""
        self._stamp(stamp_ns)
        _SIX[True].pack_into(self.buf, self.body, *six)
        return bytes(self.buf)


class TransformWriter(_Template):
    """
    Bytes of a ``tf2_msgs/TFMessage`` holding one transform ``frame_id -> child_frame_id``.

    A sequence of one ``geometry_msgs/TransformStamped``: its length, then the header, the
    child frame, the translation and the rotation.
    """

    def __init__(self, frame_id, child_frame_id):
        super().__init__((frame_id, child_frame_id), b'\x00' * 56, prefix=_U32[True].pack(1))

    def pack(self, stamp_ns, pose):
        """Return the bytes at ``stamp_ns`` of ``pose = (x, y, z, qx, qy, qz, qw)``."""
        self._stamp(stamp_ns)
        _POSE[True].pack_into(self.buf, self.body, *pose)
        return bytes(self.buf)


class Writers:
    """One writer of ``factory`` for the current frames; a new one when they change."""

    def __init__(self, factory):
        self.factory = factory
        self.key = None
        self.writer = None

    def get(self, *key):
        """Return the writer for ``key`` (the factory's arguments), built on a change."""
        if key != self.key:
            self.writer, self.key = self.factory(*key), key
        return self.writer


def clock_bytes(stamp_ns):
    """Return the CDR bytes of a ``rosgraph_msgs/Clock`` at ``stamp_ns``."""
    return _LE + _STAMP[True].pack(*split_ns(stamp_ns))


def float64_multi_array_bytes(label, data):
    """
    Return the CDR bytes of a ``std_msgs/Float64MultiArray`` of ``data`` (doubles).

    Its layout has one dimension, ``label``, of the size and stride of ``data``, and
    ``data_offset`` 0: what a ``JointGroupEffortController`` takes (``nodes/effort.py``).
    """
    n = len(data)
    buf = bytearray(_LE + _U32[True].pack(1))
    buf += _string_bytes(len(buf), label)
    buf += b'\x00' * (_pad(len(buf), 4) - len(buf))
    buf += struct.pack('<III', n, n, 0) + _U32[True].pack(n)   # size, stride, offset; count
    if n:
        buf += b'\x00' * (_pad(len(buf), 8) - len(buf))
        buf += struct.pack(f'<{n}d', *data)
    return bytes(buf)
