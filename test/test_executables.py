# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
One way to start things: every executable is a snake_case ``console_scripts`` entry.

The same name works as ``ros2 run mobile_robot_control NAME`` from a colcon install
(``test_colcon_install.py``) and as ``.venv/bin/NAME`` from the venv (here).
"""

import importlib
import os
import re
import subprocess
import sys

from entry_points import command, console_scripts, source_env, venv_executable
import pytest

NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator',
         'bringup', 'recorder', 'player', 'wheel_odometry', 'path_visualizer', 'viewer')
# `make venv` installs the executables in .venv/lib/mobile_robot_control (setup.cfg)
MADE_VENV = os.path.isdir(os.path.join(sys.prefix, 'lib', 'mobile_robot_control'))


def test_names_are_snake_case_and_their_functions_exist():
    """Every entry is ``snake_case = module:function`` and the function can be imported."""
    scripts = console_scripts()
    assert set(NODES) <= set(scripts), 'every node is an executable'
    for name, (module, function) in scripts.items():
        assert re.fullmatch(r'[a-z][a-z0-9_]*', name), name
        assert callable(getattr(importlib.import_module(module), function)), name


@pytest.mark.skipif(not MADE_VENV, reason='not the venv of `make venv`')
def test_every_executable_is_on_the_venv_path():
    """``make venv`` links each executable into .venv/bin, and no stale name is left there."""
    lib = os.path.join(sys.prefix, 'lib', 'mobile_robot_control')
    assert sorted(os.listdir(lib)) == sorted(console_scripts())
    for name in console_scripts():
        path = venv_executable(name)
        assert os.access(path, os.X_OK), name
        assert os.path.realpath(path) == os.path.realpath(os.path.join(lib, name)), name


@pytest.mark.slow
@pytest.mark.parametrize('name', sorted(set(console_scripts()) - set(NODES)))
def test_every_command_answers_help(name):
    """The commands that are not nodes print their usage under their own name."""
    proc = subprocess.run(command(name) + ['--help'], capture_output=True, text=True,
                          env=source_env(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f'usage: {name} '), proc.stdout
