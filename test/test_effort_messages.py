# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The effort command's message, without middleware: joint order, the stamp in the layout."""

import pytest
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, MultiArrayLayout

from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.nodes.effort import effort_stamp_ns, EffortInterface, STAMP_LABEL

WHEELS = ['right_wheel_joint', 'left_wheel_joint']


def _interface(order=WHEELS, topic='effort_controller/commands'):
    return EffortInterface({'effort_topic': topic, 'right_wheel_names': WHEELS[:1],
                            'left_wheel_names': WHEELS[1:],
                            'effort_joints': list(order)})


@pytest.mark.parametrize('order', [WHEELS, WHEELS[::-1]])
def test_message_round_trip_in_the_joint_order(order):
    iface = _interface(order)
    msg = iface.message(4.0, -2.0, 1_230_000_000)
    assert list(msg.data) == ([4.0, -2.0] if order == WHEELS else [-2.0, 4.0])
    assert iface.torques(msg) == (4.0, -2.0)
    dim = msg.layout.dim[0]
    assert (dim.label, dim.size, dim.stride) == (f'{STAMP_LABEL}1230000000', 2, 2)
    assert msg.layout.data_offset == 0, 'a JointGroupEffortController reads data from 0'
    assert effort_stamp_ns(msg) == 1_230_000_000
    assert iface.wrong_length(msg) is None


@pytest.mark.parametrize('order', [WHEELS, WHEELS[::-1]])
def test_the_published_bytes_are_the_message(order):
    """What the controller publishes (CDR bytes) reads back as :meth:`message`, field for field."""
    from rclpy.serialization import deserialize_message
    iface = _interface(order)
    data = iface.message_bytes(4.0, -2.0, 1_230_000_000)
    assert deserialize_message(data, Float64MultiArray) == iface.message(4.0, -2.0,
                                                                         1_230_000_000)


def test_commands_of_other_publishers_have_no_stamp():
    assert effort_stamp_ns(Float64MultiArray(data=[1.0, 2.0])) is None
    for label in ('joints', f'{STAMP_LABEL}soon', f'{STAMP_LABEL}-5'):
        layout = MultiArrayLayout(dim=[MultiArrayDimension(label=label, size=2, stride=2)])
        assert effort_stamp_ns(Float64MultiArray(layout=layout, data=[1.0, 2.0])) is None
    assert _interface().wrong_length(Float64MultiArray(data=[1.0])) == '1 efforts for 2 joints'


def test_bad_topic_or_joint_order_is_refused_naming_the_parameter():
    with pytest.raises(ParameterError, match='effort_topic'):
        _interface(topic='two words')
    with pytest.raises(ParameterError, match='effort_joints'):
        _interface(order=['right_wheel_joint', 'caster_joint'])
