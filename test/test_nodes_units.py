# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Each node on its own, over DDS: inputs published by the test, outputs against the core."""

import math
import os
import subprocess
import sys

from geometry_msgs.msg import AccelStamped, TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from conftest import CONFIG
from ros_helpers import spin_until, unique
from mobile_robot_control.core import params as P
from mobile_robot_control.core.dynamic import DynamicController
from mobile_robot_control.core.kinematic import commander_step
from mobile_robot_control.core.model import Plant
from mobile_robot_control.core.reference import ReferenceCart
from mobile_robot_control.nodes.conversions import fill_odom, ns_to_stamp, odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import endpoint_node, LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode

pytestmark = pytest.mark.ros

TOL = 1e-12
NODE_CLASSES = {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
                'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode}


class Harness:
    """A test node with publishers and subscriptions, and the node under test, on one executor."""

    def __init__(self, ctx, node):
        from rclpy.node import Node
        self.node = node
        self.probe = Node('probe', namespace=node.get_namespace(), context=ctx)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(node)
        self.executor.add_node(self.probe)
        self.received = {}

    def pub(self, msg_type, topic, qos=LOOP_QOS):
        """Create a publisher on the probe."""
        return self.probe.create_publisher(msg_type, topic, qos)

    def sub(self, msg_type, topic):
        """Record every message of ``topic`` in ``self.received[topic]``."""
        self.received[topic] = []
        self.probe.create_subscription(msg_type, topic, self.received[topic].append, LOOP_QOS)

    def wait_matched(self, *pubs):
        """Wait until every publisher has a matched subscription (bounded)."""
        assert spin_until(self.executor,
                          lambda: all(p.get_subscription_count() > 0 for p in pubs), 10.0)

    def close(self):
        """Destroy both nodes."""
        self.node.destroy_node()
        self.probe.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def harness_factory(ros_context):
    made = []

    def make(node_cls, overrides=(), namespace=''):
        node = node_cls(context=ros_context, namespace=namespace,
                        parameter_overrides=[Parameter(k, value=v) for k, v in overrides])
        h = Harness(ros_context, node)
        made.append(h)
        return h
    yield make
    for h in made:
        h.close()


def _odom(stamp_ns_, pose, twist, child='base_link'):
    return fill_odom(Odometry(), ns_to_stamp(stamp_ns_), pose, twist, 'odom', child)


def test_commander_publishes_eq9_and_its_derivative(harness_factory):
    """cmd_vel, cmd_accel and tracking_error equal core.commander_step for the same input."""
    h = harness_factory(KinematicCommanderNode, [('reference_accel_required', True)])
    ref_pub, acc_pub, odom_pub = (h.pub(Odometry, 'reference'), h.pub(AccelStamped,
                                  'reference/accel'), h.pub(Odometry, 'odom'))
    for t in ('cmd_vel', 'cmd_accel', 'tracking_error'):
        h.sub({'cmd_vel': TwistStamped, 'cmd_accel': AccelStamped,
               'tracking_error': Vector3Stamped}[t], t)
    h.wait_matched(ref_pub, acc_pub, odom_pub)
    cases = [((0.1, -0.2, 0.3), (0.4, 0.05), (0.5, 0.1, 0.2), (0.5, 0.125), (0.1, -0.05)),
             ((-1.0, 2.0, -3.0), (0.0, 0.0), (0.0, 0.0, 3.0), (0.5, 0.3), (0.0, 0.0)),
             ((0.0, 0.0, 0.0), (0.2, 0.0), (2.0, 0.0, 0.0), (0.5, 0.0), (0.0, 0.0))]
    gains = P.commander_gains(P.defaults('kinematic_commander'))
    for i, (pose, twist, rpose, rtwist, raccel) in enumerate(cases):
        stamp = (i + 1) * 10_000_000
        a = AccelStamped()
        a.header.stamp = ns_to_stamp(stamp)
        a.accel.linear.x, a.accel.angular.z = raccel
        acc_pub.publish(a)
        odom_pub.publish(_odom(stamp, pose, twist))
        ref_pub.publish(_odom(stamp, rpose, rtwist, 'reference'))
        assert spin_until(h.executor, lambda: len(h.received['tracking_error']) > i)
        # the expected values use the poses as they arrive (yaw through a quaternion)
        got_pose, _ = odom_to_tuple(_odom(stamp, pose, twist))
        got_rpose, _ = odom_to_tuple(_odom(stamp, rpose, rtwist))
        want = commander_step(got_pose, twist, got_rpose, rtwist, raccel, gains)
        cmd = h.received['cmd_vel'][i]
        acc = h.received['cmd_accel'][i]
        err = h.received['tracking_error'][i]
        assert stamp_ns(cmd.header.stamp) == stamp
        assert cmd.twist.linear.x == pytest.approx(want.v_c[0], abs=TOL)
        assert cmd.twist.angular.z == pytest.approx(want.v_c[1], abs=TOL)
        assert acc.accel.linear.x == pytest.approx(want.vdot_c[0], abs=TOL)
        assert acc.accel.angular.z == pytest.approx(want.vdot_c[1], abs=TOL)
        assert (err.vector.x, err.vector.y, err.vector.z) == pytest.approx(want.e, abs=TOL)
    v_max = P.defaults('kinematic_commander')['linear.x.max_velocity']
    assert any(abs(c.twist.linear.x) == v_max for c in h.received['cmd_vel']), \
        'the 2 m error case saturates v_c at linear.x.max_velocity'


def test_commander_drops_non_finite_and_backwards_input(harness_factory):
    """Drop NaN odometry and a stamp going backwards: no command, and counted."""
    h = harness_factory(KinematicCommanderNode)
    ref_pub, odom_pub = h.pub(Odometry, 'reference'), h.pub(Odometry, 'odom')
    h.sub(TwistStamped, 'cmd_vel')
    h.wait_matched(ref_pub, odom_pub)
    odom_pub.publish(_odom(20_000_000, (math.nan, 0.0, 0.0), (0.0, 0.0)))
    ref_pub.publish(_odom(20_000_000, (1.0, 0.0, 0.0), (0.5, 0.0)))
    assert spin_until(h.executor, lambda: h.node.drops.total >= 1)
    odom_pub.publish(_odom(20_000_000, (0.0, 0.0, 0.0), (0.0, 0.0)))
    assert spin_until(h.executor, lambda: len(h.received['cmd_vel']) == 1)
    ref_pub.publish(_odom(10_000_000, (1.0, 0.0, 0.0), (0.5, 0.0)))
    assert spin_until(h.executor, lambda: h.node.drops.total >= 2)
    spin_until(h.executor, lambda: False, 0.2)
    assert len(h.received['cmd_vel']) == 1
    assert all(math.isfinite(m.twist.linear.x) for m in h.received['cmd_vel'])


def _controller_harness(harness_factory, overrides=(), namespace=''):
    """Return a controller under test and the probe's cmd_vel, cmd_accel, odom publishers."""
    h = harness_factory(DynamicControllerNode, overrides, namespace)
    pubs = (h.pub(TwistStamped, 'cmd_vel'), h.pub(AccelStamped, 'cmd_accel'),
            h.pub(Odometry, 'odom'))
    h.sub(WrenchStamped, 'cmd_wrench')
    h.wait_matched(*pubs)
    return (h, *pubs)


def _cmd(stamp, v, w, frame_id='base_link'):
    c = TwistStamped()
    c.header.stamp = ns_to_stamp(stamp)
    c.header.frame_id = frame_id
    c.twist.linear.x, c.twist.angular.z = v, w
    return c


def test_controller_wrench_equals_core(harness_factory):
    """cmd_wrench equals DynamicController.step, and a re-sent stamp does not adapt twice."""
    h, cmd_pub, acc_pub, odom_pub = _controller_harness(harness_factory)
    core = DynamicController(P.controller_config(P.defaults('dynamic_controller')))
    inputs = [((0.5, 0.1), (0.2, -0.1), (0.4, 0.12)), ((0.6, 0.0), (0.0, 0.3), (0.45, 0.1)),
              ((0.6, 0.0), (0.0, 0.3), (0.45, 0.1))]
    stamps = [0, 10_000_000, 10_000_000]  # the last is a re-sent step
    for i, ((vc, dvc, tw), stamp) in enumerate(zip(inputs, stamps)):
        c = TwistStamped()
        c.header.stamp = ns_to_stamp(stamp)
        c.twist.linear.x, c.twist.angular.z = vc
        a = AccelStamped()
        a.header.stamp = c.header.stamp
        a.accel.linear.x, a.accel.angular.z = dvc
        odom_pub.publish(_odom(stamp, (0.0, 0.0, 0.0), tw))
        acc_pub.publish(a)
        cmd_pub.publish(c)
        assert spin_until(h.executor, lambda: len(h.received['cmd_wrench']) > i)
    want = [core.step(vc, dvc, tw, 0.01).wrench for vc, dvc, tw in inputs[:2]]
    got = [(m.wrench.force.x, m.wrench.torque.z) for m in h.received['cmd_wrench']]
    assert got[0] == pytest.approx(want[0], abs=TOL)
    assert got[1] == pytest.approx(want[1], abs=TOL)
    assert got[2] == got[1], 'a repeated stamp gets the same wrench'
    assert h.node.controller.mu_hat == pytest.approx(core.mu_hat, abs=TOL)
    assert h.received['cmd_wrench'][0].header.frame_id == 'base_link'


@pytest.mark.parametrize('time_mode, newest_only', [('realtime', True), ('lockstep', False)])
def test_controller_answers_the_newest_input_in_real_time(harness_factory, time_mode,
                                                          newest_only):
    """
    A burst of inputs does not queue up in real time: the controller answers the newest.

    In real time the loop's subscriptions keep one sample (``qos.input_qos``), so a node
    that fell behind acts on fresh data instead of working through a backlog (at 1 kHz,
    keep-last 100 had made the answered odometry 70 ms old); lockstep keeps every sample.
    """
    h, cmd_pub, acc_pub, odom_pub = _controller_harness(
        harness_factory, [('time_mode', time_mode), ('cmd_vel_timeout', 0.0)])
    burst = 20
    t0 = h.node.get_clock().now().nanoseconds
    # the controller steps on cmd_vel with the newest odometry: let it have one first
    odom_pub.publish(_odom(t0 - 10_000_000, (0.0, 0.0, 0.0), (0.4, 0.1)))
    assert spin_until(h.executor, lambda: 'odom' in h.node.latest)
    stamps = [t0 + i * 10_000_000 for i in range(burst)]
    for stamp in stamps:  # published without spinning the node: they wait in its queues
        c = _cmd(stamp, 0.5, 0.1)
        a = AccelStamped()
        a.header = c.header
        odom_pub.publish(_odom(stamp, (0.0, 0.0, 0.0), (0.4, 0.1)))
        acc_pub.publish(a)
        cmd_pub.publish(c)
    # the whole burst is in the node's queues before it takes any: every (reliable)
    # publisher has the acknowledgement of the node's subscription, its only match
    for pub in (odom_pub, acc_pub, cmd_pub):
        assert pub.wait_for_all_acked(Duration(seconds=10.0))
    got = h.received['cmd_wrench']
    assert spin_until(h.executor, lambda: any(stamp_ns(m.header.stamp) == stamps[-1] for m in got))
    # the answer to the newest command is the node's last: delivery is reliable and in
    # order, so every earlier answer has arrived too, and no older command is left to take
    taken = h.node.drops.accepted['cmd_vel']
    if newest_only:
        assert taken <= 3, f'the node took {taken} of a burst of {burst}: a backlog'
        assert len(got) <= 3, f'{len(got)} answers to a burst of {burst}: a backlog'
    else:
        assert taken == burst
        assert len(got) == burst


ERROR = b'\x02'  # DiagnosticStatus.ERROR, as it arrives


def _watchdog_reported(h, diags, text, level=b'\x01'):
    """Whether the node under test reported a fired watchdog (WARN) whose reason has ``text``."""
    name = h.node.get_fully_qualified_name()
    return any(st.name == name and st.level == level
               and text in {kv.key: kv.value for kv in st.values}.get('watchdog', '')
               for arr in diags for st in arr.status)


@pytest.mark.parametrize('stale, timeout_s', [('cmd_vel', 0.2), ('odom', 0.2), (None, 0.0)])
def test_controller_watchdog_in_real_time(harness_factory, stale, timeout_s):
    """
    Real time: a stale input fires the controller's watchdog, which stops the robot.

    One fresh pair of odometry and ``cmd_vel`` gets a forward wrench; then one input stops.
    Without ``cmd_vel`` (the commander gone) each odometry gets a braking wrench (negative
    force at a forward speed); without odometry (the plant or its link gone) the effort path
    does not go silent: the controller holds the velocity the nominal model predicts (three
    periods on), then stops the robot open loop from it (a negative force), then sends zero
    wrenches at the control rate, and a new ``cmd_vel`` is not followed. Both report the
    watchdog (ERROR) on ``/diagnostics``. With 0 (disabled) a new odometry gets nothing.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    h, cmd_pub, _, odom_pub = _controller_harness(
        harness_factory, [('time_mode', 'realtime'), ('cmd_vel_timeout', timeout_s)])
    diags = []
    h.probe.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
    now = h.node.get_clock().now().nanoseconds
    odom_pub.publish(_odom(now, (0.0, 0.0, 0.0), (0.4, 0.0)))
    assert spin_until(h.executor, lambda: 'odom' in h.node.latest)
    cmd_pub.publish(_cmd(now, 0.5, 0.0))
    got = h.received['cmd_wrench']
    assert spin_until(h.executor, lambda: any(m.wrench.force.x > 0.0 for m in got))
    answered = len(got)
    accepted = h.node.drops.accepted

    if stale == 'cmd_vel':
        # odometry goes on at 100 Hz (at another rate the controller would refuse it)
        h.probe.create_timer(0.01, lambda: odom_pub.publish(_odom(
            h.node.get_clock().now().nanoseconds, (0.0, 0.0, 0.0), (0.4, 0.0))))

        def braking():
            return any(stamp_ns(m.header.stamp) >= now + timeout_s * 1e9
                       and m.wrench.force.x < 0.0 for m in got[answered:])
        assert spin_until(h.executor, lambda: braking() and _watchdog_reported(
            h, diags, 'cmd_vel older', ERROR), 5.0)
    elif stale == 'odom':
        assert spin_until(h.executor,
                          lambda: _watchdog_reported(h, diags, 'odom older', ERROR), 3.0)
        late = [m.wrench for m in got[answered:]]
        # blind: first the wrench that holds the velocity the nominal model predicts (no
        # force on a straight line), not the law's forward one; once stale, the stop
        assert late and late[0].force.x == 0.0 and late[0].torque.z == 0.0, late[:3]
        assert any(w.force.x < 0.0 for w in late), 'it stops the robot from 0.4 m/s'
        # then zeros, at the control rate, whatever cmd_vel says
        cmds = accepted['cmd_vel']
        cmd_pub.publish(_cmd(h.node.get_clock().now().nanoseconds, 0.5, 0.0))
        assert spin_until(h.executor, lambda: accepted['cmd_vel'] == cmds + 1)
        n = len(got)
        assert spin_until(h.executor, lambda: len(got) >= n + 20, 5.0), 'the effort path goes on'
        assert all(m.wrench.force.x == 0.0 and m.wrench.torque.z == 0.0 for m in got[n:])
    else:
        odoms = accepted['odom']
        odom_pub.publish(_odom(now + 300_000_000, (0.0, 0.0, 0.0), (0.4, 0.0)))
        assert spin_until(h.executor, lambda: accepted['odom'] == odoms + 1)
        assert len(got) == answered, 'a disabled watchdog acted'


@pytest.mark.parametrize('odometry', ['moving', 'none'])
def test_a_stop_ends_on_zeros_at_the_control_rate(harness_factory, odometry):
    """
    A stop (a signal, a deactivation) ends on zero wrenches, and its ``Future`` then.

    ``moving``: the odometry goes on at 0.4 m/s whatever the brake does (a robot pushed, a
    disturbance it is held against): braking wrenches, then after 2.5 s of the odometry's
    time (STOP_LIMIT_S) zeros. ``none``: no odometry after the first: the stop goes open loop
    from the last velocity (a negative force), then zeros. Either way the node then sends
    zeros at the control rate and the stop is done.
    """
    # in a namespace of its own: an odometry at rest from anything else (CI: a stop that
    # ended at once on zeros, without a log line) would end the stop
    h, cmd_pub, _, odom_pub = _controller_harness(
        harness_factory, [('time_mode', 'realtime'), ('cmd_vel_timeout', 0.5)],
        namespace='/' + unique('stop'))
    now = h.node.get_clock().now().nanoseconds
    odom_pub.publish(_odom(now, (0.0, 0.0, 0.0), (0.4, 0.0)))
    assert spin_until(h.executor, lambda: 'odom' in h.node.latest)
    cmd_pub.publish(_cmd(now, 0.5, 0.0))
    got = h.received['cmd_wrench']
    assert spin_until(h.executor, lambda: any(m.wrench.force.x > 0.0 for m in got))
    if odometry == 'moving':
        h.probe.create_timer(0.01, lambda: odom_pub.publish(_odom(
            h.node.get_clock().now().nanoseconds, (0.0, 0.0, 0.0), (0.4, 0.0))))
    start = len(got)
    stopped = h.node.stop('test')
    assert spin_until(h.executor, stopped.done, 10.0), 'the stop ends'

    def zero(m):
        return m.wrench.force.x == 0.0 and m.wrench.torque.z == 0.0
    # the zeros come after the braking, in order: once ten of them are here, so is the rest
    # (read at the stop's end, the braking wrenches could still be on their way)
    assert spin_until(h.executor, lambda: len(got) >= start + 10 and all(
        zero(m) for m in got[-10:]), 5.0), 'zeros at the control rate'
    after = [m.wrench.force.x for m in got[start:]]
    assert any(f < 0.0 for f in after), (
        'it brakes first', after[:20], len(after),
        [m.wrench.force.x for m in got[max(0, start - 5):start]],
        [endpoint_node(i) for i in h.node.get_publishers_info_by_topic(odom_pub.topic_name)])
    assert h.node.mode == 'idle'


def test_incompatible_endpoints_are_reported(harness_factory):
    """
    Without rclpy's default QoS-event handlers (``loop_node.LoopNode``), a mismatch still shows.

    A best-effort publisher on the commander's reliable ``odom`` subscription and a
    subscription of another type on its ``cmd_vel`` (from another participant: Fast DDS
    refuses two types for one topic in one) are found by the graph check, warned about and
    listed on ``/diagnostics``; a compatible publisher is not.
    """
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from ros_helpers import make_context, shutdown_context
    from std_msgs.msg import String
    h = harness_factory(KinematicCommanderNode)
    good = h.pub(Odometry, 'reference')
    h.pub(Odometry, 'odom', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    other_ctx = make_context()
    other = Node('other_type', context=other_ctx)
    other.create_subscription(String, 'cmd_vel', lambda m: None, 10)
    try:
        _check_incompatible(h, good)
    finally:
        other.destroy_node()
        shutdown_context(other_ctx)


def _check_incompatible(h, good):
    from diagnostic_msgs.msg import DiagnosticArray
    diags = []
    h.probe.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
    h.wait_matched(good)
    found = []

    def both():
        found[:] = h.node.check_endpoints()
        return any('/probe' in f for f in found) and any('/other_type' in f for f in found)
    assert spin_until(h.executor, both, 10.0), found
    assert any(f.startswith('/odom: publisher /probe: QoS RELIABILITY') for f in found), found
    assert any(f.startswith('/cmd_vel: subscription /other_type: type std_msgs/msg/String')
               for f in found), found
    assert not any(f.startswith('/reference') for f in found), found

    def reported():
        for arr in diags:
            for st in arr.status:
                values = {kv.key: kv.value for kv in st.values}
                if st.name == '/kinematic_commander' and \
                        int(values.get('incompatible_endpoints', 0)) >= 2:
                    return True
        return False
    assert spin_until(h.executor, reported, 5.0)


def test_plant_odometry_after_known_wrenches(harness_factory):
    """The plant's odometry after known wrenches equals core.Plant stepped the same way."""
    h = harness_factory(PlantSimulatorNode, [('duration_s', 0.05)])
    w_pub = h.pub(WrenchStamped, 'cmd_wrench')
    h.sub(Odometry, 'odom')
    h.sub(Clock, '/clock')
    h.wait_matched(w_pub)
    values = P.defaults('plant_simulator')
    plant = Plant(P.plant_config(values), pose=values['initial_pose'],
                  twist=values['initial_twist'])
    wrenches = [(100.0, 5.0), (50.0, -2.0), (0.0, 0.0), (-30.0, 1.0), (10.0, 10.0)]
    for k, (f, n) in enumerate(wrenches):
        assert spin_until(h.executor, lambda: any(stamp_ns(m.header.stamp) == k * 10_000_000
                                                  for m in h.received['odom']))
        msg = WrenchStamped()
        msg.header.stamp = ns_to_stamp(k * 10_000_000)
        msg.wrench.force.x, msg.wrench.torque.z = f, n
        w_pub.publish(msg)
        plant.step((f, n), 0.01)
    assert spin_until(h.executor, lambda: h.node.done.done())
    assert spin_until(h.executor, lambda: any(stamp_ns(m.header.stamp) == 50_000_000
                                              for m in h.received['odom']))
    last = [m for m in h.received['odom'] if stamp_ns(m.header.stamp) == 50_000_000][-1]
    pose, twist = odom_to_tuple(last)
    x, y, yaw, v, w = plant.odometry()
    assert pose == pytest.approx((x, y, yaw), abs=TOL)
    assert twist == pytest.approx((v, w), abs=TOL)
    assert last.header.frame_id == 'odom' and last.child_frame_id == 'base_link'
    assert spin_until(h.executor, lambda: any(stamp_ns(m.clock) == 50_000_000
                                              for m in h.received['/clock']))


def test_reference_cart_follows_clock(harness_factory):
    """On each /clock tick the cart publishes the core ReferenceCart's pose at that time."""
    h = harness_factory(ReferenceCartNode, [('shape', 'figure_eight'), ('period_s', 20.0)])
    clock_pub = h.pub(Clock, '/clock')
    h.sub(Odometry, 'reference')
    h.sub(AccelStamped, 'reference/accel')
    h.wait_matched(clock_pub)
    values = P.defaults('reference_cart')
    values.update(shape='figure_eight', period_s=20.0)
    cart = ReferenceCart(P.reference_config(values))
    ticks = [0, 10_000_000, 20_000_000, 500_000_000, 2_000_000_000]
    for i, t in enumerate(ticks):
        clock_pub.publish(Clock(clock=ns_to_stamp(t)))
        assert spin_until(h.executor, lambda: len(h.received['reference']) > i)
    for msg, t in zip(h.received['reference'], ticks):
        pose, twist, accel = cart.advance(t * 1e-9)
        got_pose, got_twist = odom_to_tuple(msg)
        assert stamp_ns(msg.header.stamp) == t
        assert got_pose == pytest.approx(pose, abs=1e-12)
        assert got_twist == pytest.approx(twist, abs=1e-12)
    assert spin_until(h.executor, lambda: len(h.received['reference/accel']) == len(ticks))
    acc = [a for a in h.received['reference/accel'] if stamp_ns(a.header.stamp) == ticks[-1]][0]
    assert acc.accel.angular.z == pytest.approx(cart.profile(2.0)[3], abs=1e-12)


@pytest.mark.parametrize('node_cls,name,value', [
    (PlantSimulatorNode, 'mass', -1.0),
    (PlantSimulatorNode, 'friction.viscous', [1.0]),
    (PlantSimulatorNode, 'mode', 'hover'),
    (DynamicControllerNode, 'k4', [60.0, -1.0]),
    (DynamicControllerNode, 'mu_init', [5000.0, 0.0, 0.0, 0.0]),
    (DynamicControllerNode, 'eps', 0.0),
    (KinematicCommanderNode, 'k1', math.nan),
    (KinematicCommanderNode, 'linear.x.max_velocity', 'fast'),
    (ReferenceCartNode, 'shape', 'triangle'),
])
def test_runtime_parameter_rejection(harness_factory, node_cls, name, value):
    """A bad value is refused with a reason naming the parameter; the old value stays."""
    h = harness_factory(node_cls)
    before = h.node.get_parameter(name).value
    try:
        result = h.node.set_parameters([Parameter(name, value=value)])[0]
    except Exception as e:  # rclpy refuses some values itself (type or range)
        reason = str(e)
    else:
        assert not result.successful
        reason = result.reason
    assert name in reason or 'range' in reason or 'type' in reason
    after = h.node.get_parameter(name).value
    assert list(after) == list(before) if isinstance(before, (list, tuple)) or \
        hasattr(before, 'tolist') else after == before


def test_runtime_parameter_change_is_applied(harness_factory):
    """An accepted gain change reaches the core."""
    h = harness_factory(KinematicCommanderNode)
    assert h.node.set_parameters([Parameter('k1', value=3.0)])[0].successful
    assert h.node.gains.k1 == 3.0


@pytest.mark.parametrize('node', ['plant_simulator', 'dynamic_controller',
                                  'kinematic_commander', 'reference_cart'])
def test_startup_with_invalid_parameter_file_exits_nonzero(tmp_path, node):
    """An invalid parameter file: exit status 2 and one line naming the parameter."""
    bad = {'plant_simulator': 'mass: -5.0', 'dynamic_controller': 'sigma: -1.0',
           'kinematic_commander': 'k1: -1.0', 'reference_cart': 'period_s: -3.0'}[node]
    path = tmp_path / 'bad.yaml'
    path.write_text(f'{node}:\n  ros__parameters:\n    {bad}\n')
    proc = subprocess.run([sys.executable, '-m', f'mobile_robot_control.nodes.{node}',
                           '--ros-args', '--params-file', str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert bad.split(':')[0] in lines[0]
    assert 'Traceback' not in proc.stderr


@pytest.mark.parametrize('scenario', sorted(f for f in os.listdir(CONFIG) if f.endswith('.yaml')))
def test_every_config_file_starts_each_node(ros_context, scenario):
    """
    Each shipped scenario starts each node with the values the offline loader reads.

    The node gets the file as a user gives it (``--params-file``, parsed by rcl), declares
    and checks every parameter, and ends up with what ``load_scenario`` reads for it.
    """
    from mobile_robot_control.core.scenario import load_scenario
    path = os.path.join(CONFIG, scenario)
    expected = load_scenario(path).values
    for name, node_cls in NODE_CLASSES.items():
        node = node_cls(context=ros_context, cli_args=['--ros-args', '--params-file', path])
        try:
            assert node.params.values == expected[name], (scenario, name)
        finally:
            node.destroy_node()
