# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The tests' isolation (``conftest.py``, ``ros_helpers.isolate``).

A domain of the session's own and of a test's own; a middleware that talks over the loopback
interface only and maps no shared memory, in the test process and in the node processes the
tests start, so that a test run leaves nothing in ``/dev/shm`` (not even when its nodes are
SIGKILLed) and two test runs do not hear each other.
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile

import pytest
from ros_helpers import DOMAINS, held_domains, node_command, PROFILE, spin_until

SESSION_DOMAIN = int(os.environ['ROS_DOMAIN_ID'])
SEEN = []
LOOPBACK = '0100007F'  # 127.0.0.1 as /proc/net/udp writes it


def _locked(domain):
    """Whether another process finds ``domain``'s lock taken."""
    path = os.path.join(tempfile.gettempdir(), f'mobile_robot_control_domain_{domain}.lock')
    probe = ('import fcntl, sys\nf = open(sys.argv[1], "w")\ntry:\n'
             '    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept OSError:\n'
             '    sys.exit(3)\n')
    return subprocess.run([sys.executable, '-c', probe, path], timeout=60).returncode == 3


def shared_memory_maps(pid):
    """Return the Fast DDS shared-memory files process ``pid`` has mapped."""
    with open(f'/proc/{pid}/maps', encoding='ascii', errors='replace') as f:
        return sorted({line.split()[-1] for line in f if '/dev/shm/fastrtps' in line})


def udp_addresses(pid):
    """Return the local addresses (hex, as ``/proc/net/udp``) of process ``pid``'s UDP sockets."""
    inodes = set()
    for fd in os.listdir(f'/proc/{pid}/fd'):
        try:
            target = os.readlink(f'/proc/{pid}/fd/{fd}')
        except OSError:  # closed meanwhile
            continue
        if target.startswith('socket:['):
            inodes.add(target[len('socket:['):-1])
    found = []
    for table in ('udp', 'udp6'):
        with open(f'/proc/{pid}/net/{table}', encoding='ascii') as f:
            for row in list(f)[1:]:
                fields = row.split()
                if fields[9] in inodes:
                    found.append(fields[1].split(':')[0])
    return found


def test_the_session_holds_its_domain_and_the_test_middleware():
    assert SESSION_DOMAIN in DOMAINS and DOMAINS.stop - 1 <= 101, "ROS's range for Linux"
    assert SESSION_DOMAIN in held_domains() and _locked(SESSION_DOMAIN)
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == PROFILE


@pytest.mark.ros
@pytest.mark.parametrize('attempt', range(2))
def test_a_test_of_its_own_domain_gets_an_unused_one(own_domain, ros_context, attempt):
    """Neither the session's nor any earlier test's; held; subprocesses and contexts use it."""
    assert own_domain != SESSION_DOMAIN and own_domain not in SEEN
    SEEN.append(own_domain)
    assert _locked(own_domain)
    assert ros_context.get_domain_id() == own_domain
    out = subprocess.run([sys.executable, '-c', 'import os; print(os.environ["ROS_DOMAIN_ID"])'],
                         capture_output=True, text=True, timeout=60).stdout
    assert int(out) == own_domain


def test_after_it_the_session_domain_is_back():
    assert int(os.environ['ROS_DOMAIN_ID']) == SESSION_DOMAIN
    # the domains claimed stay held (no later test reuses one): the session's and the tests'
    assert set(SEEN) < set(held_domains()) and all(_locked(d) for d in SEEN)


@pytest.mark.ros
@pytest.mark.slow
def test_the_participants_of_a_run_map_no_shared_memory_and_listen_on_loopback_only(
        ros_context):
    """
    The test process's participant and a node executable's: no ``/dev/shm/fastrtps_*``.

    Each maps no Fast DDS segment (a participant with the shared-memory transport maps its own
    and its port's at once), and each of its UDP sockets is bound to 127.0.0.1: nothing off
    this machine reaches it. The node is discovered (its node in our graph) over that UDP.
    """
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    node = Node('isolation_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    ns = f'/isolation_{os.getpid()}'
    proc = subprocess.Popen(node_command('reference_cart', '-r', f'__ns:={ns}'),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert spin_until(executor, lambda: ('reference_cart', ns) in
                          node.get_node_names_and_namespaces(), 60.0), \
            'the node process is discovered'
        for pid in (os.getpid(), proc.pid):
            assert shared_memory_maps(pid) == [], pid
            addresses = udp_addresses(pid)
            assert addresses and set(addresses) == {LOOPBACK}, (pid, addresses)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
        executor.shutdown()
        node.destroy_node()


# In a mount namespace of its own (a private, empty /dev/shm): a node is started, publishes,
# is SIGKILLed; what the namespace's /dev/shm holds then is printed.
IN_PRIVATE_SHM = r"""
import os, signal, subprocess, sys
node = subprocess.Popen(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                        text=True)
print(node.stdout.readline().strip(), flush=True)  # its first message: it runs
os.kill(node.pid, signal.SIGKILL)
node.wait()
print(sorted(f for f in os.listdir('/dev/shm') if f.startswith('fastrtps')))
"""
TALKER = r"""
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('talker')
echo = node.create_subscription(String, 'chatter', lambda m: print(m.data, flush=True), 10)
pub = node.create_publisher(String, 'chatter', 10)
node.create_timer(0.05, lambda: pub.publish(String(data='heard')))
rclpy.spin(node)
"""


def _killed_in_private_shm(env):
    proc = subprocess.run(['unshare', '-m', 'sh', '-c',
                           'mount -t tmpfs tmpfs /dev/shm && exec "$0" -c "$1" "$2" -c "$3"',
                           sys.executable, IN_PRIVATE_SHM, sys.executable, TALKER],
                          capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    said, left = proc.stdout.strip().splitlines()
    assert said == 'heard', proc.stdout
    return left


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.skipif(shutil.which('unshare') is None, reason='needs unshare (util-linux)')
def test_a_node_killed_leaves_nothing_in_dev_shm():
    """
    A node SIGKILLed while it runs leaves no Fast DDS segment in ``/dev/shm`` (a private one).

    The same node on rmw_fastrtps' ``LOCALHOST`` transports leaves its segments: the check
    sees what the test middleware avoids.
    """
    probe = subprocess.run(['unshare', '-m', 'sh', '-c', 'mount -t tmpfs tmpfs /dev/shm'],
                           capture_output=True, text=True, timeout=60)
    if probe.returncode != 0:
        pytest.skip(f'no private mount namespace here: {probe.stderr.strip()[:200]}')
    assert _killed_in_private_shm(dict(os.environ)) == '[]'
    localhost = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    assert 'fastrtps_' in _killed_in_private_shm(localhost)


@pytest.mark.ros
@pytest.mark.slow
def test_two_test_runs_do_not_hear_each_other(ros_context):
    """
    A second run (a process isolated as conftest isolates one) talks only to itself.

    It claims another domain; its talker hears its own messages (it runs) while this run's
    listener on the same topic gets none and this run's graph never shows its node.
    """
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String
    got = []
    node = Node('isolation_listener', context=ros_context)
    node.create_subscription(String, '/chatter', got.append, 10)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    second = (f'import sys; sys.path.insert(0, {os.path.dirname(PROFILE)!r})\n'
              'from ros_helpers import isolate\n'
              'print(isolate(), flush=True)\n'
              'exec(sys.argv[1])\n')
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    proc = subprocess.Popen([sys.executable, '-c', second, TALKER], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        domain = int(proc.stdout.readline())
        assert domain != ros_context.get_domain_id() and domain in DOMAINS
        heard = 0
        while heard < 20:  # the second run's talker hears itself 20 times
            assert proc.stdout.readline().strip() == 'heard', proc.stderr.read()
            heard += 1
            executor.spin_once(timeout_sec=0.0)
        spin_until(executor, lambda: False, 0.5)
        assert got == [] and 'talker' not in node.get_node_names()
    finally:
        proc.kill()
        proc.communicate(timeout=60)
        executor.shutdown()
        node.destroy_node()


def test_the_test_profile_keeps_the_package_profiles_writers_and_announcements():
    """
    The tests' profile replaces the package's (a configured profile does): it keeps its timing.

    ``config/fastdds.xml`` (``mobile_robot_control/dds.py``) gives every writer a 0.1 s
    heartbeat, which quiet normal ends rely on, and every participant a 1 s announcement
    period, which a late joiner's discovery relies on (unicast discovery: 1.5-2.6 s with
    Fast DDS's 3 s); tested under other timing the nodes would not be the nodes users run.
    """
    import xml.etree.ElementTree as ET
    ns = {'p': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    here = os.path.dirname(os.path.abspath(__file__))
    package = os.path.join(os.path.dirname(here), 'config', 'fastdds.xml')

    def writers(path):
        return [ET.tostring(w) for w in ET.parse(path).getroot().findall('p:data_writer', ns)]

    def announcements(path):
        return [ET.tostring(a) for a in ET.parse(path).getroot().findall(
            'p:participant/p:rtps/p:builtin/p:discovery_config/p:leaseAnnouncement', ns)]
    assert writers(package), 'the package profile sets its writers'
    assert writers(PROFILE) == writers(package)
    assert announcements(package), 'the package profile sets its announcement period'
    assert announcements(PROFILE) == announcements(package)
