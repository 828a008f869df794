# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
What every node shares: parameter declaration from the core's specs, QoS, message checks.

No math lives here; message <-> tuple conversion and input hygiene only.
"""

import math
import sys

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
import rclpy
from rclpy.clock import Clock as RosClock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, \
    ParameterException
from rclpy._rclpy_pybind11 import RCLError
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..core.errors import ParameterError
from ..core.frames import quaternion_to_yaw, yaw_to_quaternion
from ..core.params import check_values
from ..core.scenario import ScenarioError

# The control loop is reliable: in lockstep a lost message would stall a step, and in real
# time a lost command is worse than a late one at these rates. Keep-last 100, volatile: the
# depth absorbs a burst (a bag replayed faster than it was recorded) without losing samples.
LOOP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
# Real time, subscriptions of the loop: the newest sample only. Under overload a deeper queue
# turns into latency (at 1 kHz here, keep-last 100 made the controller answer 70 ms old
# odometry); depth 1 drops the old ones instead. Publishers keep LOOP_QOS (depth is not part
# of QoS compatibility).
REALTIME_INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)


def input_qos(lockstep):
    """Return the QoS of a loop subscription: LOOP_QOS in lockstep, newest-only in real time."""
    return LOOP_QOS if lockstep else REALTIME_INPUT_QOS


# /clock as rosbag2 and the simulators publish it: reliable publisher (matches the
# best-effort subscription of rclpy's time source), keep-last 10.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)


def descriptor(spec):
    """Return the ``ParameterDescriptor`` of a core :class:`ParamSpec`."""
    d = ParameterDescriptor(description=spec.full_description, read_only=spec.read_only)
    default = spec.default
    notes = []
    if isinstance(default, bool) or isinstance(default, str):
        if spec.choices:
            notes.append('one of: ' + ', '.join(spec.choices))
    elif isinstance(default, int):
        if spec.lo is not None and spec.hi is not None:
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                            step=0)]
    elif isinstance(default, float):
        if spec.lo is not None and spec.hi is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                         to_value=float(spec.hi), step=0.0)]
    elif isinstance(default, list):
        if spec.length:
            notes.append(f'{spec.length} elements')
        if spec.lo is not None and spec.hi is not None:
            notes.append(f'each in [{spec.lo}, {spec.hi}]')
    d.additional_constraints = '; '.join(notes)
    return d


def _ros_value(value):
    """Turn a ROS parameter value into what the core specs check (arrays become lists)."""
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, (tuple, list)) or type(value).__name__ == 'array':
        return list(value)
    return value


class ParamBinding:
    """
    Declares a node's parameters from the core specs and validates every change.

    ``builder(values)`` builds the core configuration (raising :class:`ParameterError`) and
    ``apply(values)`` installs accepted values in the node.
    """

    def __init__(self, node, node_key, specs, builder=None, apply=None):
        self.node = node
        self.node_key = node_key
        self.specs = {s.name: s for s in specs}
        self.builder = builder
        self.apply = apply
        values = {}
        for spec in specs:
            try:
                p = node.declare_parameter(spec.name, spec.default, descriptor(spec))
            except (InvalidParameterValueException, InvalidParameterTypeException,
                    ParameterException) as e:
                raise ParameterError(spec.name, _one_line(e)) from None
            values[spec.name] = _ros_value(p.value)
        self.values = check_values(node_key, values)
        if builder is not None:
            builder(self.values)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _proposed(self, params):
        merged = dict(self.values)
        for p in params:
            if p.name == 'use_sim_time':
                continue
            if p.name not in self.specs:
                raise ParameterError(p.name, 'not a parameter of this node')
            merged[p.name] = self.specs[p.name].check(_ros_value(p.value))
        return merged

    def _on_set(self, params):
        try:
            merged = self._proposed(params)
            if self.builder is not None:
                self.builder(merged)
        except ParameterError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        merged = self._proposed(params)
        self.values = merged
        if self.apply is not None:
            self.apply(merged)


def _one_line(exc):
    return ' '.join(str(exc).split())


def stamp_ns(stamp):
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns):
    """Return integer nanoseconds as a ``builtin_interfaces/Time``."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def finite(*values):
    """Whether every value is a finite float."""
    return all(math.isfinite(v) for v in values)


def odom_to_tuple(msg):
    """Return ``((x, y, yaw), (v, w))`` of a ``nav_msgs/Odometry``."""
    p = msg.pose.pose.position
    q = msg.pose.pose.orientation
    t = msg.twist.twist
    return (p.x, p.y, quaternion_to_yaw(q.x, q.y, q.z, q.w)), (t.linear.x, t.angular.z)


def odom_groups(msg):
    """Return the numbers of an Odometry we use, grouped with their magnitude limits."""
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    return [((p.x, p.y, p.z), MAX_POSITION_M), ((q.x, q.y, q.z, q.w), 1.0 + 1e-6),
            ((t.linear.x, t.linear.y, t.angular.z), MAX_SPEED)]


def fill_odom(msg, stamp, pose, twist, frame_id, child_frame_id):
    """Fill a ``nav_msgs/Odometry`` with a planar pose ``(x, y, yaw)`` and twist ``(v, w)``."""
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = float(pose[0])
    msg.pose.pose.position.y = float(pose[1])
    msg.pose.pose.position.z = 0.0
    qx, qy, qz, qw = yaw_to_quaternion(pose[2])
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = qx, qy, qz, qw
    msg.twist.twist.linear.x = float(twist[0])
    msg.twist.twist.angular.z = float(twist[1])
    return msg


# Magnitudes beyond these are not a robot's: such a message is dropped as absurd.
MAX_POSITION_M = 1e6
MAX_SPEED = 100.0          # m/s and rad/s
MAX_ACCEL = 1e4            # m/s^2 and rad/s^2
MAX_WRENCH = 1e6           # N and N m
MAX_FUTURE_S = 1.0         # realtime: a stamp further ahead of the node's clock is dropped


def incompatibility(offered, requested):
    """
    Return why a publisher's QoS ``offered`` cannot serve a subscription's ``requested``.

    The rules of the RMW for the policies the loop sets: a best-effort publisher cannot
    serve a reliable subscription, a volatile one cannot serve a transient-local one.
    Return ``None`` when they match.
    """
    if (requested.reliability == ReliabilityPolicy.RELIABLE
            and offered.reliability == ReliabilityPolicy.BEST_EFFORT):
        return 'RELIABILITY'
    if (requested.durability == DurabilityPolicy.TRANSIENT_LOCAL
            and offered.durability == DurabilityPolicy.VOLATILE):
        return 'DURABILITY'
    return None


class LoopNode(Node):
    """
    A node of the control loop: rclpy's default QoS-event handlers replaced by a graph check.

    rclpy gives every publisher and subscription two event handlers (incompatible QoS and
    incompatible type) by default, and its executor adds each to the wait set on every
    wake-up: they doubled the cost of a lockstep step (``benchmarks/RESULTS.md``, (c)).
    These nodes create their endpoints without them and instead, once a second (from the
    diagnostics timer), ask the ROS graph for the endpoints on their topics: an endpoint
    with an incompatible QoS or another message type gets one warning and is listed on
    ``/diagnostics``, as rclpy's handler would have warned.
    """

    _incompatible_seen = frozenset()  # endpoint gids already warned about

    def create_publisher(self, *args, **kwargs):
        """Create a publisher without rclpy's default event handlers (see the class)."""
        kwargs.setdefault('event_callbacks', PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(*args, **kwargs)

    def create_subscription(self, *args, **kwargs):
        """Create a subscription without rclpy's default event handlers (see the class)."""
        kwargs.setdefault('event_callbacks',
                          SubscriptionEventCallbacks(use_default_callbacks=False))
        return super().create_subscription(*args, **kwargs)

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
            ours = _type_name(end.msg_type)
            for info in query(end.topic_name):
                offered, requested = (info.qos_profile, end.qos_profile) \
                    if role == 'publisher' else (end.qos_profile, info.qos_profile)
                why = _mismatch(info, ours, offered=offered, requested=requested)
                if why and _endpoint_node(info) != own:
                    found[bytes(info.endpoint_gid)] = \
                        f'{end.topic_name}: {role} {_endpoint_node(info)}: {why}'
        for gid, entry in found.items():
            if gid not in self._incompatible_seen:
                self.get_logger().warning(f'incompatible endpoint, no messages between us: '
                                          f'{entry}')
        self._incompatible_seen = self._incompatible_seen | set(found)
        return sorted(found.values())


def _type_name(msg_type):
    module = msg_type.__module__.split('.')
    return f'{module[0]}/msg/{msg_type.__name__}'


def _endpoint_node(info):
    if info.node_name == '_NODE_NAME_UNKNOWN_':
        return '(a node not yet discovered)'
    ns = info.node_namespace.rstrip('/')
    return f'{ns}/{info.node_name}'


def _mismatch(info, our_type, offered, requested):
    if info.topic_type != our_type:
        return f'type {info.topic_type} is not {our_type}'
    policy = incompatibility(offered, requested)
    return f'QoS {policy} incompatible' if policy else None


class DropCounter:
    """
    Counts dropped inputs by reason, warns (throttled), and publishes ``/diagnostics``.

    :meth:`accept` applies the input rules every subscription shares (README, "Bad input"):
    non-finite or absurd values, a wrong frame, a zero stamp (real time), a stamp from the
    future (real time) or going backwards are dropped and counted.
    """

    def __init__(self, node, status=None):
        self.node = node
        self.counts = {}
        self.last_stamp = {}
        self.status = status
        self._reported_total = 0
        self.pub_diag = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        node.create_timer(1.0, self.publish_diagnostics,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def accept(self, topic, header, groups, frames=None, realtime=False):
        """
        Return whether a message may be used; count and warn when not.

        ``groups`` is a list of ``(values, limit)``: the numbers the node uses, each bounded
        in magnitude by its limit; ``frames`` the accepted ``header.frame_id`` values (None:
        any).
        """
        for values, limit in groups:
            if not all(math.isfinite(v) for v in values):
                return self._reject(topic, 'non-finite value')
        for values, limit in groups:
            if any(abs(v) > limit for v in values):
                return self._reject(topic, f'absurd magnitude (> {limit:g})')
        if frames is not None and header.frame_id not in frames:
            allowed = ' or '.join(repr(f) for f in frames)
            return self._reject(topic, f'frame_id {header.frame_id!r} is not {allowed}')
        stamp = stamp_ns(header.stamp)
        if realtime:
            if stamp == 0:
                return self._reject(topic, 'zero stamp')
            if stamp > self.node.get_clock().now().nanoseconds + MAX_FUTURE_S * 1e9:
                return self._reject(topic, 'stamp from the future')
        last = self.last_stamp.get(topic)
        if last is not None and stamp < last:
            return self._reject(topic, 'stamp went backwards')
        self.last_stamp[topic] = stamp
        return True

    def _reject(self, topic, reason):
        self.drop(topic, reason)
        return False

    def publish_diagnostics(self):
        """Publish one ``DiagnosticStatus`` for this node on ``/diagnostics``."""
        node = self.node
        st = DiagnosticStatus()
        st.name = node.get_fully_qualified_name()
        st.hardware_id = 'mobile_robot_control'
        extra = self.status() if self.status is not None else {}
        level = extra.pop('_level', None)
        total = self.total
        bad = node.check_endpoints() if isinstance(node, LoopNode) else []
        if level is None:
            level = DiagnosticStatus.WARN if total > self._reported_total or bad else \
                DiagnosticStatus.OK
        self._reported_total = total
        if isinstance(level, int):
            # the field is a byte: rclpy stores an int unchecked and serialises garbage
            level = bytes([level])
        st.level = level
        st.message = extra.pop('_message', None) or (
            f'{len(bad)} incompatible endpoints' if bad else None) or (
            f'{total} input messages dropped' if total else 'ok')
        st.values = [KeyValue(key='dropped_total', value=str(total))]
        st.values += [KeyValue(key=f'dropped {k}', value=str(v))
                      for k, v in sorted(self.counts.items())]
        st.values += [KeyValue(key=k, value=str(v)) for k, v in extra.items()]
        if bad:
            st.values.append(KeyValue(key='incompatible_endpoints', value=str(len(bad))))
            st.values += [KeyValue(key=f'incompatible {i}', value=e) for i, e in enumerate(bad)]
        arr = DiagnosticArray()
        arr.header.stamp = node.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_diag.publish(arr)

    def drop(self, topic, reason):
        """Count one dropped message."""
        key = f'{topic}: {reason}'
        self.counts[key] = self.counts.get(key, 0) + 1
        self.node.get_logger().warning(f'dropped a message on {topic}: {reason} '
                                       f'({self.counts[key]} so far)',
                                       throttle_duration_sec=5.0)

    @property
    def total(self):
        """Total number of dropped messages."""
        return sum(self.counts.values())


class StampSync:
    """
    Lockstep input synchroniser: fires when every required input has the same stamp.

    ``add(name, stamp_ns, value)`` stores a message; ``ready()`` returns ``(stamp, values)``
    for the newest stamp that every required input has reached exactly, else ``None``.
    Optional inputs are given their message of that stamp when present.
    """

    DEPTH = 256  # as deep as a replayed burst can run ahead on one input

    def __init__(self, required, optional=()):
        self.required = tuple(required)
        self.optional = tuple(optional)
        self.buffers = {n: {} for n in self.required + self.optional}

    def add(self, name, stamp, value):
        """Store ``value`` for ``name`` at ``stamp``; keep the last ``DEPTH`` stamps per input."""
        buf = self.buffers[name]
        buf[stamp] = value
        if len(buf) > self.DEPTH:
            for s in sorted(buf)[:-self.DEPTH]:
                del buf[s]

    def ready(self):
        """Return ``(stamp, {name: value})`` for the newest common stamp, or ``None``."""
        common = None
        for n in self.required:
            keys = set(self.buffers[n])
            common = keys if common is None else common & keys
            if not common:
                return None
        stamp = max(common)
        values = {n: self.buffers[n][stamp] for n in self.required}
        for n in self.optional:
            if stamp in self.buffers[n]:
                values[n] = self.buffers[n][stamp]
        for buf in self.buffers.values():
            for s in [s for s in buf if s <= stamp]:
                del buf[s]
        return stamp, values


def make_executor(context=None):
    """
    Return the executor the nodes spin on: a ``SingleThreadedExecutor``.

    rclpy's experimental EventsExecutor runs the lockstep loop about 3x faster in one process
    (benchmarks/RESULTS.md), but in this rclpy it ignored SIGINT/SIGTERM and missed timers,
    so the nodes do not use it.
    """
    return SingleThreadedExecutor() if context is None else SingleThreadedExecutor(
        context=context)


def run(node_factory, args=None):
    """
    Jazzy ``main()`` body: init, construct, spin, clean up; bad parameters exit 2.

    A node that finishes by itself sets a ``done`` future (``rclpy.task.Future``).

    A start-up :class:`ParameterError` or :class:`ScenarioError` is printed as one line on
    stderr and the process exits with status 2.
    """
    rclpy.init(args=args)
    node = None
    executor = make_executor()
    try:
        node = node_factory()
        executor.add_node(node)
        done = getattr(node, 'done', None)
        if done is not None:
            executor.spin_until_future_complete(done)
        else:
            executor.spin()
    except (ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        if rclpy.ok():
            raise  # a real error; after a shutdown signal, a late publish is not
    finally:
        if node is not None:
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    return 0
