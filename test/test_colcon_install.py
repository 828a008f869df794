# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The colcon install tree: what ``ros2 run`` would exec on a Jazzy machine."""

from concurrent.futures import ThreadPoolExecutor
import glob
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from conftest import REPO
from entry_points import console_scripts

pytestmark = [pytest.mark.ros, pytest.mark.slow]

EXECUTABLES = sorted(console_scripts())
NODES = ['reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator',
         'bringup', 'recorder', 'player', 'wheel_odometry', 'path_visualizer', 'viewer']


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
    """package.xml, the parameter files (ros2_control examples too), launch files, policy."""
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
    launch = share / 'mobile_robot_control' / 'launch'
    assert sorted(p.name for p in launch.iterdir()) == \
        sorted(os.path.basename(p) for p in glob.glob(os.path.join(REPO, 'launch',
                                                                   '*.launch.py')))
    assert (launch / 'loop.launch.py').is_file() and (launch / 'controller.launch.py').is_file()
    # the SROS2 policy, for `ros2 security generate_artifacts` (docs/security.md)
    with open(os.path.join(REPO, 'security', 'policy.xml'), encoding='utf-8') as f:
        assert (share / 'mobile_robot_control' / 'security' / 'policy.xml').read_text() == f.read()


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


# ros2 run with the shipped file and one -p each: (parameter,
# -p value, what `ros2 param get` prints, what the node's start-up line says)
CLI_OVERRIDES = {
    'reference_cart': ('shape', 'teleop', 'String value is: teleop',
                       'lockstep, on each /clock: teleop from reference/cmd_vel (Twist'),
    'kinematic_commander': ('k1', '20.0', 'Double value is: 20.0',
                            'lockstep at 100 Hz: eq. 9 (reversible law): k1 = 20, k2 = 8'),
    'dynamic_controller': ('wheel_torque_limit', '15.0', 'Double value is: 15.0',
                           'wheel torque limit 15 N m'),
    'plant_simulator': ('mass', '60.0', 'Double value is: 60.0',
                        'lockstep at 100 Hz: dynamic plant on cmd_wrench, physics at 1000 Hz; '
                        'm = 60 kg'),
}
# the plant waits for this many odometry subscribers: the loop stays still while tested
HOLD = ['-p', 'start_min_subscribers:=100']


def _ros2(env, *args, timeout=60):
    return subprocess.run(['ros2', *args], env=env, capture_output=True, text=True,
                          timeout=timeout)


def _param(env, verb, node, *args, timeout_s=60.0):
    """
    Return ``ros2 param <verb> /<node> ...``'s output once it has found the node (bounded).

    Without the daemon each call discovers the graph anew, and may miss a node that runs.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        proc = _ros2(env, 'param', verb, '--no-daemon', f'/{node}', *args)
        out = proc.stdout.strip() + proc.stderr.strip()
        if 'Node not found' not in out or time.monotonic() > deadline:
            return out


def _cli_env(install_tree, ros2_env):
    """Return the environment of ``ros2`` commands on the install tree (it first)."""
    env = dict(ros2_env)
    here = _install_env(install_tree)
    env['PYTHONPATH'] = os.pathsep.join([here['PYTHONPATH'], ros2_env.get('PYTHONPATH', '')])
    env['AMENT_PREFIX_PATH'] = os.pathsep.join([str(install_tree),
                                                ros2_env['AMENT_PREFIX_PATH']])
    return env


def test_ros2_run_with_the_shipped_file_and_a_p_override(install_tree, ros2_cli_env, tmp_path):
    """
    Each node by ``ros2 run`` with paper.yaml and one ``-p``: the override holds.

    ``--params-file`` the installed ``paper.yaml``, ``-p`` one of its parameters: the node's
    start-up line and ``ros2 param get`` show the override; ``ros2 param set`` of a start-up
    parameter is refused with the reason, that of a run-time one succeeds.
    """
    env = _cli_env(install_tree, ros2_cli_env)
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'  # each line as it is logged

    prefix = _ros2(env, 'pkg', 'prefix', 'mobile_robot_control').stdout.strip()
    assert prefix == str(install_tree), 'ros2 run takes the install tree'
    params = install_tree / 'share' / 'mobile_robot_control' / 'config' / 'paper.yaml'
    procs = {}
    try:
        for node, (name, value, _, _) in CLI_OVERRIDES.items():
            with open(tmp_path / f'{node}.log', 'w') as out:
                procs[node] = subprocess.Popen(
                    ['ros2', 'run', 'mobile_robot_control', node, '--ros-args',
                     '--params-file', str(params), '-p', f'{name}:={value}',
                     *(HOLD if node == 'plant_simulator' else [])],
                    env=env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        # each `ros2 param` call discovers the graph anew (seconds): the gets run side by
        # side, then the sets (one of them changes a value that a get reads)
        gets = [(node, name, shown) for node, (name, _, shown, _) in CLI_OVERRIDES.items()]
        gets.append(('kinematic_commander', 'k2', 'Double value is: 8.0'))
        refused = "Setting parameter failed: '{}' is read-only: set at start-up; restart the node"
        sets = [('mode', 'kinematic', refused.format('mode')),
                ('control_rate_hz', '200.0', refused.format('control_rate_hz')),
                ('mass', '70.0', 'Set parameter successful')]
        with ThreadPoolExecutor(max_workers=len(gets)) as pool:
            got = [pool.submit(_param, env, 'get', node, name) for node, name, _ in gets]
            answers = [f.result() for f in got]
        for (node, name, shown), answer in zip(gets, answers):
            assert answer == shown, (node, name, (tmp_path / f'{node}.log').read_text())
        with ThreadPoolExecutor(max_workers=len(sets)) as pool:
            got = [pool.submit(_param, env, 'set', 'plant_simulator', name, value)
                   for name, value, _ in sets]
            answers = [f.result() for f in got]
        for (name, _, said), answer in zip(sets, answers):
            assert answer == said, name
        assert all(p.poll() is None for p in procs.values()), 'every node still runs'
        for node, (_, _, _, said) in CLI_OVERRIDES.items():
            out = (tmp_path / f'{node}.log').read_text()
            startup = [line for line in out.splitlines() if f'[{node}]: lockstep' in line]
            assert startup and said in startup[0], (node, out)
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)  # ros2 run forwards SIGINT to the node
        for p in procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)
