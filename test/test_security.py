# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
SROS2: the shipped policy, least privilege, checked against the live graph, and enforced.

* ``security/policy.xml`` is what ``security_policy`` writes
  (:mod:`mobile_robot_control.security`), and a robot's policy in a namespace names its
  topics there.
* ``ros2 security generate_artifacts`` (the real sros2, from ``../shared/ros2-tools``) makes a
  keystore from it in which, reading each enclave's ``permissions.xml``, each command topic is
  publishable by exactly the enclaves that run its publisher.
* The live graph, every node started with its enclave (security not enabled): the loop by
  ``loop.launch.py`` in one namespace, ``wheel_odometry``, the ``viewer`` and a teleop
  stand-in beside it, ``bringup --enclave --record`` (and its path_visualizer) in another:
  ``ros2 security generate_policy`` of it grants, per node, publish and subscribe apart, the
  policy's topics and services, nothing more and nothing less. A node that comes to use
  another topic or service (a lifecycle node's ``~/change_state``, ``~/transition_event``)
  fails it with one line naming the grant it lacks.
* Enforced (``../shared/secure-dds``: Fast DDS with DDS-Security, applied to the node
  processes only): a keystore of the test's domain; the four loop nodes, the recorder and the
  viewer secured as separate processes. The loop runs to its end and equals the offline
  simulator (which the unsecured loop equals, ``test_nodes_equivalence.py``); an unsecured
  process's ``cmd_wrench`` matches no subscriber and moves nothing; a process in a valid
  enclave without the permission cannot create a ``cmd_wrench`` publisher; the recorder and
  the viewer receive the whole run; ``bringup --enclave`` runs secured to its end; a node
  whose enclave lacks a grant it needs, or whose enclave the keystore lacks, exits 2 with
  one line.
"""

import asyncio
import fnmatch
import json
import os
import queue
import signal
import struct
import subprocess
import sys
import threading
import time
import types
import xml.etree.ElementTree as ET

from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pytest
import yaml

from conftest import CONFIG, REPO
from ros_helpers import claim_domain, spin_until
from entry_points import command
from mobile_robot_control import security
from mobile_robot_control.core.frames import quaternion_to_yaw
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from sros2_probe import FORCE, result_of
from viewer_process import Viewer

POLICY = os.path.join(REPO, 'security', 'policy.xml')
SECURE_DDS = os.path.join(os.path.dirname(REPO), 'shared', 'secure-dds')
PROBE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'sros2_probe.py')
PAPER = os.path.join(CONFIG, 'paper.yaml')
ROOT = security.ENCLAVE_ROOT
KINDS = ('publish', 'subscribe', 'reply', 'request')
LOOP = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator')
# topic: the processes (enclaves) whose nodes publish it; bringup's runs the four loop nodes
PUBLISHERS = {
    'cmd_wrench': {'dynamic_controller', 'bringup'},
    'effort_controller/commands': {'dynamic_controller', 'bringup'},
    'cmd_vel': {'kinematic_commander', 'bringup'},
    'cmd_accel': {'kinematic_commander', 'bringup'},
    'reference': {'reference_cart', 'bringup'},
    'reference/accel': {'reference_cart', 'bringup'},
    'reference/cmd_vel': {'teleop'},
    'odom': {'plant_simulator', 'wheel_odometry', 'bringup'},
    'joint_states': {'plant_simulator', 'bringup'},
    'clock': {'plant_simulator', 'bringup'},
    'tf': {'plant_simulator', 'reference_cart', 'wheel_odometry', 'bringup'},
}
DURATION = 2.0
STEPS = int(round(DURATION * 100)) + 1  # paper.yaml: 100 Hz, t = 0 .. DURATION
LOOP_TOPICS = ('odom', 'joint_states', 'clock', 'reference', 'reference/accel', 'cmd_vel',
               'cmd_accel', 'cmd_wrench', 'controller_state', 'tracking_error')
# as loop.launch.py records: odom last, once every other topic is recorded
# the loop's nodes wait for the recorder's subscriptions: the bag has every step
RECORDED = ['-p', 'wait_for_subscribers:=[recorder]']
TOL = 1e-9


def resolve(ns, node, name):
    """Return the full name of ``name`` in a profile of ``node`` in ``ns`` (as sros2 does)."""
    if name.startswith('/'):
        return name
    base = ns.rstrip('/') + '/'
    if name.startswith('~'):
        return base + node + name[1:]
    return base + name


def profile_grants(text):
    """Return ``{(enclave, ns, node): {kind: {full name}}}`` of a policy's text."""
    out = {}
    for enclave in ET.fromstring(text.encode()).iter('enclave'):
        for profile in enclave.iter('profile'):
            ns, node = profile.get('ns'), profile.get('node')
            grants = out.setdefault((enclave.get('path'), ns, node), {k: set() for k in KINDS})
            for group in profile:
                for kind in KINDS:
                    if group.get(kind) == 'ALLOW':
                        grants[kind] |= {resolve(ns, node, e.text) for e in group}
    return out


def differences(granted, used):
    """Return one line for each grant the live graph uses and lacks, or has and leaves."""
    lines = []
    for key in sorted(set(granted) | set(used)):
        enclave, ns, node = key
        who = f"{ns.rstrip('/')}/{node} in enclave {enclave}"
        if key not in used:
            lines.append(f'{who}: in the policy, not in the live graph')
        elif key not in granted:
            lines.append(f'{who}: in the live graph, not in the policy')
        else:
            for kind in KINDS:
                lines += [f'{who}: uses {kind} {name}, which the policy does not grant'
                          for name in sorted(used[key][kind] - granted[key][kind])]
                lines += [f'{who}: is granted {kind} {name}, which it does not use'
                          for name in sorted(granted[key][kind] - used[key][kind])]
    return lines


# ---- the policy file ---------------------------------------------------------------------

def test_the_shipped_policy_is_what_security_policy_writes():
    with open(POLICY, encoding='utf-8') as f:
        assert f.read() == security.policy_text(), \
            'security/policy.xml is stale: security_policy --output security/policy.xml'


def test_a_robots_policy_names_its_namespace_and_topics(capsys):
    """``--namespace``, ``--enclave``, ``--odom``; ``/clock`` is the robot's own; bad: exit 2."""
    assert security.main(['--namespace', 'robot_1', '--enclave', f'{ROOT}/robot_1',
                          '--odom', 'wheel_odom']) == 0
    grants = profile_grants(capsys.readouterr().out)
    assert {k[0] for k in grants} == {f'{ROOT}/robot_1/{p}' for p in security.PROCESSES}
    assert {k[1] for k in grants} == {'/robot_1'}
    controller = grants[(f'{ROOT}/robot_1/dynamic_controller', '/robot_1', 'dynamic_controller')]
    assert {'/robot_1/cmd_wrench', '/robot_1/effort_controller/commands'} <= \
        controller['publish']
    assert '/robot_1/wheel_odom' in controller['subscribe']
    assert '/robot_1/odom' not in controller['subscribe']
    assert '/robot_1/dynamic_controller/set_parameters' in controller['reply']
    plant = grants[(f'{ROOT}/robot_1/plant_simulator', '/robot_1', 'plant_simulator')]
    assert {'/robot_1/clock', '/tf', '/robot_1/wheel_odom'} <= plant['publish']
    assert '/clock' not in plant['publish']
    sim_time = profile_grants(security.policy_text(use_sim_time=True))
    assert all('/clock' in g['subscribe'] for g in sim_time.values())
    for bad in (['--enclave', 'mobile_robot_control'], ['--enclave', '/a//b'], ['--odom', '']):
        assert security.main(bad) == 2
        err = capsys.readouterr().err
        assert err.startswith('error: ') and err.count('\n') == 1, err


# ---- the keystore: who may publish what --------------------------------------------------

@pytest.fixture(scope='module')
def keystore(ros2_cli_env, tmp_path_factory):
    """Make a keystore from the shipped policy (``generate_artifacts``), in a domain of its own."""
    domain = claim_domain()
    env = dict(ros2_cli_env, ROS_DOMAIN_ID=str(domain))
    path = tmp_path_factory.mktemp('sros2') / 'keystore'
    proc = subprocess.run(['ros2', 'security', 'generate_artifacts', '-k', str(path),
                           '-p', POLICY], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return types.SimpleNamespace(path=str(path), domain=domain, env=env)


def _permissions(keystore, process):
    """Return the grant of ``process``'s enclave, read from its ``permissions.xml``."""
    path = os.path.join(keystore.path, 'enclaves', *ROOT.strip('/').split('/'), process,
                        'permissions.xml')
    grant = ET.parse(path).getroot().find('permissions/grant')
    rules = grant.findall('allow_rule')
    return types.SimpleNamespace(
        subject=grant.findtext('subject_name'), default=grant.findtext('default'),
        deny=grant.findall('deny_rule'), domains={d.text for r in rules for d in r.iter('id')},
        publish={t.text for r in rules for t in r.findall('publish/topics/topic')},
        subscribe={t.text for r in rules for t in r.findall('subscribe/topics/topic')})


def _who(perms, kind, topic):
    """Return the processes whose grant lets them ``kind`` (publish, subscribe) ``rt/<topic>``."""
    return {p for p, g in perms.items()
            if any(fnmatch.fnmatchcase(f'rt/{topic}', pattern) for pattern in getattr(g, kind))}


@pytest.mark.slow
def test_each_command_topic_is_publishable_by_its_enclaves_alone(keystore):
    perms = {p: _permissions(keystore, p) for p in security.PROCESSES}
    for process, g in perms.items():
        assert g.subject == f'CN={ROOT}/{process}' and g.default == 'DENY' and not g.deny
        assert g.domains == {str(keystore.domain)}, 'the permissions carry the domain id'
        # every grant is a name, none a pattern that could match another topic
        assert not [t for t in g.publish | g.subscribe if set(t) & set('*?[]')], process
    for topic, want in PUBLISHERS.items():
        assert _who(perms, 'publish', topic) == want, topic
    assert _who(perms, 'subscribe', 'cmd_wrench') == {'plant_simulator', 'recorder', 'bringup'}
    # the viewer and the recorder read; they write nothing but their log and parameters
    for reader in ('viewer', 'recorder'):
        assert {t for t in perms[reader].publish if t.startswith('rt/')} == \
            {'rt/rosout', 'rt/parameter_events'}
        assert all(t.startswith(f'rr/{reader}/') or t.startswith('rt/')
                   or t == 'ros_discovery_info' for t in perms[reader].publish)
    assert {t for t in perms['viewer'].subscribe if t.startswith('rt/')} == \
        {'rt/odom', 'rt/reference'}


# ---- the live graph against the policy ---------------------------------------------------

def _held_params(tmp_path):
    """paper.yaml, every conditional endpoint made (both command interfaces, teleop), held."""
    with open(PAPER, encoding='utf-8') as f:
        params = yaml.safe_load(f)
    params['/**']['ros__parameters'].update(
        command_interface='both', shape='teleop', start_min_subscribers=1000)
    path = tmp_path / 'held.yaml'
    path.write_text(yaml.safe_dump(params))
    return str(path)


class Processes:
    """Started processes, each in a session of its own, its output in a log; stop() them."""

    def __init__(self, folder):
        self.folder, self.procs = folder, {}

    def start(self, name, cmd, env, **kwargs):
        log = open(self.folder / f'{name}.log', 'w')
        self.procs[name] = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                            start_new_session=True, **kwargs)
        log.close()
        return self.procs[name]

    def output(self, name):
        return (self.folder / f'{name}.log').read_text()

    def outputs(self):
        return '\n'.join(f'--- {n} (exit {p.poll()}):\n{self.output(n)[-3000:]}'
                         for n, p in self.procs.items())

    def stop(self, *names):
        """SIGINT the named processes' groups (all by default), then SIGKILL what stays."""
        procs = [self.procs[n] for n in names or self.procs]
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)


class StandIn:
    """A teleop stand-in in its enclave (this process, security off): and the graph's view."""

    def __init__(self, domain, namespace):
        import rclpy
        from geometry_msgs.msg import Twist
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        self.ctx = Context()
        rclpy.init(args=['--ros-args', '--enclave', f'{ROOT}/teleop'], context=self.ctx,
                   domain_id=domain)
        self.node = Node('teleop', namespace=namespace, context=self.ctx)
        self.node.create_publisher(Twist, 'reference/cmd_vel', 10)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.namespace = namespace

    def nodes(self):
        """Return ``{(node, namespace, enclave)}`` of the graph in this namespace."""
        return {t for t in self.node.get_node_names_and_namespaces_with_enclaves()
                if t[1] == self.namespace}

    def subscribed(self, node):
        return {t for t, _ in self.node.get_subscriber_names_and_types_by_node(
            node, self.namespace)}

    def close(self):
        import rclpy
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.ctx)


def _daemons(envs, verb):
    """``ros2 daemon start`` (or ``stop``) in each environment's domain, side by side."""
    runs = [subprocess.Popen(['ros2', 'daemon', verb], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True) for env in envs]
    return [p.communicate(timeout=120)[0] for p in runs]


def _generate_policy(envs, folder, attempt, namespaces):
    """
    Run ``ros2 security generate_policy`` in each environment's domain; merge the grants.

    Through the ``ros2`` daemon of each domain, which has watched the graph since the test
    began (the tool's own node would have to discover the whole graph in its spin time).
    """
    runs = []
    for i, env in enumerate(envs):
        out = folder / f'live_{attempt}_{i}.xml'
        runs.append((out, subprocess.Popen(
            ['ros2', 'security', 'generate_policy', str(out)], env=env,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)))
    used = {}
    for out, proc in runs:
        said = proc.communicate(timeout=120)[0]
        assert proc.returncode == 0, said
        used.update({k: v for k, v in profile_grants(out.read_text()).items()
                     if k[1] in namespaces})
    return used


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.timeout(400)
def test_the_live_graph_uses_exactly_what_the_policy_grants(launch_env, tmp_path):
    """
    generate_policy of the running nodes, each in its enclave, equals the shipped policy.

    Two domains, so that each recorder-like node sees one robot: in the first the loop of
    ``loop.launch.py`` (its plant held at ``t = 0``: every endpoint made, nothing running),
    ``wheel_odometry``, the ``viewer`` and a teleop stand-in in namespace A; in the second
    ``bringup --enclave --record`` (one enclave for its five nodes, another for its
    path_visualizer) and a teleop stand-in in namespace B. Both command interfaces and the
    teleop cart are on, so that every endpoint a node can make is made.
    """
    params = _held_params(tmp_path)
    ns_a, ns_b = f'/sros2_a_{os.getpid()}', f'/sros2_b_{os.getpid()}'
    domain_b = claim_domain()
    env_a, env_b = dict(launch_env), dict(launch_env, ROS_DOMAIN_ID=str(domain_b))
    procs = Processes(tmp_path)
    stand_ins = []
    a_processes = LOOP + ('wheel_odometry', 'viewer', 'teleop')
    b_processes = ('bringup', 'path_visualizer', 'teleop')
    try:
        _daemons([env_a, env_b], 'start')
        procs.start('launch', ['ros2', 'launch', 'mobile_robot_control', 'loop.launch.py',
                               f'namespace:={ns_a}', f'params_file:={params}'], env_a)
        ros = ['--ros-args', '--params-file', params, '-r', f'__ns:={ns_a}',
               '-r', '/clock:=clock']
        procs.start('wheel_odometry', command('wheel_odometry') + ros +
                    ['--enclave', f'{ROOT}/wheel_odometry'], env_a)
        procs.start('viewer', command('viewer') + ros +
                    ['-p', 'port:=0', '--enclave', f'{ROOT}/viewer'], env_a)
        procs.start('bringup', command('bringup') + [
            '--enclave', ROOT, '--duration', '1000', '--quiet', '--record',
            str(tmp_path / 'held.mcap'), '--ros-args', '--params-file', PAPER,
            '--params-file', params, '-r', f'__ns:={ns_b}', '-r', '/clock:=clock'], env_b)
        stand_ins = [StandIn(int(env_a['ROS_DOMAIN_ID']), ns_a), StandIn(domain_b, ns_b)]
        a, b = stand_ins
        want_a = {(n, ns_a, f'{ROOT}/{n}') for n in a_processes}
        want_b = {(n, ns_b, f'{ROOT}/bringup') for n in security.PROCESSES['bringup']} | {
            (n, ns_b, f'{ROOT}/{n}') for n in ('path_visualizer', 'teleop')}

        def up():
            return a.nodes() == want_a and b.nodes() == want_b or any(
                p.poll() is not None for p in procs.procs.values())
        # every node, started with --enclave, runs in its enclave (security is not on)
        assert spin_until(a.executor, up, 180.0) and a.nodes() == want_a and \
            b.nodes() == want_b, (a.nodes() ^ want_a, b.nodes() ^ want_b, procs.outputs())

        granted = {}
        for ns, processes in ((ns_a, a_processes), (ns_b, b_processes)):
            granted.update({k: v for k, v in profile_grants(
                security.policy_text(namespace=ns)).items()
                if k[0].rsplit('/', 1)[1] in processes})
        # bringup's recorder subscribes to what it finds, scan by scan: until it has all
        recorded = granted[(f'{ROOT}/bringup', ns_b, 'recorder')]['subscribe']
        spin_until(b.executor, lambda: b.subscribed('recorder') >= recorded, 60.0)

        used, last = None, None
        for attempt in range(8):  # until the daemons show every node, and twice the same
            used = _generate_policy([env_a, env_b], tmp_path, attempt, (ns_a, ns_b))
            if used == granted or set(used) == set(granted) and used == last:
                break
            last = used
    finally:
        for s in stand_ins:
            s.close()
        procs.stop()
        _daemons([env_a, env_b], 'stop')
    lines = differences(granted, used)
    assert not lines, ('the live graph and the policy differ (GRAPH in '
                       'mobile_robot_control/security.py, then `security_policy --output '
                       'security/policy.xml`):\n' + '\n'.join(lines))


# ---- enforcement -------------------------------------------------------------------------

def _secure_dds_env(base):
    """Return ``base`` as ``source ../shared/secure-dds/env.bash VENV`` leaves it."""
    script = os.path.join(SECURE_DDS, 'env.bash')
    proc = subprocess.run(['bash', '-c', f'source "{script}" "{sys.prefix}" && env -0'],
                          env=base, capture_output=True, timeout=60)
    assert proc.returncode == 0, proc.stderr.decode()
    return dict(item.split('=', 1) for item in proc.stdout.decode().split('\0') if '=' in item)


def _secured(env, keystore):
    return dict(env, ROS_SECURITY_KEYSTORE=keystore.path, ROS_SECURITY_ENABLE='true',
                ROS_SECURITY_STRATEGY='Enforce')


@pytest.fixture(scope='module')
def secured(keystore):
    """
    Return the environment of a secured node process (SROS2 enforced); skip, why, without.

    ``../shared/secure-dds`` where it is; else the middleware as it is (a Jazzy install
    enforces), skipped with what the middleware says when it cannot.
    """
    if os.path.isfile(os.path.join(SECURE_DDS, 'env.bash')):
        return _secured(_secure_dds_env(keystore.env), keystore)
    env = _secured(keystore.env, keystore)
    proc = subprocess.run([sys.executable, '-c', 'import rclpy; rclpy.init(args=["--ros-args", '
                           f'"--enclave", "{ROOT}/viewer"]); rclpy.create_node("viewer")'],
                          env=env, capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        said = [line for line in (proc.stdout + proc.stderr).splitlines() if 'ecurity' in line]
        why = said[-1] if said else proc.stderr.strip()[-200:]
        pytest.skip(f'SROS2 is not enforced here ({SECURE_DDS} is absent; the middleware '
                    f'says: {why})')
    return env


class _Lines:
    """The stdout lines of a process, read by a thread: to wait on, and to read at its end."""

    def __init__(self, proc):
        self.queue, self.seen, self.all = queue.Queue(), [], []
        self.thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self.thread.start()

    def _read(self, proc):
        for line in proc.stdout:
            self.all.append(line)
            self.queue.put(line)

    def wait_for(self, text, timeout_s):
        """Wait until a line holds ``text`` (True), or ``timeout_s`` passed (False)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                self.seen.append(self.queue.get(timeout=0.2))
            except queue.Empty:
                continue
            if text in self.seen[-1]:
                return True
        return False

    def text(self):
        """Return everything the process wrote (once it has exited)."""
        self.thread.join(timeout=30)
        return ''.join(self.all)


def _watch_odom(url, end_ns, states, subscribed, stop):
    """Be a Foxglove client: subscribe the viewer's ``/odom``, keep its states to ``end_ns``."""
    import websockets

    async def watch():
        async with websockets.connect(url, subprotocols=['foxglove.sdk.v1']) as ws:
            json.loads(await ws.recv())  # serverInfo
            channels = {}
            while '/odom' not in channels:
                msg = json.loads(await ws.recv())
                if msg['op'] == 'advertise':
                    channels.update({c['topic']: c['id'] for c in msg['channels']})
            await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                {'id': 1, 'channelId': channels['/odom']}]}))
            subscribed.set()
            while not stop.is_set() and not (states and round(states[-1]['stamp'] * 1e9)
                                             >= end_ns):
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.5)
                except asyncio.TimeoutError:
                    continue
                if not isinstance(frame, bytes) or frame[0] != 0x01:
                    continue  # not Message Data
                sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
                assert sub_id == 1, f'a frame of subscription {sub_id}: {frame[:64]!r}'
                try:
                    state = json.loads(frame[13:].decode('utf-8'))
                except ValueError as e:
                    raise AssertionError(f'not one JSON state ({e}): {frame!r}') from None
                assert round(state['stamp'] * 1e9) == log_time, (state, log_time)
                states.append(state)
    asyncio.run(watch())


def _bag(path):
    messages = {}
    with open(path, 'rb') as f:
        for m in read_ros2_messages(f):
            messages.setdefault(m.channel.topic, []).append(m.ros_msg)
    return messages


def _stamp_ns(msg):
    t = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
    return t.sec * 1_000_000_000 + t.nanosec


def _pose_twist(odom):
    """Return ``((x, y, yaw), (v, w))`` of an odometry decoded by mcap_ros2 (planar pose)."""
    p, q, t = odom.pose.pose.position, odom.pose.pose.orientation, odom.twist.twist
    return (p.x, p.y, quaternion_to_yaw(q.x, q.y, q.z, q.w)), (t.linear.x, t.angular.z)


def _equals_offline(messages):
    """Check a recorded run: every loop topic at each step, the odometry the simulator's."""
    for topic in LOOP_TOPICS:
        stamps = {_stamp_ns(m) for m in messages.get(f'/{topic}', [])}
        assert len(stamps) == STEPS, (topic, sorted(messages))
    odom = {_stamp_ns(m): m for m in messages['/odom']}
    result = simulate(load_scenario(PAPER), DURATION)
    stamps = sorted(odom)
    assert stamps == list(np.round(result.t * 1e9).astype(np.int64))
    pose_twist = [_pose_twist(odom[t]) for t in stamps]
    np.testing.assert_allclose([p for p, _ in pose_twist], result.pose, atol=TOL, rtol=0)
    np.testing.assert_allclose([w for _, w in pose_twist], result.twist, atol=TOL, rtol=0)
    return odom


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.timeout(400)
def test_the_secured_loop_runs_and_intruders_are_refused(keystore, secured, tmp_path):
    """
    Enforced: the secured loop equals the offline simulator; no intruder reaches it.

    Secured, each in its enclave: the four loop nodes, the recorder (gated as
    ``loop.launch.py`` records), the viewer (a Foxglove client watches its ``/odom``); the
    plant waits for all four odometry subscribers. Meanwhile an unsecured process publishes
    wrenches of 123 N, stamped as the lockstep plant would take them, 200 a second, from
    before ``t = 0`` to after the end: its publisher matches its own unsecured listener only,
    which hears no odometry. A process in the commander's enclave gets its ``cmd_vel``
    publisher and is refused ``cmd_wrench``.
    """
    plain_env = keystore.env  # the wheels' middleware, no security: a plain ROS process
    procs = Processes(tmp_path)
    bag = tmp_path / 'secured.mcap'
    plain_result, refused_result = tmp_path / 'plain.json', tmp_path / 'refused.json'
    viewer, watcher, stop = None, None, threading.Event()
    states, subscribed = [], threading.Event()
    intruder = None
    try:
        intruder = subprocess.Popen([sys.executable, PROBE, 'plain', str(plain_result)],
                                    env=plain_env,
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    text=True)
        said = _Lines(intruder)
        refused = subprocess.run([sys.executable, PROBE, 'refused',
                                  f'{ROOT}/kinematic_commander', str(refused_result)],
                                 env=secured,
                                 capture_output=True, text=True, timeout=120)
        for name in LOOP[:3]:
            procs.start(name, command(name) + ['--ros-args', '--params-file', PAPER,
                                               '--enclave', f'{ROOT}/{name}', *RECORDED],
                        secured)
        procs.start('recorder', command('recorder') + [
            '--ros-args', '--enclave', f'{ROOT}/recorder', '-p', f'output:={bag}',
            '-p', 'discovery_period_s:=0.01'], secured)
        viewer = Viewer('/', 'publish_rate_hz:=100.0', env=secured,
                        ros_args=['--enclave', f'{ROOT}/viewer'])
        watcher = threading.Thread(target=_watch_odom, daemon=True, args=(
            viewer.url, int(DURATION * 1e9), states, subscribed, stop))
        watcher.start()
        assert subscribed.wait(60.0), 'the Foxglove client subscribed to /odom'
        assert said.wait_for('ready', 60.0), said.seen
        # commander, controller, recorder, viewer: the plant waits for all four
        plant = procs.start('plant_simulator', command('plant_simulator') + [
            '--ros-args', '--params-file', PAPER, '--enclave', f'{ROOT}/plant_simulator',
            '-p', f'duration_s:={DURATION}', '-p', 'start_min_subscribers:=4', *RECORDED],
            secured)
        assert plant.wait(timeout=240) == 0, procs.outputs()
        watcher.join(timeout=30)
        procs.stop('recorder')
        assert procs.procs['recorder'].returncode == 0, procs.outputs()
    finally:
        stop.set()
        if viewer is not None:
            viewer.stop()
        procs.stop()
        if intruder is not None:
            if intruder.poll() is None:
                intruder.send_signal(signal.SIGINT)
            intruder.wait(timeout=30)
    out = said.text()
    # a valid enclave without the permission: its writer is refused, an allowed one is made
    result = result_of(refused_result, refused.stdout + refused.stderr)
    assert result['cmd_wrench'].startswith('refused: ') and result['cmd_vel'] == 'created', \
        result
    assert any('secure-dds' in lib for lib in result['libs']), result['libs']
    # the unsecured process: its wrenches reached its own listener only; it heard nothing
    plain = result_of(plain_result, out)
    assert plain['matched_max'] == 1 and plain['forces'] == [FORCE], plain
    assert plain['odom'] == 0, 'the unsecured listener heard no odometry'

    messages = _bag(bag)
    odom = _equals_offline(messages)
    assert all(m.wrench.force.x != FORCE for m in messages['/cmd_wrench'])
    # the secured viewer drew the run: its states are the recorded odometry, to the end
    assert len(states) > 3 and round(states[-1]['stamp'] * 1e9) == max(odom), states[-3:]
    for s in states:
        m = odom[round(s['stamp'] * 1e9)]
        assert (s['x'], s['y']) == (m.pose.pose.position.x, m.pose.pose.position.y)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_bringup_runs_secured_in_its_enclave(secured, tmp_path):
    """
    ``bringup --enclave``: one process, one enclave whose profiles cover its five nodes.

    Secured, recording (its recorder is one of its nodes), its path_visualizer in its own
    enclave (bringup waits until it listens and is recorded): the run ends with exit 0, the
    bag holds the visualizer's drawings and equals the offline simulator.
    """
    bag = tmp_path / 'bringup.mcap'
    proc = subprocess.run(command('bringup') + [
        '--enclave', ROOT, '--duration', str(DURATION), '--record', str(bag), '--quiet',
        '--ros-args', '--params-file', PAPER], env=secured, capture_output=True, text=True,
        timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    messages = _bag(bag)
    _equals_offline(messages)
    assert messages.get('/path') and messages.get('/markers'), sorted(messages)


@pytest.mark.ros
@pytest.mark.slow
def test_a_node_refused_by_sros2_exits_2_with_one_line(secured):
    """The viewer in the teleop's enclave (no grant for it), and in an enclave not made."""
    runs = {enclave: subprocess.Popen(command('viewer') + [
        '--ros-args', '-p', 'port:=0', '--enclave', enclave], env=secured,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for enclave in (f'{ROOT}/teleop', f'{ROOT}/nowhere')}
    said = {}
    for enclave, proc in runs.items():
        out, err = proc.communicate(timeout=120)
        ours = [line for line in err.splitlines() if line.startswith('error: ')]
        assert proc.returncode == 2 and 'Traceback' not in out + err, out + err
        assert len(ours) == 1 and f'enclave {enclave}' in ours[0], err
        said[enclave] = ours[0]
    assert 'create_service() failed' in said[f'{ROOT}/teleop']
    assert 'does not exist' in said[f'{ROOT}/nowhere']


OTHER = '''
import time
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('other')
pub = node.create_publisher(String, 'foo', 10)
while True:
    pub.publish(String(data='x'))
    rclpy.spin_once(node, timeout_sec=0.05)
'''


@pytest.mark.ros
@pytest.mark.slow
def test_a_secured_recorder_skips_a_topic_its_enclave_may_not_read(keystore, secured,
                                                                   tmp_path):
    """
    A topic of an enclave added to the keystore, not in the recorder's profile: it goes on.

    ``ros2 security create_enclave`` adds an enclave (sros2's default permissions: anything)
    whose node publishes ``/foo``; the secured recorder finds it in the graph, is refused its
    subscription, and must warn (``not recording /foo: ...``) and record the rest instead of
    dying.
    """
    import shutil
    path = str(tmp_path / 'keystore')
    shutil.copytree(keystore.path, path)
    proc = subprocess.run(['ros2', 'security', 'create_enclave', path, f'{ROOT}/other'],
                          env=keystore.env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    env = dict(secured, ROS_SECURITY_KEYSTORE=path)
    procs = Processes(tmp_path)
    try:
        procs.start('other', [sys.executable, '-c', OTHER, '--ros-args', '--enclave',
                              f'{ROOT}/other'], env)
        recorder = procs.start('recorder', command('recorder') + [
            '--ros-args', '--enclave', f'{ROOT}/recorder', '-p',
            f"output:={tmp_path / 'other.mcap'}"], dict(env, PYTHONUNBUFFERED='1'))
        # its warning for a topic it does not record (Recorder._warn_once), or its end
        said = 'not recording /foo'
        deadline = time.monotonic() + 60.0
        while recorder.poll() is None and said not in procs.output('recorder') and \
                time.monotonic() < deadline:
            time.sleep(0.1)
        assert said in procs.output('recorder') and recorder.poll() is None, procs.outputs()
        procs.stop('recorder')
        assert recorder.returncode == 0, procs.outputs()
    finally:
        procs.stop()
