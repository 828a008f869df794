# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The offline commands need no ROS: they run with rclpy and the message packages unimportable.

Layers (DESIGN section 9): nothing outside ``nodes/`` imports rclpy; the bags are decoded by
the package's own CDR codec (``bag/cdr.py``). Each command runs in a subprocess whose
``sitecustomize`` puts an import blocker first on ``sys.meta_path``, the installed
executables unchanged.
"""

import os
import subprocess
import sys

from conftest import CONFIG
from entry_points import command, console_scripts, source_env
from ident_runs import record_run, scenario_for
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

BLOCKER = '''
import importlib.abc
import sys


class _NoRos(importlib.abc.MetaPathFinder):
    """Refuse rclpy, the rosidl runtime and every message package."""

    def find_spec(self, name, path=None, target=None):
        top = name.split('.')[0]
        if (top in ('rclpy', 'rpyutils', 'builtin_interfaces') or top.startswith('rosidl')
                or top.endswith(('_msgs', '_interfaces'))):
            raise ImportError(f'{name} is blocked: this process has no ROS')
        return None


sys.meta_path.insert(0, _NoRos())
'''
# the commands that are not nodes, by the module their entry point lives in
OFFLINE = ('simulate', 'report', 'demo', 'compare_controllers', 'montecarlo', 'identify',
           'tune')
# the modules they load on demand (cli.py imports them inside the entry functions)
MODULES = ('mobile_robot_control.analysis.compare', 'mobile_robot_control.analysis.demo',
           'mobile_robot_control.analysis.distributed', 'mobile_robot_control.analysis.figures',
           'mobile_robot_control.analysis.identify', 'mobile_robot_control.analysis.montecarlo',
           'mobile_robot_control.analysis.report', 'mobile_robot_control.analysis.tune',
           'mobile_robot_control.bag.reader', 'mobile_robot_control.core.identify')


@pytest.fixture(scope='module')
def no_ros(tmp_path_factory):
    """Return an environment whose Python processes cannot import rclpy."""
    site = tmp_path_factory.mktemp('no_ros')
    (site / 'sitecustomize.py').write_text(BLOCKER)
    env = source_env()
    env['PYTHONPATH'] = str(site) + os.pathsep + env['PYTHONPATH']
    return env


def _run(args, env, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, env=env, timeout=240, **kwargs)


def test_the_blocker_blocks(no_ros):
    proc = _run([sys.executable, '-c', 'import rclpy'], no_ros)
    assert proc.returncode == 1 and 'rclpy is blocked' in proc.stderr, proc.stderr
    proc = _run([sys.executable, '-c', 'import nav_msgs.msg'], no_ros)
    assert 'nav_msgs is blocked' in proc.stderr, proc.stderr


def test_every_offline_command_imports_without_ros(no_ros):
    scripts = console_scripts()
    lines = ['import importlib']
    for name in OFFLINE:
        module, function = scripts[name]
        lines.append(f'getattr(importlib.import_module({module!r}), {function!r})')
    lines += [f'importlib.import_module({m!r})' for m in MODULES]
    lines.append("print('imported')")
    proc = _run([sys.executable, '-c', '\n'.join(lines)], no_ros)
    assert proc.returncode == 0 and proc.stdout.strip() == 'imported', proc.stderr


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """Record a 20 s excitation run of the plant simulator (here, where rclpy is)."""
    path = tmp_path_factory.mktemp('bag') / 'run.mcap'
    record_run(scenario_for(os.path.join(CONFIG, 'excitation.yaml')), 20.0, str(path))
    return str(path)


def test_identify_and_report_read_a_bag_without_ros(no_ros, bag, tmp_path):
    out = tmp_path / 'identified.yaml'
    proc = _run(command('identify') + [bag, '--out', str(out)], no_ros)
    assert proc.returncode == 0, proc.stderr
    assert 'I + m d^2' in proc.stdout and out.exists()
    proc = _run(command('report') + [bag, '--out', str(tmp_path / 'report'), '--overview-only'],
                no_ros)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / 'report' / 'report.md').exists()
    assert (tmp_path / 'report' / 'overview.png').exists()
    proc = _run(command('simulate') + ['paper', '--duration', '1'], no_ros)
    assert proc.returncode == 0 and 'position error RMS' in proc.stdout, proc.stderr
