# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
recorder: record topics to an MCAP file, as ``ros2 bag record -s mcap`` (Jazzy) would.

Usage::

    recorder --ros-args -p output:=run.mcap [-p topics:="[odom, cmd_vel]"]
             [-p overwrite:=true] [-p discovery_period_s:=0.1]

Topics are discovered in the graph (re-scanned every ``discovery_period_s``) and recorded
with raw subscriptions: ``log_time`` is the receive time on the node's clock (sim time when
``use_sim_time`` is set), ``publish_time`` the header stamp of messages with a
``std_msgs/Header``, else ``log_time``. The subscription asks for reliable and
transient-local delivery when every publisher offers it (as rosbag2 does), and the channel
stores the QoS the publishers offered. The file is closed cleanly on shutdown, SIGINT or
SIGTERM, after the messages that have arrived and not been taken are written; a killed
recorder leaves a file whose complete chunks can be read.
"""

import functools
import struct
import sys
import threading

from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rclpy.validate_topic_name import validate_topic_name

from .conversions import stamp_ns
from .executor import run
from .parameters import ParamBinding
from .qos import adapt_request_to_offers, RECORD_DEPTH
from ..bag.schema import message_class, SchemaError
from ..bag.writer import BagWriteError, BagWriter
from ..core.errors import ParameterError
from ..core.spec import default, RECORDER
from ..core.stamps import to_ns
from ..text import one_line

DEFAULT_DISCOVERY_PERIOD_S = default('recorder', 'discovery_period_s')
FLUSH_POLL_PERIOD_S = 0.25
_HEADER_TYPE = 'std_msgs/Header'


def header_kind(cls):
    """
    Return how to find the header stamp of ``cls``: ``'first'``, ``'field'`` or ``None``.

    ``'first'``: the message begins with a ``std_msgs/Header``, so the stamp is the first 8
    bytes after the CDR encapsulation; ``'field'``: it has a ``header`` field elsewhere.
    """
    fields = list(cls.get_fields_and_field_types().items())
    if fields and fields[0] == ('header', _HEADER_TYPE):
        return 'first'
    if ('header', _HEADER_TYPE) in fields:
        return 'field'
    return None


def cdr_header_stamp_ns(data):
    """
    Return the stamp (ns) of CDR bytes of a message that begins with a ``std_msgs/Header``.

    ``None`` when the bytes are too short or the stamp is negative.
    """
    if len(data) < 12:
        return None
    fmt = '<iI' if data[1] & 1 else '>iI'
    sec, nanosec = struct.unpack_from(fmt, data, 4)
    if sec < 0:
        return None
    return to_ns(sec, nanosec)


def _hidden(topic):
    return any(part.startswith('_') for part in topic.split('/'))


class Recorder:
    """
    Records topics of the graph that ``node`` sees into an MCAP file.

    Usable in-process next to other nodes on one executor: it only adds subscriptions and
    timers to ``node``. Callbacks may run concurrently (a lock guards the writer).

    :param node: the rclpy node to subscribe with (its clock stamps ``log_time``).
    :param path: the ``.mcap`` file to create.
    :param topics: topic names to record (resolved against the node's namespace); empty or
        ``None``: every topic discovered, hidden ones (a ``_`` token) excepted.
    :param overwrite: replace an existing file instead of raising.
    :param discovery_period_s: how often the graph is scanned for new topics.
    :param wait_for_topics: subscribe to nothing until each of these topics has a publisher
        (see the parameter). A recorder that must have every message of a lockstep loop from
        ``t = 0`` is named in the loop nodes' ``wait_for_subscribers``: their publishers wait
        until they have matched its subscriptions (:mod:`.handshake`).
    :raises BagWriteError: the file exists (and not ``overwrite``) or cannot be written.
    """

    def hears(self, topic):
        """Whether ``topic`` is subscribed and matched to a publisher (from this side)."""
        sub = self._subscriptions.get(topic)
        return sub is not None and sub.get_publisher_count() > 0

    def __init__(self, node, path, topics=None, overwrite=False,
                 discovery_period_s=DEFAULT_DISCOVERY_PERIOD_S, depth=RECORD_DEPTH,
                 callback_group=None, wait_for_topics=()):
        self.node = node
        self.path = str(path)
        self.depth = int(depth)
        self.callback_group = callback_group
        self._lock = threading.Lock()
        self._writer = BagWriter(self.path, overwrite=overwrite)
        self._subscriptions = {}
        self._channels = {}  # topic: the first arguments of _on_message
        self._types = {}
        self._skipped = set()
        self._wanted = None
        self._gate = [node.resolve_topic_name(t) for t in wait_for_topics]
        self.set_topics(topics)
        self._discovery_timer = None
        self._flush_timer = node.create_timer(FLUSH_POLL_PERIOD_S, self._writer.poll,
                                              callback_group=callback_group)
        self.set_discovery_period(discovery_period_s)
        self.scan()

    @property
    def topics(self):
        """Topics being recorded: ``{name: type}``."""
        return dict(self._types)

    @property
    def message_counts(self):
        """Messages written so far, by topic."""
        return self._writer.message_counts

    @property
    def closed(self):
        """Whether :meth:`close` has been called."""
        return self._writer.closed

    def set_topics(self, topics):
        """Record ``topics`` (empty: all) from the next scan on; recorded ones stay."""
        if not topics:
            self._wanted = None
        else:
            self._wanted = {self.node.resolve_topic_name(t) for t in topics}
        self._skipped.clear()

    def set_discovery_period(self, period_s):
        """Scan the graph every ``period_s`` seconds."""
        if self._discovery_timer is not None:
            self.node.destroy_timer(self._discovery_timer)
        self._discovery_timer = self.node.create_timer(float(period_s), self.scan,
                                                       callback_group=self.callback_group)

    def _warn_once(self, topic, text):
        if topic not in self._skipped:
            self._skipped.add(topic)
            self.node.get_logger().warning(f'not recording {topic}: {text}')

    def scan(self):
        """Subscribe to the wanted topics that have appeared; return the new ones."""
        if self.closed:
            return []
        new = []
        if self._gate and not self._subscriptions and not all(
                self.node.count_publishers(t) > 0 for t in self._gate):
            return new
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subscriptions or topic in self._skipped:
                continue
            if self._wanted is not None:
                if topic not in self._wanted:
                    continue
            elif _hidden(topic):
                continue
            if len(types) != 1:
                self._warn_once(topic, f'it has several types ({", ".join(types)})')
                continue
            if self._subscribe(topic, types[0]):
                new.append(topic)
        return new

    def _subscribe(self, topic, msgtype):
        cls = message_class(msgtype)
        if cls is None:
            self._warn_once(topic, f'type {msgtype} is not installed')
            return False
        infos = [i for i in self.node.get_publishers_info_by_topic(topic)
                 if i.topic_type == msgtype]
        if not infos:
            return False  # no publisher yet: its QoS decides ours, so wait for one
        hashes = [str(i.topic_type_hash) for i in infos]
        type_hash = next((h for h in hashes if h.startswith('RIHS')), None)
        with self._lock:
            if self.closed:
                return False
            try:
                channel = self._writer.add_channel(
                    topic, msgtype, [i.qos_profile for i in infos], topic_type_hash=type_hash)
            except SchemaError as e:
                self._warn_once(topic, str(e))
                return False
        self._channels[topic] = (channel, header_kind(cls), cls)
        callback = functools.partial(self._on_message, *self._channels[topic])
        try:
            self._subscriptions[topic] = self.node.create_subscription(
                cls, topic, callback, adapt_request_to_offers(infos, self.depth), raw=True,
                callback_group=self.callback_group)
        except RuntimeError as e:   # RCLError: SROS2 refuses a topic the enclave may not read
            self._warn_once(topic, f'the middleware refused the subscription ({one_line(e)})')
            return False
        self._types[topic] = msgtype
        self.node.get_logger().info(f'recording {topic} ({msgtype})')
        return True

    def _on_message(self, channel, kind, cls, data):
        log_time = self.node.get_clock().now().nanoseconds
        publish_time = None
        if kind == 'first':
            publish_time = cdr_header_stamp_ns(data)
        elif kind == 'field':
            try:
                stamp = deserialize_message(data, cls).header.stamp
                if stamp.sec >= 0:
                    publish_time = stamp_ns(stamp)
            except Exception:  # a malformed message keeps its log time
                publish_time = None
        with self._lock:
            if not self.closed:
                self._writer.write(channel, data, log_time,
                                   log_time if publish_time is None else publish_time)

    def _drain(self):
        """
        Write the messages that have arrived and not been taken.

        The spin has ended (a signal, a launch's shutdown) while the last messages of a run
        were in the subscriptions' queues: they are the run's end, not to be lost.
        """
        for topic, sub in self._subscriptions.items():
            channel = self._channels[topic]
            while True:
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, sub.raw)
                except Exception:  # the subscription or its context is already gone
                    break
                if taken is None:
                    break
                self._on_message(*channel, taken[0])

    def close(self):
        """Stop recording and finish the file (summary and index); idempotent."""
        if self.closed:
            return
        self._drain()
        with self._lock:
            if self.closed:
                return
            self._writer.close()
        for timer in (self._discovery_timer, self._flush_timer):
            try:
                self.node.destroy_timer(timer)
            except Exception:  # the node or its context may already be gone
                pass
        for sub in self._subscriptions.values():
            try:
                self.node.destroy_subscription(sub)
            except Exception:
                pass
        counts = self.message_counts
        if self.node.context.ok():  # after a signal, rosout is gone: say nothing
            self.node.get_logger().info(
                f'wrote {sum(counts.values())} messages on {len(counts)} topics to {self.path}')


def check_topic_names(values, parameter='topics'):
    """Raise :class:`ParameterError` unless every name of ``values[parameter]`` is valid."""
    for name in values[parameter]:
        try:
            validate_topic_name(name)
        except InvalidTopicNameException as e:
            raise ParameterError(parameter, one_line(e)) from None


def _check(values):
    if not values['output']:
        raise ParameterError('output', 'required: the path of the .mcap file to write')
    check_topic_names(values)
    check_topic_names(values, 'wait_for_topics')


class RecorderNode(Node):
    """
    The ``recorder`` executable's node: parameters (``core/spec.py``), then a :class:`Recorder`.

    Keyword arguments ``output``, ``topics``, ``overwrite``, ``discovery_period_s`` override
    the parameters (for an in-process bringup); the others go to ``Node``.
    """

    def __init__(self, name='recorder', output=None, topics=None, overwrite=None,
                 discovery_period_s=None, **kwargs):
        overrides = list(kwargs.pop('parameter_overrides', []))
        for key, value in (('output', output), ('topics', topics), ('overwrite', overwrite),
                           ('discovery_period_s', discovery_period_s)):
            if value is not None:
                if key == 'topics':
                    value = [str(t) for t in value]
                elif key == 'discovery_period_s':
                    value = float(value)
                overrides.append(Parameter(key, value=value))
        super().__init__(name, parameter_overrides=overrides, **kwargs)
        self.recorder = None
        self.params = ParamBinding(self, 'recorder', RECORDER, builder=_check)
        v = self.params.values
        try:
            self.recorder = Recorder(self, v['output'], v['topics'], overwrite=v['overwrite'],
                                     discovery_period_s=v['discovery_period_s'],
                                     wait_for_topics=v['wait_for_topics'])
        except BagWriteError as e:
            raise ParameterError('output', str(e)) from None
        # after the binding's callbacks have checked them: apply what was set, and only that
        self.add_post_set_parameters_callback(self._post_set)
        topics = ', '.join(v['topics']) if v['topics'] else 'every topic but hidden ones'
        waits = f"; waits for {', '.join(v['wait_for_topics'])}" if v['wait_for_topics'] else ''
        self.get_logger().info(f"recording to {v['output']}: {topics} (graph scanned every "
                               f"{v['discovery_period_s']:g} s){waits}")

    def _post_set(self, params):
        for p in params:
            if p.name == 'topics':
                self.recorder.set_topics(p.value or [])
            elif p.name == 'discovery_period_s':
                self.recorder.set_discovery_period(p.value)

    def close(self):
        """Finish the MCAP file (idempotent)."""
        if self.recorder is not None:
            self.recorder.close()

    def destroy_node(self):
        """Finish the file, then destroy the node."""
        self.close()
        super().destroy_node()


def main(args=None):
    """Run the recorder until shutdown (Ctrl-C, SIGTERM); a bad output exits 2."""
    return run(RecorderNode, args)


if __name__ == '__main__':
    sys.exit(main())
