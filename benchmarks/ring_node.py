# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A bare rclpy relay: the floor a lockstep loop of the same hops can approach.

``ring_node.py INDEX COUNT`` subscribes ``ring_<INDEX-1>`` and republishes each message on
``ring_<INDEX>`` (Header messages, the same QoS as the control loop). Node 0 closes the
ring: it starts a lap whenever the previous lap returned.
"""

import sys

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Header

from mobile_robot_control.nodes.qos import LOOP_QOS


class RingNode(Node):
    """One hop of the ring."""

    def __init__(self, index, count, **kw):
        super().__init__(f'ring_{index}', **kw)
        self.index, self.count = index, count
        self.pub = self.create_publisher(Header, f'ring_{index}', LOOP_QOS)
        self.create_subscription(Header, f'ring_{(index - 1) % count}', self._relay, LOOP_QOS)
        self.laps = 0

    def _relay(self, msg):
        if self.index == 0:
            self.laps += 1
            msg.stamp.sec = self.laps
        self.pub.publish(msg)

    def kick(self):
        """Start the first lap (node 0)."""
        self.pub.publish(Header())


def main():
    """Run one relay node until shut down."""
    rclpy.init()
    node = RingNode(int(sys.argv[1]), int(sys.argv[2]))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # SIGTERM during a wait: rclpy's signal handler shut the context down under spin
        if rclpy.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
