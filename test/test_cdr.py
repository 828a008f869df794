# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The CDR readers and writers of the loop (bag/cdr.py) against rclpy's own serialization.

Both ways, on messages drawn by hypothesis (frames of every length, so every padding;
numbers of every magnitude): what ``rclpy.serialization.serialize_message`` writes, the
readers read back exactly; what the writers write, ``deserialize_message`` reads back exactly.
Big-endian data (another machine's rmw may write it) is read too; malformed bytes raise.
"""

import math
import struct

from builtin_interfaces.msg import Time
from geometry_msgs.msg import AccelStamped, TwistStamped, WrenchStamped
from hypothesis import given, settings, strategies as st
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from mobile_robot_control.bag import cdr

FRAMES = st.text(alphabet='abcdefghijklmnopqrstuvwxyz_/0123456789', min_size=0, max_size=23)
NUMBERS = st.floats(allow_nan=False, width=64)
STAMPS = st.tuples(st.integers(0, 2**31 - 1), st.integers(0, 999_999_999))
SIX = st.tuples(*[NUMBERS] * 6)
SEVEN = st.tuples(*[NUMBERS] * 7)
COV = st.tuples(*[st.floats(0.0, 1e3)] * 6)


def _odometry(stamp, frame, child, pose, twist, pose_cov=(0.0,) * 6, twist_cov=(0.0,) * 6):
    m = Odometry()
    m.header.stamp = Time(sec=stamp[0], nanosec=stamp[1])
    m.header.frame_id, m.child_frame_id = frame, child
    p, q = m.pose.pose.position, m.pose.pose.orientation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = pose
    lin, ang = m.twist.twist.linear, m.twist.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = twist
    for i in range(6):
        m.pose.covariance[7 * i] = pose_cov[i]
        m.twist.covariance[7 * i] = twist_cov[i]
    return m


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(STAMPS, FRAMES, FRAMES, SEVEN, SIX)
def test_odometry_reader_reads_what_rclpy_writes(stamp, frame, child, pose, twist):
    """Every field the reader returns equals the message rclpy serialized."""
    view = cdr.odometry_from_cdr(serialize_message(_odometry(stamp, frame, child, pose,
                                                             twist)))
    assert view.stamp_ns == stamp[0] * 1_000_000_000 + stamp[1]
    assert (view.frame_id, view.child_frame_id) == (frame, child)
    assert view.position + view.orientation == pose
    assert view.linear + view.angular == twist
    assert view.twist == (twist[0], twist[5])


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(STAMPS, FRAMES, FRAMES, SEVEN, SIX, COV, COV)
def test_odometry_writer_writes_what_rclpy_reads(stamp, frame, child, pose, twist, pc, tc):
    """The writer's bytes deserialize (rclpy) to the message with the same fields."""
    writer = cdr.OdometryWriter(frame, child, pc, tc)
    data = writer.pack(stamp[0] * 1_000_000_000 + stamp[1], pose, twist)
    got = deserialize_message(data, Odometry)
    want = _odometry(stamp, frame, child, pose, twist, pc, tc)
    assert got == want
    assert data == serialize_message(want)[:4] + data[4:]  # the same encapsulation


@pytest.mark.parametrize('kind', [TwistStamped, AccelStamped, WrenchStamped])
@settings(max_examples=60, deadline=None)
@given(stamp=STAMPS, frame=FRAMES, six=SIX)
def test_stamped_vectors_both_ways(kind, stamp, frame, six):
    """TwistStamped, AccelStamped and WrenchStamped: read what rclpy writes, and back."""
    m = kind()
    m.header.stamp = Time(sec=stamp[0], nanosec=stamp[1])
    m.header.frame_id = frame
    a, b = (m.twist.linear, m.twist.angular) if kind is TwistStamped else \
        (m.accel.linear, m.accel.angular) if kind is AccelStamped else \
        (m.wrench.force, m.wrench.torque)
    a.x, a.y, a.z, b.x, b.y, b.z = six
    ns = stamp[0] * 1_000_000_000 + stamp[1]
    assert cdr.vectors_from_cdr(serialize_message(m)) == (ns, frame, six[:3], six[3:])
    assert deserialize_message(cdr.VectorsWriter(frame).pack(ns, six), kind) == m


@settings(max_examples=60, deadline=None)
@given(six=SIX)
def test_twist_read_as_rclpy_writes_it(six):
    """geometry_msgs/Twist (nav2's cmd_vel, no header): the six numbers rclpy wrote."""
    from geometry_msgs.msg import Twist
    m = Twist()
    m.linear.x, m.linear.y, m.linear.z, m.angular.x, m.angular.y, m.angular.z = six
    assert cdr.twist_from_cdr(serialize_message(m)) == (six[:3], six[3:])
    with pytest.raises(ValueError):
        cdr.twist_from_cdr(serialize_message(m)[:40])


@given(STAMPS)
def test_clock_both_ways(stamp):
    """rosgraph_msgs/Clock: read what rclpy writes, and rclpy reads what is written."""
    m = Clock(clock=Time(sec=stamp[0], nanosec=stamp[1]))
    ns = stamp[0] * 1_000_000_000 + stamp[1]
    assert cdr.clock_from_cdr(serialize_message(m)) == ns
    assert deserialize_message(cdr.clock_bytes(ns), Clock) == m


@given(st.text(st.characters(exclude_categories=('Cs',), exclude_characters='\x00'), max_size=300))
def test_string_reader_reads_what_rclpy_writes(text):
    """std_msgs/String (the plant's description): any text a ROS string holds (no NUL)."""
    assert cdr.string_from_cdr(serialize_message(String(data=text))) == text
    with pytest.raises((ValueError, struct.error)):
        cdr.string_from_cdr(serialize_message(String(data=text))[:-1 - len(text.encode())])


def test_one_writer_packs_many_messages_and_keeps_none_of_the_last():
    """The template is reused: each pack is independent of the previous one."""
    w = cdr.VectorsWriter('base_link')
    first = w.pack(1, (1.0, 2.0, 3.0, 4.0, 5.0, 6.0))
    second = w.pack(2, (0.5,) * 6)
    assert cdr.vectors_from_cdr(first)[0] == 1 and cdr.vectors_from_cdr(first)[2] == (1, 2, 3)
    assert cdr.vectors_from_cdr(second) == (2, 'base_link', (0.5,) * 3, (0.5,) * 3)


def _big_endian_vectors(ns, frame, six):
    raw = frame.encode() + b'\x00'
    buf = b'\x00\x00\x00\x00' + struct.pack('>iII', ns // 10**9, ns % 10**9, len(raw)) + raw
    buf += b'\x00' * ((-(len(buf) - 4)) % 8)
    return buf + struct.pack('>6d', *six)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(STAMPS, FRAMES, st.lists(FRAMES, max_size=4), st.data())
def test_joint_state_reader_reads_what_rclpy_writes(stamp, frame, names, data):
    """Any names, and arrays of any length each (empty ones too): read back exactly."""
    arrays = [data.draw(st.lists(NUMBERS, max_size=5)) for _ in range(3)]
    m = JointState(name=names, position=arrays[0], velocity=arrays[1], effort=arrays[2])
    m.header.stamp = Time(sec=stamp[0], nanosec=stamp[1])
    m.header.frame_id = frame
    view = cdr.joint_state_from_cdr(serialize_message(m))
    assert view == (stamp[0] * 10**9 + stamp[1], frame, tuple(names), *map(tuple, arrays))


def test_big_endian_data_is_read_too():
    """An encapsulation of 0x0000 (CDR big-endian) is read in that byte order."""
    six = (1.0, -2.0, 3.5, math.pi, 0.0, -0.0)
    data = _big_endian_vectors(5_000_000_007, 'odom', six)
    assert cdr.vectors_from_cdr(data) == (5_000_000_007, 'odom', six[:3], six[3:])


@pytest.mark.parametrize('cut', [0, 3, 10, 17, 30])
def test_truncated_bytes_raise_value_error(cut):
    """Bytes that end inside a field or a string are a ValueError (or struct.error), not junk."""
    data = cdr.OdometryWriter('odom', 'base_link').pack(1, (0.0,) * 7, (0.0,) * 6)
    with pytest.raises((ValueError, struct.error)):
        cdr.odometry_from_cdr(data[:cut])
    with pytest.raises((ValueError, struct.error)):
        cdr.vectors_from_cdr(cdr.VectorsWriter('base_link').pack(1, (0.0,) * 6)[:cut + 20])
    joints = serialize_message(JointState(name=['right', 'left'], position=[1.0, 2.0],
                                          velocity=[3.0, 4.0], effort=[5.0, 6.0]))
    with pytest.raises((ValueError, struct.error)):
        cdr.joint_state_from_cdr(joints[:len(joints) - 1 - cut])
