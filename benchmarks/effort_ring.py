# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The floor of the effort chain: bare rclpy relays with its hops, processes and QoS.

``effort_ring.py ROLE [ROLE ...] --rate HZ``: the roles given, on one EventsExecutor in this
process (``all``: the four). Each relay takes the message of the hop before and publishes the
next one with its stamp, doing nothing else, with the chain's message types, topics and QoS
(publishers ``LOOP_QOS``, subscriptions the real-time ``REALTIME_INPUT_QOS``), and as little
of rclpy as a relay can use: the bytes it takes are not deserialized, the bytes it sends are a
template of the message (the chain's frames) with the stamp copied in:

* ``odometry`` (wheel_odometry's place): ``joint_states`` -> ``odom``;
* ``commander`` (kinematic_commander's): ``odom`` -> ``cmd_vel``, and it takes ``reference``;
* ``controller`` (dynamic_controller's): ``cmd_vel`` -> ``effort_controller/commands`` (the
  stamp in the layout, as the controller writes it), and it takes ``odom``;
* ``reference`` (reference_cart's): ``reference`` on a wall timer at ``--rate``.

Runs until SIGINT or SIGTERM.
"""

import argparse
import signal
import struct
import sys

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from rclpy.serialization import serialize_message

from mobile_robot_control.bag.cdr import float64_multi_array_bytes
from mobile_robot_control.nodes.effort import STAMP_LABEL
from mobile_robot_control.nodes.qos import LOOP_QOS, REALTIME_INPUT_QOS

ROLES = ('reference', 'controller', 'commander', 'odometry')


STAMP = slice(4, 12)   # a Header first: its stamp right after the 4-byte encapsulation


def _template(msg):
    """Return the CDR bytes of ``msg`` as a bytearray (its stamp to be written in)."""
    return bytearray(serialize_message(msg))


class Relay(Node):
    """One hop of the floor: ``role``'s input to its output, the stamp kept."""

    def __init__(self, role, rate_hz, **kw):
        super().__init__(f'floor_{role}', **kw)
        self.role = role
        odom = Odometry()
        odom.header.frame_id, odom.child_frame_id = 'odom', 'base_link'
        twist = TwistStamped()
        twist.header.frame_id = 'base_link'
        if role == 'odometry':
            self.out = _template(odom)
            self.pub = self.create_publisher(Odometry, 'odom', LOOP_QOS)
            self.create_subscription(JointState, 'joint_states', self._relay,
                                     REALTIME_INPUT_QOS, raw=True)
        elif role == 'commander':
            self.out = _template(twist)
            self.pub = self.create_publisher(TwistStamped, 'cmd_vel', LOOP_QOS)
            self.create_subscription(Odometry, 'odom', self._relay, REALTIME_INPUT_QOS,
                                     raw=True)
            self.create_subscription(Odometry, 'reference', self._keep, REALTIME_INPUT_QOS,
                                     raw=True)
        elif role == 'controller':
            self.pub = self.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                             LOOP_QOS)
            self.create_subscription(TwistStamped, 'cmd_vel', self._controller,
                                     REALTIME_INPUT_QOS, raw=True)
            self.create_subscription(Odometry, 'odom', self._keep, REALTIME_INPUT_QOS,
                                     raw=True)
        else:
            odom.header.frame_id, odom.child_frame_id = 'odom', 'reference'
            self.out = _template(odom)
            self.pub = self.create_publisher(Odometry, 'reference', LOOP_QOS)
            self.create_timer(1.0 / rate_hz, self._reference,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.kept = None

    def _keep(self, data):
        self.kept = data

    def _relay(self, data):
        self.out[STAMP] = data[STAMP]
        self.pub.publish(bytes(self.out))

    def _controller(self, data):
        sec, nanosec = struct.unpack_from('<iI', data, 4)
        self.pub.publish(float64_multi_array_bytes(
            f'{STAMP_LABEL}{sec * 1_000_000_000 + nanosec}', (0.0, 0.0)))

    def _reference(self):
        sec, nanosec = divmod(self.get_clock().now().nanoseconds, 1_000_000_000)
        struct.pack_into('<iI', self.out, 4, sec, nanosec)
        self.pub.publish(bytes(self.out))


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
