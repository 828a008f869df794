# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Helpers of the node tests: a collector node and a lockstep run of the loop."""

import time

import numpy as np
from geometry_msgs.msg import AccelStamped, TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from mobile_robot_control.nodes.conversions import odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.qos import LOOP_QOS
from ros_helpers import spin_until

# A test's subscriber that must not lose what it was sent keeps it all. An observer of nodes
# in other processes is not in the loop's pacing, so a test process slower than the nodes
# falls behind them, and with keep-last 100 it lost the samples it had not yet taken (a
# lockstep run of 501 steps then never reached its count; the viewer test lost odometry).
OBSERVER_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=LOOP_QOS.reliability,
                          durability=LOOP_QOS.durability)


class Collector(Node):
    """
    Subscribes the loop's outputs and keeps the last message of each stamp.

    ``keep_all``: for nodes in other processes, which the observer does not pace (it keeps all
    it is sent); on the nodes' own executor it is paced with them, and keep-last 100 bounds
    the work of a test that floods the loop with re-sent states. ``odom_delay_s`` makes it a
    slow observer: it sleeps that long on every odometry message, so that the loop runs ahead
    of it (a recorder on a loaded machine). ``every_output``: it subscribes to every output of
    the loop's nodes, as a recorder does (the nodes may then wait for it:
    ``wait_for_subscribers``).
    """

    def __init__(self, namespace='', odom_delay_s=0.0, keep_all=False, every_output=False,
                 **kwargs):
        super().__init__('collector', namespace=namespace, **kwargs)
        self.odom_delay_s = odom_delay_s
        self.qos = qos = OBSERVER_QOS if keep_all else LOOP_QOS
        self.odom, self.wrench, self.state, self.cmd, self.ref, self.err = ({} for _ in range(6))
        self.subs = {
            'odom': self.create_subscription(Odometry, 'odom', self._odom, qos),
            'reference': self.create_subscription(Odometry, 'reference', self._ref, qos),
            'cmd_wrench': self.create_subscription(WrenchStamped, 'cmd_wrench', self._wrench,
                                                   qos),
            'controller_state': self.create_subscription(JointState, 'controller_state',
                                                         self._state, qos),
            'cmd_vel': self.create_subscription(TwistStamped, 'cmd_vel', self._cmd, qos),
            'tracking_error': self.create_subscription(Vector3Stamped, 'tracking_error',
                                                       self._err, qos),
        }
        if every_output:  # the loop's other outputs too, taken and set aside (a recorder)
            clock = 'clock' if namespace else '/clock'   # a namespaced loop's own clock
            for cls, topic in ((AccelStamped, 'reference/accel'), (AccelStamped, 'cmd_accel'),
                               (Clock, clock), (JointState, 'joint_states')):
                self.subs[topic] = self.create_subscription(cls, topic, lambda _: None, qos,
                                                            raw=True)

    def matched(self, *names):
        """Whether the named subscriptions have a matched publisher each."""
        return all(self.subs[n].get_publisher_count() > 0 for n in names)

    def _odom(self, m):
        if self.odom_delay_s:
            time.sleep(self.odom_delay_s)
        pose, twist = odom_to_tuple(m)
        self.odom[stamp_ns(m.header.stamp)] = (*pose, *twist)

    def _ref(self, m):
        pose, twist = odom_to_tuple(m)
        self.ref[stamp_ns(m.header.stamp)] = (*pose, *twist)

    def _wrench(self, m):
        self.wrench[stamp_ns(m.header.stamp)] = (m.wrench.force.x, m.wrench.torque.z)

    def _state(self, m):
        self.state[stamp_ns(m.header.stamp)] = tuple(m.position)

    def _cmd(self, m):
        self.cmd[stamp_ns(m.header.stamp)] = (m.twist.linear.x, m.twist.angular.z)

    def _err(self, m):
        self.err[stamp_ns(m.header.stamp)] = (m.vector.x, m.vector.y, m.vector.z)

    def series(self, name):
        """Return ``(stamps, values)`` of one stream, sorted by stamp."""
        d = getattr(self, name)
        keys = sorted(d)
        return np.array(keys), np.array([d[k] for k in keys])


def run_bringup(params_file, duration_s, extra_args=(), timeout_s=300.0, executor='single',
                intra_process=False, collect=True, namespace=None, until=None):
    """
    Run the in-process loop for ``duration_s`` of sim time; return the collector's data.

    ``executor``: the kind (``nodes.executor.make_executor``) the loop and collector spin on;
    ``intra_process``: the loop's nodes hand each other their messages (``nodes.local_bus``);
    ``collect``: with the collector (else it is ``None``, and the loop has no subscriber
    outside itself); ``namespace``: the loop's and the collector's (with its own ``clock``).
    After the run the executor spins until the collector has the last step and
    ``until(loop)`` holds (bounded). Returns ``(finished, collector, loop)``.
    """
    from mobile_robot_control.nodes.bringup import Loop
    from mobile_robot_control.nodes.executor import make_executor
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', params_file, *extra_args], context=ctx)
    executor = make_executor(executor, context=ctx)
    try:
        collector = Collector(context=ctx, namespace=namespace or '') if collect else None
        if collector is not None:
            executor.add_node(collector)
        loop = Loop(executor, duration_s=duration_s, context=ctx, intra_process=intra_process,
                    namespace=namespace)
        deadline = time.monotonic() + timeout_s
        while not loop.plant.done.done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
            loop.raise_if_failed()
        finished = loop.plant.done.done()
        # lockstep, the last messages on their way: until the collector has the last state
        # and the answers to the one before it (the last the plant took)
        last, before = loop.plant.t_ns, loop.plant.t_ns - loop.plant.dt_ns
        waits = collector is not None and loop.plant.lockstep

        def arrived():
            return (not waits or last in collector.odom and all(
                before in getattr(collector, s) for s in ('wrench', 'state', 'cmd'))) and (
                until is None or until(loop))
        spin_until(executor, arrived, 30.0)
        loop.destroy()
        if collector is not None:
            collector.destroy_node()
        return finished, collector, loop
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
