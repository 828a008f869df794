# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Custom references: teleop input, and a reference published by a node of the user's own."""

import math
import os

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from conftest import CONFIG
from ros_helpers import spin_until
from mobile_robot_control.core import params as P
from mobile_robot_control.core.reference import ReferenceCart
from mobile_robot_control.nodes.conversions import fill_odom, ns_to_stamp, odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.executor import make_executor
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import CLOCK_QOS, LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode

pytestmark = pytest.mark.ros


def test_teleop_reference_follows_twist_stream(ros_context):
    """In teleop mode the cart integrates the Twist stream on reference/cmd_vel."""
    # The teleop watchdog runs on wall time: off here, so that a slow machine cannot zero the
    # command between two ticks (the watchdog is not what this test is about).
    cart_node = ReferenceCartNode(context=ros_context,
                                  parameter_overrides=[Parameter('shape', value='teleop'),
                                                       Parameter('teleop_timeout_s', value=0.0)])
    probe = Node('teleop_probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(cart_node)
    ex.add_node(probe)
    twist_pub = probe.create_publisher(Twist, 'reference/cmd_vel', LOOP_QOS)
    clock_pub = probe.create_publisher(Clock, '/clock', CLOCK_QOS)
    refs = []
    probe.create_subscription(Odometry, 'reference', refs.append, LOOP_QOS)
    assert spin_until(ex, lambda: twist_pub.get_subscription_count() > 0
                      and clock_pub.get_subscription_count() > 0, 10.0)
    values = P.defaults('reference_cart')
    values['shape'] = 'teleop'
    values['teleop_timeout_s'] = 0.0
    offline = ReferenceCart(P.reference_config(values))
    segments = [((0.5, 0.0), 100), ((0.4, 0.5), 100), ((0.3, -0.3), 100)]
    k = 0
    try:
        for (v, w), n in segments:
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = v, w
            twist_pub.publish(cmd)
            assert spin_until(ex, lambda: cart_node.cart._command == (v, w), 10.0)
            offline.set_command(v, w)
            for _ in range(n):
                k += 1
                clock_pub.publish(Clock(clock=ns_to_stamp(k * 10_000_000)))
                assert spin_until(ex, lambda: len(refs) >= k, 10.0)
                offline.advance(k * 0.01)
        pose, twist = odom_to_tuple(refs[-1])
        assert stamp_ns(refs[-1].header.stamp) == k * 10_000_000
        assert pose == pytest.approx(offline.pose, abs=1e-12)
        assert twist == (0.3, -0.3)
        # and it did move along the commanded arcs, not stay put
        assert math.hypot(pose[0], pose[1]) > 1.0
    finally:
        cart_node.destroy_node()
        probe.destroy_node()
        ex.shutdown()


class LaneChangeReference(Node):
    """
    A user's own reference (a shape the package does not ship): y = A sin(2 pi x / L).

    Publishes ``reference`` on every ``/clock`` tick, with the cart speed ``v`` along x.
    """

    A, L, V = 0.5, 6.0, 0.4

    def __init__(self, **kw):
        super().__init__('lane_change_reference', **kw)
        self.pub = self.create_publisher(Odometry, 'reference', LOOP_QOS)
        self.create_subscription(Clock, '/clock', self._tick, CLOCK_QOS)

    def state(self, t):
        """Pose and twist (v_r, w_r) at time ``t``."""
        k = 2.0 * math.pi / self.L
        x = self.V * t
        dx, dy = self.V, self.A * k * math.cos(k * x) * self.V
        ddx, ddy = 0.0, -self.A * k * k * math.sin(k * x) * self.V ** 2
        v = math.hypot(dx, dy)
        w = (dx * ddy - dy * ddx) / (v * v)
        return (x, self.A * math.sin(k * x), math.atan2(dy, dx)), (v, w)

    def _tick(self, msg):
        t_ns = stamp_ns(msg.clock)
        pose, twist = self.state(t_ns * 1e-9)
        self.pub.publish(fill_odom(Odometry(), ns_to_stamp(t_ns), pose, twist, 'odom',
                                   'reference'))


@pytest.mark.slow
def test_robot_tracks_a_reference_published_by_another_node(ros_context):
    """
    No reference_cart: the commander tracks whatever publishes ``reference``.

    Bound: after 30 s the position error stays below 5 cm over the last 10 s.
    """
    path = os.path.join(CONFIG, 'uncertain.yaml')
    from rclpy.context import Context
    import rclpy
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', path], context=ctx)
    # the nodes' own default executor (rclpy's EventsExecutor): 30 s of lockstep, 2x faster
    ex = make_executor('events', context=ctx)
    nodes = []
    try:
        ref = LaneChangeReference(context=ctx)
        nodes.append(ref)
        nodes.append(KinematicCommanderNode(
            context=ctx, parameter_overrides=[Parameter('reference_accel_required',
                                                        value=False)]))
        nodes.append(DynamicControllerNode(context=ctx))
        odoms = []
        probe = Node('probe', context=ctx)
        probe.create_subscription(Odometry, 'odom', odoms.append, LOOP_QOS)
        nodes.append(probe)
        plant = PlantSimulatorNode(context=ctx, parameter_overrides=[
            Parameter('duration_s', value=30.0), Parameter('initial_pose',
                                                           value=[0.0, -0.3, 0.0]),
            Parameter('start_min_subscribers', value=3)])
        nodes.append(plant)
        for n in nodes:
            ex.add_node(n)
        assert spin_until(ex, lambda: plant.done.done(), 240.0)
        spin_until(ex, lambda: False, 0.2)
    finally:
        for n in nodes:
            n.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)
    by_stamp = {stamp_ns(m.header.stamp): odom_to_tuple(m)[0] for m in odoms}
    errs = []
    for t_ns, pose in by_stamp.items():
        if t_ns >= 20e9:
            rp, _ = ref.state(t_ns * 1e-9)
            errs.append(math.hypot(rp[0] - pose[0], rp[1] - pose[1]))
    assert len(errs) > 900
    assert np.max(errs) < 0.05, f'max position error over 20-30 s: {np.max(errs):.4f} m'
    assert ref.state(30.0)[0][0] > 10.0, 'the reference did travel'
