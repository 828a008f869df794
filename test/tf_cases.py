# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
/tf with a real ``tf2_msgs/TFMessage`` subscriber.

Not collected by itself (no ``test_`` prefix): tf2_msgs is not on the PyPI index, so
``test_tf.py`` runs this module in a pytest of its own, in the environment of
``../shared/ros2-tools`` (or of a Jazzy install), where ``import tf2_msgs`` works. Run by
hand: ``source .venv/ros2-tools.bash && python -m pytest -q test/tf_cases.py``.
"""

import math
import os
import subprocess
import sys

from mcap_ros2.reader import read_ros2_messages
from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from conftest import CONFIG
from ros_helpers import spin_until
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.nodes.bringup import Loop
from mobile_robot_control.nodes.conversions import stamp_ns
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from mobile_robot_control.nodes.tf import tf_message_class, TfPublisher
from mobile_robot_control.nodes.wheel_odometry import WheelOdometryNode
from ros_loop import Collector

TFMessage = tf_message_class()
pytestmark = [pytest.mark.ros, pytest.mark.skipif(
    TFMessage is None, reason='tf2_msgs is not importable here (test_tf.py runs this module '
    'with ../shared/ros2-tools)')]

TOL = 1e-9  # the lockstep loop against the offline simulator (test_nodes_equivalence.py)
DURATION = 2.0


class TfProbe(Node):
    """A real ``/tf`` subscriber: every transform by (parent, child, stamp)."""

    def __init__(self, **kwargs):
        super().__init__('tf_probe', **kwargs)
        self.transforms = {}
        self.messages = []
        self.sub = self.create_subscription(TFMessage, '/tf', self._on_tf, LOOP_QOS)

    def _on_tf(self, msg):
        self.messages.append(msg)
        for t in msg.transforms:
            self.transforms[(t.header.frame_id, t.child_frame_id,
                             stamp_ns(t.header.stamp))] = t.transform

    def child(self, parent, child):
        """Return ``{stamp: (x, y, z, qx, qy, qz, qw)}`` of one frame pair."""
        return {s: (tr.translation.x, tr.translation.y, tr.translation.z, tr.rotation.x,
                    tr.rotation.y, tr.rotation.z, tr.rotation.w)
                for (p, c, s), tr in self.transforms.items() if (p, c) == (parent, child)}


def _pose(m):
    p, q = m.pose.pose.position, m.pose.pose.orientation
    return (p.x, p.y, 0.0, q.x, q.y, q.z, q.w)


def test_loop_tf_is_the_odometry_and_the_loop_is_unchanged():
    """
    The plant's ``odom -> base_link`` and the cart's ``odom -> reference``, each stamp's.

    Equal, bit for bit, to the pose of the ``odom`` and ``reference`` message of the same
    stamp, one per step; and the loop with /tf still equals the offline simulator to 1e-9.
    """
    path = os.path.join(CONFIG, 'uncertain.yaml')
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', path], context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    odom, ref = {}, {}
    try:
        probe = TfProbe(context=ctx)
        collector = Collector(context=ctx)
        for topic, poses in (('odom', odom), ('reference', ref)):
            def keep(m, poses=poses):
                poses[stamp_ns(m.header.stamp)] = _pose(m)
            probe.create_subscription(Odometry, topic, keep, LOOP_QOS)
        for n in (probe, collector):
            executor.add_node(n)
        loop = Loop(executor, duration_s=DURATION, context=ctx)
        assert loop.plant.tf_publisher.active and loop.reference.tf_publisher.active
        assert spin_until(executor, lambda: probe.sub.get_publisher_count() == 2, 30.0)
        assert spin_until(executor, lambda: loop.plant.done.done(), 300.0)
        steps = int(round(DURATION * 100)) + 1
        assert spin_until(executor, lambda: len(probe.child('odom', 'base_link')) == steps
                          and len(probe.child('odom', 'reference')) == steps
                          and len(odom) == steps and len(ref) == steps, 10.0)
        loop.destroy()
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
    assert probe.child('odom', 'base_link') == odom
    assert probe.child('odom', 'reference') == ref
    assert all(len(m.transforms) == 1 for m in probe.messages)
    result = simulate(load_scenario(path), DURATION)
    stamps, got = collector.series('odom')
    assert np.array_equal(stamps, np.round(result.t * 1e9).astype(np.int64))
    np.testing.assert_allclose(got[:, :3], result.pose, atol=TOL, rtol=0)
    np.testing.assert_allclose(got[:, 3:], result.twist, atol=TOL, rtol=0)
    _, wrench = collector.series('wrench')
    np.testing.assert_allclose(wrench, result.wrench[:len(wrench)], atol=TOL, rtol=0)


def test_enable_odom_tf_false_creates_no_tf_publisher(ros_context):
    """enable_odom_tf: false on each of the three nodes: no /tf publisher in the graph."""
    off = [Parameter('enable_odom_tf', value=False)]
    probe = TfProbe(context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    nodes = []
    try:
        nodes = [cls(context=ros_context, parameter_overrides=off) for cls in
                 (PlantSimulatorNode, ReferenceCartNode, WheelOdometryNode)]
        for n in nodes:
            assert not n.tf_publisher.active
            assert all(p.topic_name != '/tf' for p in n.publishers)
        # the contrast: with the default, the node's /tf publisher reaches the probe
        on = ReferenceCartNode(context=ros_context, namespace='tf_on')
        nodes.append(on)
        assert on.tf_publisher.active
        assert spin_until(executor, lambda: probe.sub.get_publisher_count() == 1, 30.0)
        assert [i.node_name for i in probe.get_publishers_info_by_topic('/tf')] == \
            ['reference_cart'] and on.get_namespace() == '/tf_on'
    finally:
        for n in nodes:
            n.destroy_node()
        probe.destroy_node()
        executor.shutdown()


def test_recorded_tf_is_in_the_bag_and_the_player_republishes_it(tmp_path, ros_context):
    """A bag of ``bringup --record`` has /tf; the player sends it again, the same."""
    from mobile_robot_control.nodes.player import PlayerNode
    bag = tmp_path / 'run.mcap'
    ns = f'/tf_bag_{os.getpid()}'
    proc = subprocess.run(
        [os.path.join(os.path.dirname(sys.executable), 'bringup'), '--duration', '1',
         '--quiet', '--record', str(bag), '--ros-args', '--params-file',
         os.path.join(CONFIG, 'paper.yaml'), '-r', f'__ns:={ns}'],
        capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    with open(bag, 'rb') as f:
        recorded = [m.ros_msg for m in read_ros2_messages(f, topics=['/tf'])]
    frames = sorted({(t.header.frame_id, t.child_frame_id) for m in recorded
                     for t in m.transforms})
    assert frames == [('odom', 'base_link'), ('odom', 'reference')]
    want = {(t.header.frame_id, t.child_frame_id, stamp_ns(t.header.stamp)):
            (t.transform.translation.x, t.transform.translation.y, t.transform.rotation.z,
             t.transform.rotation.w) for m in recorded for t in m.transforms}
    # once each: a lockstep plant waiting for an answer re-sends its state, but not its /tf
    # (tf2 drops a repeated stamp with a TF_REPEATED_DATA warning)
    assert len(want) == len(recorded) == 2 * 101, 'both transforms of every step, 0 .. 1 s'
    probe = TfProbe(context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    player = None
    try:
        player = PlayerNode(context=ros_context, parameter_overrides=[
            Parameter('bag', value=str(bag)), Parameter('topics', value=['/tf']),
            Parameter('wait_for_subscribers_s', value=10.0)])
        executor.add_node(player)
        assert spin_until(executor, lambda: player.done.done()
                          and len(probe.messages) == len(recorded), 60.0), \
            (player.done.done(), len(probe.messages), len(recorded), player.published)
        assert player.error is None
    finally:
        if player is not None:
            player.destroy_node()
        probe.destroy_node()
        executor.shutdown()
    got = {k: (tr.translation.x, tr.translation.y, tr.rotation.z, tr.rotation.w)
           for k, tr in probe.transforms.items()}
    assert got == want


def test_tf_helper_sends_one_transform_per_stamp(ros_context):
    """Each odometry's pose as one transform (CDR bytes); a repeated stamp is not sent."""
    node = Node('tf_helper', context=ros_context)
    probe = TfProbe(context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    try:
        pub = TfPublisher(node, True)
        # matched both ways (one process: at once); not "exactly one subscriber": the
        # reader of a killed process (a recorder of an earlier test) stays matched until its
        # lease ends
        assert spin_until(executor, lambda: pub.publisher.get_subscription_count() >= 1
                          and probe.sub.get_publisher_count() >= 1, 30.0)
        for k, x in ((0, 1.0), (0, 1.5), (1, 2.0)):
            m = Odometry()
            m.header.frame_id, m.child_frame_id = 'odom', 'base_link'
            m.header.stamp.sec = k
            m.pose.pose.position.x = x
            m.pose.pose.orientation.w = 1.0
            pub.publish(m)
        assert spin_until(executor, lambda: len(probe.messages) == 2, 30.0)
        assert pub.published == 2
        assert probe.child('odom', 'base_link') == {
            0: (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
            1_000_000_000: (2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)}
    finally:
        node.destroy_node()
        probe.destroy_node()
        executor.shutdown()


@pytest.mark.parametrize('frame, child', [('odom', 'base_link'), ('', 'r'), ('map', 'abc'),
                                          ('odometry_frame', 'cart_7')])
def test_transform_writer_bytes_are_the_tf_message(frame, child):
    """The bytes of TransformWriter deserialize (rclpy) to the TFMessage of the transform."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import deserialize_message
    from tf2_msgs.msg import TFMessage

    from mobile_robot_control.bag.cdr import TransformWriter
    pose = (1.5, -2.25, 0.0, 0.0, 0.0, math.sin(0.3), math.cos(0.3))
    data = TransformWriter(frame, child).pack(7_000_000_123, pose)
    t = TransformStamped()
    t.header.stamp.sec, t.header.stamp.nanosec = 7, 123
    t.header.frame_id, t.child_frame_id = frame, child
    tr, q = t.transform.translation, t.transform.rotation
    tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w = pose
    want = TFMessage(transforms=[t])
    assert deserialize_message(data, TFMessage) == want
