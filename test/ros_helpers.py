# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Helpers of the bag, recorder and player tests: isolation, bounded waits, subprocesses.

Isolation: ``test/conftest.py`` claims a free ``ROS_DOMAIN_ID`` for the session when pytest
imports it; :func:`isolate` keeps that one, and otherwise (these modules used without that
conftest) picks one at random in 1..100 for the process. Discovery is limited to
localhost; subprocesses inherit both variables.
"""

import itertools
import os
import random
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(os.path.dirname(REPO), 'shared', 'fixtures', 'external')
FIXTURE_BAG = os.path.join(FIXTURES, 'replay_testing_cmd_vel_only.mcap')
SEPARATOR = '\n' + '=' * 80 + '\n'

_DOMAIN = None
_COUNTER = itertools.count()


def isolate():
    """Give this process a private domain and localhost discovery; return the domain id."""
    global _DOMAIN
    conf = sys.modules.get('conftest')
    if conf is not None and hasattr(conf, '_claim_domain') and os.environ.get('ROS_DOMAIN_ID'):
        domain = int(os.environ['ROS_DOMAIN_ID'])
    else:
        if _DOMAIN is None:
            _DOMAIN = random.SystemRandom().randint(1, 100)
        domain = _DOMAIN
        os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return domain


def make_context():
    """Return a private, initialised rclpy ``Context`` on the isolated domain."""
    import rclpy
    from rclpy.context import Context
    domain = isolate()
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    return ctx


def shutdown_context(ctx):
    """Shut a context down (idempotent)."""
    import rclpy
    rclpy.try_shutdown(context=ctx)


def spin_until(executor, predicate, timeout_s=20.0):
    """Spin ``executor`` until ``predicate()`` holds or ``timeout_s`` pass; return it."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        executor.spin_once(timeout_sec=0.02)
    return True


def wait_until(predicate, timeout_s=20.0, period_s=0.02):
    """Poll ``predicate()`` (no spinning) until it holds or ``timeout_s`` pass; return it."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        time.sleep(period_s)
    return True


def unique(prefix):
    """Return a name unique to this process and call, for topics and namespaces."""
    return f'{prefix}_{os.getpid()}_{next(_COUNTER)}'


def node_command(module, *ros_args):
    """Return the command line running ``python -m mobile_robot_control.nodes.<module>``."""
    cmd = [sys.executable, '-m', f'mobile_robot_control.nodes.{module}']
    if ros_args:
        cmd += ['--ros-args', *ros_args]
    return cmd


def start_node(module, *ros_args):
    """Start a node executable as a subprocess (text pipes, isolated environment)."""
    isolate()
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    return subprocess.Popen(node_command(module, *ros_args), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)


def msg_file_text(package, name):
    """Return the text of an installed ``<package>/msg/<name>.msg``, found independently."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes + [sys.prefix]:
        path = os.path.join(prefix, 'share', package, 'msg', name + '.msg')
        if os.path.isfile(path):
            with open(path, encoding='utf-8', newline='') as f:
                return f.read()
    raise FileNotFoundError(f'{package}/msg/{name}.msg')


def hand_schema(root, dependencies):
    """Concatenate a root ``pkg/Type`` and its ``pkg/Type`` dependencies, in the given order."""
    package, name = root.split('/')
    parts = [msg_file_text(package, name)]
    for dep in dependencies:
        package, name = dep.split('/')
        parts.append(f'{SEPARATOR}MSG: {dep}\n{msg_file_text(package, name)}')
    return ''.join(parts)
