# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Intra-process delivery for ``bringup --intra-process``: the loop's messages without DDS.

rclpy has no intra-process communication (rclcpp's ``use_intra_process_comms``): between
two nodes of one process every message goes through the middleware, which on the
EventsExecutor takes some 30 us a hop, 226 us for the seven messages of a lockstep step
(``benchmarks/RESULTS.md``, a ring of seven hops), more than half of the step.

A :class:`LocalBus` is a transport the loop's nodes are given when they are built
(``LoopNode(bus=...)``): each of their publishers is then an :class:`Output` of the bus
and each raw subscription an :class:`Input`. Once every node is built, :meth:`LocalBus.start`
routes each output to the inputs of the other nodes on its topic and type. An output's
:meth:`~Output.publish` appends ``(callbacks, bytes)`` to one queue and, unless one is due,
gives the executor a task (``create_task``) that delivers them (:meth:`LocalBus.drain`). The
executor runs it as it runs any other callback, one at a time, so that the loop's nodes run
as they would on DDS messages. A drain delivers at most :data:`DRAIN_MAX` messages; what it
publishes makes the next task, which the executor runs after what it has ready meanwhile
(a timer, a subscriber outside the loop in the same process, a stop signal): both executors
queue a task made inside a callback behind the messages published before it.

What stays on DDS: everything a subscriber outside the loop listens to. An output still
publishes through its middleware publisher whenever its topic has more subscribers than the
inputs it feeds (a recorder, a viewer, ``ros2 topic echo``, a ``use_sim_time`` node's
``/clock``); an input fed by the bus keeps its middleware subscription (the plant's start,
the endpoint checks and ``ros2 topic info`` see it as before) but sets aside what the
middleware brings it: the bus delivered it already. Hence, in this mode, the loop's topics
between its own nodes take no message from a publisher outside the loop (each such message
is counted in :attr:`LocalBus.ignored`). Nothing of rclpy is replaced: the outputs and inputs
hold the publishers and subscriptions they were built with. Tested with the nodes
(test_local_bus.py).
"""

from collections import deque

from rclpy.serialization import serialize_message

DRAIN_MAX = 8   # messages one callback of the bus delivers: a lockstep step's seven and /clock


class Output:
    """
    A publisher of a node on the bus: to the inputs it feeds, and over DDS when needed.

    Until :meth:`LocalBus.start` it publishes over DDS only. ``publisher`` is the rclpy
    publisher; the attributes the nodes read of it (``topic_name``, ``msg_type``,
    ``get_subscription_count``) are passed on.
    """

    def __init__(self, bus, node, publisher):
        self.bus, self.node, self.publisher = bus, node, publisher
        self.topic_name, self.msg_type = publisher.topic_name, publisher.msg_type
        self.get_subscription_count = publisher.get_subscription_count
        self.callbacks = ()   # the inputs' callbacks it feeds (LocalBus.start)
        self.publish = publisher.publish

    def _route(self, callbacks):
        self.callbacks = tuple(callbacks)
        if not self.callbacks:
            return   # no input of the loop on this topic: DDS only
        bus, queue, callbacks = self.bus, self.bus.queue, self.callbacks
        local = len(callbacks)
        count, through_dds = self.get_subscription_count, self.publisher.publish

        def publish(msg):
            queue.append((callbacks, msg if isinstance(msg, bytes) else serialize_message(msg)))
            bus.due()
            if count() > local:  # a subscriber outside the loop
                through_dds(msg)
        self.publish = publish


class Input:
    """
    A raw subscription of a node on the bus: ``callback`` takes its messages' CDR bytes.

    ``from_middleware`` is what the middleware subscription calls: it hands the bytes on,
    unless the bus feeds this input (then it counts them in :attr:`LocalBus.ignored`).
    """

    def __init__(self, bus, node, callback):
        self.bus, self.node, self.callback = bus, node, callback
        self.fed = False   # by an output of another node (LocalBus.start)
        self.subscription = self.topic_name = self.msg_type = None

    def attach(self, subscription):
        """Take the middleware subscription made with :meth:`from_middleware` as callback."""
        self.subscription = subscription
        self.topic_name, self.msg_type = subscription.topic_name, subscription.msg_type

    def from_middleware(self, data):
        """Take the bytes the middleware delivered (set aside when the bus feeds this input)."""
        if self.fed:
            ignored = self.bus.ignored
            ignored[self.topic_name] = ignored.get(self.topic_name, 0) + 1
        else:
            self.callback(data)


class LocalBus:
    """The loop's messages between its nodes, in one process, in the order published."""

    def __init__(self):
        self.queue = deque()
        self.error = None        # what a delivery raised (raise_if_failed)
        self.executor = None     # the executor the loop's nodes spin on (start)
        self._due = False        # a drain task is given to the executor and has not run
        self.outputs, self.inputs = [], []
        self.routes = {}    # topic -> number of inputs of other nodes it feeds
        self.ignored = {}   # topic -> messages the middleware brought to an input the bus feeds

    def output(self, node, publisher):
        """Return the :class:`Output` of ``node``'s rclpy ``publisher`` (routed at start)."""
        out = Output(self, node, publisher)
        self.outputs.append(out)
        return out

    def input(self, node, callback):
        """
        Return an :class:`Input` of ``node`` that hands its bytes to ``callback``.

        Make its raw subscription with :meth:`Input.from_middleware` as the callback, then
        :meth:`Input.attach` it.
        """
        inp = Input(self, node, callback)
        self.inputs.append(inp)
        return inp

    def start(self, executor):
        """
        Route every output to the inputs of the other nodes on its topic and type.

        ``executor`` runs the deliveries (the one the loop's nodes spin on). Return ``self``.
        """
        self.executor = executor
        for out in self.outputs:
            fed = [i for i in self.inputs if i.subscription is not None and
                   i.node is not out.node and i.topic_name == out.topic_name and
                   i.msg_type is out.msg_type]
            if fed:
                for i in fed:
                    i.fed = True
                self.routes[out.topic_name] = len(fed)
            out._route(i.callback for i in fed)
        return self

    def due(self):
        """Make sure a drain task is given to the executor (one at a time)."""
        if not self._due:
            self._due = True
            self.executor.create_task(self.drain)

    def drain(self, limit=DRAIN_MAX):
        """
        Deliver at most ``limit`` messages, in the order published; return how many.

        The executor's task. A message published meanwhile gives it the next task, so that
        it comes back here after what else it has ready.
        """
        self._due = False
        if self.error is not None:  # a callback raised: no more deliveries
            return 0
        queue = self.queue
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
        if queue:
            self.due()
        return done

    def raise_if_failed(self):
        """
        Raise what a delivered callback raised, if one did (then the bus delivers no more).

        As an exception in a callback of the executor comes out of ``spin_once``; the
        programs that spin a loop with a bus (``bringup``) call this after each spin.
        """
        if self.error is not None:
            raise self.error
