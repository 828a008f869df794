# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The plant's description on ``plant_description``: published once, latched (core/description).

Reliable and transient-local with a depth of 1 (what ``robot_state_publisher`` gives
``robot_description``): a subscriber that comes later, a recorder started after the plant,
still gets it; the recorder records it with those QoS (it asks for transient-local when
every publisher offers it).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from ..core.description import describe, TOPIC

DESCRIPTION_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publish_description(node, values, engine='eq12'):
    """Publish the description of a plant with parameter ``values``; return the publisher."""
    pub = node.create_publisher(String, TOPIC, DESCRIPTION_QOS)
    pub.publish(String(data=describe(values, engine)))
    return pub
