# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Every declared parameter of every node refuses out-of-range and wrong-typed values.

The nine nodes with parameters: the loop's four, the recorder, the player,
wheel_odometry, path_visualizer and viewer. Each refusal carries a reason, and the node
keeps its old value and keeps working.
"""

import math

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter
from std_msgs.msg import String

from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.core import params as P
from mobile_robot_control.core.spec import ALL_SPECS, NameListSpec
from mobile_robot_control.nodes.conversions import fill_odom, ns_to_stamp
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.path_visualizer import PathVisualizerNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.player import PlayerNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.recorder import RecorderNode
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from mobile_robot_control.nodes.wheel_odometry import WheelOdometryNode
from ros_helpers import spin_until, unique
from viewer_process import Viewer

pytestmark = pytest.mark.ros

NODES = {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
         'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode,
         'wheel_odometry': WheelOdometryNode, 'path_visualizer': PathVisualizerNode}


def make_node(name, context, tmp_path):
    """Return the node ``name`` with its defaults (the recorder and player need a file)."""
    if name == 'recorder':
        return RecorderNode(context=context, output=str(tmp_path / 'walk.mcap'))
    if name == 'player':
        path = tmp_path / 'walk_play.mcap'
        with BagWriter(path) as w:
            w.write_message('/walk_chatter', String(data='one'), 1000)
        return PlayerNode(context=context, parameter_overrides=[Parameter('bag', value=str(path))])
    return NODES[name](context=context)


def bad_values(spec):
    """Return ``(label, value)`` pairs that must be refused for ``spec``."""
    d = spec.default
    if isinstance(spec, NameListSpec):
        return [('wrong type', 'text'), ('wrong type', [1.0]), ('empty name', ['']),
                ('not a topic name', ['not a topic!'])]
    if isinstance(d, bool):
        return [('wrong type', 'yes'), ('wrong type', 1.0)]
    if isinstance(d, str):
        out = [('wrong type', 1.0), ('wrong type', [1.0])]
        if spec.choices:
            out.append(('not a choice', 'no_such_choice'))
        return out
    if isinstance(d, list):
        out = [('wrong type', 'text'), ('wrong type', True), ('non-finite', [math.nan] * len(d))]
        if spec.length:
            out.append(('wrong length', [float(spec.lo or 0.0)] * (spec.length + 1)))
        if spec.lo is not None:
            out.append(('element below range', [spec.lo - 1.0] * len(d)))
        return out
    if isinstance(d, int):
        return [('wrong type', 'text'), ('wrong type', 1.5), ('below range', int(spec.lo) - 1),
                ('above range', int(spec.hi) + 1)]
    out = [('wrong type', 'text'), ('wrong type', [1.0])]
    if not spec.limit:   # a limit takes NaN (derived) and inf (none)
        out.append(('non-finite', math.nan))
    if spec.lo is not None:
        out.append(('below range', spec.lo - 1.0 - abs(spec.lo)))
    if spec.hi is not None:
        out.append(('above range', spec.hi + 1.0 + abs(spec.hi)))
    return out


def _same(a, b):
    """Whether two parameter dicts are equal, NaN (a limit left to derive) equal to NaN."""
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


def _value(node, name):
    try:
        v = node.get_parameter(name).value
    except ParameterUninitializedException:  # declared by type, never set: a name list
        return None
    return list(v) if hasattr(v, '__len__') and not isinstance(v, str) else v


# the viewer is walked in its own process (test_the_viewer_process_refuses_bad_values)
IN_PROCESS = sorted(set(ALL_SPECS) - {'viewer'})


@pytest.mark.parametrize('node_name', IN_PROCESS)
def test_every_parameter_refuses_bad_values(ros_context, tmp_path, node_name):
    """Out of range, wrong type, non-finite, wrong length, bad choice: all refused."""
    node = make_node(node_name, ros_context, tmp_path)
    try:
        before = {s.name: _value(node, s.name) for s in ALL_SPECS[node_name]}
        core_before = dict(node.params.values)
        refused = 0
        for spec in ALL_SPECS[node_name]:
            for label, value in bad_values(spec):
                try:
                    result = node.set_parameters([Parameter(spec.name, value=value)])[0]
                    ok, reason = result.successful, result.reason
                except Exception as e:  # rclpy may refuse before our callback
                    ok, reason = False, str(e)
                assert not ok, f'{spec.name} accepted {label} {value!r}'
                assert reason.strip(), f'{spec.name}: refused without a reason'
                now = _value(node, spec.name)
                assert now == before[spec.name] or (spec.limit and math.isnan(now) and
                                                    math.isnan(before[spec.name])), spec.name
                refused += 1
        assert _same(node.params.values, core_before), 'the core kept the old values'
        limits = sum(s.limit for s in ALL_SPECS[node_name])
        assert refused >= 3 * len(ALL_SPECS[node_name]) - 2 * limits
    finally:
        node.destroy_node()


def test_the_viewer_process_refuses_bad_values(ros_context):
    """
    The viewer, walked over its parameter services: every bad value refused, with a reason.

    In a process of its own: a Foxglove server started in the test process would leave the
    SDK's threads behind (``viewer_process.py``). Its values are unchanged after the walk.
    """
    from rclpy.parameter_client import AsyncParameterClient
    v = Viewer('/' + unique('viewer_walk'))
    probe = Node('viewer_walk_probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(probe)

    def call(future):
        assert spin_until(ex, future.done, 30.0), 'the viewer answers'
        return future.result()
    try:
        client = AsyncParameterClient(probe, f'{v.ns}/viewer')
        assert spin_until(ex, client.services_are_ready, 30.0), 'its parameter services'
        names = [spec.name for spec in ALL_SPECS['viewer']]
        before = call(client.get_parameters(names)).values
        refused = 0
        for spec in ALL_SPECS['viewer']:
            for label, value in bad_values(spec):
                result = call(client.set_parameters([Parameter(spec.name, value=value)]))
                result = result.results[0]
                assert not result.successful, f'{spec.name} accepted {label} {value!r}'
                assert result.reason.strip(), f'{spec.name}: refused without a reason'
                refused += 1
        assert call(client.get_parameters(names)).values == before, 'the old values kept'
        assert refused >= 3 * len(names)
        assert v.proc.poll() is None, 'and the viewer runs on'
    finally:
        v.stop()
        probe.destroy_node()
        ex.shutdown()


def test_commander_keeps_working_after_refusals(ros_context):
    """After a walk of refusals, the commander still computes commands from its inputs."""
    node = KinematicCommanderNode(context=ros_context)
    for spec in P.COMMANDER:
        for _, value in bad_values(spec):
            try:
                node.set_parameters([Parameter(spec.name, value=value)])
            except Exception:  # noqa: BLE001 - refused by rclpy itself
                pass
    probe = Node('walk_probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(probe)
    cmds = []
    probe.create_subscription(TwistStamped, 'cmd_vel', cmds.append, LOOP_QOS)
    ref = probe.create_publisher(Odometry, 'reference', LOOP_QOS)
    odom = probe.create_publisher(Odometry, 'odom', LOOP_QOS)
    try:
        assert spin_until(ex, lambda: ref.get_subscription_count() > 0
                          and odom.get_subscription_count() > 0, 10.0)
        odom.publish(fill_odom(Odometry(), ns_to_stamp(0), (0.0, 0.0, 0.0), (0.0, 0.0), 'odom',
                               'base_link'))
        ref.publish(fill_odom(Odometry(), ns_to_stamp(0), (0.04, 0.0, 0.0), (0.5, 0.0),
                              'odom', 'reference'))
        assert spin_until(ex, lambda: cmds, 10.0)
        assert cmds[0].twist.linear.x == pytest.approx(0.5 + 10.0 * 0.04)
    finally:
        node.destroy_node()
        probe.destroy_node()
        ex.shutdown()
