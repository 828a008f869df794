# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Overrides as a ROS user expects them, through rcl's own parsing.

The nodes get their arguments as ``ros2 run`` gives them: the process's (global) ROS
arguments ``--ros-args --params-file F -p name:=value``, parsed by rcl at ``rclpy.init``
(here of a context of the test's own). Node-local ``cli_args`` would not do: rcl merges
those differently (there a ``-p`` beats a node's section). With every shipped scenario:

* each node declares exactly the values the offline loader reads from the file;
* ``-p name:=value`` after the file wins, for every parameter the file sets, in every node
  that declares it (a ``-p`` is a ``/**`` entry, which a section named after the node would
  beat: the shipped files have none);
* ``-p node:name:=value`` (the per-node form) wins over both;
* in one process (``bringup``), a ``-p`` reaches every node that declares the name, and a
  name two nodes declare means the same in both (the robot's ``initial_pose`` is not the
  cart's ``initial_pose_r``).
"""

from contextlib import contextmanager
import glob
import os

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from conftest import CONFIG
from mobile_robot_control.core import params as P
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.scenario import load_scenario, read_param_file
from mobile_robot_control.core.spec import NODE_SPECS, spec
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.parameters import ros_value
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode

pytestmark = pytest.mark.ros

NODES = {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
         'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode}
FILES = sorted(glob.glob(os.path.join(CONFIG, '*.yaml')))
CASES = [(f, n) for f in FILES for n in NODES]
IDS = [f'{os.path.basename(f)}-{n}' for f, n in CASES]


def _declared(node):
    """
    Return the node's parameters as rcl has them.

    One declared by type and never set (a list of names): as the node took it, its default.
    """
    return {name: ros_value(node.get_parameter(name).value)
            if node._parameters[name].type_ != Parameter.Type.NOT_SET
            else node.params.values[name] for name in node.params.specs}


@contextmanager
def launched(node_name, *ros_args):
    """Yield the node ``node_name`` of a process started with ``--ros-args *ros_args``."""
    ctx = Context()
    rclpy.init(context=ctx, args=[node_name, '--ros-args', *ros_args])
    node = None
    try:
        node = NODES[node_name](context=ctx)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def yaml_text(value):
    """Return ``value`` as rcl parses it from ``-p name:=<text>``."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        text = repr(value)
        return text if '.' in text and 'e' not in text else f'{value:.9f}'
    if isinstance(value, list):
        return '[' + ', '.join(yaml_text(v) for v in value) + ']'
    return str(value)


def _candidates(s, value):
    if isinstance(value, bool):
        return [not value]
    if isinstance(value, str):
        return [c for c in (s.choices or ()) if c not in (value, 'waypoints')]
    if isinstance(value, int):
        return [value + 1]
    if isinstance(value, list):
        return [[x * 0.5 for x in value], [-x for x in value], [x + 0.25 for x in value]]
    return [value * 0.5, value + 0.25, value - 0.25]


def other_values(node_name, values, names):
    """
    Return ``{name: value}``: for each of ``names`` a valid value other than ``values``'.

    Each is checked against its spec and the node's configuration is built with all of them
    at once (the core's builder), so that the node accepts the set.
    """
    out = {}
    for name in names:
        s = spec(node_name, name)
        for cand in _candidates(s, values[name]):
            trial = dict(values, **out, **{name: cand})
            try:
                P.BUILDERS[node_name](P.check_values(node_name, trial))
            except ParameterError:
                continue
            if cand != values[name]:
                out[name] = s.check(cand)
                break
        assert name in out, f'no other value for {node_name}.{name}'
    return out


def _file_names(path, node_name):
    """Return the parameter names the file sets that ``node_name`` declares."""
    declared = {s.name for s in NODE_SPECS[node_name]}
    return sorted(n for section in read_param_file(path).values() for n in section
                  if n in declared)


def test_shipped_files_have_one_section_for_every_node():
    """No section named after a node: it would beat every ``-p`` of the command line."""
    for path in FILES:
        assert list(read_param_file(path)) == ['/**'], os.path.basename(path)


@pytest.mark.parametrize('path, node_name', CASES, ids=IDS)
def test_rcl_and_the_offline_loader_read_the_same_values(path, node_name):
    """Every parameter a node declares from the file equals the offline scenario's value."""
    with launched(node_name, '--params-file', path) as node:
        assert _declared(node) == load_scenario(path).values[node_name]


# the files state only what differs from the defaults: some set nothing of a node
SETTING = [(f, n) for f, n in CASES if _file_names(f, n)]


def test_the_override_cases_cover_every_node():
    """Every node has a shipped file that sets some of its parameters (the next test's)."""
    assert {n for _, n in SETTING} == set(NODES)


@pytest.mark.parametrize('path, node_name', SETTING,
                         ids=[f'{os.path.basename(f)}-{n}' for f, n in SETTING])
def test_p_after_the_file_wins_for_every_parameter_it_sets(path, node_name):
    """``--params-file F -p name:=value ...`` for every name of F the node declares."""
    names = _file_names(path, node_name)
    values = load_scenario(path).values[node_name]
    wanted = other_values(node_name, values, names)
    args = ['--params-file', path]
    for name, value in wanted.items():
        args += ['-p', f'{name}:={yaml_text(value)}']
    with launched(node_name, *args) as node:
        got = _declared(node)
        for name, value in wanted.items():
            assert got[name] == pytest.approx(value), name
        assert node.params.values == dict(values, **wanted), 'and the node uses them'


def test_the_per_node_form_wins_over_a_plain_p():
    """``-p node:name:=value`` after the file beats it and a ``-p name:=value``."""
    paper = os.path.join(CONFIG, 'paper.yaml')
    with launched('kinematic_commander', '--params-file', paper, '-p', 'k1:=20.0',
                  '-p', 'kinematic_commander:k1:=30.0', '-p', 'k2:=4.0') as node:
        assert node.gains.k1 == 30.0 and node.gains.k2 == 4.0


def test_order_and_node_sections_as_rcl_has_them(tmp_path):
    """
    What the files are built around, and why the docs say "after the file".

    rcl keeps one entry per section name (``-p name`` is ``/**``, ``-p node:name`` the
    node's), in the order the names first appear on the command line; of the entries that
    match a node the later ones win, and a value for a section already there replaces the
    old one. So a ``-p`` before the file loses to it, and a file with ``/**`` first and a
    section named after the node next (the old shipped files) beats a plain ``-p`` given
    anywhere.
    """
    new = tmp_path / 'new_style.yaml'
    new.write_text('/**:\n  ros__parameters:\n    k1: 12.5\n')
    for before in ('k1:=20.0', 'kinematic_commander:k1:=20.0'):
        with launched('kinematic_commander', '-p', before, '--params-file', str(new)) as node:
            assert node.gains.k1 == 12.5, before
    old = tmp_path / 'old_style.yaml'
    old.write_text('/**:\n  ros__parameters:\n    time_mode: lockstep\n'
                   'kinematic_commander:\n  ros__parameters:\n    k1: 10.0\n')
    with launched('kinematic_commander', '--params-file', str(old), '-p', 'k1:=20.0') as node:
        assert node.gains.k1 == 10.0


def test_one_process_p_reaches_every_node_that_has_the_name():
    """In bringup's four nodes: -p initial_pose moves the robot only, -p control_rate_hz all."""
    from mobile_robot_control.nodes.bringup import Loop
    ctx = Context()
    rclpy.init(context=ctx, args=['--ros-args', '--params-file',
                                  os.path.join(CONFIG, 'paper.yaml'),
                                  '-p', 'initial_pose:=[1.0, 2.0, 0.5]',
                                  '-p', 'control_rate_hz:=50.0', '-p', 'wheel_torque_limit:=15.0'])
    executor = SingleThreadedExecutor(context=ctx)
    try:
        loop = Loop(executor, context=ctx)
        try:
            x, y, yaw, _, _ = loop.plant.plant.odometry()
            assert (x, y, yaw) == pytest.approx((1.0, 2.0, 0.5), abs=1e-12)
            assert loop.reference.cart.pose == (0.0, 0.0, 0.0), "the cart's is initial_pose_r"
            for n in loop.nodes:
                assert n.params.values['control_rate_hz'] == 50.0, n.get_name()
            assert loop.plant.plant.config.wheel_torque_limit == 15.0
            assert loop.controller.controller.config.gains.wheel_torque_limit == 15.0
        finally:
            loop.destroy()
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
