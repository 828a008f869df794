# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Fuzzed inputs at every subscription of every loop node, lockstep and real time (item 6).

Hypothesis generates sequences of messages (``nav_msgs/Odometry``, ``TwistStamped``,
``AccelStamped``, ``WrenchStamped``, ``Twist``, ``rosgraph_msgs/Clock``) with finite, NaN,
infinite and huge fields, the right, an empty or a wrong ``frame_id``, and stamps that go
forward, backward, to zero or far ahead (up to the largest ``builtin_interfaces/Time``).
A probe publishes each one over DDS to the node under test, which runs in this process on
an executor; the test waits until the node has taken it. Properties, checked after every
message:

* the node lives: no callback raises, none takes longer than ``SLOW_CALLBACK_S``;
* every number it publishes (on every topic but ``/rosout``) is finite;
* its ``DropCounter`` accounts for every message it took: per input topic, accepted plus
  dropped (by reason) equals the messages its subscription callback received.

One node per parametrised case serves all of its examples (a node's state carries over from
one example to the next, as it would in a long run): a failure found here is kept as a
regular test on a fresh node (``test_..._example``) before the node is fixed. The suite runs
``EXAMPLES`` derandomized examples per case; ``FUZZ_EXAMPLES=500`` explores further.
"""

import math
import os
import time

from geometry_msgs.msg import AccelStamped, Twist, TwistStamped, WrenchStamped
from hypothesis import given, HealthCheck, settings, strategies as st
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from mobile_robot_control.nodes.conversions import ns_to_stamp
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import CLOCK_QOS, LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from ros_helpers import spin_until
from ros_loop import OBSERVER_QOS

pytestmark = [pytest.mark.ros, pytest.mark.slow]

WORLD, BODY = 'odom', 'base_link'
DT_NS = 10_000_000  # the nodes' default control period
MAX_STAMP_NS = (2 ** 31 - 1) * 1_000_000_000 + 999_999_999  # the largest Time
FAR_AHEAD_NS = 10 ** 6 * 1_000_000_000  # eleven days
SLOW_CALLBACK_S = 0.5
TAKE_TIMEOUT_S = 10.0
# a moderate count for the suite; FUZZ_EXAMPLES=500 explores further (then not derandomized)
EXAMPLES = int(os.environ.get('FUZZ_EXAMPLES', '8'))
NOT_CHECKED = ('/rosout', '/parameter_events', '/diagnostics')  # text, not numbers

# the float fields each message type carries, in the order the generated values fill them
FIELDS = {
    Odometry: ['pose.pose.position.x', 'pose.pose.position.y', 'pose.pose.position.z',
               'pose.pose.orientation.x', 'pose.pose.orientation.y',
               'pose.pose.orientation.z', 'pose.pose.orientation.w',
               'twist.twist.linear.x', 'twist.twist.linear.y', 'twist.twist.linear.z',
               'twist.twist.angular.x', 'twist.twist.angular.y', 'twist.twist.angular.z'],
    TwistStamped: ['twist.linear.x', 'twist.linear.y', 'twist.linear.z', 'twist.angular.x',
                   'twist.angular.y', 'twist.angular.z'],
    Twist: ['linear.x', 'linear.y', 'linear.z', 'angular.x', 'angular.y', 'angular.z'],
    AccelStamped: ['accel.linear.x', 'accel.linear.y', 'accel.linear.z', 'accel.angular.x',
                   'accel.angular.y', 'accel.angular.z'],
    WrenchStamped: ['wrench.force.x', 'wrench.force.y', 'wrench.force.z', 'wrench.torque.x',
                    'wrench.torque.y', 'wrench.torque.z'],
    Clock: [],
}
N_VALUES = max(len(f) for f in FIELDS.values())


class Input:
    """One subscription of a node: its topic, its DropCounter name, type and right frame."""

    def __init__(self, topic, counter, msg_type, frame=None):
        self.topic, self.counter, self.msg_type, self.frame = topic, counter, msg_type, frame


BOTH = ('lockstep', 'realtime')
# name: (node, its parameters, its inputs, the time modes it is fuzzed in)
CASES = {
    'reference_cart': (ReferenceCartNode, {'shape': 'teleop'}, [
        Input('/clock', '/clock', Clock), Input('reference/cmd_vel', 'reference/cmd_vel', Twist)],
        ('lockstep',)),
    'reference_cart-stamped': (
        ReferenceCartNode, {'shape': 'teleop', 'teleop_stamped': True},
        [Input('reference/cmd_vel', 'reference/cmd_vel', TwistStamped, BODY)], ('realtime',)),
    'kinematic_commander': (KinematicCommanderNode, {}, [
        Input('reference', 'reference', Odometry, WORLD),
        Input('reference/accel', 'reference/accel', AccelStamped, 'reference'),
        Input('odom', 'odom', Odometry, WORLD)], BOTH),
    'dynamic_controller': (DynamicControllerNode, {}, [
        Input('cmd_vel', 'cmd_vel', TwistStamped, BODY),
        Input('cmd_accel', 'cmd_accel', AccelStamped, BODY),
        Input('odom', 'odom', Odometry, WORLD)], BOTH),
    'plant_simulator': (PlantSimulatorNode, {}, [
        Input('cmd_wrench', 'cmd_wrench', WrenchStamped, BODY)], BOTH),
    'plant_simulator-kinematic': (PlantSimulatorNode, {'mode': 'kinematic'}, [
        Input('cmd_vel', 'cmd_vel', TwistStamped, BODY)], BOTH),
    # lockstep, not started: it waits for more observers than there are
    'plant_simulator-waiting': (PlantSimulatorNode, {'start_min_subscribers': 99}, [
        Input('cmd_wrench', 'cmd_wrench', WrenchStamped, BODY)], ('lockstep',)),
}
PARAMS = [(name, mode) for name, case in CASES.items() for mode in case[3]]


# --- strategies --------------------------------------------------------------------------

SPECIAL = [math.nan, -math.nan, math.inf, -math.inf, 1e12, -1e12, 1e300, 5e-324, -0.0, 0.0,
           1e6, -1e6, 1e4, 100.0, -100.0, 1.0 + 1e-3]
good_number = st.floats(-1.0, 1.0)
any_number = st.one_of(st.sampled_from(SPECIAL), st.floats())
# finite values at and inside the nodes' magnitude limits (MAX_WRENCH, MAX_SPEED, ...)
edge_number = st.sampled_from([1e6, -1e6, 1e4, -1e4, 100.0, -100.0, 1.0, 0.0])
good_values = st.lists(good_number, min_size=N_VALUES, max_size=N_VALUES)


@st.composite
def values(draw):
    """Return the message's numbers: all good, one bad among good ones, or all random."""
    kind = draw(st.sampled_from(['good', 'one bad', 'some bad', 'edges', 'random']))
    if kind == 'random':
        return draw(st.lists(any_number, min_size=N_VALUES, max_size=N_VALUES))
    if kind == 'edges':
        return draw(st.lists(edge_number, min_size=N_VALUES, max_size=N_VALUES))
    out = draw(good_values)
    if kind == 'one bad':
        out[draw(st.integers(0, N_VALUES - 1))] = draw(any_number)
    elif kind == 'some bad':  # the fields the nodes use most: x and yaw (rate) of each type
        for i in draw(st.sets(st.sampled_from([0, 3, 5, 6, 7, 12]), min_size=1)):
            out[i] = draw(any_number)
    return out


STAMPS = ['now', 'forward', 'backward', 'zero', 'far ahead', 'max', 'repeat']
# (input, stamp, frame, numbers), sent ``times`` in a row (a command held over many steps)
# weighted towards what a node uses (a stamp it expects, its frame), so that synchronised
# inputs drive its state deep as well
message = st.tuples(st.integers(0, 2), st.sampled_from(['now'] * 3 + ['forward'] * 3 + STAMPS),
                    st.sampled_from(['right', 'right', 'right', 'empty', 'wrong']), values())
# a command at the limits, held: the same numbers sent again and again on time
held = st.tuples(st.tuples(st.integers(0, 2), st.sampled_from(['now', 'forward']),
                           st.just('right'),
                           st.lists(edge_number, min_size=N_VALUES, max_size=N_VALUES)),
                 st.sampled_from([30, 100]))
messages = st.lists(st.one_of(st.tuples(message, st.sampled_from([1, 1, 3])), held),
                    min_size=1, max_size=6)


# --- the node under test -----------------------------------------------------------------

def _set(msg, path, value):
    *parents, name = path.split('.')
    for p in parents:
        msg = getattr(msg, p)
    setattr(msg, name, value)


def _floats(msg):
    """Yield every float of a message (recursively)."""
    if isinstance(msg, float):
        yield msg
    elif hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            yield from _floats(getattr(msg, name))
    elif hasattr(msg, '__iter__') and not isinstance(msg, (str, bytes)):
        for x in msg:
            yield from _floats(x)


class Harness:
    """A node, a probe publishing to its inputs and listening to its outputs, counters."""

    def __init__(self, ctx, node_cls, params, inputs, mode):
        overrides = [Parameter('time_mode', value=mode)]
        overrides += [Parameter(k, value=v) for k, v in params.items()]
        self.node = node_cls(context=ctx, parameter_overrides=overrides)
        self.inputs = inputs
        self.lockstep = mode == 'lockstep'
        self.probe = Node('fuzz_probe', context=ctx)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self.taken = {i.counter: 0 for i in inputs}
        self.slowest = (0.0, None)
        self.error = None
        self.outputs = []
        self.sent = 0
        self.sim_ns = 0  # lockstep: the time the stamps are relative to
        self.last = {}   # the last stamp sent on each input
        subs = {s.topic_name: s for s in self.node.subscriptions}
        self.pubs = {}
        for i in inputs:
            sub = subs[self.node.resolve_topic_name(i.topic)]
            sub.callback = self._counting(i.counter, sub.callback)
            qos = CLOCK_QOS if i.msg_type is Clock else LOOP_QOS
            self.pubs[i.counter] = self.probe.create_publisher(i.msg_type, i.topic, qos)
        for pub in self.node.publishers:
            if pub.topic_name not in NOT_CHECKED:
                self.probe.create_subscription(
                    pub.msg_type, pub.topic_name,
                    lambda m, t=pub.topic_name: self.outputs.append((t, m)), OBSERVER_QOS)
        assert spin_until(self.executor, lambda: all(p.get_subscription_count() > 0
                                                     for p in self.pubs.values()),
                          TAKE_TIMEOUT_S)
        if isinstance(self.node, PlantSimulatorNode) and self.lockstep:
            # the waiting one never starts
            spin_until(self.executor, lambda: self.node.started, 1.0)

    def _counting(self, counter, callback):
        def counted(msg):
            self.taken[counter] += 1
            start = time.monotonic()
            try:
                callback(msg)
            except BaseException as e:
                self.error = e
                raise
            finally:
                took = time.monotonic() - start
                if took > self.slowest[0]:
                    self.slowest = (took, (counter, msg))
        return counted

    def base_ns(self):
        """Return the time 'now' stands for: the plant's step, the sim clock, or the clock."""
        if not self.lockstep:
            return self.node.get_clock().now().nanoseconds
        if isinstance(self.node, PlantSimulatorNode):
            return self.node.t_ns
        return self.sim_ns

    def stamp(self, counter, kind):
        base = self.base_ns()
        last = self.last.get(counter, base)
        if kind == 'forward':
            if self.lockstep and not isinstance(self.node, PlantSimulatorNode):
                self.sim_ns += DT_NS
                return self.sim_ns
            return base + DT_NS
        return {'now': base, 'backward': max(0, min(base, last) - 5 * DT_NS), 'zero': 0,
                'far ahead': base + FAR_AHEAD_NS, 'max': MAX_STAMP_NS, 'repeat': last}[kind]

    def build(self, spec):
        which, kind, frame, numbers = spec
        inp = self.inputs[which % len(self.inputs)]
        msg = inp.msg_type()
        stamp_ns = self.stamp(inp.counter, kind)
        self.last[inp.counter] = stamp_ns
        if isinstance(msg, Clock):
            msg.clock = ns_to_stamp(stamp_ns)
        elif hasattr(msg, 'header'):
            msg.header.stamp = ns_to_stamp(stamp_ns)
            msg.header.frame_id = {'right': inp.frame or '', 'empty': '',
                                   'wrong': 'wrong_frame'}[frame]
        for path, value in zip(FIELDS[inp.msg_type], numbers):
            _set(msg, path, float(value))
        if isinstance(msg, Odometry) and frame != 'wrong':
            msg.child_frame_id = BODY
        return inp, msg

    def send(self, spec):
        """Publish one generated message; wait until the node took it; check the node."""
        inp, msg = self.build(spec)
        before = self.taken[inp.counter]
        self.pubs[inp.counter].publish(msg)
        self.sent += 1
        assert spin_until(self.executor, lambda: self.taken[inp.counter] > before or self.error,
                          TAKE_TIMEOUT_S), \
            f'{inp.counter}: the node did not take the message {msg}'
        if self.error is not None:
            raise self.error
        self.check()

    def check(self):
        took, what = self.slowest
        assert took < SLOW_CALLBACK_S, f'a callback took {took:.1f} s on {what}'
        drops, accepted = self.node.drops.counts, self.node.drops.accepted
        for counter, taken in self.taken.items():
            dropped = sum(n for key, n in drops.items() if key.startswith(f'{counter}: '))
            assert accepted.get(counter, 0) + dropped == taken, \
                (counter, taken, accepted.get(counter, 0), dict(drops))
        for topic, msg in self.outputs:
            assert all(math.isfinite(x) for x in _floats(msg)), (topic, msg)
        self.outputs.clear()

    def close(self):
        self.node.destroy_node()
        self.probe.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def harness(ros_context, request):
    name, mode = request.param
    node_cls, params, inputs, _ = CASES[name]
    h = Harness(ros_context, node_cls, params, inputs, mode)
    yield h
    h.close()


@pytest.mark.timeout(300)
@pytest.mark.parametrize('harness', PARAMS, indirect=True, ids=[f'{n}-{m}' for n, m in PARAMS])
@settings(max_examples=EXAMPLES, deadline=None, derandomize='FUZZ_EXAMPLES' not in os.environ,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(sequence=messages)
def test_fuzzed_messages_neither_kill_nor_poison_a_node(harness, sequence):
    for spec, times in sequence:
        for _ in range(times):
            harness.send(spec)
    # the node is alive: a good message afterwards is still taken and counted
    harness.send((0, 'forward', 'right', [0.0] * 6 + [1.0] + [0.0] * (N_VALUES - 7)))
    spin_until(harness.executor, lambda: False, 0.02)  # outputs in flight arrive
    harness.check()


# --- what the fuzzing found, kept as regular tests ----------------------------------------

@pytest.mark.parametrize('kind', ['far ahead', 'max'])
def test_reference_cart_clock_far_ahead_example(ros_context, kind):
    """
    A ``/clock`` far ahead is dropped at once, and the cart goes on with the next one.

    Found by the fuzzing: the cart integrated up to it in 10 ms RK4 sub-steps (10^8 of them
    for eleven days), and the node hung in its callback.
    """
    node_cls, params, inputs, _ = CASES['reference_cart']
    h = Harness(ros_context, node_cls, params, inputs, 'lockstep')
    try:
        zeros = [0.0] * N_VALUES
        h.send((0, kind, 'right', zeros))
        assert list(h.node.drops.counts) == ['/clock: time jumped ahead (> 10 s)']
        h.send((0, 'forward', 'right', zeros))
        assert h.node.drops.accepted == {'/clock': 1}
        assert spin_until(h.executor, lambda: any(t == '/reference' for t, _ in h.outputs), 5.0)
        h.check()
    finally:
        h.close()


LIMIT_WRENCH = [1e6, 0.0, 0.0, 0.0, 0.0, 1e6] + [0.0] * (N_VALUES - 6)


def test_plant_held_wrench_at_the_limits_lockstep_example(ros_context):
    """
    A wrench at the input limits, held, does not kill the plant: the step is withheld.

    Found by the fuzzing: ``F = N = 1e6`` (accepted: the limit is 1e6) blew the dynamics up
    within 18 steps (no wheel torque limit by default), ``math.cos(inf)`` raised in the
    plant's callback, and the node died.
    """
    node_cls, params, inputs, _ = CASES['plant_simulator']
    h = Harness(ros_context, node_cls, params, inputs, 'lockstep')
    try:
        for _ in range(30):
            h.send((0, 'now', 'right', LIMIT_WRENCH))
        assert h.node.drops.accepted == {'cmd_wrench': 30} and h.node.k == 30
        assert h.node.drops.counts.get('odom: diverged step withheld: state held', 0) > 0
        assert spin_until(h.executor, lambda: any(t == '/odom' for t, _ in h.outputs), 5.0)
        h.check()
        assert h.node.plant.diverged() is False
    finally:
        h.close()


def test_plant_held_wrench_at_the_limits_realtime_example(ros_context):
    """The same in real time: the timer integrates the held command, and the node lives."""
    node_cls, params, inputs, _ = CASES['plant_simulator']
    h = Harness(ros_context, node_cls, params, inputs, 'realtime')
    try:
        end = time.monotonic() + 0.6
        while time.monotonic() < end:
            h.send((0, 'now', 'right', LIMIT_WRENCH))
            spin_until(h.executor, lambda: False, 0.01)
        assert h.node.drops.counts.get('odom: diverged step withheld: state held', 0) > 0
        h.check()
    finally:
        h.close()


def test_plant_counts_a_command_ahead_before_its_start_example(ros_context):
    """Found by the fuzzing: before its start the lockstep plant ignored it uncounted."""
    node_cls, params, inputs, _ = CASES['plant_simulator-waiting']
    h = Harness(ros_context, node_cls, params, inputs, 'lockstep')
    try:
        h.send((0, 'forward', 'right', [0.0] * N_VALUES))
        assert not h.node.started
        assert h.node.drops.counts == {'cmd_wrench: stamp ahead of the simulation': 1}
    finally:
        h.close()
