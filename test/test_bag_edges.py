# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The reader at its edges (issue, item 5): CRCs, incomplete summaries, relative topic names.

Files are written with the ``mcap`` library, as other writers (rosbag2's) make them, and
damaged byte by byte: a summary that fails its CRC is not used (one warning, the data
section is read instead), chunk and data-section CRCs are checked, a summary without
Channel records is completed from the chunks (``info()`` and reading agree), topics match
with or without a leading ``/``, and a reference to a channel defined nowhere is a clear
one-line error, not a ``KeyError``.
"""

import pathlib
import struct
import warnings

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from mobile_robot_control.bag import reader
from mobile_robot_control.bag.schema import schema_text

STRING = 'std_msgs/msg/String'
N = 30


def _write(path, topics=('topic', 'other'), compression=CompressionType.ZSTD, tweak=None,
           **options):
    """Write N String messages on each of ``topics`` (relative names, as rosbag2's bags)."""
    with open(path, 'wb') as f:
        w = Writer(f, chunk_size=512, compression=compression, **options)
        w.start(profile='ros2', library='edge test writer')
        sid = w.register_schema(STRING, 'ros2msg', schema_text(STRING).encode())
        ids = [w.register_channel(t, 'cdr', sid, {'offered_qos_profiles': ''}) for t in topics]
        for i in range(N):
            for k, cid in enumerate(ids):
                t = 1000 + 10 * i + k
                w.add_message(cid, t, serialize_message(String(data=f'{topics[k]} {i}')), t)
        if tweak is not None:
            tweak(w)
        w.finish()
    return str(path)


def _texts(path, **kwargs):
    return [(m.topic, m.message.data) for m in reader.read_messages(path, **kwargs)]


def _expected(topics=('topic', 'other')):
    return [(t, f'{t} {i}') for i in range(N) for t in topics]


def _summary_start(data):
    footer = len(data) - 8 - 29
    return struct.unpack('<Q', data[footer + 9:footer + 17])[0]


def _quiet(fn, *args, **kwargs):
    """Call ``fn`` and return ``(result, warning texts)``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        result = fn(*args, **kwargs)
    return result, [str(w.message) for w in caught if issubclass(w.category, reader.BagWarning)]


def test_a_summary_that_fails_its_crc_is_not_used(tmp_path):
    """The schema text flipped in the summary: the data section's schema is the one read."""
    good = _write(tmp_path / 'good.mcap')
    data = bytearray(pathlib.Path(good).read_bytes())
    k = data.rindex(b'string data')  # the schema text, repeated in the summary
    assert k > _summary_start(data)
    data[k] ^= 0x20  # 'String data'
    bad = tmp_path / 'bad_summary.mcap'
    bad.write_bytes(bytes(data))
    with open(bad, 'rb') as f:  # the mcap library alone reads the damaged text
        (schema,) = make_reader(f).get_summary().schemas.values()
    assert b'String data' in schema.data
    info, said = _quiet(reader.info, bad)
    assert len(said) == 1 and 'summary CRC mismatch' in said[0] and '\n' not in said[0]
    assert {c.definition for c in info.channels} == {schema_text(STRING)}
    assert info.message_count == 2 * N and [c.message_count for c in info.channels] == [N, N]
    got, said = _quiet(_texts, bad)
    assert sorted(got) == sorted(_expected()) and len(said) == 1
    told = []
    assert reader.info(bad, on_warning=told.append) == info  # a callback instead
    assert len(told) == 1 and told[0] == said[0]


def test_an_unreadable_footer_or_summary_falls_back_or_fails_in_one_line(tmp_path):
    good = _write(tmp_path / 'good.mcap')
    data = pathlib.Path(good).read_bytes()
    start = _summary_start(data)
    footer = len(data) - 8 - 29
    outside = bytearray(data)  # summary_start past the footer
    outside[footer + 9:footer + 17] = struct.pack('<Q', len(data) + 100)
    garbage = bytearray(data)  # the summary's records overwritten, CRC left out (0)
    garbage[start:start + 16] = b'\xff' * 16
    garbage[footer + 25:footer + 29] = b'\0\0\0\0'
    for name, content in (('outside.mcap', outside), ('garbage.mcap', garbage)):
        p = tmp_path / name
        p.write_bytes(bytes(content))
        info, said = _quiet(reader.info, p)
        assert len(said) == 1 and name in said[0], said
        assert info.message_count == 2 * N
        assert sorted(_quiet(_texts, p)[0]) == sorted(_expected())
    footerless = bytearray(data)
    footerless[footer] = 0x7f  # not a footer opcode
    p = tmp_path / 'footer.mcap'
    p.write_bytes(bytes(footerless))
    info, said = _quiet(reader.info, p)
    assert 'unreadable footer' in said[0] and info.message_count == 2 * N


def test_chunk_crcs_are_checked(tmp_path):
    """An uncompressed chunk with one payload byte changed fails its CRC: a one-line error."""
    good = _write(tmp_path / 'plain.mcap', compression=CompressionType.NONE)
    data = bytearray(pathlib.Path(good).read_bytes())
    k = data.index(b'other 7')
    data[k + 6] = ord('8')  # still valid CDR: only the CRC can tell
    bad = tmp_path / 'bad_chunk.mcap'
    bad.write_bytes(bytes(data))
    for call in (lambda: list(reader.read_raw(bad)), lambda: reader.info(bad, verify=True),
                 lambda: list(reader.read_raw(bad, topics=['other']))):
        with pytest.raises(reader.BagError, match='crc') as e:
            call()
        assert 'bad_chunk.mcap' in str(e.value) and '\n' not in str(e.value)


def test_the_data_section_crc_is_checked_when_reading_front_to_back(tmp_path):
    good = _write(tmp_path / 'data_crc.mcap', enable_data_crcs=True)
    data = bytearray(pathlib.Path(good).read_bytes())
    k = data.index(b'edge test writer')  # the Header: outside every chunk
    data[k] = ord('E')
    bad = tmp_path / 'bad_data.mcap'
    bad.write_bytes(bytes(data))
    assert reader.info(good, verify=True).message_count == 2 * N
    with pytest.raises(reader.BagError, match='crc'):
        reader.info(bad, verify=True)


def test_a_chunk_indexed_file_without_summary_channels_reads(tmp_path):
    """Channels and schemas only in the chunks: info and reading agree, in log-time order."""
    path = _write(tmp_path / 'no_channels.mcap', repeat_channels=False, repeat_schemas=False)
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary.chunk_indexes and not summary.channels
    assert summary.statistics.channel_message_counts
    info = reader.info(path)
    assert info.message_count == 2 * N
    assert [(c.topic, c.msgtype, c.message_count) for c in info.channels] == \
        [('topic', STRING, N), ('other', STRING, N)]
    assert _texts(path) == _expected()
    assert _texts(path, topics=['/other']) == _expected(('other',))
    assert [m.log_time_ns for m in reader.read_raw(path, start_time_ns=1100)] == \
        [1000 + 10 * i + k for i in range(10, N) for k in range(2)]


def test_statistics_without_channel_records_are_not_reported_alone(tmp_path):
    """Unchunked, no Channel records in the summary: the channels still have their counts."""
    path = _write(tmp_path / 'unchunked.mcap', repeat_channels=False, repeat_schemas=False,
                  use_chunking=False)
    info = reader.info(path)
    assert sum(c.message_count for c in info.channels) == info.message_count == 2 * N
    assert {c.topic for c in info.channels} == {'topic', 'other'}
    assert sorted(_texts(path)) == sorted(_expected())


def test_inconsistent_statistics_are_counted_again(tmp_path):
    def drop_counts(w):
        w._Writer__statistics.channel_message_counts.clear()
    path = _write(tmp_path / 'no_counts.mcap', tweak=drop_counts)
    info = reader.info(path)
    assert [c.message_count for c in info.channels] == [N, N] and info.message_count == 2 * N


def test_a_channel_defined_nowhere_is_a_clear_error(tmp_path):
    def ghost(w):
        stats = w._Writer__statistics
        stats.channel_message_counts[99] += 1
        stats.message_count += 1
    path = _write(tmp_path / 'ghost.mcap', tweak=ghost)
    for call in (lambda: reader.info(path), lambda: list(reader.read_raw(path))):
        with pytest.raises(reader.BagError, match='channel 99') as e:
            call()
        assert 'KeyError' not in str(e.value) and 'ghost.mcap' in str(e.value)


@pytest.mark.parametrize('recorded', ['topic', '/topic'])
@pytest.mark.parametrize('wanted', ['topic', '/topic'])
def test_topics_match_with_or_without_a_leading_slash(tmp_path, recorded, wanted):
    for indexed in (True, False):
        path = _write(tmp_path / f'{indexed}.mcap', topics=(recorded, 'other'),
                      use_chunking=indexed)
        got = [(m.topic, m.message.data) for m in reader.read_messages(path, topics=[wanted])]
        assert got == [(recorded, f'{recorded} {i}') for i in range(N)]
