# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``wait_for_subscribers``: a lockstep node's messages wait until the named subscribers listen.

The publisher's own matched count decides (``nodes/handshake.py``): the subscriber named
gets every message from the first, in order, whenever it subscribes; the cross-process
case, a recorder in its own process, is ``test_launch.py``'s loop launch with
``record:=true`` (the bag has every step of every topic) and
``test_nodes_equivalence.py``'s four processes.
"""

import os

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from conftest import CONFIG
from mobile_robot_control.nodes.conversions import stamp_ns
from mobile_robot_control.nodes.handshake import HeldOutput, listened
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from ros_helpers import spin_until, start_node, unique, WarningLogger

pytestmark = pytest.mark.ros


@pytest.fixture
def graph(ros_context):
    """Yield ``(executor, make_node)``: nodes in a namespace of the test's own, destroyed after."""
    executor = SingleThreadedExecutor(context=ros_context)
    ns = '/' + unique('handshake')
    nodes = []

    def make(name, cls=Node, **kwargs):
        node = cls(name, namespace=ns, context=ros_context, **kwargs)
        executor.add_node(node)
        nodes.append(node)
        return node
    yield executor, make
    for node in nodes:
        node.destroy_node()
    executor.shutdown()


def _listener(make, name, qos=LOOP_QOS):
    got = []
    node = make(name)
    node.create_subscription(String, 'chatter', lambda m: got.append(m.data), qos)
    return node, got


def test_held_until_the_named_subscriber_listens_then_all_in_order(graph):
    """Messages published before the recorder subscribes reach it (and every other one)."""
    executor, make = graph
    talker = make('talker')
    out = HeldOutput(talker, talker.create_publisher(String, 'chatter', LOOP_QOS),
                     ['recorder'])
    _, early = _listener(make, 'viewer')
    assert spin_until(executor, lambda: out.publisher.get_subscription_count() == 1)
    # the recorder it waits for counts as a subscriber already: it will get every message
    # (the plant builds joint_states only while someone listens)
    assert out.get_subscription_count() == 2
    msg = String()
    for i in range(5):
        msg.data = f'step {i}'   # one message object, reused: held as bytes
        out.publish(msg)
    spin_until(executor, lambda: False, 0.2)
    assert early == [] and out.held is not None, 'held: the recorder is not there'
    _, recorded = _listener(make, 'recorder')
    assert spin_until(executor, lambda: len(recorded) == 5)
    out.publish(String(data='step 5'))
    assert spin_until(executor, lambda: len(recorded) == 6 and len(early) == 6)
    assert recorded == early == [f'step {i}' for i in range(6)]
    assert out.held is None and out.publish == out.inner.publish, 'direct from then on'
    assert out.get_subscription_count() == 2, 'the viewer and the recorder'


def test_a_subscription_it_cannot_serve_does_not_hold_it(graph):
    """One that asks transient-local of a volatile publisher never matches: not waited for."""
    executor, make = graph
    talker = make('talker')
    pub = talker.create_publisher(String, 'chatter', LOOP_QOS)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    _listener(make, 'latched', latched)
    _listener(make, 'recorder')
    assert spin_until(executor, lambda: listened(talker, pub, ['recorder']))
    assert pub.get_subscription_count() == 1 and talker.count_subscribers(pub.topic_name) == 2
    assert not listened(talker, pub, ['recorder', 'absent'])


def test_a_named_subscriber_that_never_comes_holds_for_the_timeout_then_one_warning(graph):
    executor, make = graph
    talker = make('talker')
    talker_logger = WarningLogger(talker.get_logger())
    talker.get_logger = lambda: talker_logger
    out = HeldOutput(talker, talker.create_publisher(String, 'chatter', LOOP_QOS),
                     ['recorder'], timeout_s=0.3)
    _, got = _listener(make, 'viewer')
    assert spin_until(executor, lambda: out.publisher.get_subscription_count() == 1)
    out.publish(String(data='first'))
    assert spin_until(executor, lambda: got == ['first'], 10.0)
    assert len(talker_logger.warnings) == 1 and 'wait_for_subscribers' in \
        talker_logger.warnings[0], talker_logger.warnings


@pytest.mark.parametrize('time_mode, held', [('lockstep', True), ('realtime', False)])
def test_a_loop_nodes_publishers_are_held_in_lockstep_only(graph, time_mode, held):
    executor, make = graph
    node = make('reference_cart', ReferenceCartNode, parameter_overrides=[
        Parameter('time_mode', value=time_mode),
        Parameter('wait_for_subscribers', value=['recorder'])])
    assert isinstance(node.pub_ref, HeldOutput) == held
    assert isinstance(node.pub_accel, HeldOutput) == held
    plain = make('other_cart', ReferenceCartNode,
                 parameter_overrides=[Parameter('time_mode', value=time_mode)])
    assert not isinstance(plain.pub_ref, HeldOutput), 'no wait_for_subscribers: plain'


@pytest.mark.slow
def test_a_run_that_ends_while_an_output_is_held_sends_it_before_its_process_ends(graph):
    """
    A lockstep plant's ``/clock``, held for a recorder that subscribed to ``odom`` only, waits.

    The run (21 steps) ends while the recorder (here: the node that answers ``odom`` with the
    wrench) has not subscribed to ``/clock`` and ``joint_states``; it subscribes after the
    last ``odom``, and gets every step of both from ``t = 0``: the plant's process ended with
    them unsent (CI: a bag whose ``/clock`` was empty, its recorder stopped before it had
    subscribed).
    """
    executor, make = graph
    recorder = make('recorder')
    pub = recorder.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
    odom, clock, joints = [], [], []

    def answer(msg):
        odom.append(stamp_ns(msg.header.stamp))
        wrench = WrenchStamped()
        wrench.header.stamp, wrench.header.frame_id = msg.header.stamp, 'base_link'
        pub.publish(wrench)
    recorder.create_subscription(Odometry, 'odom', answer, LOOP_QOS)
    ns = recorder.get_namespace()
    plant = start_node('plant_simulator', '-r', f'__ns:={ns}', '-r', '/clock:=clock',
                       '--params-file', os.path.join(CONFIG, 'paper.yaml'),
                       '-p', 'enable_odom_tf:=false', '-p', 'duration_s:=0.2',
                       '-p', 'wait_for_subscribers:=[recorder]')
    try:
        assert spin_until(executor, lambda: 200_000_000 in odom or plant.poll() is not None,
                          60.0), 'the run reaches its end'
        recorder.create_subscription(Clock, 'clock', lambda m: clock.append(m.clock), LOOP_QOS)
        recorder.create_subscription(JointState, 'joint_states',
                                     lambda m: joints.append(m.header.stamp), LOOP_QOS)
        every = [k * 10_000_000 for k in range(21)]
        assert spin_until(executor, lambda: len(clock) == len(joints) == 21
                          or plant.poll() is not None, 60.0)
        # acknowledged before it ended (run's deliver): in this process's reader by now
        assert spin_until(executor, lambda: len(clock) == len(joints) == 21, 5.0), \
            (len(clock), len(joints), plant.poll())
        assert [stamp_ns(t) for t in clock] == [stamp_ns(t) for t in joints] == every
        assert plant.wait(timeout=60) == 0
    finally:
        if plant.poll() is None:
            plant.kill()
        err = plant.communicate(timeout=30)[1]
    assert 'ending: waiting for recorder to subscribe to' in err, err
