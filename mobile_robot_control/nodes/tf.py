# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``/tf`` of the nodes that own a pose: one planar transform per sample, as tf2_ros would send.

The plant and ``wheel_odometry`` publish ``odom`` -> ``base_link``, the reference cart
``odom`` -> its own frame: each the pose of the ``nav_msgs/Odometry`` it has just published,
with the same stamp. ``tf2_msgs`` is not on the PyPI index (a Jazzy install has it; here
``../shared/ros2-tools``): without it the node runs as before and says once that ``/tf`` is
off. The transform is packed as CDR bytes into a template of its frames
(:class:`.cdr.TransformWriter`): a node pays one ``struct`` pack and one publish per step.
A repeated stamp (a lockstep plant re-sending its state while it waits, wheel_odometry
answering it) is not sent again: tf2 would drop it with a ``TF_REPEATED_DATA`` warning.
"""

from ..bag.cdr import TransformWriter, Writers
from .conversions import stamp_ns
from .qos import LOOP_QOS

# what tf2_ros's TransformBroadcaster offers (DynamicBroadcasterQoS): reliable, volatile,
# keep-last 100
TF_QOS = LOOP_QOS
TF_TOPIC = '/tf'


def tf_message_class():
    """Return ``tf2_msgs.msg.TFMessage``, or ``None`` when tf2_msgs is not installed."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


class TfPublisher:
    """
    Publishes one transform on ``/tf`` from the pose of an ``Odometry`` message.

    :param node: the node that publishes (its ``create_publisher`` is used).
    :param enabled: the node's ``enable_odom_tf`` parameter; false: no publisher, nothing said.
    :param message_class: the ``TFMessage`` class, or ``None`` (tf2_msgs not installed);
        by default :func:`tf_message_class`.

    ``active`` says whether a ``/tf`` publisher exists; ``published`` counts the messages.
    """

    def __init__(self, node, enabled, message_class=False):
        self.publisher = None
        self.published = 0
        self._last = None  # (stamp, frame, child) of the last transform sent
        if not enabled:
            return
        cls = tf_message_class() if message_class is False else message_class
        if cls is None:
            node.get_logger().warning('tf2_msgs is not installed: /tf is off (odom carries '
                                      'the same pose); enable_odom_tf:=false silences this')
            return
        self._writers = Writers(TransformWriter)  # CDR bytes, packed per transform
        self.publisher = node.create_publisher(cls, TF_TOPIC, TF_QOS)

    @property
    def active(self):
        """Whether this node publishes ``/tf``."""
        return self.publisher is not None

    def publish(self, odom):
        """
        Publish ``odom.header.frame_id`` -> ``odom.child_frame_id`` at ``odom``'s pose.

        Unless the last transform sent had the same stamp and frames.
        """
        if self.publisher is None:
            return
        h, p = odom.header, odom.pose.pose
        self.publish_pose(stamp_ns(h.stamp), h.frame_id,
                          odom.child_frame_id,
                          (p.position.x, p.position.y, p.position.z, p.orientation.x,
                           p.orientation.y, p.orientation.z, p.orientation.w))

    def publish_pose(self, stamp_ns, frame_id, child_frame_id, pose):
        """
        Publish ``frame_id -> child_frame_id`` at ``pose = (x, y, z, qx, qy, qz, qw)``.

        Unless the last transform sent had the same stamp and frames.
        """
        if self.publisher is None:
            return
        key = (stamp_ns, frame_id, child_frame_id)
        if key == self._last:
            return
        self._last = key
        self.publisher.publish(self._writers.get(frame_id, child_frame_id).pack(stamp_ns, pose))
        self.published += 1
