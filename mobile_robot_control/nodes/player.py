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
reliability and durability. ``topics`` selects channels as recorded, with or without a
leading ``/`` (``odom`` and ``/odom`` both select a channel recorded as either); a filter
that selects nothing is an error. Channels whose type is not installed are skipped with one
warning each.

Before the first message the player waits for discovery, at most ``wait_for_subscribers_s``
(default 5 s): it starts as soon as every played topic has a matched subscription and every
subscription the ROS graph shows on those topics is matched, so that a subscriber that was
already running receives the whole bag. DDS may take one participant announcement period
(3 s with Fast DDS) to discover a running subscriber: the graph cannot tell that one is
still to come, hence the bound when some topic has no subscriber at all.

The node finishes by itself (``done``) after the last message unless it loops. A file that
cannot be read is reported in one line and the process exits with 2; the reader's warnings
(an incomplete file, a damaged summary) are one log line each.
"""

import sys
import threading
import time
import warnings

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from .conversions import ns_to_stamp
from .executor import run
from .parameters import ParamBinding
from .qos import CLOCK_QOS, playback_qos
from ..bag.reader import BagError, info, installed_class, normalize_topic, read_raw
from ..core.errors import ParameterError
from ..core.spec import PLAYER
from ..text import one_line

CLOCK_TOPIC = '/clock'
ACK_TIMEOUT_S = 5.0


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
        self._warned = set()
        self._thread = None
        self.params = ParamBinding(self, 'player', PLAYER, builder=_check, apply=self._apply)
        v = self.params.values
        self.bag = v['bag']
        self.loop = v['loop']
        self._rate = v['rate']
        self._clock_period_ns = int(1e9 / v['clock_rate_hz']) if v['clock_rate_hz'] else 0
        self._wait_s = v['wait_for_subscribers_s']
        self._recover = v['recover']
        try:
            bag = info(self.bag, verify=not self._recover, recover=self._recover,
                       on_warning=self._bag_warning)
        except BagError as e:
            raise ParameterError('bag', str(e)) from None
        self._pubs, self._counts, self._types = self._create_publishers(bag, v['topics'],
                                                                        v['publish_clock'])
        self._clock_pub = None
        if v['publish_clock']:
            self._clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self._start_ns = bag.start_time_ns + int(round(v['start_offset_s'] * 1e9))
        self._last_clock_ns = None
        self._anchor = (0, self._start_ns)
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

    def _apply(self, values):
        if values['rate'] != self._rate:
            self._set_rate(values['rate'])

    # --- set-up -------------------------------------------------------------------------

    def _bag_warning(self, text):
        """Log a warning of the bag reader once, as one line (from any thread)."""
        if text not in self._warned:
            self._warned.add(text)
            self.get_logger().warning(text)

    def _create_publishers(self, bag, topics, publish_clock):
        wanted = {normalize_topic(t) for t in topics} or None
        if wanted is not None:
            recorded = {normalize_topic(ch.topic) for ch in bag.channels}
            if not wanted & recorded:
                listed = ', '.join(sorted({ch.topic for ch in bag.channels})) or 'none'
                raise ParameterError('topics', f'{", ".join(topics)}: no such topic in '
                                     f'{self.bag} (its topics: {listed})')
            for name in sorted(wanted - recorded):
                self.get_logger().warning(f'topics: {name} is not in {self.bag}')
        pubs, counts, types = {}, {}, {}
        for ch in bag.channels:
            if wanted is not None and normalize_topic(ch.topic) not in wanted:
                continue
            if publish_clock and normalize_topic(ch.topic) == CLOCK_TOPIC:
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
        return pubs, counts, types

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
        self._clock_pub.publish(Clock(clock=ns_to_stamp(t_ns)))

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

    def discovery_pending(self):
        """
        Return ``(unmatched, alone)``: the played topics still waiting for discovery.

        ``unmatched``: topics on which the ROS graph shows more subscriptions than the
        publisher has matched; ``alone``: topics without any subscription yet. Names are
        the publishers' (remapped) ones.
        """
        pubs = {p.topic_name: p for t, p in self._pubs.items() if self._counts.get(t)}
        if self._clock_pub is not None:
            pubs[self._clock_pub.topic_name] = self._clock_pub
        unmatched, alone = [], []
        for name, pub in sorted(pubs.items()):
            matched = pub.get_subscription_count()
            if matched < self.count_subscribers(name):
                unmatched.append(name)
            elif matched == 0:
                alone.append(name)
        return unmatched, alone

    def _wait_for_subscribers(self):
        """Wait for discovery (see the module), at most ``wait_for_subscribers_s``."""
        if self._wait_s <= 0.0:
            return
        deadline = time.monotonic() + self._wait_s
        while not self._stop.is_set():
            unmatched, alone = self.discovery_pending()
            if not unmatched and not alone:
                return
            if time.monotonic() >= deadline:
                if unmatched:
                    self.get_logger().warning(
                        f'subscriptions on {", ".join(unmatched)} not matched after '
                        f'{self._wait_s:g} s (incompatible QoS?); playing anyway')
                if alone:
                    self.get_logger().info(
                        f'no subscriber on {", ".join(alone)} after {self._wait_s:g} s; '
                        'playing anyway')
                return
            self._stop.wait(0.01)

    def _play_once(self):
        with self._timing:
            self._anchor = (time.monotonic_ns(), self._start_ns)
        if self._clock_pub is not None:
            self._publish_clock(self._start_ns)
        for m in read_raw(self.bag, topics=sorted(self._pubs), start_time_ns=self._start_ns,
                          recover=self._recover, on_warning=self._bag_warning):
            if not self._wait_until(m.log_time_ns):
                return False
            if self._clock_pub is not None:
                self._publish_clock(m.log_time_ns)
            if self._types.get(m.topic) != m.msgtype:
                continue  # a skipped channel of the same name (other spelling or type)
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
                self.error = f'replay failed: {one_line(e)}'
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


def _check(values):
    if not values['bag']:
        raise ParameterError('bag', 'required: the path of the .mcap file to play')


def _warnings_to_log(name):
    """Show every Python warning of this process as one ROS log line, without source lines."""
    from rclpy.logging import get_logger
    logger = get_logger(name)

    def show(message, category, filename, lineno, file=None, line=None):
        logger.warning(f'{category.__name__}: {one_line(message)}')

    warnings.showwarning = show


def main(args=None):
    """Play the bag; exit 0 when done, 2 when the file (or a parameter) is bad."""
    nodes = []

    def factory():
        _warnings_to_log('player')
        nodes.append(PlayerNode())
        return nodes[-1]

    status = run(factory, args)
    if status == 0 and nodes and nodes[0].error:
        print(f'error: {nodes[0].error}', file=sys.stderr)
        return 2
    return status


if __name__ == '__main__':
    sys.exit(main())
