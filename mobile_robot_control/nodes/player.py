# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
player: replay an MCAP file (ours or one from ``ros2 bag record``) on its topics.

Usage::

    player --ros-args -p bag:=run.mcap [-p rate:=2.0] [-p start_offset_s:=1.5]
           [-p loop:=true] [-p topics:="[/odom]"] [-p publish_clock:=true]
           [-p clock_rate_hz:=100.0] [-p wait_for_subscribers_s:=5.0]
           [-r /odom:=/replayed/odom]

Messages are published with their recorded topic names (so ``-r`` remaps them) at the
pace of their ``log_time``, scaled by ``rate``; the QoS follows the recorded publishers'
reliability and durability. Channels whose type is not installed are skipped with one
warning each. The node finishes by itself (``done``) after the last message unless it
loops. A file that cannot be read is reported in one line and the process exits with 2.
"""

import math
import sys
import threading
import time

from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, \
    ParameterException, ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from .common import CLOCK_QOS, run
from ..bag.reader import BagError, info, installed_class, read_raw
from ..core.errors import ParameterError

CLOCK_TOPIC = '/clock'
ACK_TIMEOUT_S = 5.0


def playback_qos(profiles):
    """
    Return the QoS to replay a topic whose publishers offered ``profiles``.

    Reliability and durability are the recorded ones when every profile agrees (reliable,
    volatile otherwise, as rosbag2's default); keep-last 10 for transient-local topics (what
    a late subscriber gets, as rosbag2) and 100 otherwise, so a fast replay does not overrun
    a reliable subscriber.
    """
    reliability = {p.reliability for p in profiles}
    durability = {p.durability for p in profiles}
    rel = ReliabilityPolicy.RELIABLE
    if len(reliability) == 1 and reliability <= {ReliabilityPolicy.BEST_EFFORT}:
        rel = ReliabilityPolicy.BEST_EFFORT
    dur = DurabilityPolicy.VOLATILE
    if len(durability) == 1 and durability <= {DurabilityPolicy.TRANSIENT_LOCAL}:
        dur = DurabilityPolicy.TRANSIENT_LOCAL
    depth = 10 if dur == DurabilityPolicy.TRANSIENT_LOCAL else 100
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=rel,
                      durability=dur)


def _one_line(text):
    return ' '.join(str(text).split())


def _time_msg(ns):
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


class PlayerNode(Node):
    """
    The ``player`` executable's node; plays on a thread of its own, ``done`` when finished.

    ``published`` counts the messages sent; ``error`` is the one-line reason a replay
    stopped early (a file damaged past its index), else ``None``.
    """

    def __init__(self, name='player', **kwargs):
        super().__init__(name, **kwargs)
        self.done = Future()
        self.error = None
        self.published = 0
        self.play_started_ns = None
        self.play_finished_ns = None
        self._stop = threading.Event()
        self._timing = threading.Lock()
        self._thread = None
        self._declare()
        v = self._values()
        self.bag = v['bag']
        self.loop = v['loop']
        self._rate = v['rate']
        self._clock_period_ns = int(1e9 / v['clock_rate_hz']) if v['clock_rate_hz'] else 0
        self._wait_s = v['wait_for_subscribers_s']
        self._recover = v['recover']
        try:
            bag = info(self.bag, verify=not self._recover, recover=self._recover)
        except BagError as e:
            raise ParameterError('bag', str(e)) from None
        self._pubs, self._counts = self._create_publishers(bag, v['topics'], v['publish_clock'])
        self._clock_pub = None
        if v['publish_clock']:
            self._clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self._start_ns = bag.start_time_ns + int(round(v['start_offset_s'] * 1e9))
        self._last_clock_ns = None
        self._anchor = (0, self._start_ns)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        total = sum(self._counts.values())
        if total == 0 or bag.end_time_ns < self._start_ns:
            self.get_logger().warning(f'nothing to play from {self.bag}')
            self.done.set_result(True)
            return
        self.get_logger().info(
            f'playing {len(self._pubs)} topics from {self.bag} at rate {self._rate:g}')
        self._thread = threading.Thread(target=self._play, name='player', daemon=True)
        self._thread.start()

    # --- parameters ---------------------------------------------------------------------

    def _declare_one(self, name, value, description, lo=None, hi=None, read_only=True):
        d = ParameterDescriptor(description=description, read_only=read_only)
        if lo is not None:
            d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
        try:
            self.declare_parameter(name, value, d)
        except (InvalidParameterTypeException, InvalidParameterValueException,
                ParameterException) as e:
            raise ParameterError(name, _one_line(e)) from None

    def _declare(self):
        self._declare_one('bag', '', 'path of the MCAP file to play (required)')
        self._declare_one('rate', 1.0, 'playback speed factor (> 0; 2 plays twice as fast)',
                          0.001, 1000.0, read_only=False)
        self._declare_one('start_offset_s', 0.0,
                          'seconds of the bag to skip from its first message (>= 0)',
                          0.0, 1e9)
        self._declare_one('loop', False, 'play the bag again and again (never finishes)')
        self._declare_one('topics', Parameter.Type.STRING_ARRAY,
                          'topic names of the bag to play, as recorded; empty: all')
        self._declare_one('publish_clock', False,
                          'publish rosgraph_msgs/Clock on /clock from the messages\' log_time '
                          '(a /clock channel of the bag is then not played)')
        self._declare_one('clock_rate_hz', 0.0,
                          'with publish_clock, also publish /clock at this rate between '
                          'messages, in Hz (0: only with each message)', 0.0, 10000.0)
        self._declare_one('recover', False,
                          'play a file without a summary (a killed recorder) up to its last '
                          'complete chunk')
        self._declare_one('wait_for_subscribers_s', 0.0,
                          'wait up to this many seconds for every played topic to have a '
                          'matched subscriber before starting (0: do not wait)', 0.0, 3600.0)

    def _values(self):
        v = {}
        for name in ('bag', 'rate', 'start_offset_s', 'loop', 'topics', 'publish_clock',
                     'clock_rate_hz', 'wait_for_subscribers_s', 'recover'):
            try:
                v[name] = self.get_parameter(name).value
            except ParameterUninitializedException:
                v[name] = None
        v['topics'] = list(v['topics'] or [])
        if not v['bag']:
            raise ParameterError('bag', 'required: the path of the .mcap file to play')
        _check_rate(v['rate'])
        for name in ('start_offset_s', 'clock_rate_hz', 'wait_for_subscribers_s'):
            if not math.isfinite(v[name]) or v[name] < 0.0:
                raise ParameterError(name, f'must be >= 0, got {v[name]}')
        for t in v['topics']:
            if not t:
                raise ParameterError('topics', 'topic names must be non-empty')
        return v

    def _on_set(self, params):
        for p in params:
            if p.name == 'rate':
                try:
                    _check_rate(p.value)
                except ParameterError as e:
                    return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        for p in params:
            if p.name == 'rate':
                self._set_rate(float(p.value))

    # --- set-up -------------------------------------------------------------------------

    def _create_publishers(self, bag, topics, publish_clock):
        wanted = {t if t.startswith('/') else '/' + t for t in topics} or None
        pubs, counts, types = {}, {}, {}
        for ch in bag.channels:
            if wanted is not None and ch.topic not in wanted:
                continue
            if publish_clock and ch.topic == CLOCK_TOPIC:
                self.get_logger().warning(
                    f'not playing {CLOCK_TOPIC} of the bag: publish_clock is set')
                continue
            cls = installed_class(ch)
            if cls is None:
                reason = (f'type {ch.msgtype or "(no schema)"} is not installed'
                          if ch.message_encoding == 'cdr'
                          else f'encoding {ch.message_encoding!r} is not cdr')
                self.get_logger().warning(f'skipping {ch.topic}: {reason}')
                continue
            if ch.topic in types:
                if types[ch.topic] != ch.msgtype:
                    self.get_logger().warning(
                        f'skipping a second channel on {ch.topic} of type {ch.msgtype}')
                    continue
            else:
                types[ch.topic] = ch.msgtype
                pubs[ch.topic] = self.create_publisher(cls, ch.topic,
                                                       playback_qos(ch.qos_profiles))
            counts[ch.topic] = counts.get(ch.topic, 0) + ch.message_count
        return pubs, counts

    # --- timing -------------------------------------------------------------------------

    def _set_rate(self, rate):
        with self._timing:
            now = time.monotonic_ns()
            wall, bag_ns = self._anchor
            self._anchor = (now, bag_ns + int((now - wall) * self._rate))
            self._rate = rate

    def _bag_now(self, now):
        wall, bag_ns = self._anchor
        return bag_ns + int((now - wall) * self._rate)

    def _due(self, t_ns):
        wall, bag_ns = self._anchor
        return wall + int((t_ns - bag_ns) / self._rate)

    def _publish_clock(self, t_ns):
        if self._last_clock_ns is not None and t_ns <= self._last_clock_ns:
            return
        self._last_clock_ns = t_ns
        self._clock_pub.publish(Clock(clock=_time_msg(t_ns)))

    def _wait_until(self, t_ns):
        """Sleep until bag time ``t_ns`` is due; False when stopped."""
        next_tick = time.monotonic_ns()
        while True:
            now = time.monotonic_ns()
            with self._timing:
                due = self._due(t_ns)
                bag_now = self._bag_now(now)
            if now >= due:
                return True
            timeout = due - now
            if self._clock_pub is not None and self._clock_period_ns:
                if now >= next_tick:
                    self._publish_clock(min(bag_now, t_ns))
                    next_tick = now + self._clock_period_ns
                timeout = min(timeout, next_tick - now)
            if self._stop.wait(timeout / 1e9):
                return False

    # --- playback thread ----------------------------------------------------------------

    def _wait_for_subscribers(self):
        if self._wait_s <= 0.0:
            return
        pubs = dict((t, p) for t, p in self._pubs.items() if self._counts.get(t))
        if self._clock_pub is not None:
            pubs[CLOCK_TOPIC] = self._clock_pub
        deadline = time.monotonic() + self._wait_s
        while not self._stop.is_set():
            pending = [t for t, p in pubs.items() if p.get_subscription_count() == 0]
            if not pending:
                return
            if time.monotonic() >= deadline:
                self.get_logger().warning(
                    f'no subscriber on {", ".join(sorted(pending))} after '
                    f'{self._wait_s:g} s; playing anyway')
                return
            self._stop.wait(0.01)

    def _play_once(self):
        with self._timing:
            self._anchor = (time.monotonic_ns(), self._start_ns)
        if self._clock_pub is not None:
            self._publish_clock(self._start_ns)
        for m in read_raw(self.bag, topics=sorted(self._pubs), start_time_ns=self._start_ns,
                          recover=self._recover):
            if not self._wait_until(m.log_time_ns):
                return False
            if self._clock_pub is not None:
                self._publish_clock(m.log_time_ns)
            self._pubs[m.topic].publish(m.data)
            self.published += 1
        return True

    def _play(self):
        try:
            self._wait_for_subscribers()
            self.play_started_ns = time.monotonic_ns()
            while not self._stop.is_set():
                if not self._play_once() or not self.loop:
                    break
                self._last_clock_ns = None
            self.play_finished_ns = time.monotonic_ns()
            if not self._stop.is_set():
                pubs = list(self._pubs.values())
                if self._clock_pub is not None:
                    pubs.append(self._clock_pub)
                for pub in pubs:
                    pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        except BagError as e:
            self.error = str(e)
        except Exception as e:  # publishing races a shutdown: only then is it expected
            if not self._stop.is_set() and self.context.ok():
                self.error = f'replay failed: {_one_line(e)}'
        finally:
            try:
                self.done.set_result(self.error is None)
            except Exception:
                pass

    def stop(self):
        """Stop the replay (the thread ends within one wait)."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=ACK_TIMEOUT_S + 1.0)

    def destroy_node(self):
        """Stop the replay thread, then destroy the node."""
        self.stop()
        super().destroy_node()


def _check_rate(value):
    if not isinstance(value, float) or not math.isfinite(value) or value <= 0.0:
        raise ParameterError('rate', f'must be a number > 0, got {value!r}')
    return value


def main(args=None):
    """Play the bag; exit 0 when done, 2 when the file (or a parameter) is bad."""
    nodes = []

    def factory():
        nodes.append(PlayerNode())
        return nodes[-1]

    status = run(factory, args)
    if status == 0 and nodes and nodes[0].error:
        print(f'error: {nodes[0].error}', file=sys.stderr)
        return 2
    return status


if __name__ == '__main__':
    sys.exit(main())
