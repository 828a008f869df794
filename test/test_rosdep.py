# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``rosdep install --from-paths src`` resolves every key of package.xml on Jazzy.

Against ``../shared/rosdep/jazzy-noble-keys.tsv`` (the keys of ros/rosdistro for Jazzy, with
whether each has an Ubuntu rule; the tests skip with a reason when it is absent): every
dependency of package.xml is a key there that resolves on Ubuntu (a rule for ``ubuntu`` or
a released ROS package). And nothing is missing: every third-party module the package and
its tests import is covered by a key of package.xml or, when it has no key, by the pip line
of the README.
"""

import ast
import os
import re
import sys
import xml.etree.ElementTree as ET

import pytest

from conftest import REPO

KEYS_TSV = os.path.join(os.path.dirname(REPO), 'shared', 'rosdep', 'jazzy-noble-keys.tsv')
DEPEND_TAGS = ('depend', 'build_depend', 'build_export_depend', 'buildtool_depend',
               'buildtool_export_depend', 'exec_depend', 'test_depend', 'doc_depend')
RESOLVES_ON_UBUNTU = ('ubuntu', 'ros-package')

# import name -> the rosdep key that provides it
KEY_OF_MODULE = {
    'rclpy': 'rclpy', 'builtin_interfaces': 'builtin_interfaces', 'std_msgs': 'std_msgs',
    'geometry_msgs': 'geometry_msgs', 'nav_msgs': 'nav_msgs', 'sensor_msgs': 'sensor_msgs',
    'rosgraph_msgs': 'rosgraph_msgs', 'diagnostic_msgs': 'diagnostic_msgs',
    'rcl_interfaces': 'rcl_interfaces', 'ament_index_python': 'ament_index_python',
    'tf2_msgs': 'tf2_msgs', 'launch': 'launch', 'launch_ros': 'launch_ros',
    'lifecycle_msgs': 'lifecycle_msgs',
    'visualization_msgs': 'visualization_msgs',
    'numpy': 'python3-numpy', 'numba': 'python3-numba', 'yaml': 'python3-yaml',
    'llvmlite': 'python3-numba',  # numba's compiler (Ubuntu's python3-numba depends on it)
    'scipy': 'python3-scipy',
    'matplotlib': 'python3-matplotlib', 'mujoco': 'python3-mujoco-pip',
    'PIL': 'python3-matplotlib',  # optional (compare.py); Ubuntu's matplotlib depends on it
    # the tests
    'pytest': 'python3-pytest', 'hypothesis': 'python3-hypothesis',
    'rosbags': 'python3-rosbags-pip', 'mcap_ros2': 'mcap-ros2-support',
    'ament_flake8': 'ament_flake8', 'ament_pep257': 'ament_pep257',
    'websockets': 'python3-websockets', 'google': 'python3-protobuf',  # the viewer's client
}
# import name -> its pip distribution, for the modules without a rosdep key
PIP_ONLY = {'mcap': 'mcap', 'foxglove': 'foxglove-sdk', 'dask': 'dask', 'optuna': 'optuna'}
# the package, and the tests' and benchmarks' own modules (imported by one another)
LOCAL = {'mobile_robot_control'} | {
    os.path.splitext(f)[0] for d in ('test', 'benchmarks')
    for f in os.listdir(os.path.join(REPO, d)) if f.endswith('.py')}


def _keys():
    if not os.path.exists(KEYS_TSV):
        pytest.skip(f'no rosdep key list at {KEYS_TSV} (../shared/rosdep/README.md)')
    keys = {}
    with open(KEYS_TSV, encoding='utf-8') as f:
        for line in f:
            if line.strip():
                key, source, rule = line.rstrip('\n').split('\t')
                keys[key] = (source, rule)
    return keys


def _dependencies():
    """Return ``[(tag, key)]`` of package.xml."""
    root = ET.parse(os.path.join(REPO, 'package.xml')).getroot()
    return [(tag, el.text.strip()) for tag in DEPEND_TAGS for el in root.iter(tag)]


def _imports(folder):
    """Return the top-level names of the modules the Python files under ``folder`` import."""
    names = set()
    for dirpath, _, files in os.walk(os.path.join(REPO, folder)):
        for name in files:
            if not name.endswith('.py'):
                continue
            with open(os.path.join(dirpath, name), encoding='utf-8') as f:
                tree = ast.parse(f.read())
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names.update(a.name.split('.')[0] for a in node.names)
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names.add(node.module.split('.')[0])
    return {n for n in names if n not in sys.stdlib_module_names and n not in LOCAL}


def test_every_key_resolves_for_jazzy_on_ubuntu():
    keys = _keys()
    deps = _dependencies()
    assert deps, 'package.xml has dependencies'
    unknown = [key for _, key in deps if key not in keys]
    assert not unknown, f'not rosdep keys for Jazzy: {unknown} (no rule: a README pip line)'
    no_rule = [key for _, key in deps if keys[key][1] not in RESOLVES_ON_UBUNTU]
    assert not no_rule, f'keys without an Ubuntu rule: {no_rule}'


def test_package_xml_is_a_valid_format_3_manifest():
    # catkin_pkg reads package.xml for colcon and rosdep (colcon-ros brings it)
    parse_package = pytest.importorskip('catkin_pkg.package', reason='catkin_pkg is not '
                                        'installed (colcon-ros brings it)').parse_package
    warnings = []
    package = parse_package(os.path.join(REPO, 'package.xml'), warnings=warnings)
    package.validate()
    assert package.package_format == 3 and not warnings
    assert package.get_build_type() == 'ament_python'


@pytest.mark.slow
@pytest.mark.parametrize('folder, tags', [('mobile_robot_control', ('exec_depend', 'depend')),
                                          ('launch', ('exec_depend', 'depend')),
                                          ('test', DEPEND_TAGS)])
def test_every_import_has_a_dependency(folder, tags):
    """A module the package (or a test) imports is a key of package.xml, or in the pip line."""
    declared = {key for tag, key in _dependencies() if tag in tags}
    missing = []
    for module in sorted(_imports(folder)):
        if module in PIP_ONLY:
            continue  # test_readme_installs_what_has_no_key
        if KEY_OF_MODULE.get(module) not in declared:
            missing.append(f'{module} ({KEY_OF_MODULE.get(module, "no known key")})')
    assert not missing, f'{folder} imports modules package.xml does not provide: {missing}'


def test_readme_installs_what_has_no_key():
    """The README's Jazzy steps install each dependency without a key with pip."""
    keys = _keys()
    with open(os.path.join(REPO, 'README.md'), encoding='utf-8') as f:
        readme = f.read()
    section = readme.split('## On a ROS 2 Jazzy machine', 1)[1].split('\n## ', 1)[0]
    pip_lines = [line for line in section.splitlines() if re.search(r'\bpip3? install\b', line)]
    assert pip_lines, 'a pip line in the Jazzy steps'
    for module, dist in PIP_ONLY.items():
        assert dist not in keys and f'python3-{dist}' not in keys, f'{dist} has a key now'
        assert any(re.search(rf'[\s\'"]{re.escape(dist)}([=<>\'"\s]|$)', line)
                   for line in pip_lines), f'no pip line installs {dist}'
    assert 'rosdep install --from-paths src' in section
    # rosdep installs the pip keys (python3-rosbags-pip, mcap-ros2-support) with pip, which
    # Ubuntu Noble refuses without this (PEP 668; rosdep's docs: pip_and_pep_668)
    assert 'PIP_BREAK_SYSTEM_PACKAGES=1' in section
