# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Real-time mode: wall timers, newest data, command timeouts (0 disables)."""

import math
import os

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from conftest import CONFIG
from ros_helpers import spin_until
from mobile_robot_control.nodes.conversions import odom_to_tuple
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from ros_loop import run_bringup

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.serial]  # real time: alone


@pytest.mark.parametrize('intra_process', [False, True], ids=['dds', 'intra_process'])
def test_realtime_loop_tracks_the_reference(intra_process):
    """The four nodes on wall timers close the loop: the position error shrinks."""
    finished, col, _ = run_bringup(os.path.join(CONFIG, 'paper.yaml'), 4.0,
                                   extra_args=['-p', 'time_mode:=realtime'], timeout_s=60.0,
                                   intra_process=intra_process)
    assert finished
    _, odom = col.series('odom')
    _, ref = col.series('ref')
    assert len(odom) > 100 and len(ref) > 100
    first = math.hypot(odom[0, 0] - ref[0, 0], odom[0, 1] - ref[0, 1])
    # newest data: compare the last odometry with the last reference
    last = math.hypot(odom[-1, 0] - ref[-1, 0], odom[-1, 1] - ref[-1, 1])
    assert first > 0.5 and last < 0.5 * first
    assert all(math.isfinite(x) for row in odom for x in row)


@pytest.mark.parametrize('action,timeout,expect_stop', [
    ('brake', 0.2, True), ('zero', 0.0, False)])
def test_plant_command_timeout(ros_context, action, timeout, expect_stop):
    """With a timeout the plant brakes when wrenches stop; 0 disables the timeout."""
    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('time_mode', value='realtime'), Parameter('cmd_timeout_s', value=timeout),
        Parameter('timeout_action', value=action), Parameter('initial_pose',
                                                             value=[0.0, 0.0, 0.0])])
    probe = Node('probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    pub = probe.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
    odoms = []
    probe.create_subscription(Odometry, 'odom', odoms.append, LOOP_QOS)
    try:
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0, 10.0)
        sent = [0]

        def push():
            msg = WrenchStamped()
            msg.header.stamp = probe.get_clock().now().to_msg()
            msg.wrench.force.x = 100.0
            pub.publish(msg)
            sent[0] += 1
        timer = probe.create_timer(0.01, push)
        assert spin_until(ex, lambda: odoms and odom_to_tuple(odoms[-1])[1][0] > 0.5, 20.0)
        timer.cancel()
        probe.destroy_timer(timer)
        v_at_stop = odom_to_tuple(odoms[-1])[1][0]
        spin_until(ex, lambda: False, 2.0)
        v_end = odom_to_tuple(odoms[-1])[1][0]
    finally:
        plant.destroy_node()
        probe.destroy_node()
        ex.shutdown()
    if expect_stop:
        # without the brake the frictionless plant would coast at v_at_stop
        assert abs(v_end) < 0.2 * v_at_stop, 'braking towards rest after the timeout'
    else:
        assert v_end > v_at_stop, 'no timeout: the last wrench is still applied'
