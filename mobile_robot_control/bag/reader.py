# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Read an MCAP file written by us or by rosbag2 (``ros2 bag record -s mcap``).

Every failure to read a file (missing, empty, not MCAP, truncated, corrupt) raises
:class:`BagError`, whose text is one line naming the file. A file without a footer (a killed
recorder) is refused unless ``recover=True``: then it is read front to back, keeping every
complete chunk.

The CRCs are checked: the summary's (Footer ``summary_crc``) when the file is opened, each
chunk's uncompressed CRC when it is decompressed, the data section's (DataEnd) on a front to
back read. A summary that fails its CRC or cannot be parsed is not used: the data section is
read front to back instead, with one warning. A summary that lacks the Channel or Schema
records its index or statistics refer to (some writers leave them in the chunks only) is
completed from the data section.

Topic names are matched as recorded, with or without a leading ``/``: ``odom`` selects a
channel recorded as ``odom`` or as ``/odom`` (rosbag2's own test bags have relative names).

Channels whose type is not installed here, or whose encoding is not CDR, are skipped by
:func:`read_messages` with one warning each (``on_skip`` callback, or :class:`BagWarning`).
Every warning is one line; an ``on_warning(text)`` callback (a node's logger) receives them
instead of Python's ``warnings``.
"""

import os
import struct
from typing import NamedTuple, Optional
import warnings
import zlib

from mcap.exceptions import UnsupportedCompressionError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, DataEnd, Footer, Message, Schema
from mcap.stream_reader import StreamReader
import yaml

from .schema import DURABILITY_NAMES, HISTORY_NAMES, LIVELINESS_NAMES, message_class, \
    normalize_type_name, RELIABILITY_NAMES, RMW_DURATION_INFINITE_NS, SchemaError
from ..core.stamps import to_ns
from ..text import one_line

MCAP_MAGIC = b'\x89MCAP0\r\n'
# opcode, record length, summary_start, summary_offset_start, summary_crc
FOOTER_SIZE = 1 + 8 + 8 + 8 + 4
_CRC_BLOCK = 1 << 20
# The "infinite" durations some RMWs reported before RMW_DURATION_INFINITE (Foxy bags).
_FOXY_INFINITE = {(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)}


class BagError(Exception):
    """A file that cannot be read as an MCAP bag; ``str()`` is one line."""


class BagWarning(UserWarning):
    """Something in a bag was skipped (a channel, or the tail of an incomplete file)."""


class ChannelInfo(NamedTuple):
    """One channel (topic) of a bag; ``qos_profiles``: its :class:`QosSettings`."""

    id: int
    topic: str
    msgtype: str
    message_encoding: str
    schema_encoding: str
    definition: str
    offered_qos_profiles: str
    qos_profiles: tuple
    type_hash: str
    message_count: int


class BagInfo(NamedTuple):
    """What a bag holds; ``complete`` is false for a file without footer read with recover."""

    path: str
    profile: str
    library: str
    channels: tuple
    message_count: int
    start_time_ns: int
    end_time_ns: int
    complete: bool


class RawMessage(NamedTuple):
    """A message as stored: CDR bytes."""

    topic: str
    msgtype: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


class BagMessage(NamedTuple):
    """A message deserialized into its rclpy class."""

    topic: str
    msgtype: str
    message: object
    log_time_ns: int
    publish_time_ns: int


def _describe(exc):
    text = one_line(exc)
    name = type(exc).__name__
    return f'{name}: {text}' if text else name


def _warn(text):
    """Issue one :class:`BagWarning` (the default ``on_warning``)."""
    warnings.warn(text, BagWarning, stacklevel=4)


def normalize_topic(topic):
    """Return ``topic`` with a leading ``/``: how recorded names and filters are compared."""
    return topic if topic.startswith('/') else '/' + topic


def _damaged(path, exc):
    if isinstance(exc, UnsupportedCompressionError):
        return BagError(f'{path}: {one_line(exc)} (its Python package is not installed)')
    return BagError(f'{path}: corrupt MCAP file ({_describe(exc)})')


# --- QoS -------------------------------------------------------------------------------------

class QosSettings(NamedTuple):
    """
    One ``offered_qos_profiles`` entry, as plain numbers (no rclpy needed to read a bag).

    Policies are rmw's enum values (which compare equal to rclpy's ``IntEnum`` policies);
    durations are integer nanoseconds. :func:`parse_qos_profile` makes the rclpy profile.
    """

    history: int
    depth: int
    reliability: int
    durability: int
    deadline_ns: int
    lifespan_ns: int
    liveliness: int
    liveliness_lease_duration_ns: int
    avoid_ros_namespace_conventions: bool


def _unknown(names):
    return next(number for number, name in names.items() if name == 'unknown')


def _policy(names, value, key):
    if isinstance(value, bool):
        raise ValueError(f'{key}: expected a policy, got {value!r}')
    if isinstance(value, int):
        return value if value in names else _unknown(names)
    if isinstance(value, str):
        wanted = value.strip().lower()
        for number, name in names.items():
            if name == wanted:
                return number
        if wanted.isdigit():
            return _policy(names, int(wanted), key)
        return _unknown(names)
    raise ValueError(f'{key}: expected a policy, got {value!r}')


def _duration(value, key):
    if value is None:
        return 0
    if not isinstance(value, dict):
        raise ValueError(f'{key}: expected {{sec, nsec}}, got {value!r}')
    sec = int(value.get('sec', 0))
    nsec = int(value.get('nsec', 0))
    ns = to_ns(sec, nsec)
    if (sec, nsec) in _FOXY_INFINITE or ns >= RMW_DURATION_INFINITE_NS:
        ns = RMW_DURATION_INFINITE_NS
    return max(ns, 0)


def qos_settings(fields):
    """
    Return the :class:`QosSettings` of one ``offered_qos_profiles`` entry (a dict).

    Policies may be rmw names (``reliable``, metadata v9 / Jazzy) or integers (older bags).
    """
    if not isinstance(fields, dict):
        raise ValueError(f'expected a mapping, got {fields!r}')
    return QosSettings(
        history=_policy(HISTORY_NAMES, fields.get('history', 1), 'history'),
        depth=int(fields.get('depth', 0) or 0),
        reliability=_policy(RELIABILITY_NAMES, fields.get('reliability', 0), 'reliability'),
        durability=_policy(DURABILITY_NAMES, fields.get('durability', 0), 'durability'),
        deadline_ns=_duration(fields.get('deadline'), 'deadline'),
        lifespan_ns=_duration(fields.get('lifespan'), 'lifespan'),
        liveliness=_policy(LIVELINESS_NAMES, fields.get('liveliness', 0), 'liveliness'),
        liveliness_lease_duration_ns=_duration(fields.get('liveliness_lease_duration'),
                                               'liveliness_lease_duration'),
        avoid_ros_namespace_conventions=bool(
            fields.get('avoid_ros_namespace_conventions', False)))


def qos_settings_list(text):
    """
    Return the :class:`QosSettings` of an ``offered_qos_profiles`` YAML text.

    Accepts Jazzy's string enums and the older integer enums; ``''`` and ``[]`` give ``[]``.
    Raises ``ValueError`` on text that is not such a list.
    """
    if text is None or not str(text).strip():
        return []
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ValueError(f'offered_qos_profiles is not YAML: {one_line(e)}') from None
    if data is None:
        return []
    if not isinstance(data, list):
        raise ValueError('offered_qos_profiles is not a list')
    return [qos_settings(d) for d in data]


def parse_qos_profile(fields):
    """Return the rclpy ``QoSProfile`` of one ``offered_qos_profiles`` entry (a dict)."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, \
        ReliabilityPolicy
    q = fields if isinstance(fields, QosSettings) else qos_settings(fields)
    kwargs = dict(
        history=HistoryPolicy(q.history), depth=q.depth,
        reliability=ReliabilityPolicy(q.reliability), durability=DurabilityPolicy(q.durability),
        deadline=Duration(nanoseconds=q.deadline_ns),
        lifespan=Duration(nanoseconds=q.lifespan_ns),
        liveliness=LivelinessPolicy(q.liveliness),
        liveliness_lease_duration=Duration(nanoseconds=q.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=q.avoid_ros_namespace_conventions)
    with warnings.catch_warnings():
        # A discovered profile has keep_last/unknown history with depth 0: keep it as stored.
        warnings.simplefilter('ignore')
        return QoSProfile(**kwargs)


def parse_qos_profiles(text):
    """Return the rclpy ``QoSProfile`` list of an ``offered_qos_profiles`` YAML text."""
    return [parse_qos_profile(q) for q in qos_settings_list(text)]


# --- file access -----------------------------------------------------------------------------

def _open(path):
    path = os.fspath(path)
    try:
        f = open(path, 'rb')
    except FileNotFoundError:
        raise BagError(f'{path}: no such file') from None
    except IsADirectoryError:
        raise BagError(f'{path}: is a directory, not an MCAP file') from None
    except OSError as e:
        raise BagError(f'{path}: cannot read: {one_line(e.strerror or e)}') from None
    try:
        if os.path.isdir(path):
            raise BagError(f'{path}: is a directory, not an MCAP file')
        if os.fstat(f.fileno()).st_size == 0:
            raise BagError(f'{path}: empty file, not an MCAP file')
        if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f'{path}: not an MCAP file (bad magic)')
        f.seek(0)
    except BaseException:
        f.close()
        raise
    return path, f


class _SummaryError(Exception):
    """The summary section of a file with a footer cannot be trusted (one-line reason)."""


class _Bag:
    """An open file, its header, and its summary when it has a valid one."""

    def __init__(self, path, recover, warn=None):
        self.path, self.file = _open(path)
        self.warn = warn or _warn
        try:
            self.size = os.fstat(self.file.fileno()).st_size
            self.reader = SeekingReader(self.file, validate_crcs=True)
            try:
                self.header = self.reader.get_header()
            except Exception as e:
                raise BagError(f'{self.path}: corrupt MCAP header ({_describe(e)})') from None
            self.summary = None
            self.complete = True
            if not self._ends_with_magic():
                if not recover:
                    raise BagError(f'{self.path}: truncated MCAP file (no footer: an '
                                   'interrupted recording?)')
                self.complete = False
                self.warn(f'{self.path}: incomplete MCAP file (no footer); reading its '
                          'complete records only')
            else:
                try:
                    self.summary = self._read_summary()
                except _SummaryError as e:
                    self.warn(f'{self.path}: {e}; reading the data section front to back '
                              'instead')
                if self.summary is not None:
                    self._complete_summary(recover)
        except BaseException:
            self.file.close()
            raise

    def _ends_with_magic(self):
        if self.size < 2 * len(MCAP_MAGIC):
            return False
        self.file.seek(self.size - len(MCAP_MAGIC))
        return self.file.read(len(MCAP_MAGIC)) == MCAP_MAGIC

    def _read_summary(self):
        """Return the summary (``None`` if the file has none) after checking its CRC."""
        footer_at = self.size - len(MCAP_MAGIC) - FOOTER_SIZE
        if footer_at < len(MCAP_MAGIC):
            raise _SummaryError('no room for a footer')
        self.file.seek(footer_at)
        raw = self.file.read(FOOTER_SIZE)
        opcode, length = raw[0], int.from_bytes(raw[1:9], 'little')
        if opcode != Opcode.FOOTER or length != FOOTER_SIZE - 9:
            raise _SummaryError('unreadable footer')
        summary_start, _, crc = struct.unpack('<QQI', raw[9:])
        if summary_start == 0:
            return None
        if not len(MCAP_MAGIC) <= summary_start <= footer_at:
            raise _SummaryError(f'the footer points outside the file (summary at '
                                f'{summary_start})')
        if crc != 0:
            # from the start of the summary up to the footer's summary_crc field (MCAP spec)
            computed, pos, end = 0, summary_start, footer_at + FOOTER_SIZE - 4
            self.file.seek(pos)
            while pos < end:
                block = self.file.read(min(_CRC_BLOCK, end - pos))
                if not block:
                    break
                computed = zlib.crc32(block, computed)
                pos += len(block)
            if computed != crc:
                raise _SummaryError(f'summary CRC mismatch (0x{computed:08x}, the footer '
                                    f'says 0x{crc:08x}): the summary is damaged')
        try:
            return self.reader.get_summary()
        except Exception as e:
            raise _SummaryError(f'unreadable summary ({_describe(e)})') from None

    def _missing(self):
        """Return the channel and schema ids the summary refers to but does not hold."""
        summary = self.summary
        channels = set(summary.channels)
        wanted = set()
        if summary.statistics is not None:
            wanted |= {cid for cid, n in summary.statistics.channel_message_counts.items()}
        for index in summary.chunk_indexes:
            wanted |= set(index.message_index_offsets)
        missing_channels = wanted - channels
        missing_schemas = {c.schema_id for c in summary.channels.values()
                           if c.schema_id != 0 and c.schema_id not in summary.schemas}
        stats = summary.statistics
        if not summary.channels and (summary.chunk_indexes
                                     or (stats is not None and stats.message_count)):
            missing_channels.add(None)  # no channel at all: not even an id to look for
        return missing_channels, missing_schemas

    def _complete_summary(self, recover):
        """Add the Channel and Schema records the summary lacks, from the data section."""
        missing_channels, missing_schemas = self._missing()
        if not missing_channels and not missing_schemas:
            return
        summary = self.summary
        found_channels, found_schemas = {}, {}
        for record in self.records(recover):
            if isinstance(record, Schema):
                found_schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                found_channels.setdefault(record.id, record)
                missing_schemas |= {record.schema_id} - set(summary.schemas) - {0}
            if None not in missing_channels and set(found_channels) >= missing_channels \
                    and set(found_schemas) | set(summary.schemas) >= missing_schemas:
                break
        for cid, channel in found_channels.items():
            summary.channels.setdefault(cid, channel)
        for sid, schema in found_schemas.items():
            summary.schemas.setdefault(sid, schema)
        missing_channels, missing_schemas = self._missing()
        if missing_channels:
            ids = ', '.join(str(c) for c in sorted(missing_channels - {None}))
            raise BagError(f'{self.path}: corrupt MCAP file (the index refers to channel '
                           f'{ids or "records"} that the file does not define)')
        if missing_schemas:
            ids = ', '.join(str(s) for s in sorted(missing_schemas))
            raise BagError(f'{self.path}: corrupt MCAP file (a channel refers to schema '
                           f'{ids} that the file does not define)')

    @property
    def indexed(self):
        return self.summary is not None and bool(self.summary.chunk_indexes)

    def records(self, recover):
        """
        Yield every record of the data section front to back (chunks opened).

        Chunk and data-section CRCs are checked; a recovered file stops at its damage.
        """
        self.file.seek(0)
        stream = StreamReader(self.file, validate_crcs=True)
        it = iter(stream.records)
        while True:
            try:
                record = next(it)
            except StopIteration:
                return
            except Exception as e:
                if recover and not self.complete:
                    return
                raise _damaged(self.path, e) from None
            if isinstance(record, (DataEnd, Footer)):
                return  # the summary section follows: not data
            yield record

    def close(self):
        self.file.close()


def _msgtype(schema):
    if schema is None or not schema.name:
        return ''
    try:
        return normalize_type_name(schema.name)
    except SchemaError:
        return schema.name


def _scan(bag, recover, schemas, chans):
    """Yield the Message records of a front-to-back read, filling ``schemas`` and ``chans``."""
    for record in bag.records(recover):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            chans[record.id] = record
        elif isinstance(record, Message):
            yield record


def _channel_info(channel, schema, count, warn):
    text = channel.metadata.get('offered_qos_profiles', '')
    try:
        profiles = tuple(qos_settings_list(text))
    except ValueError as e:
        warn(f'{channel.topic}: unreadable offered_qos_profiles ({one_line(e)})')
        profiles = ()
    definition = ''
    if schema is not None:
        definition = schema.data.decode('utf-8', errors='replace')
    return ChannelInfo(
        id=channel.id, topic=channel.topic, msgtype=_msgtype(schema),
        message_encoding=channel.message_encoding,
        schema_encoding=schema.encoding if schema is not None else '',
        definition=definition, offered_qos_profiles=text, qos_profiles=profiles,
        type_hash=channel.metadata.get('topic_type_hash', ''), message_count=count)


def _statistics(summary):
    """Return the summary's Statistics when they agree with its channels, else ``None``."""
    stats = summary.statistics if summary is not None else None
    if stats is None:
        return None
    counts = stats.channel_message_counts
    if sum(counts.values()) != stats.message_count or not set(counts) <= set(summary.channels):
        return None
    return stats


def info(path, recover=False, verify=False, on_warning=None):
    """
    Return the :class:`BagInfo` of a bag: channels with message counts, time range.

    The summary is used when the file has one whose statistics agree with its channels;
    otherwise (or with ``verify=True``, which also checks every chunk's CRC and compression
    and the data section's CRC) the file is read front to back. ``on_warning(text)``
    receives the warnings (default: :class:`BagWarning`).
    """
    warn = on_warning or _warn
    bag = _Bag(path, recover, warn)
    try:
        summary = bag.summary
        stats = None if verify else _statistics(summary)
        if stats is not None:
            counts = dict(stats.channel_message_counts)
            total, start, end = stats.message_count, stats.message_start_time, \
                stats.message_end_time
            schemas, chans = summary.schemas, summary.channels
        else:
            schemas, chans, counts = {}, {}, {}
            total, start, end = 0, None, None
            for record in _scan(bag, recover, schemas, chans):
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                total += 1
                t = record.log_time
                start = t if start is None else min(start, t)
                end = t if end is None else max(end, t)
            if summary is not None:  # channels without messages are listed in the summary
                for cid, channel in summary.channels.items():
                    chans.setdefault(cid, channel)
                for sid, schema in summary.schemas.items():
                    schemas.setdefault(sid, schema)
        unknown = sorted(set(counts) - set(chans))
        if unknown:
            raise BagError(f'{bag.path}: corrupt MCAP file (messages on channel '
                           f'{", ".join(map(str, unknown))} that the file does not define)')
        channels = tuple(
            _channel_info(c, schemas.get(c.schema_id), counts.get(cid, 0), warn)
            for cid, c in sorted(chans.items()))
        return BagInfo(path=bag.path, profile=bag.header.profile, library=bag.header.library,
                       channels=channels, message_count=int(total),
                       start_time_ns=int(start or 0), end_time_ns=int(end or 0),
                       complete=bag.complete)
    finally:
        bag.close()


def channels(path, recover=False, on_warning=None):
    """Return the :class:`ChannelInfo` of every channel of a bag."""
    return list(info(path, recover=recover, on_warning=on_warning).channels)


def _iter_raw(bag, topics, start_time_ns, recover, log_time_order=True):
    """
    Yield ``(channel, schema, message)`` in log-time order where the file is indexed.

    ``log_time_order`` false: in file order (no merge of the chunks by time).
    """
    if isinstance(topics, str):
        topics = [topics]
    wanted = None if topics is None else {normalize_topic(t) for t in topics}
    if bag.indexed:
        names = None
        if wanted is not None:  # the names as recorded
            names = sorted({c.topic for c in bag.summary.channels.values()
                            if normalize_topic(c.topic) in wanted})
            if not names:
                return
        it = bag.reader.iter_messages(topics=names, starting_at=start_time_ns,
                                      log_time_order=log_time_order)
        while True:
            try:
                schema, channel, message = next(it)
            except StopIteration:
                return
            except Exception as e:
                raise _damaged(bag.path, e) from None
            yield channel, schema, message
    schemas, chans = {}, {}
    for record in _scan(bag, recover, schemas, chans):
        channel = chans.get(record.channel_id)
        if channel is None:
            raise BagError(f'{bag.path}: corrupt MCAP file (a message on unknown channel '
                           f'{record.channel_id})')
        if wanted is not None and normalize_topic(channel.topic) not in wanted:
            continue
        if start_time_ns is not None and record.log_time < start_time_ns:
            continue
        yield channel, schemas.get(channel.schema_id), record


def read_raw(path, topics=None, start_time_ns=None, recover=False, on_warning=None,
             log_time_order=True):
    """
    Yield every message of a bag as a :class:`RawMessage` (CDR bytes).

    :param topics: topic names to read, as recorded, with or without a leading ``/``
        (``None``: all).
    :param start_time_ns: skip messages logged before this time.
    :param recover: read a file without footer up to its last complete chunk.
    :param on_warning: called with the text of each warning (default: :class:`BagWarning`).
    :param log_time_order: false: in file order, which a stable sort by ``log_time_ns``
        turns into the log-time order (ties in file order, as the merge breaks them).

    Messages come in log-time order when the file is indexed, else in file order.
    """
    bag = _Bag(path, recover, on_warning)
    try:
        for channel, schema, message in _iter_raw(bag, topics, start_time_ns, recover,
                                                  log_time_order):
            yield RawMessage(channel.topic, _msgtype(schema), message.data, message.log_time,
                             message.publish_time)
    finally:
        bag.close()


def read_parsed(path, parsers):
    """
    Return ``[(log_time_ns, topic, parsed), ...]`` of the topics of ``parsers``, by log time.

    ``parsers``: ``{topic: (msgtype, parse)}``, topics with a leading ``/``; ``parse`` turns
    a message's CDR bytes into what the caller uses (the readers of :mod:`.cdr`), with
    no rclpy message object built. Read in file order and sorted stably by log time: the
    order of :func:`read_raw` (whose merge of the chunks breaks ties by file position),
    without the merge. A message of another type, or bytes that ``parse`` refuses
    (``ValueError``, ``struct.error``), is a :class:`BagError`.
    """
    rows = []
    for m in read_raw(path, topics=list(parsers), log_time_order=False):
        topic = normalize_topic(m.topic)
        msgtype, parse = parsers[topic]
        if m.msgtype != msgtype:
            raise BagError(f'{path}: {m.topic} is {m.msgtype or "of no type"}, not {msgtype}')
        try:
            parsed = parse(m.data)
        except (ValueError, struct.error) as e:
            raise BagError(f'{path}: cannot read a message on {m.topic} ({e})') from None
        rows.append((m.log_time_ns, topic, parsed))
    rows.sort(key=lambda row: row[0])
    return rows


def read_messages(path, topics=None, start_time_ns=None, recover=False, on_skip=None,
                  on_warning=None):
    """
    Yield every message of a bag as a :class:`BagMessage` (rclpy message).

    ``(topic, msgtype, message, log_time_ns, publish_time_ns)``; see :func:`read_raw` for
    the arguments. A channel whose type is not installed, or not CDR, is skipped with one
    call ``on_skip(topic, msgtype, reason)`` (default: a warning, see ``on_warning``).
    """
    from rclpy.serialization import deserialize_message
    warn = on_warning or _warn

    def skip(topic, msgtype, reason):
        if on_skip is not None:
            on_skip(topic, msgtype, reason)
        else:
            warn(f'skipping {topic} ({msgtype or "no schema"}): {reason}')

    bag = _Bag(path, recover, warn)
    classes = {}
    try:
        for channel, schema, message in _iter_raw(bag, topics, start_time_ns, recover):
            if channel.id not in classes:
                classes[channel.id] = _class_for(channel, schema, skip)
            cls = classes[channel.id]
            if cls is None:
                continue
            msgtype = _msgtype(schema)
            try:
                msg = deserialize_message(message.data, cls)
            except Exception as e:
                raise BagError(f'{bag.path}: cannot deserialize a message on {channel.topic} '
                               f'as {msgtype} ({_describe(e)})') from None
            yield BagMessage(channel.topic, msgtype, msg, message.log_time, message.publish_time)
    finally:
        bag.close()


def _class_for(channel, schema, skip):
    msgtype = _msgtype(schema)
    if channel.message_encoding != 'cdr':
        skip(channel.topic, msgtype, f'message encoding {channel.message_encoding!r} is not cdr')
        return None
    cls = message_class(msgtype) if msgtype else None
    if cls is None:
        skip(channel.topic, msgtype, 'type not installed' if msgtype else 'no schema')
    return cls


def installed_class(channel_info) -> Optional[type]:
    """Return the rclpy class for a :class:`ChannelInfo`, or ``None`` (not installed/not CDR)."""
    if channel_info.message_encoding != 'cdr' or not channel_info.msgtype:
        return None
    return message_class(channel_info.msgtype)
