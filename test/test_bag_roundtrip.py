# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Writer and reader: what we write, rosbags and mcap_ros2 read back; damaged files fail."""

import os
import pathlib
import time
import warnings

from geometry_msgs.msg import TwistStamped
from mcap.reader import make_reader, NonSeekingReader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap_ros2.reader import read_ros2_messages
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from ros_helpers import FIXTURE_BAG, plain, sample_message, sample_stamp_ns, SAMPLE_TYPES, \
    STAMPED
from std_msgs.msg import String

from mobile_robot_control.bag import reader
from mobile_robot_control.bag.schema import qos_profiles_to_yaml, schema_text
from mobile_robot_control.bag.writer import BagExistsError, BagWriteError, BagWriter

N = 40
LOG0 = 2_000_000_000_000
QOS = [QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                  reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)]


def _topic(name):
    return name if name.startswith('/') else '/' + name


def _log_time(i, k):
    return LOG0 + i * 10_000_000 + k


def _write_samples(path, chunk_size=4096):
    """Write N messages of every sample topic; return what was written, in log order."""
    written = []
    with BagWriter(path, chunk_size=chunk_size) as w:
        for i in range(N):
            for k, name in enumerate(SAMPLE_TYPES):
                msg = sample_message(name, i)
                log = _log_time(i, k)
                pub = sample_stamp_ns(i) if name in STAMPED else None
                w.write_message(_topic(name), msg, log, pub, qos_profiles=QOS)
                written.append((_topic(name), msg, log, log if pub is None else pub))
    return written


@pytest.fixture(scope='module')
def sample_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('bag') / 'samples.mcap'
    return str(path), _write_samples(path)


def test_header_schemas_and_channels_are_rosbag2s(sample_bag):
    path, _ = sample_bag
    with open(path, 'rb') as f:
        r = make_reader(f)
        assert r.get_header().profile == 'ros2'
        summary = r.get_summary()
    assert summary.statistics.message_count == N * len(SAMPLE_TYPES)
    assert summary.statistics.chunk_count > 1
    assert summary.chunk_indexes and all(c.compression == 'zstd' for c in summary.chunk_indexes)
    assert all(c.message_index_offsets for c in summary.chunk_indexes)
    schemas = {s.name: s for s in summary.schemas.values()}
    assert set(schemas) == set(SAMPLE_TYPES.values())
    for name, s in schemas.items():
        assert s.encoding == 'ros2msg'
        assert s.data.decode() == schema_text(name)
    for c in summary.channels.values():
        assert c.message_encoding == 'cdr'
        assert c.metadata['offered_qos_profiles'] == qos_profiles_to_yaml(QOS)
        assert c.metadata['topic_type_hash'].startswith('RIHS01_')


def test_our_reader_gives_back_every_message(sample_bag):
    path, written = sample_bag
    got = list(reader.read_messages(path))
    assert len(got) == len(written)
    for (topic, msg, log, pub), m in zip(written, got):
        assert (m.topic, m.msgtype, m.log_time_ns, m.publish_time_ns) == \
            (topic, SAMPLE_TYPES[topic if topic == '/clock' else topic[1:]], log, pub)
        assert m.message == msg
    raw = list(reader.read_raw(path, topics=['/cmd_vel']))
    # CDR leaves its alignment padding undefined (Fast CDR copies whatever the buffer held),
    # so raw payloads compare by length and by value, not byte for byte
    want = [sample_message('cmd_vel', i) for i in range(N)]
    assert [len(r.data) for r in raw] == [len(serialize_message(m)) for m in want]
    assert [deserialize_message(r.data, TwistStamped) for r in raw] == want
    later = list(reader.read_raw(path, start_time_ns=_log_time(N - 2, 0)))
    assert len(later) == 2 * len(SAMPLE_TYPES)
    chans = {c.topic: c for c in reader.channels(path)}
    assert all(c.message_count == N for c in chans.values())
    q = chans['/odom'].qos_profiles[0]
    assert (q.reliability, q.durability, q.depth) == (ReliabilityPolicy.RELIABLE,
                                                      DurabilityPolicy.VOLATILE, 10)


@pytest.mark.slow
def test_rosbags_reads_every_message(sample_bag):
    path, written = sample_bag
    with AnyReader([pathlib.Path(path)]) as r:
        assert {c.topic: c.msgcount for c in r.connections} == \
            {_topic(n): N for n in SAMPLE_TYPES}
        got = [(c.topic, t, r.deserialize(raw, c.msgtype)) for c, t, raw in r.messages()]
    assert len(got) == len(written)
    for (topic, msg, log, _), (gtopic, gtime, gmsg) in zip(written, got):
        assert (gtopic, gtime) == (topic, log)
        assert plain(gmsg, msg) == plain(msg, msg)


def test_mcap_ros2_reads_every_message(sample_bag):
    path, written = sample_bag
    got = list(read_ros2_messages(path))
    assert len(got) == len(written)
    for (topic, msg, log, pub), g in zip(written, got):
        assert (g.channel.topic, g.log_time_ns, g.publish_time_ns) == (topic, log, pub)
        assert plain(g.ros_msg, msg) == plain(msg, msg)


def test_writer_refuses_to_overwrite(tmp_path):
    path = tmp_path / 'exists.mcap'
    path.write_bytes(b'precious')
    with pytest.raises(BagExistsError, match='refusing to overwrite'):
        BagWriter(path)
    assert path.read_bytes() == b'precious'
    BagWriter(path, overwrite=True).close()
    assert reader.info(path).message_count == 0


@pytest.mark.parametrize('where', ['missing_dir/x.mcap', ''])
def test_writer_unwritable_path(tmp_path, where):
    path = tmp_path / where if where else tmp_path  # a directory is not writable as a file
    with pytest.raises(BagWriteError) as e:
        BagWriter(path, overwrite=True)
    assert '\n' not in str(e.value)


def _chunk_ends(data):
    """Return the end offsets of the chunk records in an MCAP byte string."""
    import io
    f = io.BytesIO(data)
    ends = []
    for record in StreamReader(f, emit_chunks=True).records:
        if isinstance(record, Chunk):
            ends.append(f.tell())
    return ends


def test_damaged_files_raise_one_line_bag_error(tmp_path, sample_bag):
    path, written = sample_bag
    data = pathlib.Path(path).read_bytes()
    cut = len(data) // 2
    ends = _chunk_ends(data)
    cases = {
        'empty.mcap': b'',
        'text.mcap': b'this is not an mcap file\n' * 10,
        'magic_only.mcap': data[:8],
        'truncated.mcap': data[:cut],
    }
    corrupt = bytearray(data)
    corrupt[ends[1] - 40] ^= 0xFF  # inside the compressed data of the second chunk
    cases['corrupt.mcap'] = bytes(corrupt)
    for name, content in cases.items():
        p = tmp_path / name
        p.write_bytes(content)
        with pytest.raises(reader.BagError) as e:
            list(reader.read_raw(p))
        assert '\n' not in str(e.value) and name in str(e.value)
        with pytest.raises(reader.BagError):
            reader.info(p, verify=True)
    for missing in (tmp_path / 'nope.mcap', tmp_path):
        with pytest.raises(reader.BagError):
            reader.info(missing)


def test_recover_reads_the_complete_chunks_of_a_truncated_file(tmp_path, sample_bag):
    path, written = sample_bag
    data = pathlib.Path(path).read_bytes()
    ends = _chunk_ends(data)
    cut = (ends[2] + ends[3]) // 2  # the fourth chunk is cut in its middle
    p = tmp_path / 'cut.mcap'
    p.write_bytes(data[:cut])
    # the messages of the first three chunks, from the intact file's index
    with open(path, 'rb') as f:
        index = make_reader(f).get_summary().chunk_indexes
    complete = [ci for ci in index if ci.chunk_start_offset + ci.chunk_length <= cut]
    assert len(complete) == 3
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        got = list(reader.read_messages(p, recover=True))
        info = reader.info(p, recover=True)
    assert any(issubclass(w.category, reader.BagWarning) for w in caught)
    assert not info.complete and info.message_count == len(got)
    kept = written[:len(got)]
    assert len(got) > 0 and len(got) < len(written)
    assert max(m.log_time_ns for m in got) <= max(ci.message_end_time for ci in complete)
    assert [(m.topic, m.message, m.log_time_ns) for m in got] == \
        [(t, msg, log) for t, msg, log, _ in kept]


def test_unknown_types_are_skipped_with_one_warning(tmp_path):
    path = tmp_path / 'mixed.mcap'
    with BagWriter(path) as w:
        fake = w.add_channel('/fake', 'fake_msgs/msg/Nope',
                             definition=('ros2msg', 'int32 x\n'))
        for i in range(5):
            w.write(fake, b'\x00\x01\x00\x00' + i.to_bytes(4, 'little'), 10 + i)
            w.write_message('/chatter', String(data=str(i)), 10 + i)
    skipped = []
    got = list(reader.read_messages(path, on_skip=lambda *a: skipped.append(a)))
    assert [m.message.data for m in got] == [str(i) for i in range(5)]
    assert len(skipped) == 1 and skipped[0][:2] == ('/fake', 'fake_msgs/msg/Nope')
    with pytest.warns(reader.BagWarning, match='fake_msgs/msg/Nope'):
        assert len(list(reader.read_messages(path))) == 5
    assert len(list(reader.read_raw(path))) == 10
    assert {c.topic for c in reader.channels(path)} == {'/fake', '/chatter'}


def test_chunks_reach_the_disk_while_writing(tmp_path):
    path = tmp_path / 'live.mcap'
    w = BagWriter(path, chunk_size=1_000_000, max_chunk_age_s=0.05)
    for i in range(3):
        w.write_message('/chatter', String(data=str(i)), 100 + i)
    time.sleep(0.06)
    w.poll()  # the open chunk is older than max_chunk_age_s: it is written out
    with open(path, 'rb') as f:  # a second reader of the live file, as after a kill
        got = []
        try:
            for _, _, m in NonSeekingReader(f).iter_messages(log_time_order=False):
                got.append(m.log_time)
        except Exception:  # the file has no footer yet
            pass
    assert got == [100, 101, 102]
    w.close()
    assert reader.info(path).message_count == 3


def test_reads_the_rosbag2_fixture():
    if not os.path.isfile(FIXTURE_BAG):
        pytest.skip(f'external fixture folder absent: {os.path.dirname(FIXTURE_BAG)}')
    (ch,) = reader.channels(FIXTURE_BAG)
    assert (ch.topic, ch.msgtype, ch.message_count) == \
        ('/vehicle/cmd_vel', 'geometry_msgs/msg/TwistStamped', 51)
    (q,) = ch.qos_profiles  # the integer-enum form of older rosbag2
    assert (q.history, q.depth, q.reliability, q.durability) == (
        HistoryPolicy.KEEP_LAST, 1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
    ours = list(reader.read_messages(FIXTURE_BAG))
    theirs = list(read_ros2_messages(FIXTURE_BAG))
    assert len(ours) == len(theirs) == 51
    for m, t in zip(ours, theirs):
        assert (m.log_time_ns, m.publish_time_ns) == (t.log_time_ns, t.publish_time_ns)
        assert plain(t.ros_msg, m.message) == plain(m.message, m.message)
