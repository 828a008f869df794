# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The base of the loop's four nodes: input accounting, ``/diagnostics``, an endpoint check.

And the node's time (:meth:`LoopNode.time_msg`), its start-up line
(:meth:`LoopNode.announce`) and its transport: its endpoints are the middleware's, or
those of the loop's local bus when it is given one (:mod:`.local_bus`), and in lockstep its
publishers hold their first messages for the subscribers of ``wait_for_subscribers``
(:mod:`.handshake`).
"""

import struct
import time

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile

from .conversions import ns_to_stamp
from .diagnostics import Diagnostics
from .handshake import HeldOutput
from .inputs import DropCounter
from .parameters import StartupParameters
from .qos import endpoint_mismatch, endpoint_node, held_qos, type_name


class LoopNode(StartupParameters, Node):
    """
    A node of the control loop: rclpy's default QoS-event handlers replaced by a graph check.

    Every loop node has ``drops`` (a :class:`~.inputs.DropCounter` of its inputs) and
    ``diagnostics`` (set ``diagnostics.status`` to add the node's own values). A refused
    change of a start-up parameter says so (:class:`~.parameters.StartupParameters`).

    rclpy gives every publisher and subscription two event handlers (incompatible QoS and
    incompatible type) by default, and its executor adds each to the wait set on every
    wake-up: they doubled the cost of a lockstep step (``benchmarks/RESULTS.md``, lockstep).
    These nodes create their endpoints without them and instead, once a second (from the
    diagnostics timer), ask the ROS graph for the endpoints on their topics: an endpoint
    with an incompatible QoS or another message type gets one warning and is listed on
    ``/diagnostics``, as rclpy's handler would have warned.

    ``bus``: a :class:`~.local_bus.LocalBus` the node's publishers and raw subscriptions are
    made on (``bringup --intra-process``), or None: the middleware's only.
    """

    _incompatible_seen = frozenset()  # endpoint gids already warned about
    _bus = None   # rclpy's Node.__init__ makes /parameter_events before ours runs
    held_outputs = ()  # its HeldOutputs (wait_for_subscribers): the end sends what they hold

    def __init__(self, node_name, bus=None, **kwargs):
        super().__init__(node_name, **kwargs)
        self._bus = bus
        self.drops = DropCounter.for_node(self)
        # lockstep: the simulated time this node has reached (the stamp of its last step)
        self.sim_time_ns = None
        self.diagnostics = Diagnostics(self, self.drops, endpoints=self.check_endpoints,
                                       now=self.time_msg)
        self._sim_clock = self.get_clock().ros_time_is_active
        self.add_post_set_parameters_callback(self._on_use_sim_time)

    def _on_use_sim_time(self, parameters):
        if any(p.name == 'use_sim_time' for p in parameters):
            self._sim_clock = self.get_clock().ros_time_is_active

    def now_ns(self):
        """
        Return the node's ROS time now [ns], at the cost of one system call.

        ``get_clock().now()`` builds an ``rclpy.time.Time`` per call (several microseconds,
        a few times per message in real time); without ``use_sim_time`` the ROS clock is the
        system clock (``CLOCK_REALTIME``, as ``time.time_ns()``), with it the ``/clock``
        time from rclpy.
        """
        if self._sim_clock:
            return self.get_clock().now().nanoseconds
        return time.time_ns()

    def time_msg(self):
        """
        Return the node's time now, as a stamp (``/diagnostics`` carries it).

        Its ROS clock (with ``use_sim_time``, the time ``/clock`` gives); in lockstep without
        ``use_sim_time``, the simulated time it has reached, which its outputs carry too: a
        lockstep loop lives on the plant's time, whether its nodes listen to ``/clock`` or not.
        """
        if self.sim_time_ns is not None and not self.get_clock().ros_time_is_active:
            return ns_to_stamp(self.sim_time_ns)
        return self.get_clock().now().to_msg()

    def read_cdr(self, topic, reader, data):
        """
        Return ``reader(data)`` of a raw subscription's bytes (``bag.cdr``), or ``None``.

        Bytes a reader cannot read are dropped and counted (DDS delivers only well-formed
        samples of the topic's type between ROS nodes: this is a guard, not a path).
        """
        try:
            return reader(data)
        except (ValueError, struct.error, UnicodeDecodeError):
            self.drops.drop(topic, 'malformed CDR bytes')
            return None

    def announce(self, timing, what):
        """Log the node's one start-up line: ``timing`` (time mode, rate), then ``what``."""
        clock = ', use_sim_time' if self.get_clock().ros_time_is_active else ''
        self.get_logger().info(f'{timing}{clock}: {what}')

    def create_publisher(self, *args, **kwargs):
        """
        Create a publisher without rclpy's default event handlers (see the class).

        On the node's bus, its :class:`~.local_bus.Output`; in lockstep with
        ``wait_for_subscribers``, a :class:`~.handshake.HeldOutput` of it (not a
        transient-local one: a late subscriber gets what it keeps), whose history is
        :func:`~.qos.held_qos`'s. Both publish as the rclpy publisher does (a message or its
        CDR bytes).
        """
        kwargs.setdefault('event_callbacks', PublisherEventCallbacks(use_default_callbacks=False))
        args = list(args)
        qos = args[2] if len(args) > 2 else kwargs['qos_profile']
        if not isinstance(qos, QoSProfile):
            qos = QoSProfile(depth=qos)   # a depth, as rclpy takes it
        latched = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        names = () if latched else self._held_for()
        if names:  # what the named subscribers have not acknowledged is kept (HELD_DEPTH)
            qos = held_qos(qos)
            if len(args) > 2:
                args[2] = qos
            else:
                kwargs['qos_profile'] = qos
        pub = super().create_publisher(*args, **kwargs)
        if self._bus is not None:
            pub = self._bus.output(self, pub)
        if not names:
            return pub
        held = HeldOutput(self, pub, names)
        self.held_outputs = (*self.held_outputs, held)
        return held

    def _held_for(self):
        """Return the nodes this node's publishers wait for (lockstep, wait_for_subscribers)."""
        binding = getattr(self, 'params', None)   # the node's ParamBinding, once bound
        values = binding.values if binding is not None else {}
        if values.get('time_mode') != 'lockstep':
            return ()
        return tuple(values.get('wait_for_subscribers') or ())

    def create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        """
        Create a subscription without rclpy's default event handlers (see the class).

        A raw one on the node's bus takes its messages from the bus's :class:`~.local_bus.Input`
        (which the middleware subscription feeds while no output of the loop does).
        """
        kwargs.setdefault('event_callbacks',
                          SubscriptionEventCallbacks(use_default_callbacks=False))
        if self._bus is None or not kwargs.get('raw', False):
            return super().create_subscription(msg_type, topic, callback, *args, **kwargs)
        inp = self._bus.input(self, callback)
        sub = super().create_subscription(msg_type, topic, inp.from_middleware, *args, **kwargs)
        inp.attach(sub)
        return sub

    def check_endpoints(self):
        """
        Return the incompatible endpoints on this node's topics, warning once for each new one.

        Each entry: ``'<topic>: <publisher|subscription> <node>: <policy or type>'``.
        """
        found = {}  # endpoint gid -> description
        own = self.get_fully_qualified_name()
        ends = [(sub, self.get_publishers_info_by_topic, 'publisher')
                for sub in self.subscriptions]
        ends += [(pub, self.get_subscriptions_info_by_topic, 'subscription')
                 for pub in self.publishers
                 if pub.topic_name not in ('/rosout', '/parameter_events')]
        for end, query, role in ends:
            ours = type_name(end.msg_type)
            for info in query(end.topic_name):
                offered, requested = (info.qos_profile, end.qos_profile) \
                    if role == 'publisher' else (end.qos_profile, info.qos_profile)
                why = endpoint_mismatch(info, ours, offered=offered, requested=requested)
                if why and endpoint_node(info) != own:
                    found[bytes(info.endpoint_gid)] = \
                        f'{end.topic_name}: {role} {endpoint_node(info)}: {why}'
        for gid, entry in found.items():
            if gid not in self._incompatible_seen:
                self.get_logger().warning(f'incompatible endpoint, no messages between us: '
                                          f'{entry}')
        self._incompatible_seen = self._incompatible_seen | set(found)
        return sorted(found.values())


def timing(values):
    """Return the time mode and control rate of a node's parameter ``values``, for its line."""
    return f"{values['time_mode']} at {values['control_rate_hz']:g} Hz"


def numbers(values):
    """Return a list of numbers as ``[a, b]`` with ``:g`` each (for start-up lines)."""
    return '[' + ', '.join(f'{v:g}' for v in values) + ']'
