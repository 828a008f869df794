# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The offline loader against rcl itself: the same parameter files read by both.

Each file is given to an rclpy node (``--ros-args --params-file``: the parameter overrides
rclpy hands the node are rcl's reading of the file) and to the offline loader
(:func:`read_param_file` and :func:`parameter_overrides`): the same names, the same types
and values, or both refuse the file. The package's nodes, given a file with a value of the
wrong type, refuse it with the message the loader gives (the loader adds how to write it).

The loader refuses more than rcl where rcl silently ignores a mistake (a section that names
no node, a parameter no node declares: ``test_core_scenario.py``) or reads a file in a way
that depends on its internals (:data:`STRICTER`).
"""

import glob
import importlib.util
import math
import os
import subprocess
import sys
import textwrap

from mobile_robot_control.core import params as P
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.scenario import load_scenario, parameter_overrides, \
    parse_value, read_param_file, ros_type, ScenarioError
import pytest

pytestmark = pytest.mark.ros

CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'config')
SCENARIOS = sorted(glob.glob(os.path.join(CONFIG, '*.yaml')))
REFUSED = 'refused'
# A value that is not set ([]) leaves a node its default since the nodes' parameter binding
# moved to nodes/parameters.py; before, the node refused it ('got None'), the loader not.
NOT_SET_KEEPS_THE_DEFAULT = pytest.mark.skipif(
    importlib.util.find_spec('mobile_robot_control.nodes.parameters') is None,
    reason='the nodes refuse a value that is not set before nodes/parameters.py')


@pytest.fixture(scope='module')
def ros_context():
    """
    Yield one rclpy context for the module, held by an anchor node (overrides conftest's).

    The module reads some 200 files through rcl, each by a node of its own; with a context
    per test, each would create and destroy a DDS participant (rmw_fastrtps makes one with a
    context's first node and destroys it with its last). One participant for all of them:
    the module exercises rcl's parameter parsing, not the middleware's start-up.
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    ctx = Context()
    rclpy.init(context=ctx)
    anchor = Node('yaml_rules_anchor', context=ctx, start_parameter_services=False,
                  enable_rosout=False)
    try:
        yield ctx
    finally:
        anchor.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _canon(value):
    """Return a value comparable across both readers (NaN equal to NaN, -0.0 to itself)."""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, dict):
        return {k: _canon(v) for k, v in value.items()}
    if hasattr(value, 'tolist'):
        value = value.tolist()
    if isinstance(value, (list, tuple)) or type(value).__name__ == 'array':
        return [_canon(v) for v in value]
    return value


def rcl_reading(ctx, args, node='probe', namespace=''):
    """Return ``{name: (type, value)}`` rclpy gives ``node`` for ``args``, or REFUSED."""
    from rclpy._rclpy_pybind11 import RCLError
    from rclpy.node import Node
    try:
        n = Node(node, namespace=namespace or None, context=ctx, cli_args=['--ros-args', *args],
                 start_parameter_services=False, enable_rosout=False)
    except RCLError:
        return REFUSED
    try:
        # the overrides are what rcl made of the file, before any declaration
        return {name: (p.type_.name, _canon(p.value))
                for name, p in n._parameter_overrides.items()}
    finally:
        n.destroy_node()


def offline_reading(path, node='probe', namespace=''):
    """Return ``{name: (type, value)}`` the offline loader gives ``node``, or REFUSED."""
    try:
        sections = read_param_file(path)
    except ScenarioError:
        return REFUSED
    return {name: (ros_type(v), _canon(v))
            for name, v in parameter_overrides(sections, node, namespace).items()}


def _file(tmp_path, text, name='params.yaml'):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding='utf-8')
    return str(path)


def _both(ros_context, path, node='probe', namespace=''):
    ros = rcl_reading(ros_context, ['--params-file', path], node, namespace)
    return ros, offline_reading(path, node, namespace)


# One parameter `v`, written as rcl's parser sees it in the wild; the bad ones both refuse.
VALUES = [
    # doubles
    '1e-4', '1.0e-4', '.5', '5.', '-0.5', '+.5', '1E3', '1.e5', '0.0', '-0.0', '08', '09.5',
    '0x1p3', '0x1.8p1', '1e308', '2.2250738585072014e-308', '0e5',
    '.inf', '-.inf', '+.inf', '.Inf', '-.INF', '.nan', '.NaN', 'inf', '-inf', 'Infinity',
    'nan', '-nan', 'nan(1)', '99999999999999999999', '9223372036854775808',
    # integers
    '65', '-3', '+3', '0', '-0', '00', '0x10', '-0x10', '0X1F', '010', '0755',
    '9223372036854775807', '5 # a comment',
    # bools, in every spelling rcl knows
    'true', 'True', 'TRUE', 'yes', 'Yes', 'YES', 'y', 'Y', 'on', 'On', 'ON',
    'false', 'False', 'FALSE', 'no', 'No', 'NO', 'n', 'N', 'off', 'Off', 'OFF',
    # strings
    'heavy', 'tRue', '"true"', "'65'", '"1e-4"', '""', "''", '" 5"', '~', 'null', '1_000',
    '0o10', '0b101', '0x', '1e', '1e400', '1e-400', '1e-310', '4.9e-324', '1.8e308',
    '.iNf', '-.nan', '+.nan', '.Nan', '12abc', '3.14.15', '2024-01-01', '1:30',
    '!!str 65', '!!str true', '!!str 1e-4', '!!int "5"',
    # tags other than !!str do not change the type
    '!!float 65', '!!int 5', '!!bool yes', '! 65', '!custom 65',
    # block scalars
    '|\n      65', '>-\n      65',
    # lists
    '[1, 2]', '[1.0, 2.0]', '[1e-4, .5, .inf]', '[0x10, 8]', '[true, false]', '[y, yes, off]',
    '[a, b]', '["a", b]', '[a, !!str 5, "6"]', '[]', '\n      - 1.0\n      - 2.0',
    # what rcl refuses
    '', '!!null', '!!str', '[1.0, 2]', '[1, 2.0]', '[1, "2"]', '[a, 1]', '["1", 2]',
    '[1, true]', '[1, ~]', '[1, ""]', '&x 5\n    w: *x',
]


@pytest.mark.parametrize('text', VALUES)
def test_a_value_reads_the_same_offline_and_in_ros(ros_context, tmp_path, text):
    path = _file(tmp_path, f'probe:\n  ros__parameters:\n    v: {text}\n')
    ros, offline = _both(ros_context, path)
    assert offline == ros


# Whole files: structure, nesting, documents, precedence; the bad ones both refuse.
FILES = {
    'nested keys': """
        probe:
          ros__parameters:
            friction: {viscous: [1.0, 2.0], coulomb_speed: .05}
            disturbance:
              constant: [3.0, 4.0]
              seed: 7
        """,
    'a block list': """
        probe:
          ros__parameters:
            v:
              - 1.0
              - 2.0
        """,
    'quoted and odd keys': """
        probe:
          ros__parameters:
            "v w": 1
            5: 1
            true: 2
            a/b: 3
            a.b: 4
        """,
    'empty parameters': 'probe:\n  ros__parameters: {}\n',
    'an empty list is not set': 'probe:\n  ros__parameters:\n    v: []\n    w: 1\n',
    'refused: an empty mapping before another parameter':
        'probe:\n  ros__parameters:\n    v: {}\n    w: 1\n',
    'several documents': """
        probe:
          ros__parameters: {v: 1}
        ---
        probe:
          ros__parameters: {w: 2.0}
        """,
    'nested namespaces': """
        robot_1:
          probe:
            ros__parameters: {v: 1}
        /robot_2:
          probe:
            ros__parameters: {w: 1}
        """,
    'a repeated name, same type: the later': """
        probe:
          ros__parameters:
            v: 1
            v: 2
            a: {b: 1}
            a.b: 2
        """,
    'a later section wins': """
        probe:
          ros__parameters: {v: 1, w: 1}
        /**:
          ros__parameters: {v: 2}
        """,
    'a repeated key keeps its first place': """
        /**:
          ros__parameters: {v: 1}
        probe:
          ros__parameters: {v: 2}
        /**:
          ros__parameters: {v: 3}
        """,
    'keys as written are different sections': """
        probe:
          ros__parameters: {v: 1}
        /**:
          ros__parameters: {v: 2}
        /probe:
          ros__parameters: {v: 3}
        """,
    'a repeated key across documents': """
        /**:
          ros__parameters: {v: 1}
        probe:
          ros__parameters: {v: 2}
        ---
        /**:
          ros__parameters: {v: 3}
        """,
    'refused: ros__parameters without a mapping': 'probe:\n  ros__parameters:\n',
    'refused: no ros__parameters': 'probe: {v: 1}\n',
    'refused: a scalar section': 'probe: 5\n',
    'refused: a list at the top': '- 1\n',
    'refused: ros__parameters at the top': 'ros__parameters: {v: 1}\n',
    'refused: a value beside ros__parameters': """
        probe:
          ros__parameters: {v: 1}
          other: 2
        """,
    'refused: a partial wildcard': '"/probe_*":\n  ros__parameters: {v: 1}\n',
    'refused: a partial namespace wildcard': '"/robot_*/probe":\n  ros__parameters: {v: 1}\n',
    'refused: a hyphen': '/robot-1/probe:\n  ros__parameters: {v: 1}\n',
    'refused: a leading digit': '1probe:\n  ros__parameters: {v: 1}\n',
    'refused: a namespace with a leading digit': '/1/probe:\n  ros__parameters: {v: 1}\n',
    'refused: a repeated slash': '//probe:\n  ros__parameters: {v: 1}\n',
    'refused: a trailing slash': '/probe/:\n  ros__parameters: {v: 1}\n',
    'refused: a space': '"pro be":\n  ros__parameters: {v: 1}\n',
    'refused: a list as a key': 'probe:\n  ros__parameters:\n    ? [a]\n    : 1\n',
    'refused: an empty key': 'probe:\n  ros__parameters:\n    "": 1\n',
    'refused: an alias': 'probe:\n  ros__parameters:\n    v: &a 1\n    w: *a\n',
    'refused: ros__parameters twice': """
        probe:
          ros__parameters: {v: 1}
          ros__parameters: {w: 1}
        """,
}


@pytest.mark.parametrize('name', list(FILES))
def test_a_file_reads_the_same_offline_and_in_ros(ros_context, tmp_path, name):
    path = _file(tmp_path, FILES[name])
    for namespace in ('', '/robot_1', '/robot_2'):
        ros, offline = _both(ros_context, path, namespace=namespace)
        assert offline == ros, namespace
    assert (ros == REFUSED) == name.startswith('refused')


KEYS = ['plant_simulator', '/plant_simulator', '/**', '**', '/*', '*', '/**/plant_simulator',
        '**/plant_simulator', '/*/plant_simulator', '/robot_1/plant_simulator',
        'robot_1/plant_simulator', '/robot_1/**', 'robot_1/**', '/robot_1/*',
        '/robot_1/**/plant_simulator', '/**/robot_1/*', '/**/**', '/**/*', '/*/**',
        '/robot_2/**', '/robot_1', 'plant_simulatorr', '/a/robot_1/plant_simulator']


@pytest.mark.parametrize('namespace', ['', '/robot_1', '/a/robot_1'])
def test_sections_match_a_node_as_in_ros(ros_context, tmp_path, namespace):
    for i, key in enumerate(KEYS):
        path = _file(tmp_path, f"'{key}':\n  ros__parameters:\n    v: 1\n", f'{i}.yaml')
        ros, offline = _both(ros_context, path, 'plant_simulator', namespace)
        assert offline == ros, key


# rcl takes these, but what it makes of them depends on its internals (a parameter given
# twice with two types keeps whichever type rcl looks at first; a list in a list is
# flattened or dropped; an empty mapping is "not set" only at the end of a section); the
# loader refuses them.
STRICTER = {
    'an empty mapping at the end': 'probe:\n  ros__parameters:\n    w: 1\n    v: {}\n',
    'a name given twice with two types': 'probe:\n  ros__parameters:\n    v: 1\n    v: 2.0\n',
    'a list in a list': 'probe:\n  ros__parameters:\n    v: [1, [2, 3]]\n',
    'a mapping in a list': 'probe:\n  ros__parameters:\n    v: [{a: 1}, {a: 2}]\n',
}


@pytest.mark.parametrize('name', list(STRICTER))
def test_what_rcl_garbles_the_loader_refuses(ros_context, tmp_path, name):
    ros, offline = _both(ros_context, _file(tmp_path, STRICTER[name]))
    assert ros != REFUSED and offline == REFUSED


@pytest.mark.parametrize('text', ['1e-4', '65', '010', 'y', 'off', '"5"', 'heavy', '[]',
                                  '[1, 2]', '[1.0, 2.0]', '[a, "b"]', '- 1', '5 # c',
                                  '', '[1, 2.0]', '{a: 1}', 'a: 1', '*x'])
def test_a_command_line_value_reads_as_with_dash_p(ros_context, text):
    ros = rcl_reading(ros_context, ['-p', f'v:={text}'])
    try:
        value = parse_value(text, 'v')
        offline = {'v': (ros_type(value), _canon(value))}
    except ScenarioError:
        offline = REFUSED
    assert offline == ros


def _node_classes():
    from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
    from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
    from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
    from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
    return {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
            'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode}


def _start(ros_context, node, path):
    """Construct the package's ``node`` with the file, as its executable does; return it."""
    return _node_classes()[node](context=ros_context,
                                 cli_args=['--ros-args', '--params-file', path])


def _started_values(ros_context, node, path):
    """Return the checked parameter values ``node`` starts with, given the file."""
    n = _start(ros_context, node, path)
    try:
        return _canon(n.params.values)
    finally:
        n.destroy_node()


@pytest.mark.parametrize('path', SCENARIOS, ids=os.path.basename)
def test_every_shipped_scenario_reads_the_same_offline_and_in_ros(ros_context, path):
    scenario = load_scenario(path)
    for node in P.NODE_SPECS:
        ros, offline = _both(ros_context, path, node)
        assert ros != REFUSED and offline == ros, node
        # and the node itself starts with the values the offline simulator uses
        assert _started_values(ros_context, node, path) == _canon(scenario.values[node])


# A value of the wrong type: the node's start-up message, and the loader's (the same, and
# how to write the value).
WRONG_TYPES = [
    ('plant_simulator', 'mass: 65'),
    ('plant_simulator', 'friction: {viscous: [1, 2]}'),
    ('plant_simulator', 'disturbance: {seed: 1.0}'),
    ('plant_simulator', 'publish_clock: 1'),
    ('plant_simulator', 'mode: 5'),
    ('plant_simulator', 'wheel_radius: heavy'),
    ('plant_simulator', 'initial_pose: 0.0'),
    ('dynamic_controller', "sigma: '1e-4'"),
    ('dynamic_controller', 'k4: [60, 60]'),
    ('dynamic_controller', 'gamma: 500.0'),
    ('kinematic_commander', 'k1: 10'),
    ('reference_cart', 'shape: on'),
    ('reference_cart', 'teleop_stamped: 0'),
]


@pytest.mark.parametrize('node, body', WRONG_TYPES)
def test_a_wrong_type_is_refused_with_the_nodes_message(ros_context, tmp_path, node, body):
    path = _file(tmp_path, f'{node}:\n  ros__parameters:\n    {body}\n')
    with pytest.raises(ParameterError) as offline:
        load_scenario(path)
    with pytest.raises(ParameterError) as ros:
        _start(ros_context, node, path)
    assert ros.value.name == offline.value.name
    assert str(offline.value).startswith(str(ros.value) + '; write ') or \
        str(offline.value).startswith(str(ros.value) + '; quote it')


@pytest.mark.parametrize('section, node, body', [
    ('/**', 'plant_simulator', 'sigma: 1e-4'),  # another node's parameter: the plant ignores it
    ('dynamic_controller', 'dynamic_controller', 'sigma: 1e-4'),
    ('dynamic_controller', 'dynamic_controller', 'k4: [1e2, 6e1]'),
    pytest.param('plant_simulator', 'plant_simulator', 'friction: {viscous: []}',
                 marks=NOT_SET_KEEPS_THE_DEFAULT),
    ('reference_cart', 'reference_cart', 'teleop_stamped: yes'),
])
def test_what_the_loader_takes_a_node_takes_with_the_same_values(ros_context, tmp_path,
                                                                 section, node, body):
    path = _file(tmp_path, f"'{section}':\n  ros__parameters:\n    {body}\n")
    assert _started_values(ros_context, node, path) == _canon(load_scenario(path).values[node])


@pytest.mark.slow
def test_the_executable_prints_the_loaders_message_without_the_hint(tmp_path):
    path = _file(tmp_path, 'plant_simulator:\n  ros__parameters:\n    mass: 65\n')
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.plant_simulator',
                           '--ros-args', '--params-file', path],
                          capture_output=True, text=True, timeout=60)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    with pytest.raises(ParameterError) as err:
        load_scenario(path)
    assert lines[0] == "error: invalid parameter 'mass': Trying to set parameter 'mass' to " \
                       "'65' of type 'INTEGER', expecting type 'DOUBLE': mass"
    assert f'error: {err.value}' == \
        f'{lines[0]}; write 65.0: ROS does not turn an integer into a double'


def test_nan_is_compared_as_nan():
    assert _canon(math.nan) == _canon(float('nan')) and _canon(-0.0) != _canon(0.0)
