# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
An MCAP writer for rosbag2-compatible files (what ``ros2 bag record -s mcap`` writes).

Header profile ``ros2``; one schema per type (``ros2msg``); channels with message encoding
``cdr`` and the metadata ``offered_qos_profiles`` (Jazzy's YAML) and ``topic_type_hash``;
messages are the raw CDR bytes, chunked, zstd-compressed and indexed.

No ``rosbag2`` metadata record is written: it is optional, and without it rosbag2 (Jazzy)
reads the summary and parses the QoS YAML as the current metadata version.

A killed writer leaves a file whose complete chunks can still be read: every chunk is handed
to the operating system as soon as it is written, and a chunk is closed when it reaches
``chunk_size`` bytes or holds messages older than ``max_chunk_age_s`` (see :meth:`poll`).
"""

import os
import threading
import time

from mcap.writer import CompressionType, IndexType, LIBRARY_IDENTIFIER, Writer

from .schema import message_definition, qos_profiles_to_yaml, type_hash, type_name_of
from ..text import one_line

DEFAULT_CHUNK_SIZE = 256 * 1024
DEFAULT_MAX_CHUNK_AGE_S = 1.0
LIBRARY = f'mobile_robot_control; {LIBRARY_IDENTIFIER}'
_UINT64_MAX = 2**64 - 1


class BagWriteError(OSError):
    """A bag that cannot be written; ``str()`` is one line."""


class BagExistsError(BagWriteError, FileExistsError):
    """The output file exists and overwriting was not asked for."""


class BagWriter:
    """
    Writes one MCAP file; usable as a context manager. Thread-safe.

    :param path: the ``.mcap`` file to create.
    :param overwrite: replace an existing file instead of raising :class:`BagExistsError`.
    :param chunk_size: uncompressed bytes after which a chunk is closed and written.
    :param max_chunk_age_s: seconds after which a chunk with messages is closed by
        :meth:`write` or :meth:`poll` (0 disables), bounding what a kill loses.
    :param compression: ``'zstd'`` or ``''`` (none).
    """

    def __init__(self, path, overwrite=False, chunk_size=DEFAULT_CHUNK_SIZE,
                 max_chunk_age_s=DEFAULT_MAX_CHUNK_AGE_S, compression='zstd'):
        self.path = os.fspath(path)
        if compression not in ('zstd', ''):
            raise ValueError(f'compression must be zstd or empty, got {compression!r}')
        try:
            self._file = open(self.path, 'wb' if overwrite else 'xb')
        except FileExistsError:
            raise BagExistsError(f'{self.path} exists; refusing to overwrite it '
                                 f'(set overwrite to replace it)') from None
        except OSError as e:
            raise BagWriteError(f'cannot write {self.path}: {e.strerror or e}') from None
        self._lock = threading.RLock()
        self._writer = Writer(
            self._file, chunk_size=int(chunk_size),
            compression=CompressionType.ZSTD if compression else CompressionType.NONE,
            index_types=IndexType.ALL, repeat_channels=True, repeat_schemas=True,
            use_chunking=True, use_statistics=True, use_summary_offsets=True,
            enable_crcs=True)
        self._max_age_ns = int(max(0.0, float(max_chunk_age_s)) * 1e9)
        self._schemas = {}
        self._channels = {}
        self._sequences = {}
        self._counts = {}
        self._pending_since = None
        self._closed = False
        self._guard(self._start)

    def _start(self):
        self._writer.start(profile='ros2', library=LIBRARY)
        self._file.flush()
        self._written = self._file.tell()

    def _guard(self, fn, *args):
        try:
            return fn(*args)
        except OSError as e:
            raise BagWriteError(f'cannot write {self.path}: {one_line(e.strerror or e)}') \
                from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def closed(self):
        """Whether :meth:`close` has been called."""
        return self._closed

    @property
    def message_counts(self):
        """Messages written so far, by topic."""
        with self._lock:
            return {topic: self._counts[cid] for topic, (cid, _) in self._channels.items()}

    def channel_id(self, topic):
        """Return the channel id of ``topic``, or ``None`` if it has no channel yet."""
        entry = self._channels.get(topic)
        return None if entry is None else entry[0]

    def add_channel(self, topic, msgtype, qos_profiles=(), topic_type_hash=None,
                    offered_qos_profiles=None, definition=None):
        """
        Register ``topic`` of type ``pkg/msg/Type``; return its channel id.

        :param qos_profiles: the rclpy QoS profiles its publishers offer.
        :param topic_type_hash: ``RIHS01_...``; by default, the one of the installed type.
        :param offered_qos_profiles: the YAML text to store instead of ``qos_profiles``'.
        :param definition: ``(encoding, text)`` of the schema instead of the installed one.
        :raises SchemaError: the type's definition is not installed.
        :raises ValueError: ``topic`` exists with another type.
        """
        with self._lock:
            self._check_open()
            if topic in self._channels:
                cid, existing = self._channels[topic]
                if existing != msgtype:
                    raise ValueError(f'topic {topic} is recorded as {existing}, not {msgtype}')
                return cid
            if msgtype not in self._schemas:
                encoding, text = definition or message_definition(msgtype)
                self._schemas[msgtype] = self._guard(
                    self._writer.register_schema, msgtype, encoding, text.encode('utf-8'))
            if offered_qos_profiles is None:
                offered_qos_profiles = qos_profiles_to_yaml(qos_profiles)
            if topic_type_hash is None:
                topic_type_hash = type_hash(msgtype)
            metadata = {'offered_qos_profiles': offered_qos_profiles,
                        'topic_type_hash': topic_type_hash or ''}
            cid = self._guard(self._writer.register_channel, topic, 'cdr',
                              self._schemas[msgtype], metadata)
            self._channels[topic] = (cid, msgtype)
            self._sequences[cid] = 0
            self._counts[cid] = 0
            return cid

    def write(self, channel, data, log_time_ns, publish_time_ns=None):
        """
        Write serialized CDR ``data`` on a channel (its id or topic name).

        Times are integer nanoseconds (``publish_time_ns`` defaults to ``log_time_ns``).
        """
        with self._lock:
            self._check_open()
            cid = channel if isinstance(channel, int) else self._channels[channel][0]
            if cid not in self._sequences:
                raise KeyError(f'no channel {channel!r}')
            log_time_ns = int(log_time_ns)
            publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
            for name, t in (('log_time_ns', log_time_ns), ('publish_time_ns', publish_time_ns)):
                if not 0 <= t <= _UINT64_MAX:
                    raise ValueError(f'{name} must be in [0, 2^64), got {t}')
            self._sequences[cid] += 1
            self._guard(self._writer.add_message, cid, log_time_ns, bytes(data),
                        publish_time_ns, self._sequences[cid])
            self._counts[cid] += 1
            now = time.monotonic_ns()
            if self._file.tell() != self._written:
                # A chunk was closed: hand it to the OS now, so that a kill keeps it.
                self._guard(self._file.flush)
                self._written = self._file.tell()
                self._pending_since = None
            elif self._pending_since is None:
                self._pending_since = now
            self._flush_if_old(now)

    def write_message(self, topic, message, log_time_ns, publish_time_ns=None,
                      qos_profiles=()):
        """Serialize an rclpy message and write it, adding the channel when it is new."""
        from rclpy.serialization import serialize_message
        with self._lock:
            cid = self.channel_id(topic)
            if cid is None:
                cid = self.add_channel(topic, type_name_of(message), qos_profiles)
            self.write(cid, serialize_message(message), log_time_ns, publish_time_ns)

    def _flush_if_old(self, now):
        if (self._max_age_ns and self._pending_since is not None
                and now - self._pending_since >= self._max_age_ns):
            self._flush()

    def _flush(self):
        self._guard(self._writer.flush)
        self._written = self._file.tell()
        self._pending_since = None

    def poll(self):
        """
        Close and write the open chunk if it holds messages older than ``max_chunk_age_s``.

        Call it periodically (a timer) when messages may stop arriving.
        """
        with self._lock:
            if not self._closed:
                self._flush_if_old(time.monotonic_ns())

    def flush(self):
        """Close and write the open chunk now (smaller chunks compress less well)."""
        with self._lock:
            if not self._closed:
                self._flush()

    def close(self):
        """Write the summary (schemas, channels, statistics, indexes) and close the file."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._guard(self._writer.finish)
                self._guard(self._file.flush)
            finally:
                self._file.close()

    def _check_open(self):
        if self._closed:
            raise BagWriteError(f'{self.path} is closed')
