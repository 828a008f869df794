# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The player at its edges (issue, item 5): discovery, relative topic names, its warnings.

A subscriber that runs before the player starts receives every message of a bag with the
default parameters (the player waits for discovery): our own bag, a rosbag2-style bag with
topic names recorded without a leading ``/`` (like rosbag2's own ``talker`` test bag,
written here with the ``mcap`` library) and the external rosbag2 fixture. The ``topics``
filter matches names with or without ``/``; a filter matching nothing is one line and exit
code 2. ``recover:=true`` logs the incomplete file as one ROS log line.
"""

import os
import shutil
import subprocess
import sys
import time

from geometry_msgs.msg import TwistStamped
from mcap.writer import Writer
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from ros_helpers import FIXTURE_BAG, make_context, node_command, shutdown_context, \
    spin_until, unique
# everything the player sends is kept: the test is about discovery, not queue depth
from ros_loop import OBSERVER_QOS
from std_msgs.msg import String

from mobile_robot_control.bag.reader import read_raw
from mobile_robot_control.bag.schema import schema_text
from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.spec import PLAYER
from mobile_robot_control.nodes.conversions import ns_to_stamp
from mobile_robot_control.nodes.player import PlayerNode

pytestmark = [pytest.mark.ros, pytest.mark.slow]

# rosbag2's talker bag: reliable, volatile, integer enums (metadata version 4)
TALKER_QOS = ('- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n'
              '    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n'
              '  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n'
              '  avoid_ros_namespace_conventions: false')


@pytest.fixture
def ctx(own_domain):
    """Return a context in a domain of the test's own: bags play on absolute topics (/odom)."""
    c = make_context()
    yield c
    shutdown_context(c)


def _odom_bag(path, n=400, period_ns=2_000_000):
    """Write ``n`` odometry messages ``period_ns`` apart with our writer."""
    with BagWriter(path, chunk_size=16 * 1024) as w:
        for i in range(n):
            msg = Odometry()
            msg.header.stamp = ns_to_stamp(1_000_000_000 + i * period_ns)
            msg.header.frame_id = 'odom'
            msg.pose.pose.position.x = 0.01 * i
            msg.pose.pose.orientation.w = 1.0
            w.write_message('/odom', msg, 1_000_000_000 + i * period_ns)
    return path


def talker_bag(path, n=10, period_ns=100_000_000, summary_channels=True):
    """
    Write a bag like rosbag2's ``talker`` test bag: relative names ``topic`` and ``rosout``.

    ``std_msgs/msg/String`` on ``topic``, ``rcl_interfaces/msg/Log`` on ``rosout`` and an
    empty ``parameter_events`` channel, zstd chunks, written with the ``mcap`` library;
    ``summary_channels=False`` leaves the Channel and Schema records out of the summary.
    """
    from rcl_interfaces.msg import Log
    with open(path, 'wb') as f:
        w = Writer(f, chunk_size=1024, repeat_channels=summary_channels,
                   repeat_schemas=summary_channels)
        w.start(profile='ros2', library='rosbag2-like test writer')
        ids = {}
        for topic, msgtype in (('topic', 'std_msgs/msg/String'),
                               ('rosout', 'rcl_interfaces/msg/Log'),
                               ('parameter_events', 'rcl_interfaces/msg/ParameterEvent')):
            sid = w.register_schema(msgtype, 'ros2msg', schema_text(msgtype).encode())
            ids[topic] = w.register_channel(topic, 'cdr', sid,
                                            {'offered_qos_profiles': TALKER_QOS})
        t0 = 1_585_866_235_112_411_371
        for i in range(n):
            t = t0 + i * period_ns
            w.add_message(ids['topic'], t, serialize_message(String(data=f'Hello, world! {i}')),
                          t, sequence=i)
            log = Log(name='talker', msg=f'Publishing: Hello, world! {i}', level=20)
            w.add_message(ids['rosout'], t + 1000, serialize_message(log), t + 1000, sequence=i)
        w.finish()
    return path


def _listen(node, topic, msg_type, got):
    node.create_subscription(msg_type, topic, got.append, OBSERVER_QOS, raw=True)


def _play_to_running_subscriber(ctx, bag, topic, msg_type, *params, want=None):
    """Start a subscriber, then the player executable with ``params``; return what arrived."""
    want = want if want is not None else [m.data for m in read_raw(bag, topics=[topic])]
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node(unique('listener'), context=ctx)
    got = []
    _listen(listener, topic, msg_type, got)
    executor.add_node(listener)
    spin_until(executor, lambda: False, 0.3)  # the subscriber is running
    proc = subprocess.Popen(node_command('player', '-p', f'bag:={bag}', *params),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert spin_until(executor, lambda: proc.poll() is not None, 60.0)
        spin_until(executor, lambda: len(got) >= len(want), 2.0)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        listener.destroy_node()
        executor.shutdown()
    assert proc.returncode == 0, err
    return got, want, err


def test_the_default_waits_for_discovery():
    """The player's default waits: a default of 0 loses the start of the bag."""
    (spec,) = [s for s in PLAYER if s.name == 'wait_for_subscribers_s']
    assert spec.default > 3.0, 'longer than one Fast DDS announcement period'


def test_a_running_subscriber_gets_every_message_of_our_bag(ctx, tmp_path):
    bag = str(_odom_bag(tmp_path / 'odom.mcap'))
    got, want, _ = _play_to_running_subscriber(ctx, bag, '/odom', Odometry)
    assert len(want) == 400
    assert got == want, f'{len(got)} of {len(want)} messages'


def test_a_running_subscriber_gets_every_message_of_a_talker_bag(ctx, tmp_path):
    """Relative names: ``topic`` is played on ``/topic``; the filter ``topic`` selects it."""
    bag = talker_bag(tmp_path / 'talker.mcap')
    want = [serialize_message(String(data=f'Hello, world! {i}')) for i in range(10)]
    got, _, _ = _play_to_running_subscriber(ctx, bag, '/topic', String, '-p',
                                            'topics:=[topic]', '-p', 'rate:=5.0', want=want)
    assert got == want, f'{len(got)} of {len(want)} messages'


def test_a_running_subscriber_gets_every_message_of_the_rosbag2_fixture(ctx):
    if not os.path.isfile(FIXTURE_BAG):
        pytest.skip(f'external fixture folder absent: {os.path.dirname(FIXTURE_BAG)}')
    got, want, _ = _play_to_running_subscriber(ctx, FIXTURE_BAG, '/vehicle/cmd_vel',
                                               TwistStamped, '-p', 'rate:=4.0')
    assert len(want) == 51
    assert got == want, f'{len(got)} of {len(want)} messages'


@pytest.mark.parametrize('bag_names,topics', [
    (('topic', 'rosout'), ['topic']), (('topic', 'rosout'), ['/topic']),
    (('/topic', '/rosout'), ['topic']), (('/topic', '/rosout'), ['/topic'])])
def test_topics_match_with_or_without_a_leading_slash(ctx, tmp_path, bag_names, topics):
    bag = tmp_path / 'names.mcap'
    with BagWriter(bag) as w:
        for i in range(5):
            for name in bag_names:
                w.write_message(name, String(data=f'{name} {i}'), 1000 + i)
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    got = []
    listener.create_subscription(String, '/topic', got.append, OBSERVER_QOS)
    player = PlayerNode(context=ctx, parameter_overrides=[
        Parameter('bag', value=str(bag)), Parameter('topics', value=topics),
        Parameter('rate', value=100.0)])
    executor.add_node(listener)
    executor.add_node(player)
    try:
        assert spin_until(executor, lambda: player.done.done() and len(got) >= 5, 30.0)
    finally:
        player.destroy_node()
        listener.destroy_node()
        executor.shutdown()
    assert player.error is None and player.published == 5
    assert [m.data for m in got] == [f'{bag_names[0]} {i}' for i in range(5)]


def test_a_filter_that_matches_nothing_is_an_error(ctx, tmp_path):
    bag = talker_bag(tmp_path / 'talker.mcap')
    with pytest.raises(ParameterError, match="'topics'.*no such topic.*rosout, topic"):
        PlayerNode(context=ctx, parameter_overrides=[
            Parameter('bag', value=str(bag)), Parameter('topics', value=['/odom'])])
    proc = subprocess.run(node_command('player', '-p', f'bag:={bag}', '-p', 'topics:=[odom]'),
                          capture_output=True, text=True, timeout=60)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and 'topics' in lines[0] and 'odom' in lines[0], proc.stderr


def test_recover_logs_one_line_per_warning(tmp_path):
    """A killed recording played with recover: one ROS warning line, no Python warnings."""
    path = tmp_path / 'live.mcap'
    writer = BagWriter(str(path))
    for i in range(20):
        writer.write_message('/recovered', String(data=str(i)), 1000 + i)
    writer.flush()
    writer.write_message('/recovered', String(data='lost'), 2000)
    killed = tmp_path / 'killed.mcap'
    shutil.copyfile(path, killed)  # no summary, no footer
    writer.close()
    start = time.monotonic()
    proc = subprocess.run(node_command('player', '-p', f'bag:={killed}', '-p', 'recover:=true',
                                       '-p', 'wait_for_subscribers_s:=0.0'),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    warns = [ln for ln in lines if 'WARN' in ln]
    assert len(warns) == 1 and 'incomplete MCAP file' in warns[0], proc.stderr
    assert all(ln.startswith('[') for ln in lines), 'only ROS log lines: ' + proc.stderr
    assert 'warnings.warn' not in proc.stderr and 'BagWarning' not in proc.stderr
    assert time.monotonic() - start < 30.0


def test_discovery_pending_names_the_topics(ctx, tmp_path):
    """Alone: no subscription yet; once a subscription exists and is matched, nothing."""
    bag = str(_odom_bag(tmp_path / 'odom.mcap', n=3))
    player = PlayerNode(context=ctx, parameter_overrides=[
        Parameter('bag', value=bag), Parameter('wait_for_subscribers_s', value=3600.0)])
    executor = SingleThreadedExecutor(context=ctx)
    listener = Node('listener', context=ctx)
    executor.add_node(player)
    executor.add_node(listener)
    try:
        assert player.discovery_pending() == ([], ['/odom'])
        got = []
        listener.create_subscription(Odometry, '/odom', got.append, OBSERVER_QOS)
        # the wait ends with the subscription (not after an hour)
        assert spin_until(executor, lambda: player.done.done() and len(got) == 3, 30.0)
        assert player.discovery_pending() == ([], [])
    finally:
        player.destroy_node()
        listener.destroy_node()
        executor.shutdown()


def test_python_warnings_of_the_player_process_are_one_log_line():
    code = ('import warnings, rclpy\n'
            'from mobile_robot_control.nodes.player import _warnings_to_log\n'
            'rclpy.init()\n'
            '_warnings_to_log("player")\n'
            'warnings.warn("something\\nodd", UserWarning)\n'
            'rclpy.shutdown()\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'WARN' in lines[0] and 'UserWarning: something odd' in lines[0]
