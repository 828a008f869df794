# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A bag is a record of truth: replaying its inputs into a fresh controller gives its wrenches.

A lockstep run of the uncertain scenario is recorded (in-process bringup with the recorder);
then the player replays ``cmd_vel``, ``cmd_accel`` and ``odom`` with ``/clock`` from the bag
into a new ``dynamic_controller`` (``use_sim_time``), whose ``cmd_wrench`` must equal the
recorded one stamp for stamp.
"""

import os
import subprocess
import sys

from geometry_msgs.msg import WrenchStamped
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from conftest import CONFIG, REPO
from ros_helpers import spin_until
from mobile_robot_control.bag.reader import read_messages
from mobile_robot_control.nodes.conversions import stamp_ns
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.qos import LOOP_QOS

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SCENARIO = os.path.join(CONFIG, 'uncertain.yaml')


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp('truth') / 'run.mcap'
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.bringup',
                           '--duration', '3', '--record', str(bag), '--quiet', '--ros-args',
                           '--params-file', SCENARIO, '--log-level', 'warn'],
                          capture_output=True, text=True, timeout=180, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    return bag


# Alone, in make test's first phase: the player replays at the bag's rate on the wall clock;
# under the other worker's load the fresh controller answered 187 of 301 steps (2026-12-17)
@pytest.mark.serial
def test_replayed_inputs_reproduce_the_recorded_wrenches(recorded):
    """Same inputs, same stamps: the fresh controller's wrenches equal the recorded ones."""
    want = {}
    for item in read_messages(str(recorded), topics=['/cmd_wrench']):
        msg = item[2]
        want[stamp_ns(msg.header.stamp)] = (msg.wrench.force.x, msg.wrench.torque.z)
    assert len(want) == 301, 'one wrench per control period over 3 s (t = 0 .. 3 s)'
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', SCENARIO], context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    got = {}
    player = None
    try:
        ctrl = DynamicControllerNode(context=ctx, parameter_overrides=[
            Parameter('use_sim_time', value=True)])
        probe = Node('probe', context=ctx)
        probe.create_subscription(
            WrenchStamped, 'cmd_wrench',
            lambda m: got.__setitem__(stamp_ns(m.header.stamp),
                                      (m.wrench.force.x, m.wrench.torque.z)), LOOP_QOS)
        ex.add_node(ctrl)
        ex.add_node(probe)
        player = subprocess.Popen(
            [sys.executable, '-m', 'mobile_robot_control.nodes.player', '--ros-args',
             '-p', f'bag:={recorded}', '-p', 'topics:=[/cmd_vel, /cmd_accel, /odom]',
             '-p', 'publish_clock:=true', '-p', 'wait_for_subscribers_s:=20.0'],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert spin_until(ex, lambda: len(got) >= len(want) or player.poll() is not None, 120)
        spin_until(ex, lambda: len(got) >= len(want), 5.0)
        assert player.wait(timeout=60) == 0, player.stderr.read()
        assert ctrl.get_clock().now().nanoseconds > 0, 'the controller ran on the bag clock'
    finally:
        if player is not None and player.poll() is None:
            player.kill()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)
    missing = sorted(set(want) - set(got))
    assert not missing and set(got) <= set(want), (len(got), len(want), missing[:5])
    for stamp, wrench in want.items():
        assert got[stamp] == pytest.approx(wrench, abs=1e-9), stamp
