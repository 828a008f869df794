# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The package's executables as ``setup.py`` declares them, and how a test runs one."""

import os
import re
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENTRY = re.compile(r"^\s*'(\w+) = (mobile_robot_control[\w.]*):(\w+)',?\s*(#.*)?$", re.M)


def console_scripts():
    """
    Return ``{name: (module, function)}`` of every ``console_scripts`` entry of setup.py.

    setup.py lists them as literal ``'name = module:function'`` strings, one a line.
    """
    with open(os.path.join(REPO, 'setup.py'), encoding='utf-8') as f:
        text = f.read()
    return {name: (module, function) for name, module, function, _ in ENTRY.findall(text)}


def venv_executable(name):
    """Return the path of ``name`` in the running venv's bin folder (it may not exist)."""
    return os.path.join(os.path.dirname(sys.executable), name)


def command(name):
    """
    Return the command line that runs executable ``name``, as a user runs it.

    The venv's ``.venv/bin/<name>`` when ``make venv`` has installed it; otherwise the same
    entry function from the source tree (the tests then still run the code a user runs).
    """
    path = venv_executable(name)
    if os.path.exists(path):
        return [path]
    module, function = console_scripts()[name]
    return [sys.executable, '-c',
            f'import sys; from {module} import {function}; sys.exit({function}())']


def source_env():
    """Return an environment in which the source tree comes first on ``PYTHONPATH``."""
    return dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))


def run_in_process(name, args):
    """
    Run executable ``name``'s entry function here, as ``sys.exit(function(args))`` would.

    Return a ``subprocess.CompletedProcess`` (``returncode``, ``stdout``, ``stderr``). For
    the cases of one executable after one of them has run as a real process (``command``):
    what differs from case to case is the entry function's work, not the process's start.
    """
    import contextlib
    import importlib
    import io
    import subprocess
    module, function = console_scripts()[name]
    entry = getattr(importlib.import_module(module), function)
    out, err = io.StringIO(), io.StringIO()
    argv = [str(a) for a in args]
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = entry(argv)
        except SystemExit as e:   # argparse, or an entry that exits
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return subprocess.CompletedProcess([name, *argv], code or 0, out.getvalue(),
                                       err.getvalue())
