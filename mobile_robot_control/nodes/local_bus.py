# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Intra-process delivery for ``bringup --intra-process``: the loop's messages without DDS.

rclpy has no intra-process communication (rclcpp's ``use_intra_process_comms``): between
two nodes of one process every message goes through the middleware, which on the
EventsExecutor takes some 30 us a hop, 226 us for the seven messages of a lockstep step
(``benchmarks/RESULTS.md``, a ring of seven hops), more than half of the step.
:class:`LocalBus` hands a loop node's CDR bytes to its sibling nodes' raw subscription
callbacks directly: a publisher's :meth:`publish` appends ``(callbacks, bytes)`` to one
queue and, unless one is due, gives the executor a task (``create_task``) that delivers
them (:meth:`drain`). The executor runs it as it runs any other callback, one at a time, so
that the loop's nodes run as they would on DDS messages. A drain delivers at most
:data:`DRAIN_MAX` messages; what it publishes makes the next task, which the executor runs
after what it has ready meanwhile (a timer, a subscriber outside the loop in the same
process, a stop signal): both executors queue a task made inside a callback behind the
messages published before it.

What stays on DDS: everything a subscriber outside the loop listens to. A routed
publisher still publishes through the middleware whenever its topic has more subscribers
than the siblings fed by the bus (a recorder, a viewer, ``ros2 topic echo``, a
``use_sim_time`` node's ``/clock``); the siblings' own subscriptions stay in the graph (the
plant's start, the endpoint checks and ``ros2 topic info`` see them as before) but ignore
what the middleware brings them: the bus delivered it already. Hence, in this mode, the
loop's topics between its own nodes take no message from a publisher outside the loop
(each such message is counted in :attr:`LocalBus.ignored`). Pure Python, no middleware
call but ``get_subscription_count``: tested with the nodes (test_local_bus.py).
"""

from collections import deque

from rclpy.serialization import serialize_message

DRAIN_MAX = 8   # messages one callback of the bus delivers: a lockstep step's seven and /clock


class LocalBus:
    """The loop's messages between its nodes, in one process, in the order published."""

    def __init__(self):
        self._queue = deque()
        self.error = None        # what a delivery raised (raise_if_failed)
        self.executor = None     # the executor the loop's nodes spin on (Loop.add_to)
        self._due = False        # a drain task is given to the executor and has not run
        self.routes = {}    # topic -> number of sibling subscriptions it feeds
        self.ignored = {}   # topic -> messages the middleware brought to a routed subscription

    def wire(self, nodes):
        """
        Route every publisher of ``nodes`` to the raw subscriptions of ``nodes`` on its topic.

        A subscription and a publisher of the same node are not routed to each other. Set
        :attr:`executor` before the first message. Return ``self``.
        """
        subscriptions = {}
        for node in nodes:
            for sub in node.subscriptions:
                if sub.raw:
                    subscriptions.setdefault(sub.topic_name, []).append((node, sub))
        callbacks = {}  # subscription -> its own callback, taken before it is replaced
        for node in nodes:
            for pub in node.publishers:
                siblings = [sub for owner, sub in subscriptions.get(pub.topic_name, ())
                            if owner is not node and sub.msg_type is pub.msg_type]
                if not siblings:
                    continue
                for sub in siblings:
                    if sub not in callbacks:
                        callbacks[sub] = sub.callback
                        sub.callback = self._ignore(sub.topic_name)
                self._route(pub, tuple(callbacks[s] for s in siblings))
        return self

    def _ignore(self, topic):
        ignored = self.ignored

        def ignore(_data):
            ignored[topic] = ignored.get(topic, 0) + 1
        return ignore

    def _route(self, pub, callbacks):
        queue = self._queue
        through_dds = pub.publish
        local = len(callbacks)
        count = pub.get_subscription_count
        self.routes[pub.topic_name] = local

        def publish(msg):
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            queue.append((callbacks, data))
            if not self._due:
                self._due = True
                self.executor.create_task(self.drain)
            if count() > local:  # a subscriber outside the loop
                through_dds(msg)
        pub.publish = publish

    def drain(self, limit=DRAIN_MAX):
        """
        Deliver at most ``limit`` messages, in the order published; return how many.

        The executor's task. A message published meanwhile gives it the next task, so that
        it comes back here after what else it has ready.
        """
        self._due = False
        if self.error is not None:  # a callback raised: no more deliveries
            return 0
        queue = self._queue
        done = 0
        try:
            while queue and done < limit:
                callbacks, data = queue.popleft()
                for callback in callbacks:
                    callback(data)
                done += 1
        except Exception as e:  # kept for raise_if_failed, see below
            # a task that raises takes the EventsExecutor down with a segmentation fault
            # (rclpy 7.1, seen): the error waits for the spinning program instead
            self.error = e
            queue.clear()
            return done
        if queue and not self._due:
            self._due = True
            self.executor.create_task(self.drain)
        return done

    def raise_if_failed(self):
        """
        Raise what a delivered callback raised, if one did (then the bus delivers no more).

        As an exception in a callback of the executor comes out of ``spin_once``; the
        programs that spin a loop with a bus (``bringup``) call this after each spin.
        """
        if self.error is not None:
            raise self.error
