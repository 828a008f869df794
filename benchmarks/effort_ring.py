# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The floor of the effort chain: bare rclpy relays with its hops, processes and QoS.

``effort_ring.py ROLE [ROLE ...] --rate HZ``: the roles given, on one EventsExecutor in this
process (``all``: the four). Each relay takes the message of the hop before and publishes the
next one with its stamp, doing nothing else, with the chain's message types, topics and QoS
(publishers ``LOOP_QOS``, subscriptions the real-time ``REALTIME_INPUT_QOS``):

* ``odometry`` (wheel_odometry's place): ``joint_states`` -> ``odom``;
* ``commander`` (kinematic_commander's): ``odom`` -> ``cmd_vel``, and it takes ``reference``;
* ``controller`` (dynamic_controller's): ``cmd_vel`` -> ``effort_controller/commands`` (the
  stamp in the layout, as the controller writes it), and it takes ``odom``;
* ``reference`` (reference_cart's): ``reference`` on a wall timer at ``--rate``.

Runs until SIGINT or SIGTERM.
"""

import argparse
import signal
import sys

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, MultiArrayLayout

from mobile_robot_control.nodes.effort import STAMP_LABEL
from mobile_robot_control.nodes.qos import LOOP_QOS, REALTIME_INPUT_QOS

ROLES = ('reference', 'controller', 'commander', 'odometry')


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Relay(Node):
    """One hop of the floor: ``role``'s input to its output, the stamp kept."""

    def __init__(self, role, rate_hz, **kw):
        super().__init__(f'floor_{role}', **kw)
        self.role = role
        if role == 'odometry':
            self.out = Odometry()
            self.pub = self.create_publisher(Odometry, 'odom', LOOP_QOS)
            self.create_subscription(JointState, 'joint_states', self._odometry,
                                     REALTIME_INPUT_QOS)
        elif role == 'commander':
            self.out = TwistStamped()
            self.pub = self.create_publisher(TwistStamped, 'cmd_vel', LOOP_QOS)
            self.create_subscription(Odometry, 'odom', self._commander, REALTIME_INPUT_QOS)
            self.create_subscription(Odometry, 'reference', self._keep, REALTIME_INPUT_QOS)
        elif role == 'controller':
            self.pub = self.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                             LOOP_QOS)
            self.create_subscription(TwistStamped, 'cmd_vel', self._controller,
                                     REALTIME_INPUT_QOS)
            self.create_subscription(Odometry, 'odom', self._keep, REALTIME_INPUT_QOS)
        else:
            self.out = Odometry()
            self.pub = self.create_publisher(Odometry, 'reference', LOOP_QOS)
            self.create_timer(1.0 / rate_hz, self._reference,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.kept = None

    def _keep(self, msg):
        self.kept = msg

    def _odometry(self, msg):
        self.out.header.stamp = msg.header.stamp
        self.pub.publish(self.out)

    def _commander(self, msg):
        self.out.header.stamp = msg.header.stamp
        self.pub.publish(self.out)

    def _controller(self, msg):
        dim = MultiArrayDimension(label=f'{STAMP_LABEL}{_ns(msg.header.stamp)}', size=2,
                                  stride=2)
        self.pub.publish(Float64MultiArray(layout=MultiArrayLayout(dim=[dim]),
                                           data=[0.0, 0.0]))

    def _reference(self):
        self.out.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(self.out)


def main(argv=None):
    """Run the relays asked for until stopped."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('roles', nargs='+', choices=ROLES + ('all',))
    ap.add_argument('--rate', type=float, required=True, help="the reference's rate [Hz]")
    args, ros = ap.parse_known_args(argv)
    roles = ROLES if 'all' in args.roles else args.roles
    signal.signal(signal.SIGTERM, signal.default_int_handler)   # SIGTERM ends it as SIGINT
    rclpy.init(args=ros, signal_handler_options=SignalHandlerOptions.NO)
    from rclpy.experimental import EventsExecutor
    ex = EventsExecutor()
    nodes = [Relay(role, args.rate) for role in roles]
    for n in nodes:
        ex.add_node(n)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ex.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
