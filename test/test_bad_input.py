# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Bad messages at every subscription of every node.

NaN, Inf, absurd magnitudes, a wrong or empty frame_id, stamps going backwards, from the
future and zero (real time) are each dropped and counted with their reason, good messages
are counted as accepted, both counts are reported on ``/diagnostics``, and nothing
non-finite is ever published. Documented exception: commands (body-frame messages) with an
empty frame_id are taken as in ``base_frame_id`` and used.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_system_default

from ros_helpers import spin_until
from mobile_robot_control.nodes.conversions import ns_to_stamp
from mobile_robot_control.nodes.diagnostics import status_values
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode

pytestmark = pytest.mark.ros


def _set_value(msg, value):
    if isinstance(msg, Odometry):
        msg.pose.pose.position.x = value
    elif isinstance(msg, TwistStamped):
        msg.twist.linear.x = value
    elif isinstance(msg, AccelStamped):
        msg.accel.linear.x = value
    else:
        msg.wrench.force.x = value


WORLD, BODY = 'odom', 'base_link'
# (node, its extra parameters, subscription, type, good frame, frame rule)
SUBSCRIPTIONS = [
    (ReferenceCartNode, {'shape': 'teleop', 'teleop_stamped': True}, 'reference/cmd_vel',
     TwistStamped, BODY, 'body'),
    (KinematicCommanderNode, {}, 'reference', Odometry, WORLD, 'world'),
    (KinematicCommanderNode, {}, 'reference/accel', AccelStamped, 'reference', 'any'),
    (KinematicCommanderNode, {}, 'odom', Odometry, WORLD, 'world'),
    (DynamicControllerNode, {}, 'cmd_vel', TwistStamped, BODY, 'body'),
    (DynamicControllerNode, {}, 'cmd_accel', AccelStamped, BODY, 'body'),
    (DynamicControllerNode, {}, 'odom', Odometry, WORLD, 'world'),
    (PlantSimulatorNode, {}, 'cmd_wrench', WrenchStamped, BODY, 'body'),
]
OUTPUTS = {'reference': Odometry, 'cmd_vel': TwistStamped, 'cmd_accel': AccelStamped,
           'cmd_wrench': WrenchStamped, 'odom': Odometry}


def _numbers(msg):
    """Yield every float of a message (recursively)."""
    if isinstance(msg, float):
        yield msg
        return
    if hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            yield from _numbers(getattr(msg, name))
    elif hasattr(msg, '__iter__') and not isinstance(msg, str):
        for x in msg:
            if isinstance(x, float) or hasattr(x, 'get_fields_and_field_types'):
                yield from _numbers(x)


@pytest.mark.parametrize('node_cls,extra,topic,msg_type,frame,rule', SUBSCRIPTIONS,
                         ids=[f'{s[0].__name__}-{s[2]}' for s in SUBSCRIPTIONS])
def test_bad_messages_are_dropped_counted_and_reported(ros_context, node_cls, extra, topic,
                                                       msg_type, frame, rule):
    """Each kind of bad message is dropped with its reason; outputs stay finite."""
    params = [Parameter('time_mode', value='realtime')]
    params += [Parameter(k, value=v) for k, v in extra.items()]
    node = node_cls(context=ros_context, parameter_overrides=params)
    probe = Node('bad_input_probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(probe)
    pub = probe.create_publisher(msg_type, topic, LOOP_QOS)
    outputs = []
    for out_topic, out_type in OUTPUTS.items():
        if out_topic != topic:
            probe.create_subscription(out_type, out_topic, outputs.append, LOOP_QOS)
    diags = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', diags.append,
                              qos_profile_system_default)
    try:
        assert spin_until(ex, lambda: pub.get_subscription_count() > 0, 10.0)
        now = node.get_clock().now().nanoseconds

        def send(value=1.0, frame_id=frame, stamp=None):
            """Publish one message; return 'dropped' or 'accepted', as the node counted it."""
            msg = msg_type()
            msg.header.stamp = ns_to_stamp(now if stamp is None else stamp)
            msg.header.frame_id = frame_id
            if isinstance(msg, Odometry):
                msg.pose.pose.orientation.w = 1.0
            _set_value(msg, value)
            dropped, accepted = node.drops.total, node.drops.accepted.get(topic, 0)
            pub.publish(msg)
            # every message is either dropped or accepted: wait for the node to say which
            assert spin_until(ex, lambda: node.drops.total > dropped
                              or node.drops.accepted.get(topic, 0) > accepted, 10.0), \
                'the node neither dropped nor accepted the message'
            return 'dropped' if node.drops.total > dropped else 'accepted'

        cases = [('non-finite', dict(value=math.nan)), ('non-finite', dict(value=math.inf)),
                 ('absurd', dict(value=1e12)), ('zero stamp', dict(stamp=0)),
                 ('future', dict(stamp=now + 60 * 10 ** 9))]
        if rule != 'any':
            cases.append(('frame_id', dict(frame_id='some_other_frame')))
        if rule == 'world':
            cases.append(('frame_id', dict(frame_id='')))
        for reason, kwargs in cases:
            assert send(**kwargs) == 'dropped', f'{reason} was not dropped'
            assert any(reason in k for k in node.drops.counts), (reason, node.drops.counts)
        assert send(stamp=now) == 'accepted', 'a good message passes'
        good = 1
        if rule == 'body':
            assert send(stamp=now + 1, frame_id='') == 'accepted', \
                'empty body frame = base_link'
            good += 1
        assert send(stamp=now - 10 ** 9) == 'dropped', 'a stamp going backwards was not dropped'
        assert any('backwards' in k for k in node.drops.counts)
        name = node.get_fully_qualified_name()

        def reported():
            for arr in diags:
                for st in arr.status:
                    values = status_values(st)
                    if st.name == name and int(values.get('dropped_total', 0)) >= len(cases) \
                            and int(values.get(f'accepted {topic}', 0)) >= good:
                        return st
            return None
        assert spin_until(ex, lambda: reported() is not None, 5.0)
        st = reported()
        # WARN for the drops (ERROR where a real-time controller's watchdog fired meanwhile:
        # its odometry, all of it dropped, went stale)
        assert st.level in (DiagnosticStatus.WARN, DiagnosticStatus.ERROR)
        assert 'dropped' in st.message
        spin_until(ex, lambda: False, 0.3)
        for msg in outputs:
            assert all(math.isfinite(x) for x in _numbers(msg)), msg
    finally:
        node.destroy_node()
        probe.destroy_node()
        ex.shutdown()
