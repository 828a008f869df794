# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The core is pure numpy: importing all of it loads neither ROS nor the other wings."""

import json
import os
import pkgutil
import subprocess
import sys

import mobile_robot_control.core as core
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

PROBE = """
import importlib, json, pkgutil, sys
import mobile_robot_control.core as core
names = [m.name for m in pkgutil.iter_modules(core.__path__, 'mobile_robot_control.core.')]
for name in names:
    importlib.import_module(name)
print(json.dumps({'modules': names, 'loaded': sorted(sys.modules)}))
"""

FORBIDDEN_ROOTS = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs',
                   'geometry_msgs', 'nav_msgs', 'sensor_msgs', 'rosgraph_msgs',
                   'rosidl_runtime_py', 'ament_index_python', 'mcap', 'matplotlib', 'mujoco')
FORBIDDEN_WINGS = ('mobile_robot_control.nodes', 'mobile_robot_control.bag',
                   'mobile_robot_control.analysis', 'mobile_robot_control.cli',
                   'mobile_robot_control.physics')


@pytest.mark.slow
def test_importing_the_core_loads_no_ros():
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    out = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                         check=True, env=env, cwd=REPO, timeout=120)
    report = json.loads(out.stdout)
    expected = {'model', 'kinematic', 'dynamic', 'reference', 'metrics', 'params', 'scenario',
                'simulate', 'frames', 'errors'}
    assert expected <= {name.rsplit('.', 1)[1] for name in report['modules']}
    loaded = report['loaded']
    ros = [m for m in loaded if m.split('.')[0] in FORBIDDEN_ROOTS]
    assert not ros, f'the core imported {ros}'
    wings = [m for m in loaded if m.startswith(FORBIDDEN_WINGS)]
    assert not wings, f'the core imported {wings}'


def test_the_probe_sees_every_core_module():
    # The subprocess lists the modules itself; this guards the listing against a wrong path.
    here = {m.name for m in pkgutil.iter_modules(core.__path__)}
    assert {'model', 'simulate', 'scenario'} <= here
