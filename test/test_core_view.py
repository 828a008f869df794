# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
What a viewer draws, without ROS: the thinned, bounded path (Trail) and the robot's shapes.

And the CDR reader of the observers (``bag/cdr.py``) against rclpy's own serialisation.
"""

import math

from builtin_interfaces.msg import Time
from hypothesis import given, settings, strategies as st
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import serialize_message

from mobile_robot_control.core.view import cart_shapes, robot_shapes, Trail
from mobile_robot_control.bag.cdr import odometry_from_cdr


def _offer_all(trail, poses):
    kept = []
    for i, p in enumerate(poses):
        if trail.offer(i, p, lambda p=p: p):
            kept.append(p)
    return kept


def test_every_pose_is_kept_without_thinning():
    poses = [(0.01 * i, 0.0, 0.0) for i in range(50)]
    t = Trail(0.0, 1000)
    assert _offer_all(t, poses) == poses
    assert list(t.items) == poses and t.last == poses[-1]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-3, 3)),
                min_size=1, max_size=200),
       st.floats(0.0, 2.0), st.integers(1, 50))
def test_kept_poses_are_offered_ones_apart_by_min_distance_and_the_newest(poses, d, n):
    """Thinning keeps the first pose, then each >= d from the last kept; the newest n stay."""
    t = Trail(d, n)
    kept = _offer_all(t, poses)
    assert kept[0] == poses[0]
    for a, b in zip(kept, kept[1:]):
        assert math.hypot(b[0] - a[0], b[1] - a[1]) >= d
    assert list(t.items) == kept[-n:]
    assert t.last == tuple(float(v) for v in poses[-1])


def test_a_repeated_stamp_is_kept_once_and_an_older_one_restarts_the_trail():
    t = Trail(0.0, 100)
    assert t.offer(5, (0.0, 0.0, 0.0), lambda: 'a')
    assert not t.offer(5, (1.0, 0.0, 0.0), lambda: 'again')  # a lockstep re-send
    assert t.offer(6, (2.0, 0.0, 0.0), lambda: 'b')
    assert list(t.items) == ['a', 'b']
    assert t.offer(1, (9.0, 9.0, 0.0), lambda: 'new run')
    assert list(t.items) == ['new run']


def test_the_item_is_made_only_for_a_kept_pose():
    made = []
    t = Trail(1.0, 100)
    for i in range(10):
        t.offer(i, (0.1 * i, 0.0, 0.0), lambda i=i: made.append(i) or i)
    assert made == [0]  # 0.9 m in all: no other pose is 1 m from the first


def test_limits_change_keeps_the_newest():
    t = Trail(0.0, 10)
    _offer_all(t, [(float(i), 0.0, 0.0) for i in range(10)])
    version = t.version
    t.set_limits(0.5, 3)
    assert [p[0] for p in t.items] == [7.0, 8.0, 9.0] and t.version > version


@pytest.mark.parametrize('bad', [dict(min_distance=-1.0), dict(min_distance=math.nan),
                                 dict(max_poses=0)])
def test_bad_limits_are_refused(bad):
    with pytest.raises(ValueError):
        Trail(**bad)


def test_the_robot_is_drawn_at_its_pose_with_its_wheels_on_the_axle():
    r, R, yaw = 0.165, 0.28, 0.7
    shapes = robot_shapes((1.0, 2.0, yaw), r, R)
    body, right, left, arrow = shapes
    assert body.kind == 'cube' and body.position[:2] == (1.0, 2.0)
    assert body.size[0] == pytest.approx(2 * R)
    assert body.orientation == pytest.approx((0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
    # the wheels: R to the right and to the left of the axle midpoint, diameter 2 r
    lateral = (-math.sin(yaw), math.cos(yaw))
    for wheel, side in ((right, -1.0), (left, 1.0)):
        assert wheel.kind == 'cylinder' and wheel.size[:2] == (2 * r, 2 * r)
        assert wheel.position[0] == pytest.approx(1.0 + side * R * lateral[0])
        assert wheel.position[1] == pytest.approx(2.0 + side * R * lateral[1])
        # the cylinder's axis (its z) lies along the axle (the body's y)
        x, y, z, w = wheel.orientation
        axis = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
        assert abs(axis[0] * lateral[0] + axis[1] * lateral[1]) == pytest.approx(1.0)
        assert axis[2] == pytest.approx(0.0, abs=1e-12)
    assert arrow.kind == 'arrow' and arrow.position[:2] == (1.0, 2.0)
    cart = cart_shapes((3.0, -1.0, -0.2), R)
    assert [s.position[:2] for s in cart] == [(3.0, -1.0)] * 2


_frames = st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\0'),
                  max_size=12)
_finite = st.floats(-1e6, 1e6)


@settings(max_examples=100, deadline=None)
@given(_frames, _frames, st.integers(0, 2**31 - 1), st.integers(0, 999_999_999),
       st.lists(_finite, min_size=9, max_size=9))
def test_cdr_reader_reads_what_rclpy_serialises(frame, child, sec, nanosec, v):
    """Stamp, frames, pose and planar twist, for frame names of every length (alignment)."""
    m = Odometry()
    m.header.stamp = Time(sec=sec, nanosec=nanosec)
    m.header.frame_id, m.child_frame_id = frame, child
    p, q = m.pose.pose.position, m.pose.pose.orientation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = v[:7]
    m.pose.covariance = [float(i) for i in range(36)]
    m.twist.twist.linear.x, m.twist.twist.angular.z = v[7], v[8]
    m.twist.twist.linear.y = 123.0  # a neighbour that must not be read
    view = odometry_from_cdr(serialize_message(m))
    assert view.stamp_ns == sec * 1_000_000_000 + nanosec
    assert (view.frame_id, view.child_frame_id) == (frame, child)
    assert view.position == tuple(v[:3]) and view.orientation == tuple(v[3:7])
    assert view.twist == (v[7], v[8])


def test_cdr_reader_refuses_truncated_data():
    data = serialize_message(Odometry())
    inside_twist = len(data) - 36 * 8 - 1  # the twist covariance, last, is not read
    odometry_from_cdr(data[:inside_twist + 1])
    for n in (0, 3, 10, 60, inside_twist):
        with pytest.raises(ValueError):
            odometry_from_cdr(data[:n])
