# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Test isolation: a ROS domain of our own, discovery on localhost only.

At import, before any test creates a ROS context, the session takes the first free
``ROS_DOMAIN_ID`` in 1..100 by holding an exclusive lock on a file in the temp directory,
so that two test runs on one machine never hear each other. Subprocesses inherit it. A test
that SIGKILLs nodes takes another domain for itself (:func:`own_domain`).
"""

import fcntl
import os
import subprocess
import sys
import tempfile
import time

import pytest

_LOCKS = []  # the domains this session holds, to its end


def _claim_domain():
    """Take the first free ``ROS_DOMAIN_ID`` in 1..100, held until the session ends."""
    start = os.getpid() % 100
    for i in range(100):
        domain = 1 + (start + i) % 100
        path = os.path.join(tempfile.gettempdir(), f'mobile_robot_control_domain_{domain}.lock')
        f = open(path, 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _LOCKS.append(f)
        return domain
    raise RuntimeError('no free ROS_DOMAIN_ID in 1..100')


os.environ['ROS_DOMAIN_ID'] = str(_claim_domain())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '1')
# the batch's compiled loop shares its robots among numba's threads (one per core): one here,
# where two test workers share the two cores with DDS tests (a test runs it on two)
os.environ.setdefault('NUMBA_NUM_THREADS', '1')

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')
FIXTURES = os.path.join(os.path.dirname(REPO), 'shared', 'fixtures', 'external')
ROS2_TOOLS = os.path.join(os.path.dirname(REPO), 'shared', 'ros2-tools')


def pytest_unconfigure(config):
    """Release the session's domains (their locks) as it ends."""
    while _LOCKS:
        _LOCKS.pop().close()


@pytest.fixture
def own_domain(monkeypatch):
    """
    Give the test a ROS domain of its own, used by no other test of the session; return it.

    For a test that must be alone on an absolute topic (``/clock``), and the tests that
    SIGKILL a node: a process killed while it has Fast DDS's shared memory
    open can leave that memory (``/dev/shm``, named after the domain's ports) in a state
    that blocks other participants of its domain (eProsima/Fast-DDS#1144). The test's
    subprocesses inherit the domain, and the contexts created after this fixture (list it
    first) use it; the session's domain stays clean for the tests that follow.
    """
    domain = _claim_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    return domain


@pytest.fixture(scope='session')
def ros2_cli_env():
    """
    Return the environment in which the real Jazzy ``ros2`` command runs; skip without it.

    ``../shared/ros2-tools`` (see its README) holds ros2cli for a pip-only venv: its
    ``install.sh`` puts it into this test's venv (idempotent, a few seconds) and writes
    ``ros2-tools.bash``, whose environment is returned, with this session's domain.
    """
    install = os.path.join(ROS2_TOOLS, 'install.sh')
    if not os.path.isfile(install):
        pytest.skip(f'no ros2 command line here ({ROS2_TOOLS} is absent)')
    # one install at a time: the test workers of `make test` (pytest-xdist) share the venv
    with open(os.path.join(sys.prefix, '.ros2-tools.lock'), 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        proc = subprocess.run(['bash', install, sys.prefix], capture_output=True, text=True,
                              timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    script = os.path.join(sys.prefix, 'ros2-tools.bash')
    proc = subprocess.run(['bash', '-c', f'source "{script}" && env -0'], capture_output=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr.decode()
    env = dict(item.split('=', 1) for item in proc.stdout.decode().split('\0') if '=' in item)
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE'):
        env[key] = os.environ[key]
    return env


@pytest.fixture(scope='session')
def launch_env(ros2_cli_env):
    """
    Return the ``ros2`` environment, this checkout registered as the package's share.

    ``install.sh`` links the venv's ``share/mobile_robot_control`` to this checkout, so that
    ``ros2 launch mobile_robot_control ...`` finds ``launch/`` as a colcon install would.
    """
    if not os.path.isdir(os.path.join(sys.prefix, 'lib', 'mobile_robot_control')):
        pytest.skip(f'mobile_robot_control is not pip -e installed in {sys.prefix}')
    with open(os.path.join(sys.prefix, '.ros2-tools.lock'), 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        proc = subprocess.run(['bash', os.path.join(ROS2_TOOLS, 'install.sh'), sys.prefix, REPO],
                              capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    env = dict(ros2_cli_env)
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'
    return env


@pytest.fixture
def ros_context():
    """Yield a private, initialised rclpy context, shut down after the test."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def spin_until(executor, predicate, timeout_s=30.0):
    """
    Spin ``executor`` until ``predicate()`` is true or ``timeout_s`` of wall time pass.

    Returns the final value of ``predicate()``: a bounded wait, never a hang.
    """
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        executor.spin_once(timeout_sec=0.05)
    return True


@pytest.fixture(autouse=True)
def _no_half_built_shared_memory():
    """
    Before each test, remove the Fast DDS segments a dead process left half-built.

    One such segment hangs every participant created after it, in every domain, and so every
    later test that starts a node (``mobile_robot_control.shm``); each removal is reported as
    a warning.
    """
    import warnings
    from mobile_robot_control.shm import remove_half_built_segments
    for path in remove_half_built_segments():
        warnings.warn(f'removed {path}: a Fast DDS shared-memory segment a dead process left '
                      'half-built (it hangs every new participant: mobile_robot_control/shm.py)')
    yield
