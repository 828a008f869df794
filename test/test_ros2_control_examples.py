# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ros2_control examples agree with each other and with the nodes.

``config/ros2_control/``: the URDF ``<ros2_control>`` block, the ``controller_manager``
file and the nodes' parameter file name the same joints in the same order, the same torque
limit, and values the nodes accept.
"""

import os
import xml.etree.ElementTree as ET

import yaml

from conftest import CONFIG
from mobile_robot_control.core import spec as S
from mobile_robot_control.core.scenario import load_scenario, read_param_file

EXAMPLES = os.path.join(CONFIG, 'ros2_control')


def _yaml(name):
    with open(os.path.join(EXAMPLES, name), encoding='utf-8') as f:
        return yaml.safe_load(f)


def _robot_values():
    return read_param_file(os.path.join(EXAMPLES, 'robot.yaml'))['/**']


def test_controllers_file_has_an_effort_group_and_a_joint_state_broadcaster():
    doc = _yaml('controllers.yaml')
    cm = doc['controller_manager']['ros__parameters']
    types = {name: v['type'] for name, v in cm.items() if isinstance(v, dict)}
    assert types == {'joint_state_broadcaster': 'joint_state_broadcaster/JointStateBroadcaster',
                     'effort_controller': 'effort_controllers/JointGroupEffortController'}
    values = _robot_values()
    effort = doc['effort_controller']['ros__parameters']
    # the controller's topic and data order are the dynamic_controller's
    assert values['effort_topic'] == 'effort_controller/commands'
    assert effort['joints'] == values['effort_joints']
    jsb = doc['joint_state_broadcaster']['ros__parameters']
    assert sorted(jsb['joints']) == sorted(values['right_wheel_names']
                                           + values['left_wheel_names'])
    assert {'position', 'velocity'} <= set(jsb['interfaces'])


def test_urdf_block_gives_each_wheel_an_effort_command_interface():
    root = ET.parse(os.path.join(EXAMPLES, 'wheels.ros2_control.urdf')).getroot()
    block = root.find('ros2_control')
    assert block.get('type') == 'system' and block.find('hardware/plugin').text
    values = _robot_values()
    limit = values['wheel_torque_limit']
    joints = block.findall('joint')
    assert [j.get('name') for j in joints] == values['right_wheel_names'] + \
        values['left_wheel_names']
    for j in joints:
        commands = j.findall('command_interface')
        assert [c.get('name') for c in commands] == ['effort'], j.get('name')
        params = {p.get('name'): float(p.text) for p in commands[0].findall('param')}
        assert params == {'min': -limit, 'max': limit}
        states = {s.get('name') for s in j.findall('state_interface')}
        assert {'position', 'velocity', 'effort'} <= states


def test_robot_parameters_are_accepted_by_the_nodes():
    scenario = load_scenario(os.path.join(EXAMPLES, 'robot.yaml'))
    ctrl = scenario.values['dynamic_controller']
    assert ctrl['command_interface'] == 'effort' and ctrl['time_mode'] == 'realtime'
    assert ctrl['wheel_torque_limit'] == _robot_values()['wheel_torque_limit']
    names = {s.name for s in S.WHEEL_ODOMETRY}
    odometry = S.check_values('wheel_odometry', {k: v for k, v in _robot_values().items()
                                                 if k in names})
    assert odometry['time_mode'] == 'realtime'
    nominal = scenario.controller().nominal
    assert (odometry['wheel_radius'], odometry['wheel_separation']) == \
        (nominal.wheel_radius, 2.0 * nominal.half_axle_length)
