# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Read an MCAP file written by us or by rosbag2 (``ros2 bag record -s mcap``).

Every failure to read a file (missing, empty, not MCAP, truncated, corrupt) raises
:class:`BagError`, whose text is one line naming the file. A file without a footer (a killed
recorder) is refused unless ``recover=True``: then it is read front to back, keeping every
complete chunk.

Channels whose type is not installed here, or whose encoding is not CDR, are skipped by
:func:`read_messages` with one warning each (``on_skip`` callback, or :class:`BagWarning`).
"""

import os
from typing import NamedTuple, Optional
import warnings

from mcap.exceptions import UnsupportedCompressionError
from mcap.reader import SeekingReader
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, \
    ReliabilityPolicy
from rclpy.serialization import deserialize_message
import yaml

from .schema import DURABILITY_NAMES, HISTORY_NAMES, LIVELINESS_NAMES, message_class, \
    normalize_type_name, RELIABILITY_NAMES, RMW_DURATION_INFINITE_NS, SchemaError
from ..text import one_line

MCAP_MAGIC = b'\x89MCAP0\r\n'
# The "infinite" durations some RMWs reported before RMW_DURATION_INFINITE (Foxy bags).
_FOXY_INFINITE = {(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)}


class BagError(Exception):
    """A file that cannot be read as an MCAP bag; ``str()`` is one line."""


class BagWarning(UserWarning):
    """Something in a bag was skipped (a channel, or the tail of an incomplete file)."""


class ChannelInfo(NamedTuple):
    """One channel (topic) of a bag."""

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


def _damaged(path, exc):
    if isinstance(exc, UnsupportedCompressionError):
        return BagError(f'{path}: {one_line(exc)} (its Python package is not installed)')
    return BagError(f'{path}: corrupt MCAP file ({_describe(exc)})')


# --- QoS -------------------------------------------------------------------------------------

def _policy(enum, names, value, key):
    if isinstance(value, bool):
        raise ValueError(f'{key}: expected a policy, got {value!r}')
    if isinstance(value, int):
        try:
            return enum(value)
        except ValueError:
            return enum.UNKNOWN
    if isinstance(value, str):
        wanted = value.strip().lower()
        for number, name in names.items():
            if name == wanted:
                return enum(number)
        if wanted.isdigit():
            return _policy(enum, names, int(wanted), key)
        return enum.UNKNOWN
    raise ValueError(f'{key}: expected a policy, got {value!r}')


def _duration(value, key):
    if value is None:
        return Duration()
    if not isinstance(value, dict):
        raise ValueError(f'{key}: expected {{sec, nsec}}, got {value!r}')
    sec = int(value.get('sec', 0))
    nsec = int(value.get('nsec', 0))
    ns = sec * 1_000_000_000 + nsec
    if (sec, nsec) in _FOXY_INFINITE or ns >= RMW_DURATION_INFINITE_NS:
        ns = RMW_DURATION_INFINITE_NS
    return Duration(nanoseconds=max(ns, 0))


def parse_qos_profile(fields):
    """
    Return the rclpy ``QoSProfile`` of one ``offered_qos_profiles`` entry (a dict).

    Policies may be rmw names (``reliable``, metadata v9 / Jazzy) or integers (older bags).
    """
    if not isinstance(fields, dict):
        raise ValueError(f'expected a mapping, got {fields!r}')
    kwargs = dict(
        history=_policy(HistoryPolicy, HISTORY_NAMES, fields.get('history', 1), 'history'),
        depth=int(fields.get('depth', 0) or 0),
        reliability=_policy(ReliabilityPolicy, RELIABILITY_NAMES,
                            fields.get('reliability', 0), 'reliability'),
        durability=_policy(DurabilityPolicy, DURABILITY_NAMES,
                           fields.get('durability', 0), 'durability'),
        deadline=_duration(fields.get('deadline'), 'deadline'),
        lifespan=_duration(fields.get('lifespan'), 'lifespan'),
        liveliness=_policy(LivelinessPolicy, LIVELINESS_NAMES,
                           fields.get('liveliness', 0), 'liveliness'),
        liveliness_lease_duration=_duration(fields.get('liveliness_lease_duration'),
                                            'liveliness_lease_duration'),
        avoid_ros_namespace_conventions=bool(
            fields.get('avoid_ros_namespace_conventions', False)))
    with warnings.catch_warnings():
        # A discovered profile has keep_last/unknown history with depth 0: keep it as stored.
        warnings.simplefilter('ignore')
        return QoSProfile(**kwargs)


def parse_qos_profiles(text):
    """
    Return the list of rclpy ``QoSProfile`` of an ``offered_qos_profiles`` YAML text.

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
    return [parse_qos_profile(d) for d in data]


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


class _Bag:
    """An open file, its header, and its summary when it has a valid one."""

    def __init__(self, path, recover):
        self.path, self.file = _open(path)
        try:
            self.reader = SeekingReader(self.file, validate_crcs=True)
            try:
                self.header = self.reader.get_header()
            except Exception as e:
                raise BagError(f'{self.path}: corrupt MCAP header ({_describe(e)})') from None
            self.summary = None
            self.complete = True
            try:
                self.summary = self.reader.get_summary()
            except Exception as e:
                if not recover:
                    if not self._ends_with_magic():
                        raise BagError(f'{self.path}: truncated MCAP file (no footer: an '
                                       'interrupted recording?)') from None
                    raise BagError(f'{self.path}: corrupt MCAP footer or summary '
                                   f'({_describe(e)})') from None
                self.complete = False
                warnings.warn(f'{self.path}: incomplete MCAP file (no valid footer); reading '
                              'its complete records only', BagWarning, stacklevel=3)
        except BaseException:
            self.file.close()
            raise

    def _ends_with_magic(self):
        size = os.fstat(self.file.fileno()).st_size
        if size < 2 * len(MCAP_MAGIC):
            return False
        self.file.seek(size - len(MCAP_MAGIC))
        return self.file.read(len(MCAP_MAGIC)) == MCAP_MAGIC

    @property
    def indexed(self):
        return self.summary is not None and bool(self.summary.chunk_indexes)

    def records(self, recover):
        """Yield every record front to back (chunks opened); stop at damage if recovering."""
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
            yield record
            if isinstance(record, Footer):
                return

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


def _channel_info(channel, schema, count):
    text = channel.metadata.get('offered_qos_profiles', '')
    try:
        profiles = tuple(parse_qos_profiles(text))
    except ValueError as e:
        warnings.warn(f'{channel.topic}: unreadable offered_qos_profiles ({e})', BagWarning,
                      stacklevel=3)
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


def info(path, recover=False, verify=False):
    """
    Return the :class:`BagInfo` of a bag: channels with message counts, time range.

    The summary is used when the file has one; otherwise (or with ``verify=True``, which
    also checks every chunk's CRC and compression) the file is read front to back.
    """
    bag = _Bag(path, recover)
    try:
        summary = bag.summary
        if summary is not None and summary.statistics is not None and not verify:
            stats = summary.statistics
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
        channels = tuple(
            _channel_info(c, schemas.get(c.schema_id), counts.get(cid, 0))
            for cid, c in sorted(chans.items()))
        return BagInfo(path=bag.path, profile=bag.header.profile, library=bag.header.library,
                       channels=channels, message_count=int(total),
                       start_time_ns=int(start or 0), end_time_ns=int(end or 0),
                       complete=bag.complete)
    finally:
        bag.close()


def channels(path, recover=False):
    """Return the :class:`ChannelInfo` of every channel of a bag."""
    return list(info(path, recover=recover).channels)


def _iter_raw(bag, topics, start_time_ns, recover):
    """Yield ``(channel, schema, message)`` in log-time order where the file is indexed."""
    if isinstance(topics, str):
        topics = [topics]
    wanted = None if topics is None else set(topics)
    if bag.indexed:
        it = bag.reader.iter_messages(topics=None if wanted is None else sorted(wanted),
                                      starting_at=start_time_ns, log_time_order=True)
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
        if wanted is not None and channel.topic not in wanted:
            continue
        if start_time_ns is not None and record.log_time < start_time_ns:
            continue
        yield channel, schemas.get(channel.schema_id), record


def read_raw(path, topics=None, start_time_ns=None, recover=False):
    """
    Yield every message of a bag as a :class:`RawMessage` (CDR bytes).

    :param topics: topic names to read (``None``: all).
    :param start_time_ns: skip messages logged before this time.
    :param recover: read a file without footer up to its last complete chunk.

    Messages come in log-time order when the file is indexed, else in file order.
    """
    bag = _Bag(path, recover)
    try:
        for channel, schema, message in _iter_raw(bag, topics, start_time_ns, recover):
            yield RawMessage(channel.topic, _msgtype(schema), message.data, message.log_time,
                             message.publish_time)
    finally:
        bag.close()


def read_messages(path, topics=None, start_time_ns=None, recover=False, on_skip=None):
    """
    Yield every message of a bag as a :class:`BagMessage` (rclpy message).

    ``(topic, msgtype, message, log_time_ns, publish_time_ns)``; see :func:`read_raw` for
    the arguments. A channel whose type is not installed, or not CDR, is skipped with one
    call ``on_skip(topic, msgtype, reason)`` (default: a :class:`BagWarning`).
    """
    def skip(topic, msgtype, reason):
        if on_skip is not None:
            on_skip(topic, msgtype, reason)
        else:
            warnings.warn(f'skipping {topic} ({msgtype or "no schema"}): {reason}',
                          BagWarning, stacklevel=3)

    bag = _Bag(path, recover)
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
