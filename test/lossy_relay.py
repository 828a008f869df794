# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A lossy relay of odometry for the fault tests: ``odom_raw`` -> ``odom``, dropping a share.

Each message is dropped with probability ``drop_fraction``, drawn from a seeded
``random.Random`` (the same seed drops the same positions of the stream). Drops are counted
by a :class:`mobile_robot_control.nodes.inputs.DropCounter`, so the relay reports them on
``/diagnostics`` once per second like the loop's nodes (key ``dropped_total``; ``forwarded``
and ``received`` are added), and in :attr:`LossyRelay.dropped` for an in-process test.
"""

import random

from nav_msgs.msg import Odometry
from rclpy.node import Node

from mobile_robot_control.nodes.diagnostics import Diagnostics
from mobile_robot_control.nodes.inputs import DropCounter
from mobile_robot_control.nodes.qos import LOOP_QOS

DROP_REASON = 'dropped on purpose (lossy relay)'


class LossyRelay(Node):
    """Forwards ``source`` to ``target``, dropping each message with ``drop_fraction``."""

    def __init__(self, drop_fraction=0.3, seed=0, source='odom_raw', target='odom',
                 name='lossy_relay', **kwargs):
        super().__init__(name, **kwargs)
        if not 0.0 <= drop_fraction < 1.0:
            raise ValueError(f'drop_fraction {drop_fraction} is not in [0, 1)')
        self.drop_fraction = drop_fraction
        self.source = source
        self.rng = random.Random(seed)
        self.received = 0
        self.forwarded = 0
        self.drops = DropCounter.for_node(self)
        self.diagnostics = Diagnostics(self, self.drops, status=lambda: {
            'received': self.received, 'forwarded': self.forwarded,
            'drop_fraction': self.drop_fraction})
        self.pub = self.create_publisher(Odometry, target, LOOP_QOS)
        self.create_subscription(Odometry, source, self._on_message, LOOP_QOS)

    @property
    def dropped(self):
        """Return the number of messages dropped on purpose."""
        return self.drops.total

    def _on_message(self, msg):
        self.received += 1
        if self.rng.random() < self.drop_fraction:
            self.drops.drop(self.source, DROP_REASON)
            return
        self.forwarded += 1
        self.pub.publish(msg)
