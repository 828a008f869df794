# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The README and ``docs/`` cannot drift from the code.

* ``docs/parameters.md`` is what ``parameter_docs`` generates, and its tables match what the
  running nodes declare;
* ``docs/interfaces.md`` lists exactly the topics and types the four nodes create;
* the README stays short, keeps the two commands, and maps every page of ``docs/``;
* every relative link resolves (file and heading), and every executable the docs tell users
  to run is a ``console_scripts`` entry of ``setup.py``.
"""

import glob
import os
import re

import pytest
from rclpy.parameter import Parameter

from conftest import REPO
from entry_points import console_scripts
from mobile_robot_control.nodes import doc
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.path_visualizer import PathVisualizerNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from mobile_robot_control.nodes.tf import tf_message_class
from mobile_robot_control.nodes.wheel_odometry import WheelOdometryNode

pytestmark = pytest.mark.ros

# declared by rclpy itself for every node
BUILTIN = ('use_sim_time', 'start_type_description_service')
BUILTIN_TOPICS = ('/parameter_events',)
NODES = {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
         'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode,
         'wheel_odometry': WheelOdometryNode, 'path_visualizer': PathVisualizerNode}
# endpoints that exist only when asked for: the ros2_control effort interface, the
# nav2 input
VARIANTS = [(DynamicControllerNode, {'command_interface': 'both'}),
            (DynamicControllerNode, {'time_mode': 'realtime', 'command_source': 'velocity',
                                     'cmd_vel_stamped': False}),
            (PlantSimulatorNode, {'command_interface': 'effort'})]
README = os.path.join(REPO, 'README.md')
README_MAX_BYTES = 12_000
DOCS = sorted(glob.glob(os.path.join(REPO, 'docs', '*.md')))
PAGES = [README] + DOCS
# the venv's own tools, which a page may name without them being ours
VENV_TOOLS = ('python', 'python3', 'pip', 'pytest', 'colcon')
# how the docs tell users to start one of our executables
RUN_PATTERNS = (r'ros2 run mobile_robot_control ([\w-]+)', r'\.venv/bin/([\w-]+)',
                r'lib/mobile_robot_control/([\w-]+)', r'\$\(VENV\)/bin/([\w-]+)')
# the styles of start-up that are gone
OLD_STYLES = ('mobile-robot-', 'python -m mobile_robot_control', 'cli demo')


def _read(path):
    with open(path, encoding='utf-8') as f:
        return f.read()


def _rel(path):
    return os.path.relpath(path, REPO)


def _parameter_tables():
    tables, current = {}, None
    for line in _read(os.path.join(REPO, 'docs', 'parameters.md')).splitlines():
        m = re.match(r'#### `(\w+)`', line)
        if m:
            current = tables.setdefault(m.group(1), {})
            continue
        m = re.match(r'\| `([\w.]+)` \| (.*?) \| (.*?) \| (.*?) \| (.*?) \| (.*) \|$', line)
        if m and current is not None:
            unit, description = m.group(3), m.group(6).replace('\\|', '|')
            current[m.group(1)] = (m.group(2), f'{description} [{unit}]' if unit else description,
                                   m.group(5))
    return tables


def _fmt(value):
    if hasattr(value, 'tolist'):
        value = value.tolist()
    return doc._fmt(list(value) if isinstance(value, (list, tuple)) else value)


def _without_code_blocks(text):
    return re.sub(r'^```.*?^```', '', text, flags=re.S | re.M)


def _slug(heading):
    """Return GitHub's anchor of a markdown heading."""
    text = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return text.replace(' ', '-')


def _anchors(path):
    text = _without_code_blocks(_read(path))
    return {_slug(m.group(1)) for m in re.finditer(r'^#+ (.*)$', text, re.M)}


def _links(path):
    """Yield ``(target path, anchor)`` of every relative link of a markdown page."""
    for m in re.finditer(r'\[[^\]]*\]\(([^)\s]+)\)', _without_code_blocks(_read(path))):
        target = m.group(1)
        if re.match(r'[a-z]+:', target):
            continue
        file_part, _, anchor = target.partition('#')
        resolved = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) \
            if file_part else path
        yield resolved, anchor


@pytest.mark.parametrize('node', sorted(NODES))
def test_parameter_tables_match_declared_parameters(ros_context, node):
    """Same names, defaults, units, descriptions and read-only flags as the node declares."""
    tables = _parameter_tables()
    assert node in tables, f'docs/parameters.md has no table for {node}'
    n = NODES[node](context=ros_context)
    try:
        names = [p for p in n._parameters if p not in BUILTIN]
        assert sorted(names) == sorted(tables[node]), 'docs/parameters.md lists others'
        for name in names:
            default, description, at_run_time = tables[node][name]
            declared = n.describe_parameter(name)
            desc = declared.description
            assert description == desc, name
            assert at_run_time == ('no (start-up)' if declared.read_only else 'yes'), name
            # a list of names declared by type and not set has no ROS value: its default
            value = n.params.values[name] \
                if n._parameters[name].type_ == Parameter.Type.NOT_SET \
                else n.get_parameter(name).value
            assert default == _fmt(value), name
            assert desc, f'{name} has no description'
    finally:
        n.destroy_node()


def test_parameters_page_is_what_parameter_docs_writes():
    """docs/parameters.md is generated: regenerate it with `make docs` when this fails."""
    text = _read(os.path.join(REPO, 'docs', 'parameters.md'))
    assert text == doc.page(), 'run `make docs` (parameter_docs --output docs/parameters.md)'
    assert f'generated by `{doc.COMMAND}`' in text


def _documented_topics():
    text = _read(os.path.join(REPO, 'docs', 'interfaces.md'))
    section = text.split('## Topics', 1)[1].split('\n## ', 1)[0]
    topics = {}
    for line in section.splitlines():
        m = re.match(r'\| `([\w/]+)` \| (.*?) \|', line)
        if m:
            name = m.group(1) if m.group(1).startswith('/') else '/' + m.group(1)
            topics[name] = set(re.findall(r'`(\w+/\w+)`', m.group(2)))
    return topics


def test_interfaces_list_the_topics_and_types_of_the_nodes(ros_context):
    """Every topic the loop's nodes create, with its type, is in the table, and no other."""
    from rclpy.parameter import Parameter
    documented = _documented_topics()
    if tf_message_class() is None:
        documented.pop('/tf')  # the nodes publish it when tf2_msgs is installed
    created = {}
    for cls, overrides in [(c, {}) for c in NODES.values()] + VARIANTS:
        n = cls(context=ros_context,
                parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        try:
            for endpoint in list(n.publishers) + list(n.subscriptions):
                if endpoint.topic_name in BUILTIN_TOPICS:
                    continue
                pkg = endpoint.msg_type.__module__.split('.')[0]
                created[endpoint.topic_name] = f'{pkg}/{endpoint.msg_type.__name__}'
        finally:
            n.destroy_node()
    assert sorted(created) == sorted(documented)
    for topic, msg_type in created.items():
        assert msg_type in documented[topic], topic


def test_readme_is_short_and_keeps_the_two_commands():
    """A README is read top to bottom once: under 12 KB, with `make demo` and `make test`."""
    size = os.path.getsize(README)
    assert size < README_MAX_BYTES, f'README.md is {size} bytes'
    text = _read(README)
    assert 'make demo' in text and 'make test' in text


def test_readme_maps_every_page_of_docs():
    """Every docs/*.md the README links exists, and every one of them is linked."""
    linked = {target for target, _ in _links(README)
              if _rel(target).startswith('docs' + os.sep)}
    for target in linked:
        assert os.path.exists(target), _rel(target)
    assert set(DOCS) <= linked, 'pages missing from the README map: ' + ', '.join(
        _rel(p) for p in sorted(set(DOCS) - linked))


@pytest.mark.parametrize('page', PAGES, ids=_rel)
def test_links_resolve(page):
    """Every relative link of a page names an existing file, and an existing heading."""
    for target, anchor in _links(page):
        assert os.path.exists(target), f'{_rel(page)}: no {_rel(target)}'
        if anchor:
            assert target.endswith('.md'), f'{_rel(page)}: anchor into {_rel(target)}'
            assert anchor in _anchors(target), f'{_rel(page)}: no #{anchor} in {_rel(target)}'


def test_executables_named_in_the_docs_are_entry_points():
    """What the docs and the Makefile tell users to run works under ros2 run and the venv."""
    scripts = console_scripts()
    sources = PAGES + [os.path.join(REPO, 'Makefile')]
    for path in sources:
        text = _read(path)
        for pattern in RUN_PATTERNS:
            for name in re.findall(pattern, text):
                if name.isupper():
                    continue  # a placeholder: `.venv/bin/NAME`
                assert name in scripts or name in VENV_TOOLS, f'{_rel(path)}: {name}'
        for old in OLD_STYLES:
            assert old not in text, f'{_rel(path)} still says {old!r}'


def test_usage_lists_every_executable():
    """docs/usage.md names every executable of setup.py."""
    text = _read(os.path.join(REPO, 'docs', 'usage.md'))
    missing = [name for name in console_scripts() if f'`{name}`' not in text]
    assert not missing, missing


def test_every_bringup_option_is_in_the_usage_table():
    """docs/usage.md's row of ``bringup`` names each of its command-line options."""
    from mobile_robot_control.nodes.bringup import parser
    row = next(line for line in _read(os.path.join(REPO, 'docs', 'usage.md')).splitlines()
               if line.startswith('| `bringup` |'))
    options = [o for a in parser()._actions for o in a.option_strings
               if o.startswith('--') and o != '--help']
    assert options and '--intra-process' in options
    for option in options:  # --visualize / --no-visualize: either half
        pair = (option, option.replace('--no-', '--') if option.startswith('--no-')
                else '--no-' + option[2:])
        assert any(f'`{o}' in row for o in pair), option
