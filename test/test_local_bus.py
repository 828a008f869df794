# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``bringup --intra-process``: the loop's nodes hand each other their messages.

Real nodes on a real executor: the bus (``nodes/local_bus.py``) carries the loop's messages
between its four nodes, and whatever listens from outside the loop (the test's collector,
a recorder) still gets every message over DDS. The run equals the offline simulator as the
loop over DDS does (test_nodes_equivalence.py), with and without a subscriber outside.
"""

import os
import subprocess
import sys

from geometry_msgs.msg import WrenchStamped
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pytest
import rclpy
from rclpy.context import Context

from conftest import CONFIG
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.core.spec import EXECUTORS
from mobile_robot_control.nodes.bringup import Loop
from mobile_robot_control.nodes.executor import make_executor
from mobile_robot_control.nodes.local_bus import LocalBus
from mobile_robot_control.nodes.qos import LOOP_QOS
from ros_helpers import spin_until
from ros_loop import run_bringup
from test_nodes_equivalence import _compare, DURATION, TOL

pytestmark = [pytest.mark.ros, pytest.mark.slow]

UNCERTAIN = os.path.join(CONFIG, 'uncertain.yaml')
ROUTED = {'/clock', '/reference', '/reference/accel', '/odom', '/cmd_vel', '/cmd_accel',
          '/cmd_wrench'}


@pytest.mark.parametrize('executor', EXECUTORS)
def test_intra_process_bringup_equals_offline_simulation(executor):
    """The bus carries the loop; the collector outside it gets every step over DDS."""
    steps = int(round(DURATION * 100)) + 1
    finished, collector, loop = run_bringup(
        UNCERTAIN, DURATION, executor=executor, intra_process=True,
        until=lambda loop: loop.bus.ignored.get('/odom', 0) >= 2 * steps)
    assert finished, 'the lockstep run reached its duration'
    assert set(loop.bus.routes) == ROUTED
    assert loop.bus.routes['/odom'] == 2, 'odom feeds the commander and the controller'
    # the collector listens to odom: the plant published it over DDS too, and the
    # commander's and the controller's own subscriptions set aside both copies of each step
    # (and of each state re-sent, should a step have waited on a loaded machine)
    assert loop.bus.ignored['/odom'] >= 2 * steps and loop.bus.ignored['/odom'] % 2 == 0
    result = simulate(load_scenario(UNCERTAIN), DURATION)
    assert np.max(result.mu_hat) > 0.0, 'the adaptation is exercised'
    _compare(collector, result)


def test_without_a_subscriber_outside_the_loop_nothing_goes_through_the_middleware():
    """
    No outside subscriber: no routed message is published over DDS, and the run is the same.

    In a namespace of its own: the readers of a process an earlier test killed (a recorder)
    stay matched until their lease ends, and the loop would publish over DDS for them.
    """
    finished, _, loop = run_bringup(UNCERTAIN, DURATION, executor='events',
                                    intra_process=True, collect=False,
                                    namespace=f'/alone_{os.getpid()}')
    assert finished
    assert loop.bus.ignored == {}, 'no copy came back through the middleware'
    result = simulate(load_scenario(UNCERTAIN), DURATION)
    x, y, yaw, v, w = loop.plant.plant.odometry()
    np.testing.assert_allclose([x, y, yaw], result.pose[-1], atol=TOL, rtol=0)
    np.testing.assert_allclose([v, w], result.twist[-1], atol=TOL, rtol=0)


def test_an_outside_publisher_on_a_loop_topic_reaches_no_node_and_is_counted():
    """With the bus, the topics between the loop's nodes take nothing from outside it."""
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', UNCERTAIN], context=ctx)
    executor = make_executor('events', context=ctx)
    try:
        loop = Loop(executor, duration_s=1.0, context=ctx, intra_process=True)
        loop.plant.hold = True  # not started: the wrench is the only message
        probe = rclpy.create_node('outside_publisher', context=ctx)
        executor.add_node(probe)
        pub = probe.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
        msg = WrenchStamped()
        msg.wrench.force.x = 5.0
        pub.publish(msg)
        assert spin_until(executor, lambda: loop.bus.ignored.get('/cmd_wrench', 0) >= 1,
                          timeout_s=30.0), 'the plant\'s subscription received it'
        assert loop.plant.k == 0 and loop.plant.plant.applied == (0.0, 0.0)
        assert loop.bus.ignored == {'/cmd_wrench': 1}
        loop.destroy()
        probe.destroy_node()
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize('executor', EXECUTORS)
def test_an_error_in_a_delivered_callback_comes_out_of_the_spin_loop(executor):
    """
    A callback of the bus that raises: its error is raised by ``raise_if_failed``.

    As an error in an executor's callback comes out of ``spin_once``. Raised inside the
    executor's task instead, it took the EventsExecutor down with a segmentation fault.
    """
    ctx = Context()
    rclpy.init(context=ctx)
    ex = make_executor(executor, context=ctx)
    try:
        sender = rclpy.create_node('sender', context=ctx)
        receiver = rclpy.create_node('receiver', context=ctx)
        got = []

        def on_message(data):
            got.append(data)
            if len(got) == 2:
                raise ValueError('the second message')
        bus = LocalBus()   # the transport, given explicitly to two plain rclpy nodes
        inp = bus.input(receiver, on_message)
        inp.attach(receiver.create_subscription(WrenchStamped, 'w', inp.from_middleware,
                                                LOOP_QOS, raw=True))
        pub = bus.output(sender, sender.create_publisher(WrenchStamped, 'w', LOOP_QOS))
        bus.start(ex)
        for node in (sender, receiver):
            ex.add_node(node)
        for _ in range(3):
            pub.publish(WrenchStamped())
        with pytest.raises(ValueError, match='the second message'):
            for _ in range(50):
                ex.spin_once(timeout_sec=0.1)
                bus.raise_if_failed()
        assert len(got) == 2, 'no message is delivered after the error'
        for node in (sender, receiver):
            node.destroy_node()
    finally:
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


def test_bringup_intra_process_records_every_step(tmp_path):
    """``bringup --intra-process --record``: the in-process recorder gets the whole run."""
    bag = tmp_path / 'run.mcap'
    duration = 2.0
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.bringup',
                           '--duration', str(duration), '--intra-process', '--record',
                           str(bag), '--no-visualize', '--quiet', '--ros-args',
                           '--params-file', os.path.join(CONFIG, 'paper.yaml')],
                          capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    stamps = {}
    loop_topics = ROUTED | {'/controller_state', '/tracking_error'}
    with open(bag, 'rb') as f:
        for m in read_ros2_messages(f, topics=sorted(loop_topics)):
            t = m.ros_msg.clock if m.channel.topic == '/clock' else m.ros_msg.header.stamp
            stamps.setdefault(m.channel.topic, set()).add((t.sec, t.nanosec))
    steps = int(round(duration * 100)) + 1
    for topic in sorted(loop_topics):
        assert len(stamps.get(topic, ())) == steps, (topic, sorted(stamps))
