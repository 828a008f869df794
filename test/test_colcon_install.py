# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The colcon install tree: what ``ros2 run`` would exec on a Jazzy machine (issue 3, item 7)."""

import glob
import os
import shutil
import subprocess
import sys

import pytest

from conftest import REPO
from entry_points import console_scripts

pytestmark = [pytest.mark.ros, pytest.mark.slow]

EXECUTABLES = sorted(console_scripts())
NODES = ['reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator',
         'bringup', 'recorder', 'player', 'wheel_odometry']


@pytest.fixture(scope='module')
def install_tree(tmp_path_factory):
    colcon = os.path.join(os.path.dirname(sys.executable), 'colcon')
    if not os.path.exists(colcon):
        colcon = shutil.which('colcon')
    assert colcon, 'colcon-core is a pinned test dependency'
    base = tmp_path_factory.mktemp('colcon')
    src = base / 'src'
    src.mkdir()
    # build from a copy, as a workspace would hold it, without the venv or caches
    shutil.copytree(REPO, src / 'mobile_robot_control',
                    ignore=shutil.ignore_patterns('.venv', '.git', 'build', 'install', 'log',
                                                  'runs', '__pycache__', '*.egg-info'))
    proc = subprocess.run([colcon, '--log-base', str(base / 'log'), 'build',
                           '--base-paths', str(src), '--build-base', str(base / 'build'),
                           '--install-base', str(base / 'install')],
                          cwd=base, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return base / 'install' / 'mobile_robot_control'


def test_executables_are_in_lib(install_tree):
    """Every console_script of setup.py, and nothing else, is where ``ros2 run`` looks."""
    lib = install_tree / 'lib' / 'mobile_robot_control'
    assert set(NODES) <= set(EXECUTABLES)
    assert sorted(p.name for p in lib.iterdir() if p.is_file()) == EXECUTABLES
    for name in EXECUTABLES:
        assert os.access(lib / name, os.X_OK), name


def _install_env(install_tree):
    env = dict(os.environ)
    site = glob.glob(str(install_tree / 'lib' / 'python3*' / 'site-packages'))
    env['PYTHONPATH'] = os.pathsep.join(site + [env.get('PYTHONPATH', '')])
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(
        [str(install_tree), env.get('AMENT_PREFIX_PATH', sys.prefix)])
    return env


def test_installed_commands_start(install_tree):
    """The installed commands that are not nodes answer --help; parameter_docs its page."""
    env = _install_env(install_tree)
    lib = install_tree / 'lib' / 'mobile_robot_control'
    for name in sorted(set(EXECUTABLES) - set(NODES)):
        proc = subprocess.run([str(lib / name), '--help'], env=env, cwd=str(install_tree),
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, (name, proc.stderr)
        assert proc.stdout.startswith(f'usage: {name} '), (name, proc.stdout)
    proc = subprocess.run([str(lib / 'parameter_docs')], env=env, cwd=str(install_tree),
                          capture_output=True, text=True, timeout=60)
    with open(os.path.join(REPO, 'docs', 'parameters.md'), encoding='utf-8') as f:
        assert proc.stdout == f.read()


def test_share_holds_package_xml_config_and_index_marker(install_tree):
    """package.xml, the parameter files (ros2_control examples too), the index marker."""
    share = install_tree / 'share'
    assert (share / 'mobile_robot_control' / 'package.xml').is_file()
    configs = {os.path.basename(p) for p in glob.glob(str(share / 'mobile_robot_control' /
                                                          'config' / '*.yaml'))}
    assert configs == {os.path.basename(p) for p in glob.glob(os.path.join(REPO, 'config',
                                                                           '*.yaml'))}
    examples = share / 'mobile_robot_control' / 'config' / 'ros2_control'
    assert sorted(p.name for p in examples.iterdir()) == \
        sorted(os.listdir(os.path.join(REPO, 'config', 'ros2_control')))
    assert (share / 'ament_index' / 'resource_index' / 'packages' /
            'mobile_robot_control').is_file()


def test_installed_executable_runs_to_completion(install_tree):
    """The installed bringup runs the paper scenario for 2 s of sim time and exits 0."""
    env = _install_env(install_tree)
    params = install_tree / 'share' / 'mobile_robot_control' / 'config' / 'paper.yaml'
    exe = install_tree / 'lib' / 'mobile_robot_control' / 'bringup'
    proc = subprocess.run([str(exe), '--duration', '2', '--quiet', '--ros-args',
                           '--params-file', str(params)],
                          env=env, cwd=str(install_tree), capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    probe = subprocess.run([sys.executable, '-c', 'import mobile_robot_control; '
                            'print(mobile_robot_control.__file__)'],
                           env=env, cwd=str(install_tree), capture_output=True, text=True,
                           timeout=60)
    assert str(install_tree) in probe.stdout, 'the install tree, not the source, was run'
