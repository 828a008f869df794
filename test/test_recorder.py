# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The recorder over DDS: in-process and as a process; what it writes others can read."""

import contextlib
import math
import os
import pathlib
import signal
import time
import warnings

from geometry_msgs.msg import WrenchStamped
from mcap.reader import NonSeekingReader
from mcap_ros2.reader import read_ros2_messages
from nav_msgs.msg import Odometry
import pytest
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, \
    ReliabilityPolicy
from rosbags.highlevel import AnyReader
from ros_helpers import hand_schema, make_context, plain, sample_message, sample_stamp_ns, \
    SAMPLE_TYPES, shutdown_context, spin_until, STAMPED, start_node, unique, wait_until
from std_msgs.msg import String

from conftest import CONFIG
from mobile_robot_control.bag import reader
from mobile_robot_control.bag.cdr import odometry_from_cdr
from mobile_robot_control.bag.reader import parse_qos_profiles
from mobile_robot_control.bag.schema import message_class
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.nodes.conversions import set_stamp, stamp_ns
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.recorder import Recorder, RecorderNode

pytestmark = pytest.mark.ros

N = 8
PUB_QOS = QoSProfile(depth=100)


@pytest.fixture
def ctx():
    c = make_context()
    yield c
    shutdown_context(c)


def _full(ns, name):
    return name if name.startswith('/') else f'{ns}/{name}'


def _talker(ctx, ns, names=tuple(SAMPLE_TYPES)):
    node = Node('talker', namespace=ns, context=ctx)
    pubs = {_full(ns, n): (n, node.create_publisher(message_class(SAMPLE_TYPES[n]), n, PUB_QOS))
            for n in names}
    return node, pubs


def _publish_samples(executor, pubs, indices):
    for i in indices:
        for name, pub in pubs.values():
            pub.publish(sample_message(name, i))
        executor.spin_once(timeout_sec=0.0)


def _expected_publish_time(name, i, log_time):
    return sample_stamp_ns(i) if name in STAMPED else log_time


def _check_file(path, pubs, t_before, t_after, count=N):
    """Check a recorded file with rosbags and mcap_ros2 against the samples published."""
    with AnyReader([pathlib.Path(path)]) as r:
        by_topic = {}
        for c, t, raw in r.messages(connections=[c for c in r.connections if c.topic in pubs]):
            by_topic.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    assert {t: len(v) for t, v in by_topic.items()} == {t: count for t in pubs}
    for topic, items in by_topic.items():
        name = pubs[topic][0]
        for i, (log_time, msg) in enumerate(items):
            sent = sample_message(name, i)
            assert plain(msg, sent) == plain(sent, sent), (topic, i)
            assert t_before <= log_time <= t_after
    seen = {}
    for m in read_ros2_messages(str(path), topics=list(pubs)):
        topic = m.channel.topic
        name = pubs[topic][0]
        i = seen[topic] = seen.get(topic, -1) + 1
        sent = sample_message(name, i)
        assert plain(m.ros_msg, sent) == plain(sent, sent), (topic, i)
        assert t_before <= m.log_time_ns <= t_after
        assert m.publish_time_ns == _expected_publish_time(name, i, m.log_time_ns), topic
    assert {t: n + 1 for t, n in seen.items()} == {t: count for t in pubs}


def test_records_published_messages_in_process(own_domain, ctx, tmp_path):
    # a domain of its own: /clock is absolute, and a node another test left behind in the
    # session's domain would be a second publisher of it (seen with pytest-xdist's order)
    assert ctx.get_domain_id() == own_domain
    ns = '/' + unique('rec')
    executor = SingleThreadedExecutor(context=ctx)
    talker, pubs = _talker(ctx, ns)
    latched = talker.create_publisher(
        String, 'latched', QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(String(data='published before the recorder existed'))
    sensor = talker.create_publisher(String, 'best_effort', qos_profile_sensor_data)
    listed_node = Node('recorder_listed', namespace=ns, context=ctx)
    relative = [n for n in SAMPLE_TYPES] + ['latched', 'best_effort']
    listed = Recorder(listed_node, tmp_path / 'listed.mcap', topics=relative)
    all_node = Node('recorder_all', context=ctx)
    everything = Recorder(all_node, tmp_path / 'all.mcap')
    for n in (talker, listed_node, all_node):
        executor.add_node(n)
    try:
        every = [p for _, p in pubs.values()] + [latched, sensor]
        assert spin_until(executor, lambda: all(p.get_subscription_count() >= 2 for p in every))
        t_before = time.time_ns()
        _publish_samples(executor, pubs, range(N))

        def received(rec):
            counts = rec.message_counts
            return all(counts.get(t, 0) >= N for t in pubs) and counts.get(f'{ns}/latched')
        assert spin_until(executor, lambda: received(listed) and received(everything))
        t_after = time.time_ns()
        infos = {t: talker.get_publishers_info_by_topic(t)[0] for t in pubs}
        subscriptions = dict(listed._subscriptions)
    finally:
        listed.close()
        everything.close()
        for n in (talker, listed_node, all_node):
            n.destroy_node()
        executor.shutdown()

    assert set(listed.topics) == set(pubs) | {f'{ns}/latched', f'{ns}/best_effort'}
    # the subscriptions follow the offers: transient-local for the latched topic (so its
    # message from before the recorder arrived), best effort for the sensor-data one
    assert subscriptions[f'{ns}/latched'].qos_profile.durability == \
        DurabilityPolicy.TRANSIENT_LOCAL
    assert subscriptions[f'{ns}/best_effort'].qos_profile.reliability == \
        ReliabilityPolicy.BEST_EFFORT
    assert subscriptions[f'{ns}/odom'].qos_profile.reliability == ReliabilityPolicy.RELIABLE

    for path in (tmp_path / 'listed.mcap', tmp_path / 'all.mcap'):
        _check_file(path, pubs, t_before, t_after)
        chans = {c.topic: c for c in reader.channels(path)}
        assert chans[f'{ns}/latched'].message_count == 1
        (latched_msg,) = reader.read_messages(path, topics=[f'{ns}/latched'])
        assert latched_msg.message.data == 'published before the recorder existed'
        assert latched_msg.publish_time_ns == latched_msg.log_time_ns
        for topic, info in infos.items():
            ch = chans[topic]
            assert ch.msgtype == SAMPLE_TYPES[pubs[topic][0]]
            assert ch.type_hash == str(info.topic_type_hash)
            (offered,) = parse_qos_profiles(ch.offered_qos_profiles)
            assert (offered.reliability, offered.durability) == (
                ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
        (offered,) = chans[f'{ns}/latched'].qos_profiles
        assert offered.durability == DurabilityPolicy.TRANSIENT_LOCAL
        (offered,) = chans[f'{ns}/best_effort'].qos_profiles
        assert offered.reliability == ReliabilityPolicy.BEST_EFFORT
        assert 'reliability: best_effort' in chans[f'{ns}/best_effort'].offered_qos_profiles
        assert chans[f'{ns}/cmd_vel'].definition == hand_schema(
            'geometry_msgs/TwistStamped', ['geometry_msgs/Twist', 'geometry_msgs/Vector3',
                                           'std_msgs/Header', 'builtin_interfaces/Time'])
        assert chans[f'{ns}/odom'].definition == hand_schema('nav_msgs/Odometry', [
            'geometry_msgs/PoseWithCovariance', 'geometry_msgs/Pose', 'geometry_msgs/Point',
            'geometry_msgs/Quaternion', 'geometry_msgs/TwistWithCovariance',
            'geometry_msgs/Twist', 'geometry_msgs/Vector3', 'std_msgs/Header',
            'builtin_interfaces/Time'])
    assert not any('/_' in t for t in everything.topics)


def _recovered(path):
    """Count the messages readable now from a file being written (or left by a kill)."""
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', reader.BagWarning)
        try:
            return list(reader.read_raw(path, recover=True))
        except reader.BagError:
            return []


def _start_recorder(executor, path, topics, pubs):
    proc = start_node('recorder', '-p', f'output:={path}', '-p',
                      f"topics:=[{', '.join(topics)}]")
    matched = spin_until(executor, lambda: proc.poll() is not None or all(
        p.get_subscription_count() >= 1 for _, p in pubs.values()), timeout_s=30.0)
    if not matched or proc.poll() is not None:
        proc.kill()
        out, err = proc.communicate(timeout=10)
        pytest.fail(f'the recorder did not subscribe (exit {proc.returncode}): {err}')
    return proc


@contextlib.contextmanager
def _in_process(ctx, path, name):
    """
    Yield ``(executor, publisher, recorder, recorder_node, topic)``: a String talker, ``name``.

    PUB_QOS (keep-last 100, as the loop) and an in-process :class:`Recorder` of that topic
    writing ``path``, both on one executor, matched before the block; all closed after it.
    """
    ns = '/' + unique(name)
    executor = SingleThreadedExecutor(context=ctx)
    talker = Node('talker', namespace=ns, context=ctx)
    pub = talker.create_publisher(String, name, PUB_QOS)
    rec_node = Node(f'recorder_{name}', namespace=ns, context=ctx)
    rec = Recorder(rec_node, path, topics=[name])
    for node in (talker, rec_node):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: rec.hears(f'{ns}/{name}')
                          and pub.get_subscription_count() == 1)
        yield executor, pub, rec, rec_node, f'{ns}/{name}'
    finally:
        rec.close()
        for node in (talker, rec_node):
            node.destroy_node()
        executor.shutdown()


def test_a_recorder_far_behind_loses_none_of_a_reliable_topic(ctx, tmp_path):
    """A burst of 3 x 100 reliable messages the recorder takes none of until it ends: all kept."""
    n = 3 * PUB_QOS.depth
    with _in_process(ctx, tmp_path / 'behind.mcap', 'burst') as (executor, pub, rec, _, topic):
        for i in range(n):  # no spin in between: the recorder falls n messages behind
            pub.publish(String(data=str(i)))
        assert spin_until(executor, lambda: rec.message_counts.get(topic, 0) >= n,
                          20.0), f'{rec.message_counts} of {n} recorded'
    got = [m.ros_msg.data for m in read_ros2_messages(str(tmp_path / 'behind.mcap'))]
    assert got == [str(i) for i in range(n)], 'every message, in order'


def test_closing_writes_what_has_arrived_but_was_not_taken(ctx, tmp_path):
    """
    Messages in the recorder's queues when it closes (its spin ended: a signal) are written.

    The talker waits until the recorder's reader has acknowledged each message (they are in
    its queue), and the recorder is closed without having spun once after: every one is in
    the file, in order. A launch's shutdown signals the recorder while the last messages of
    the run are in flight; before, they were dropped with the queue.
    """
    n = 5
    with _in_process(ctx, tmp_path / 'queued.mcap', 'last') as \
            (executor, pub, rec, rec_node, topic):
        executor.remove_node(rec_node)  # from here on nothing takes the recorder's messages
        for i in range(n):
            pub.publish(String(data=str(i)))
        assert pub.wait_for_all_acked(Duration(seconds=20.0)), 'acknowledged by the reader'
        assert rec.message_counts.get(topic, 0) == 0, 'none taken before the close'
    got = [m.ros_msg.data for m in read_ros2_messages(str(tmp_path / 'queued.mcap'))]
    assert got == [str(i) for i in range(n)], 'every message that had arrived, in order'


@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_recorder_process_closes_the_file_on_a_signal(ctx, tmp_path, sig):
    ns = '/' + unique('proc')
    executor = SingleThreadedExecutor(context=ctx)
    talker, pubs = _talker(ctx, ns, ('cmd_vel', 'odom', 'chatter', 'joint_states'))
    executor.add_node(talker)
    path = tmp_path / 'process.mcap'
    proc = _start_recorder(executor, path, list(pubs), pubs)
    try:
        t_before = time.time_ns()
        _publish_samples(executor, pubs, range(N))
        # the recorder writes its chunks out within about a second: wait to see them all
        assert wait_until(lambda: len(_recovered(path)) >= N * len(pubs), timeout_s=20.0)
        t_after = time.time_ns()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        talker.destroy_node()
        executor.shutdown()
    assert proc.returncode == 0, err
    assert 'Traceback' not in out + err
    info = reader.info(path, verify=True)
    assert info.complete
    _check_file(path, pubs, t_before, t_after)


@pytest.mark.slow
def test_sigkill_leaves_a_file_whose_complete_chunks_read_back(own_domain, ctx, tmp_path):
    assert ctx.get_domain_id() == own_domain  # the SIGKILL's domain is its own
    ns = '/' + unique('kill')
    executor = SingleThreadedExecutor(context=ctx)
    talker, pubs = _talker(ctx, ns, ('cmd_vel',))
    executor.add_node(talker)
    path = tmp_path / 'killed.mcap'
    proc = _start_recorder(executor, path, list(pubs), pubs)
    try:
        _publish_samples(executor, pubs, range(20))
        assert wait_until(lambda: len(_recovered(path)) >= 20, timeout_s=20.0)
        _publish_samples(executor, pubs, range(20, 40))  # some of them in the open chunk
        proc.kill()
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        talker.destroy_node()
        executor.shutdown()
    assert proc.returncode == -signal.SIGKILL
    with pytest.raises(reader.BagError, match='truncated'):
        reader.info(path)
    # mcap's own non-seeking reader recovers the complete chunks, up to the damage
    stamps = []
    with open(path, 'rb') as f:
        try:
            for _, channel, m in NonSeekingReader(f).iter_messages(log_time_order=False):
                assert channel.topic == f'{ns}/cmd_vel'
                stamps.append(m.publish_time)
        except Exception:  # the end of the file is a record cut short (or nothing)
            pass
    ours = [m.publish_time_ns for m in _recovered(path)]
    assert 20 <= len(stamps) <= 40
    assert ours == stamps == [sample_stamp_ns(i) for i in range(len(stamps))]


@pytest.mark.slow
def test_bad_output_is_one_line_and_a_nonzero_exit(tmp_path):
    existing = tmp_path / 'exists.mcap'
    existing.write_bytes(b'keep me')
    procs = {
        'existing file': start_node('recorder', '-p', f'output:={existing}'),
        'missing directory': start_node('recorder', '-p',
                                        f'output:={tmp_path}/missing/x.mcap'),
        'a directory': start_node('recorder', '-p', f'output:={tmp_path}',
                                  '-p', 'overwrite:=true'),
        'no output': start_node('recorder'),
        'bad period': start_node('recorder', '-p', f'output:={tmp_path}/p.mcap',
                                 '-p', 'discovery_period_s:=-1.0'),
    }
    for what, proc in procs.items():
        out, err = proc.communicate(timeout=30)
        assert proc.returncode != 0, what
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, (what, err)
        assert 'Traceback' not in out + err, what
    assert existing.read_bytes() == b'keep me'
    assert not (tmp_path / 'p.mcap').exists()


def test_recorder_node_parameters(ctx, tmp_path):
    path = tmp_path / 'params.mcap'
    node = RecorderNode(context=ctx, output=str(path), topics=['odom'])  # as bringup does
    try:
        for name in ('output', 'topics', 'overwrite', 'discovery_period_s'):
            assert node.describe_parameter(name).description
        assert node.describe_parameter('discovery_period_s').floating_point_range
        for bad in ([Parameter('discovery_period_s', value=0.0)],
                    [Parameter('discovery_period_s', value=math.nan)],
                    [Parameter('topics', value=['not a topic!'])],
                    [Parameter('output', value=str(tmp_path / 'other.mcap'))]):
            (result,) = node.set_parameters(bad)
            assert not result.successful and result.reason, bad[0].name
        (result,) = node.set_parameters([Parameter('discovery_period_s', value=0.5)])
        assert result.successful
        assert set(node.recorder._wanted) == {'/odom'}
        (result,) = node.set_parameters([Parameter('topics', value=['cmd_vel', '/clock'])])
        assert result.successful and node.recorder._wanted == {'/cmd_vel', '/clock'}
    finally:
        node.close()
        node.destroy_node()
    assert reader.info(path).complete
    with pytest.raises(ParameterError, match='output'):
        RecorderNode(context=ctx)
    with pytest.raises(ParameterError, match='refusing to overwrite'):
        RecorderNode(context=ctx, output=str(path))


def test_wait_for_topics_subscribes_nothing_until_each_has_a_publisher(ctx, tmp_path):
    """wait_for_topics: nothing is recorded until each listed topic has a publisher, then all."""
    ns = '/' + unique('gate')
    executor = SingleThreadedExecutor(context=ctx)
    talker = Node('talker', namespace=ns, context=ctx)
    a = talker.create_publisher(String, 'a', PUB_QOS)
    odom = talker.create_publisher(String, 'odom', PUB_QOS)
    node = Node('recorder', namespace=ns, context=ctx)
    rec = Recorder(node, tmp_path / 'gate.mcap', topics=['odom', 'a', 'b', 'c'],
                   discovery_period_s=0.01, wait_for_topics=['c', 'odom'])
    for n in (talker, node):
        executor.add_node(n)
    try:
        # the recorder's graph has a and odom (positive evidence), yet it records nothing
        assert spin_until(executor, lambda: {f'{ns}/a', f'{ns}/odom'} <= {
            t for t, _ in node.get_topic_names_and_types()} and
            node.count_publishers(f'{ns}/odom') == 1)
        rec.scan()
        assert rec.topics == {}
        b = talker.create_publisher(String, 'b', PUB_QOS)
        c = talker.create_publisher(String, 'c', PUB_QOS)
        assert spin_until(executor, lambda: len(rec.topics) == 4 and all(
            rec.hears(f'{ns}/{t}') for t in ('a', 'b', 'c', 'odom')))
        assert all(p.get_subscription_count() == 1 for p in (a, b, c, odom))
    finally:
        rec.close()
        for n in (talker, node):
            n.destroy_node()
        executor.shutdown()


def test_wait_for_topics_names_are_checked(ctx, tmp_path):
    with pytest.raises(ParameterError, match='wait_for_topics'):
        RecorderNode(context=ctx, output=str(tmp_path / 'x.mcap'), parameter_overrides=[
            Parameter('wait_for_topics', value=['bad name'])])


@pytest.mark.slow
@pytest.mark.parametrize('steps, stopped', [(100, 60), (400, 300)])
def test_a_stopped_recorder_loses_no_step_of_a_lockstep_loop(ctx, tmp_path, steps, stopped):
    """
    A recorder process stopped (SIGSTOP) for many steps of a lockstep plant loses none of them.

    The plant (a process, ``wait_for_subscribers: [recorder]``) is answered by a wrench node in
    this process; the recorder is stopped after step 10 and continued ``stopped`` steps later,
    while the loop runs on without it. Every step's ``clock``, ``odom`` and ``joint_states`` is
    in the bag: the writers of a node told to wait for the recorder keep every step it has not
    acknowledged (keep-all), not the last 100 (a starved observer of four processes lost a step
    so, in CI) nor the last 10 (``/clock``'s keep-last 10 lost them when a loaded, secured
    recorder fell behind); and a run that ends while one of them waits for the recorder's
    subscription sends what it holds first (``test_handshake.py``).
    """
    ns = '/' + unique('behind')
    path = tmp_path / 'behind.mcap'
    node = Node('wrench', namespace=ns, context=ctx)
    pub = node.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
    stamps = []

    def answer(data):
        t_ns = odometry_from_cdr(data).stamp_ns
        stamps.append(t_ns)
        msg = WrenchStamped()
        set_stamp(msg.header.stamp, t_ns)
        msg.header.frame_id = 'base_link'
        pub.publish(msg)
    node.create_subscription(Odometry, 'odom', answer, LOOP_QOS, raw=True)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    common = ['-r', f'__ns:={ns}', '-r', '/clock:=clock']
    # a small socket buffer: what arrives while it is stopped overflows it, as a loaded
    # recorder's did; each lost step must be sent again from its writer's history
    with open(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'], encoding='utf-8') as f:
        profile = f.read().replace('<type>UDPv4</type>',
                                   '<type>UDPv4</type><maxMessageSize>8192</maxMessageSize>'
                                   '<receiveBufferSize>8192</receiveBufferSize>')
    small = tmp_path / 'small_buffer.xml'
    small.write_text(profile)
    recorder = start_node('recorder', *common, '-p', f'output:={path}', '-p',
                          f'topics:=[{ns}/clock, {ns}/odom, {ns}/joint_states]',
                          env={'FASTRTPS_DEFAULT_PROFILES_FILE': str(small)})
    plant = start_node('plant_simulator', *common, '--params-file',
                       os.path.join(CONFIG, 'paper.yaml'), '-p', 'enable_odom_tf:=false',
                       '-p', f'duration_s:={steps / 100.0}', '-p', 'start_min_subscribers:=2',
                       '-p', 'wait_for_subscribers:=[recorder]')
    try:
        assert spin_until(executor, lambda: len(stamps) > 10 or plant.poll() is not None,
                          60.0), 'the loop runs'
        os.kill(recorder.pid, signal.SIGSTOP)
        assert spin_until(executor, lambda: len(stamps) > 10 + stopped
                          or plant.poll() is not None, 60.0), 'the loop runs on without it'
        os.kill(recorder.pid, signal.SIGCONT)
        assert spin_until(executor, lambda: plant.poll() is not None, 60.0)
        assert plant.returncode == 0, plant.communicate()[1]
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=60) == 0, recorder.communicate()[1]
    finally:
        for proc in (plant, recorder):
            if proc.poll() is None:
                os.kill(proc.pid, signal.SIGCONT)
                proc.kill()
            proc.communicate(timeout=30)
        node.destroy_node()
        executor.shutdown()
    got = {}
    for m in read_ros2_messages(str(path)):
        msg = m.ros_msg
        got.setdefault(m.channel.topic, set()).add(
            stamp_ns(msg.clock if hasattr(msg, 'clock') else msg.header.stamp))
    every = {k * 10_000_000 for k in range(steps + 1)}
    assert got == {f'{ns}/{topic}': every for topic in ('clock', 'odom', 'joint_states')}, \
        {topic: sorted(every - s)[:5] for topic, s in got.items()}
