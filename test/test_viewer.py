# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
viewer: the live run served to Foxglove over its WebSocket protocol.

The real ``viewer`` executable runs as a subprocess; a real WebSocket client (the
``websockets`` package) connects with the Foxglove SDK's subprotocol, reads ``serverInfo``
and the advertised channels, subscribes and receives the messages while a lockstep loop
runs (``bringup`` in another process). The JSON states equal the odometry a DDS subscriber
of the test receives; the protobuf messages, decoded with the schema the server advertises
(the ``protobuf`` package, as the Foxglove app does), hold the odometry's poses. The server
listens on 127.0.0.1 only, offers no capability, and a client's attempts to publish or to
set a parameter reach nothing in the ROS graph.
"""

import asyncio
import base64
import json
import os
import signal
import socket
import struct
import subprocess
import threading

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
import websockets

from conftest import CONFIG
from entry_points import command, source_env
from mobile_robot_control.core.spec import default
from mobile_robot_control.nodes.conversions import odom_to_tuple, stamp_ns
from ros_helpers import spin_until, unique
from ros_loop import OBSERVER_QOS
from viewer_process import Viewer

pytestmark = pytest.mark.ros

SUBPROTOCOL = 'foxglove.sdk.v1'
DURATION_S = 3.0


def test_the_default_is_this_machine_only_on_the_foxglove_port():
    assert default('viewer', 'host') == '127.0.0.1'
    assert default('viewer', 'port') == 8765


@pytest.fixture(scope='module')
def viewer():
    # 100 Hz of wall time: the live run (3 s simulated in lockstep) may take 0.3 s of wall
    # time on a fast machine, in which the default 10 Hz sent the client 3 states (CI)
    v = Viewer('/' + unique('viewer'), 'publish_rate_hz:=100.0')
    try:
        yield v
    finally:
        v.stop()


def _listening_addresses(port):
    """Return the local addresses with a TCP socket listening on ``port`` (from /proc)."""
    found = []
    for name in ('/proc/net/tcp', '/proc/net/tcp6'):
        if not os.path.exists(name):
            continue
        with open(name) as f:
            for line in list(f)[1:]:
                fields = line.split()
                address, hex_port = fields[1].split(':')
                if int(hex_port, 16) == port and fields[3] == '0A':  # LISTEN
                    found.append(address)
    return found


def test_it_listens_on_localhost_only_by_default(viewer):
    assert viewer.host == '127.0.0.1'
    # 0100007F: 127.0.0.1 in the kernel's byte order; no wildcard (00000000) nor other address
    assert _listening_addresses(viewer.port) == ['0100007F']


class Collector(Node):
    """The test's own DDS view of the loop: every odom and reference message."""

    def __init__(self, **kwargs):
        super().__init__('viewer_test_collector', **kwargs)
        self.got = {'odom': {}, 'reference': {}}
        for topic in self.got:
            self.create_subscription(Odometry, topic,
                                     lambda m, t=topic: self.got[t].setdefault(
                                         stamp_ns(m.header.stamp), m), OBSERVER_QOS)


def _message_class(channel):
    """Return the protobuf class of an advertised channel, from its FileDescriptorSet."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel['schema']))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    descriptor = pool.FindMessageTypeByName(channel['schemaName'])
    if hasattr(message_factory, 'GetMessageClass'):  # protobuf >= 4.22 (the pinned one)
        return message_factory.GetMessageClass(descriptor)
    return message_factory.MessageFactory(pool).GetPrototype(descriptor)  # Ubuntu's 3.21


def _message_data(frame):
    """Return ``(subscription id, log time, payload)`` of a binary Message Data frame."""
    assert frame[0] == 0x01, f'opcode {frame[0]}'
    sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
    return sub_id, log_time, frame[13:]


async def _handshake(ws):
    """Return ``(serverInfo, {topic: channel})`` after the first advertisements."""
    info = json.loads(await ws.recv())
    channels = {}
    while len(channels) < 6:
        msg = json.loads(await ws.recv())
        if msg['op'] == 'advertise':
            channels.update({c['topic']: c for c in msg['channels']})
    return info, channels


async def _watch_the_run(viewer, ns, start_loop, end_ns, received):
    """
    Subscribe to three channels, start the loop, receive until the run's end is shown.

    ``received`` (``{topic: [(log time, payload)]}``, filled as frames come) is the caller's:
    what came is known should the run's end not come.
    """
    async with websockets.connect(viewer.url, subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        info, channels = await _handshake(ws)
        wanted = {1: f'{ns}/odom', 2: f'{ns}/path', 3: f'{ns}/markers'}
        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': i, 'channelId': channels[t]['id']} for i, t in wanted.items()]}))
        loop = start_loop()
        received.update({t: [] for t in wanted.values()})
        while not (received[wanted[1]] and received[wanted[1]][-1][0] == end_ns
                   and received[wanted[2]] and received[wanted[3]]):
            frame = await ws.recv()
            if isinstance(frame, bytes):
                sub_id, log_time, payload = _message_data(frame)
                received[wanted[sub_id]].append((log_time, payload))
        return info, channels, received, loop


def _no_end(bringup, received, collector):
    """Say what came of a run whose end the client did not receive."""
    said = 'bringup did not start'
    if bringup:
        p = bringup[0]
        if p.poll() is None:
            p.kill()
        _, err = p.communicate(timeout=30)
        said = f'bringup (exit {p.returncode}) printed:\n{err[-3000:]}'
    last = {t: (len(v), v[-1][0] if v else None) for t, v in received.items()}
    stamps = sorted(collector.got['odom'])
    return (f'the client did not receive the end of the run; (count, last log time) per channel: '
            f"{last}; the test's own subscriber had {len(stamps)} odometry messages, the last "
            f'at {stamps[-1] if stamps else None} ns; {said}')


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_a_client_receives_the_live_run(viewer):
    ns = viewer.ns
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    collector = Collector(context=ctx, namespace=ns)
    executor.add_node(collector)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    bringup = []

    def start_loop():
        bringup.append(subprocess.Popen(command('bringup') + [
            '--duration', str(DURATION_S), '--no-visualize', '--quiet', '--ros-args',
            '--params-file', os.path.join(CONFIG, 'paper.yaml'), '-p',
            'start_min_subscribers:=4', '-r', f'__ns:={ns}'],  # commander, controller, us
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=source_env()))
        return bringup[0]

    received = {}
    try:
        try:
            info, channels, received, loop = asyncio.run(asyncio.wait_for(
                _watch_the_run(viewer, ns, start_loop, int(DURATION_S * 1e9), received),
                240.0))
        except TimeoutError:
            pytest.fail(_no_end(bringup, received, collector))
        _, err = loop.communicate(timeout=120)
        assert loop.returncode == 0, err[-3000:]
    finally:
        for p in bringup:
            if p.poll() is None:
                p.kill()
                p.wait()
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
        spinner.join(timeout=10)

    assert info['op'] == 'serverInfo' and info['capabilities'] == []
    assert set(channels) == {f'{ns}/{t}' for t in ('odom', 'reference', 'path',
                                                   'reference_path', 'markers')} | {'/tf'}
    assert channels[f'{ns}/path']['schemaName'] == 'foxglove.PosesInFrame'
    assert channels[f'{ns}/markers']['schemaName'] == 'foxglove.SceneUpdate'
    assert channels['/tf']['schemaName'] == 'foxglove.FrameTransforms'
    assert channels[f'{ns}/odom']['encoding'] == 'json'

    odom = collector.got['odom']
    states = received[f'{ns}/odom']
    assert len(states) > 3, 'the run is shown while it runs, not only at its end'
    for log_time, payload in states:  # each state is a DDS odometry, logged at its stamp
        s = json.loads(payload)
        (x, y, yaw), (v, w) = odom_to_tuple(odom[log_time])
        assert round(s['stamp'] * 1e9) == log_time
        assert (s['x'], s['y'], s['v'], s['w']) == (x, y, v, w)
        assert s['yaw'] == pytest.approx(yaw, abs=1e-12)
    assert [t for t, _ in states] == sorted(t for t, _ in states)

    positions = [(m.pose.pose.position.x, m.pose.pose.position.y)
                 for _, m in sorted(odom.items())]
    path_cls = _message_class(channels[f'{ns}/path'])
    last_time, payload = received[f'{ns}/path'][-1]
    path = path_cls.FromString(payload)
    assert path.frame_id == 'odom' and len(path.poses) > 10
    index = {p: i for i, p in enumerate(positions)}
    kept = [index[(p.position.x, p.position.y)] for p in path.poses]
    assert kept == sorted(kept) and kept[0] == 0, 'the path: odometry poses, in order'

    scene_cls = _message_class(channels[f'{ns}/markers'])
    for log_time, payload in received[f'{ns}/markers']:
        scene = scene_cls.FromString(payload)
        robot = next(e for e in scene.entities if e.id == 'robot')
        at = odom[robot.timestamp.seconds * 1_000_000_000 + robot.timestamp.nanos]
        body = robot.cubes[0].pose.position
        assert (body.x, body.y) == (at.pose.pose.position.x, at.pose.pose.position.y)
        assert robot.frame_id == 'odom' and len(robot.cylinders) == 2


async def _try_to_write(viewer, ns):
    """Advertise and publish as a client, call a service, set a parameter; return replies."""
    async with websockets.connect(viewer.url, subprotocols=[SUBPROTOCOL]) as ws:
        await _handshake(ws)
        replies = []

        async def reply():
            while True:
                msg = await ws.recv()
                if isinstance(msg, str) and json.loads(msg)['op'] in ('status',
                                                                      'serviceCallFailure'):
                    replies.append(json.loads(msg)['message'])
                    return

        await ws.send(json.dumps({'op': 'advertise', 'channels': [
            {'id': 7, 'topic': f'{ns}/cmd_wrench', 'encoding': 'cdr',
             'schemaName': 'geometry_msgs/msg/WrenchStamped'}]}))
        await reply()
        await ws.send(bytes([0x01]) + struct.pack('<I', 7) + b'\x00\x01\x00\x00' + bytes(60))
        await reply()
        await ws.send(json.dumps({'op': 'setParameters', 'id': 'p',
                                  'parameters': [{'name': 'host', 'value': '0.0.0.0'}]}))
        await reply()
        await ws.send(bytes([0x02]) + struct.pack('<III', 1, 1, 3) + b'cdr' + bytes(8))
        await reply()
        return replies


def test_a_client_cannot_write_into_the_graph(viewer):
    ns = viewer.ns
    replies = asyncio.run(asyncio.wait_for(_try_to_write(viewer, ns), 60.0))
    assert 'clientPublish' in replies[0] and 'Unknown channel' in replies[1]
    assert 'parameters' in replies[2] and 'services' in replies[3]
    ctx = Context()
    rclpy.init(context=ctx)
    probe = Node('viewer_probe', context=ctx, namespace=ns)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(probe)
    try:
        def viewer_seen():
            return ('viewer', ns) in probe.get_node_names_and_namespaces()
        assert spin_until(executor, viewer_seen, 30.0)
        # the viewer's endpoints: its two subscriptions and what every rclpy node has
        subs = dict(probe.get_subscriber_names_and_types_by_node('viewer', ns))
        assert set(subs) >= {f'{ns}/odom', f'{ns}/reference'}
        pubs = dict(probe.get_publisher_names_and_types_by_node('viewer', ns))
        assert set(pubs) == {'/rosout', '/parameter_events'}, pubs
        assert probe.count_publishers(f'{ns}/cmd_wrench') == 0
        # and the parameter is the one it started with
        client = probe.create_client(_get_parameters_type(), f'{ns}/viewer/get_parameters')
        assert client.wait_for_service(timeout_sec=30.0)
        future = client.call_async(_get_parameters_type().Request(names=['host']))
        assert spin_until(executor, future.done, 30.0)
        assert future.result().values[0].string_value == '127.0.0.1'
    finally:
        probe.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)


def _get_parameters_type():
    from rcl_interfaces.srv import GetParameters
    return GetParameters


def test_a_bad_host_is_one_line_and_exit_2():
    proc = subprocess.run(command('viewer') + ['--ros-args', '-p', 'host:=not a host', '-r',
                                               f'__ns:=/{unique("viewer_bad")}'],
                          capture_output=True, text=True, env=source_env(), timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith('error:')]
    assert len(lines) == 1 and 'host' in lines[0], proc.stderr


def test_the_viewer_declares_its_table(ros_context):
    """
    The viewer process declares every parameter of its table (description, read-only).

    Asked over its real parameter services from this process: the server runs in the viewer
    process only (a foxglove server started in the test process left runtime threads behind,
    and a later test's node could not be destroyed).
    """
    from rclpy.parameter_client import AsyncParameterClient

    from mobile_robot_control.core.spec import VIEWER
    from mobile_robot_control.nodes.parameters import descriptor
    v = Viewer('/' + unique('viewer_table'))
    probe = Node('viewer_table_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    try:
        client = AsyncParameterClient(probe, f'{v.ns}/viewer')
        assert spin_until(executor, client.services_are_ready, 30.0), 'its parameter services'
        future = client.describe_parameters([spec.name for spec in VIEWER])
        assert spin_until(executor, future.done, 30.0)
        declared = future.result().descriptors
        assert [d.name for d in declared] == [spec.name for spec in VIEWER]
        for spec, d in zip(VIEWER, declared):
            assert d.description == descriptor(spec).description, spec.name
            assert d.read_only == spec.read_only, spec.name
    finally:
        v.stop()
        probe.destroy_node()
        executor.shutdown()


def test_sigint_stops_the_server_and_exits_0():
    v = Viewer('/' + unique('viewer_sigint'))
    try:
        v.proc.send_signal(signal.SIGINT)
        assert v.proc.wait(timeout=30) == 0
    finally:
        v.stop()
    with pytest.raises(OSError):  # nothing listens on its port any more
        socket.create_connection(('127.0.0.1', v.port), timeout=5).close()
