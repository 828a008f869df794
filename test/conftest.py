# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Test isolation: a ROS domain of our own, a middleware on the loopback interface only.

At import, before any test creates a ROS context, the session claims a free ``ROS_DOMAIN_ID``
and sets the middleware of every participant of the run (:func:`ros_helpers.isolate`): the
Fast DDS profile ``fastdds_localhost.xml``, UDP on 127.0.0.1 and no shared memory, so that
two test runs on one machine never hear each other, nothing off the machine hears them, and a
node the tests kill leaves nothing in ``/dev/shm`` (``test_isolation.py`` shows all three).
Subprocesses inherit the environment. A test that SIGKILLs nodes takes another domain for
itself (:func:`own_domain`).
"""

import fcntl
import os
import re
import subprocess
import sys

import pytest
from ros_helpers import claim_domain, isolate, MIDDLEWARE_KEYS, release_domains

isolate()
os.environ.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '1')
# the batch's compiled loop shares its robots among numba's threads (one per core): one here,
# where two test workers share the two cores with DDS tests (a test runs it on two)
os.environ.setdefault('NUMBA_NUM_THREADS', '1')

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')
FIXTURES = os.path.join(os.path.dirname(REPO), 'shared', 'fixtures', 'external')
ROS2_TOOLS = os.path.join(os.path.dirname(REPO), 'shared', 'ros2-tools')


def pytest_collection_modifyitems(config, items):
    """
    Keep on one test worker the tests of a module that share an expensive set-up.

    A module-scoped fixture of the module, or a module that marks itself
    ``xdist_group`` (a per-process cache of recorded runs): under ``make test``'s
    ``-n 2 --dist loadgroup`` its set-up then runs once, where spread over both workers it
    ran on each (a 30 s recording twice).
    """
    for item in items:
        module = item.nodeid.split('::', 1)[0]
        shared = any(fd.scope in ('module', 'package', 'session') and fd.baseid == module
                     for defs in item._fixtureinfo.name2fixturedefs.values() for fd in defs)
        if shared and item.get_closest_marker('xdist_group') is None:
            item.add_marker(pytest.mark.xdist_group(module))


def pytest_unconfigure(config):
    """Release the session's domains (their locks) as it ends."""
    release_domains()


@pytest.fixture
def own_domain(monkeypatch):
    """
    Give the test a ROS domain of its own, used by no other test of the session; return it.

    For a test that must be alone on an absolute topic (``/clock``), and the tests that
    SIGKILL a node: the endpoints of a killed process stay in its domain's graph until its
    participant's lease ends (20 s), matched to the publishers of later tests. The test's
    subprocesses inherit the domain, and the contexts created after this fixture (list it
    first) use it; the session's domain stays clean for the tests that follow. Held to the
    session's end.
    """
    domain = claim_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    return domain


def _install_ros2_tools(*packages):
    """
    Run ``ros2-tools/install.sh`` into this venv, unless it ran already with these arguments.

    One at a time (the test workers of ``make test`` share the venv). Not again when its
    stamp says it ran: ``install.sh`` replaces ``ros2msgs`` (``rm -rf`` then ``mv``), and a
    node process of the other worker that loaded ``tf2_msgs``' type support meanwhile failed
    (``libtf2_msgs__rosidl_typesupport_fastrtps_c.so: cannot open shared object file``: a
    recorder without ``/tf``, in a ``make test`` run).
    """
    install = os.path.join(ROS2_TOOLS, 'install.sh')
    tarball = os.path.join(ROS2_TOOLS, 'msgs', 'ros2msgs.tar.gz')
    key = repr([(p, os.stat(p).st_mtime_ns, os.stat(p).st_size) for p in (install, tarball)]
               + sorted(os.listdir(os.path.join(ROS2_TOOLS, 'wheels'))) + list(packages))
    stamp = os.path.join(sys.prefix, '.ros2-tools.stamp' + ''.join(
        f'-{os.path.basename(p)}' for p in packages))
    with open(os.path.join(sys.prefix, '.ros2-tools.lock'), 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        installed = [os.path.join(sys.prefix, 'ros2-tools.bash')] + [
            os.path.join(sys.prefix, 'share', _package_name(p), 'package.xml') for p in packages]
        if os.path.isfile(stamp) and open(stamp, encoding='utf-8').read() == key and \
                all(os.path.exists(p) for p in installed):
            return
        proc = subprocess.run(['bash', install, sys.prefix, *packages], capture_output=True,
                              text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        with open(stamp, 'w', encoding='utf-8') as f:
            f.write(key)


def _package_name(checkout):
    """Return the ``<name>`` of the ``package.xml`` of an ament package ``checkout``."""
    with open(os.path.join(checkout, 'package.xml'), encoding='utf-8') as f:
        return re.search(r'<name>\s*([^<\s]+)\s*</name>', f.read()).group(1)


@pytest.fixture(scope='session')
def ros2_cli_env():
    """
    Return the environment in which the real Jazzy ``ros2`` command runs; skip without it.

    ``../shared/ros2-tools`` (see its README) holds ros2cli for a pip-only venv: its
    ``install.sh`` puts it into this test's venv (idempotent, a few seconds) and writes
    ``ros2-tools.bash``, whose environment is returned, with this session's domain.
    """
    if not os.path.isfile(os.path.join(ROS2_TOOLS, 'install.sh')):
        pytest.skip(f'no ros2 command line here ({ROS2_TOOLS} is absent)')
    _install_ros2_tools()
    script = os.path.join(sys.prefix, 'ros2-tools.bash')
    proc = subprocess.run(['bash', '-c', f'source "{script}" && env -0'], capture_output=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr.decode()
    env = dict(item.split('=', 1) for item in proc.stdout.decode().split('\0') if '=' in item)
    for key in MIDDLEWARE_KEYS:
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
    _install_ros2_tools(REPO)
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
