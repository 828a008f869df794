# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The README's parameter tables match what the running nodes declare (so they cannot drift)."""

import os
import re

import pytest

from conftest import REPO
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode

pytestmark = pytest.mark.ros

# declared by rclpy itself for every node
BUILTIN = ('use_sim_time', 'start_type_description_service')
NODES = {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
         'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode}


def _readme_tables():
    text = open(os.path.join(REPO, 'README.md'), encoding='utf-8').read()
    tables, current = {}, None
    for line in text.splitlines():
        m = re.match(r'#### `(\w+)`', line)
        if m:
            current = tables.setdefault(m.group(1), {})
            continue
        m = re.match(r'\| `([\w.]+)` \| (.*?) \| (.*?) \| (.*) \|$', line)
        if m and current is not None:
            current[m.group(1)] = (m.group(2), m.group(4).replace('\\|', '|'))
    return tables


def _fmt(value):
    from mobile_robot_control.nodes.doc import _fmt as fmt
    if hasattr(value, 'tolist'):
        value = value.tolist()
    return fmt(list(value) if isinstance(value, (list, tuple)) else value)


@pytest.mark.parametrize('node', sorted(NODES))
def test_readme_parameter_table_matches_declared_parameters(ros_context, node):
    """Same names, defaults and descriptions as the node's declared parameters."""
    tables = _readme_tables()
    assert node in tables, f'README has no table for {node}'
    n = NODES[node](context=ros_context)
    try:
        names = [p for p in n._parameters if p not in BUILTIN]
        assert sorted(names) == sorted(tables[node]), 'README lists other parameters'
        for name in names:
            default, description = tables[node][name]
            desc = n.describe_parameter(name).description
            assert description == desc, name
            assert default == _fmt(n.get_parameter(name).value), name
            assert desc, f'{name} has no description'
    finally:
        n.destroy_node()
