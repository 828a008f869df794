# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ros2_control effort interface of the controller and the plant: messages <-> torques.

``effort_controllers/JointGroupEffortController`` takes a ``std_msgs/Float64MultiArray`` on
``<controller>/commands``: one effort per joint, in the order of its ``joints`` parameter,
and no header. :class:`EffortInterface` holds that order (``effort_joints``) against the
right and left wheel joints (``right_wheel_names``, ``left_wheel_names``), checks the topic
name, and converts wheel torques to messages and back (the math: ``core/wheels.py``).

The stamp of the step: the controller describes the array in its layout, one dimension
labelled ``wheel_efforts t_ns=<stamp>`` (size and stride the number of joints), where
``<stamp>`` is that of the odometry it answers in integer nanoseconds. A
JointGroupEffortController reads ``data`` only and ignores the layout; the lockstep plant
reads the stamp from it to match the command to its step and to drop a re-sent one, as it
does with a wrench's header. A command without it (from any other publisher) is taken as
the answer to the state the plant published last.
"""

from rclpy.exceptions import InvalidTopicNameException
from rclpy.validate_topic_name import validate_topic_name
from std_msgs.msg import Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout

from .inputs import MAX_WRENCH
from ..bag.cdr import float64_multi_array_bytes
from ..core.errors import ParameterError
from ..core.spec import wheel_joints
from ..core.wheels import efforts_in_order, joint_permutation, wheel_torques_from_efforts
from ..text import one_line

# An effort command has no header: the input rules that need one (frame, stamp) do not apply,
# and DropCounter.accept() is given this empty one (any frame, never going backwards).
NO_HEADER = Header()
STAMP_LABEL = 'wheel_efforts t_ns='


def effort_stamp_ns(msg):
    """Return the step stamp [ns] an effort command carries in its layout, or ``None``."""
    dims = msg.layout.dim
    if len(dims) != 1 or not dims[0].label.startswith(STAMP_LABEL):
        return None
    try:
        stamp = int(dims[0].label[len(STAMP_LABEL):])
    except ValueError:
        return None
    return stamp if stamp >= 0 else None


class EffortInterface:
    """The effort topic and joint order of a node's ``command_interface`` parameters."""

    def __init__(self, values):
        topic = values['effort_topic']
        try:
            validate_topic_name(topic)
        except InvalidTopicNameException as e:
            raise ParameterError('effort_topic', one_line(e)) from None
        self.topic = topic
        self.joints = list(values['effort_joints'])
        self.permutation = joint_permutation(wheel_joints(values), self.joints)

    def message(self, tau_right, tau_left, t_ns):
        """Return the ``Float64MultiArray`` of the wheel torques, in the joint order."""
        n = len(self.joints)
        dim = MultiArrayDimension(label=f'{STAMP_LABEL}{int(t_ns)}', size=n, stride=n)
        return Float64MultiArray(layout=MultiArrayLayout(dim=[dim]),
                                 data=efforts_in_order(tau_right, tau_left, self.permutation))

    def message_bytes(self, tau_right, tau_left, t_ns):
        """Return :meth:`message` as its CDR bytes (what the controller publishes)."""
        return float64_multi_array_bytes(
            f'{STAMP_LABEL}{int(t_ns)}', efforts_in_order(tau_right, tau_left, self.permutation))

    def groups(self, msg):
        """Return the numbers of ``msg`` to check, with their magnitude limit (DropCounter)."""
        return [(tuple(msg.data), MAX_WRENCH)]

    def wrong_length(self, msg):
        """Return why ``msg`` is not one effort per joint, or ``None``."""
        if len(msg.data) != len(self.joints):
            return f'{len(msg.data)} efforts for {len(self.joints)} joints'
        return None

    def torques(self, msg):
        """Return ``(tau_right, tau_left)`` of a checked effort command."""
        return wheel_torques_from_efforts(msg.data, self.permutation)
