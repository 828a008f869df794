# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The player over DDS: a real rosbag2 file, remapping, /clock, skipped types, bad files."""

import io
import os
import pathlib

from geometry_msgs.msg import TwistStamped
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap_ros2.reader import read_ros2_messages
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from ros_helpers import FIXTURE_BAG, make_context, plain, shutdown_context, spin_until, \
    start_node, unique
from std_msgs.msg import String

from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.nodes.player import PlayerNode

pytestmark = pytest.mark.ros

TOPIC = '/vehicle/cmd_vel'
SUB_QOS = QoSProfile(depth=100)


@pytest.fixture
def fixture_bag():
    if not os.path.isfile(FIXTURE_BAG):
        pytest.skip(f'external fixture folder absent: {os.path.dirname(FIXTURE_BAG)}')
    return FIXTURE_BAG


@pytest.fixture(scope='module')
def recorded():
    """Return the fixture's messages as mcap_ros2 decodes them."""
    if not os.path.isfile(FIXTURE_BAG):
        pytest.skip(f'external fixture folder absent: {os.path.dirname(FIXTURE_BAG)}')
    return list(read_ros2_messages(FIXTURE_BAG))


@pytest.fixture
def ctx(own_domain):
    """Return a context in a domain of the test's own: bags play on absolute topics (/odom)."""
    c = make_context()
    yield c
    shutdown_context(c)


def _player(ctx, **params):
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return PlayerNode(context=ctx, parameter_overrides=overrides)


def _same(received, recorded):
    assert len(received) == len(recorded)
    for got, rec in zip(received, recorded):
        assert plain(rec.ros_msg, got) == plain(got, got)


def test_plays_every_message_of_a_rosbag2_file(ctx, fixture_bag, recorded):
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    got = []
    listener.create_subscription(TwistStamped, TOPIC, got.append, SUB_QOS)
    rate = 2.0
    player = _player(ctx, bag=fixture_bag, rate=rate, wait_for_subscribers_s=10.0)
    executor.add_node(listener)
    executor.add_node(player)
    try:
        assert spin_until(executor, lambda: player.done.done() and len(got) >= 51, 30.0)
    finally:
        player.destroy_node()
        listener.destroy_node()
        executor.shutdown()
    assert player.done.result() is True and player.error is None
    assert player.published == 51
    _same(got, recorded)
    assert len({(m.header.stamp.sec, m.header.stamp.nanosec) for m in got}) == 51
    # the player sleeps until each message is due: the replay lasts at least the bag / rate
    span_ns = recorded[-1].log_time_ns - recorded[0].log_time_ns
    assert player.play_finished_ns - player.play_started_ns >= span_ns / rate


@pytest.mark.slow
def test_remapping_in_a_subprocess(ctx, fixture_bag, recorded):
    target = '/' + unique('remapped')
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    got, original = [], []
    listener.create_subscription(TwistStamped, target, got.append, SUB_QOS)
    listener.create_subscription(TwistStamped, TOPIC, original.append, SUB_QOS)
    executor.add_node(listener)
    proc = start_node('player', '-p', f'bag:={fixture_bag}', '-p', 'rate:=4.0',
                      '-p', 'wait_for_subscribers_s:=15.0', '-r', f'{TOPIC}:={target}')
    try:
        assert spin_until(executor, lambda: proc.poll() is not None and len(got) >= 51, 40.0)
        spin_until(executor, lambda: False, 0.2)  # anything sent to the old name arrives
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        listener.destroy_node()
        executor.shutdown()
    assert proc.returncode == 0, err
    assert 'Traceback' not in out + err
    _same(got, recorded)
    assert original == []


def test_clock_and_start_offset(ctx, fixture_bag, recorded):
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    got, clocks = [], []
    listener.create_subscription(TwistStamped, TOPIC, got.append, SUB_QOS)
    listener.create_subscription(Clock, '/clock', clocks.append, SUB_QOS)
    offset_s = 0.5
    start = recorded[0].log_time_ns + int(offset_s * 1e9)
    expected = [m for m in recorded if m.log_time_ns >= start]
    player = _player(ctx, bag=fixture_bag, rate=2.0, start_offset_s=offset_s,
                     publish_clock=True, clock_rate_hz=50.0, wait_for_subscribers_s=10.0)
    executor.add_node(listener)
    executor.add_node(player)
    try:
        assert spin_until(executor, lambda: player.done.done() and len(got) >= len(expected)
                          and clocks and _ns(clocks[-1]) == expected[-1].log_time_ns, 30.0)
    finally:
        player.destroy_node()
        listener.destroy_node()
        executor.shutdown()
    assert 0 < len(expected) < len(recorded)
    _same(got, expected)
    times = [_ns(c) for c in clocks]
    assert times == sorted(times) and len(set(times)) == len(times)
    assert times[0] == start and times[-1] == expected[-1].log_time_ns
    # a clock at each message's log time (and ticks at clock_rate_hz while waiting)
    assert {m.log_time_ns for m in expected} <= set(times)
    assert all(start <= t <= expected[-1].log_time_ns for t in times)


def _ns(clock):
    return clock.clock.sec * 1_000_000_000 + clock.clock.nanosec


def test_loop_plays_again(ctx, fixture_bag):
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    got = []
    listener.create_subscription(TwistStamped, TOPIC, got.append, SUB_QOS)
    player = _player(ctx, bag=fixture_bag, rate=20.0, loop=True, wait_for_subscribers_s=10.0)
    executor.add_node(listener)
    executor.add_node(player)
    try:
        assert spin_until(executor, lambda: len(got) > 2 * 51, 30.0)
        assert not player.done.done()
    finally:
        player.destroy_node()
        listener.destroy_node()
        executor.shutdown()


def test_player_parameters(ctx, fixture_bag):
    player = _player(ctx, bag=fixture_bag, rate=0.5)
    try:
        for name in ('bag', 'rate', 'start_offset_s', 'loop', 'topics', 'publish_clock',
                     'clock_rate_hz', 'wait_for_subscribers_s'):
            assert player.describe_parameter(name).description, name
        for bad in (-1.0, 0.0, float('nan'), float('inf')):
            (r,) = player.set_parameters([Parameter('rate', value=bad)])
            assert not r.successful and r.reason, bad
        (r,) = player.set_parameters([Parameter('bag', value='other.mcap')])
        assert not r.successful
        (r,) = player.set_parameters([Parameter('rate', value=3.0)])
        assert r.successful
    finally:
        player.destroy_node()
    with pytest.raises(ParameterError, match='bag'):
        _player(ctx)
    with pytest.raises(ParameterError, match='start_offset_s'):
        _player(ctx, bag=fixture_bag, start_offset_s=-1.0)


@pytest.mark.slow
def test_uninstalled_types_are_skipped_with_one_warning(ctx, tmp_path):
    topic = '/' + unique('chatter')
    path = tmp_path / 'mixed.mcap'
    with BagWriter(path) as w:
        fake = w.add_channel('/fake', 'fake_msgs/msg/Nope', definition=('ros2msg', 'int32 x\n'))
        for i in range(5):
            w.write(fake, b'\x00\x01\x00\x00' + i.to_bytes(4, 'little'), 1000 + i)
            w.write_message(topic, String(data=f'm{i}'), 1000 + i)
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    got = []
    listener.create_subscription(String, topic, got.append, SUB_QOS)
    executor.add_node(listener)
    proc = start_node('player', '-p', f'bag:={path}', '-p', 'wait_for_subscribers_s:=15.0')
    try:
        assert spin_until(executor, lambda: proc.poll() is not None and len(got) >= 5, 40.0)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        listener.destroy_node()
        executor.shutdown()
    assert proc.returncode == 0, err
    assert [m.data for m in got] == [f'm{i}' for i in range(5)]
    warnings = [ln for ln in err.splitlines() if 'WARN' in ln]
    assert len(warnings) == 1 and 'fake_msgs/msg/Nope' in warnings[0], err


def _sample_bag(path):
    with BagWriter(path, chunk_size=512) as w:
        for i in range(200):
            w.write_message('/chatter', String(data=f'message {i} ' * 4), 1000 + i)
    return pathlib.Path(path).read_bytes()


@pytest.mark.slow
def test_bad_files_are_one_line_and_exit_2(tmp_path):
    data = _sample_bag(tmp_path / 'good.mcap')
    f = io.BytesIO(data)
    chunk_ends = [f.tell() for r in StreamReader(f, emit_chunks=True).records
                  if isinstance(r, Chunk)]
    corrupt = bytearray(data)
    corrupt[chunk_ends[2] - 20] ^= 0xFF  # inside the compressed data of the third chunk
    files = {
        'truncated.mcap': data[:len(data) // 2],
        'corrupt.mcap': bytes(corrupt),
        'empty.mcap': b'',
        'text.mcap': b'no MCAP here\n',
        'header_only.mcap': data[:40],
    }
    procs = {}
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
        procs[name] = start_node('player', '-p', f'bag:={tmp_path / name}')
    procs['missing.mcap'] = start_node('player', '-p', f'bag:={tmp_path / "missing.mcap"}')
    for name, proc in procs.items():
        out, err = proc.communicate(timeout=30)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert proc.returncode == 2, (name, err)
        assert len(lines) == 1 and name in lines[0], (name, err)
        assert 'Traceback' not in out + err, name
