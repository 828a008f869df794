# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ros2_control effort path: wheel efforts instead of the wrench.

The controller publishes ``Bbar_o^-1 taubar`` as a ``std_msgs/Float64MultiArray`` in the
``effort_joints`` order (what a ``JointGroupEffortController`` takes); the plant takes it as
a gz_ros2_control robot would and maps it back through ``Bbar``. An effort command has no
header: the controller writes the stamp it answers into the array's layout, which a
JointGroupEffortController ignores and the lockstep plant uses to match it to its step, as
it does with a wrench's header. The lockstep loop over the effort path equals the offline
simulator, hence the wrench loop (``test_nodes_equivalence.py``), to 1e-9 on every
published number (measured: the same bits in pose, 3e-17 in twist); the joint order is
reversed here, so that a mix-up of the wheels would show.
"""

import os
import subprocess
import sys
import time

import numpy as np
import pytest
from geometry_msgs.msg import AccelStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from conftest import CONFIG
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.nodes.bringup import Loop
from mobile_robot_control.nodes.conversions import fill_odom, ns_to_stamp
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.effort import effort_stamp_ns, EffortInterface
from mobile_robot_control.nodes.executor import make_executor
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from ros_helpers import spin_until, unique
from ros_loop import Collector

pytestmark = pytest.mark.ros

TOL = 1e-9
DURATION = 5.0
WEAK_MOTORS = 10.0   # N m per wheel
EFFORT_TOPIC = 'effort_controller/commands'
LEFT_FIRST = ['left_wheel_joint', 'right_wheel_joint']  # the JointGroupEffortController's order


class EffortCollector(Collector):
    """The loop's outputs, the effort commands and the plant's joint states, by stamp."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.efforts, self.joints = {}, {}
        self.effort_messages = 0
        self.subs[EFFORT_TOPIC] = self.create_subscription(
            Float64MultiArray, EFFORT_TOPIC, self._effort, self.qos)
        self.subs['joint_states'] = self.create_subscription(
            JointState, 'joint_states', self._joints, self.qos)

    def _effort(self, m):
        # the stamp the controller answered, from the layout (a re-sent one: the same data)
        self.efforts[effort_stamp_ns(m)] = tuple(m.data)
        self.effort_messages += 1

    def _joints(self, m):
        self.joints[m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec] = \
            (tuple(m.name), tuple(m.effort))


def _check_against_offline(collector, result, efforts_reversed=True):
    t_ns = np.round(result.t * 1e9).astype(np.int64)
    stamps, odom = collector.series('odom')
    assert np.array_equal(stamps, t_ns), 'one odometry per control period, t = 0 .. duration'
    np.testing.assert_allclose(odom[:, :3], result.pose, atol=TOL, rtol=0)
    np.testing.assert_allclose(odom[:, 3:], result.twist, atol=TOL, rtol=0)
    es, efforts = collector.series('efforts')
    # one effort for each step taken; the answer to the final state may come or not (the
    # plant has finished: a race with the end of the test)
    assert np.array_equal(es[:len(t_ns) - 1], t_ns[:-1]), 'one effort for each step taken'
    assert len(es) in (len(t_ns) - 1, len(t_ns)), 'and perhaps one for the final state'
    if efforts_reversed:
        efforts = efforts[:, ::-1]  # left first -> (right, left)
    np.testing.assert_allclose(efforts[:len(t_ns) - 1], result.wheel_torque[:len(t_ns) - 1],
                               atol=TOL, rtol=0)
    ss, state = collector.series('state')
    np.testing.assert_allclose(state[:, 2:6], result.mu_hat[:len(ss)], atol=TOL, rtol=0)
    cs, cmd = collector.series('cmd')
    np.testing.assert_allclose(cmd, result.v_c[:len(cs)], atol=TOL, rtol=0)
    # joint_states as joint_state_broadcaster: names, and the torque applied over the step
    names, applied = collector.joints[int(t_ns[-1])]
    assert names == ('right_wheel_joint', 'left_wheel_joint')
    np.testing.assert_allclose(applied, result.wheel_torque[-2], atol=TOL, rtol=0)
    return float(np.max(np.abs(odom[:, :3] - result.pose)))


@pytest.mark.slow
@pytest.mark.parametrize('plant_interface, resend', [('effort', False), ('both', False),
                                                     ('effort', True)])
def test_lockstep_effort_loop_equals_offline_simulation(plant_interface, resend):
    """
    Controller on both interfaces, plant on efforts or either (left first): 1e-9.

    ``resend``: the plant re-sends its state every 5 ms besides, as it does for a late
    command, so that re-sent effort commands arrive after their step: they must not move it.
    """
    path = os.path.join(CONFIG, 'uncertain.yaml')
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', path], context=ctx)
    # the nodes' own default executor: the loop equals the offline one on either
    # (test_nodes_equivalence.py), and runs faster on this one
    executor = make_executor('events', context=ctx)
    # 10 N m motors: the shipped 20 N m are not reached within the envelope's start
    effort = {'command_interface': 'both', 'effort_joints': LEFT_FIRST,
              'wheel_torque_limit': WEAK_MOTORS}
    try:
        collector = EffortCollector(context=ctx)
        executor.add_node(collector)
        plant = dict(effort, command_interface=plant_interface)
        loop = Loop(executor, duration_s=DURATION, context=ctx,
                    overrides={'dynamic_controller': effort, 'plant_simulator': plant})
        if resend:
            def resend_state():
                if loop.plant.started and not loop.plant.done.done():
                    loop.plant._send(time.monotonic_ns(), first=False)
            collector.create_timer(0.005, resend_state)
        expected = {'effort': [EFFORT_TOPIC], 'both': ['cmd_wrench', EFFORT_TOPIC]}
        assert loop.plant.input_topics == expected[plant_interface]
        assert spin_until(executor, lambda: loop.plant.done.done(), 240.0)
        n = int(round(DURATION * 100))
        spin_until(executor, lambda: len(collector.efforts) >= n and len(collector.odom) > n
                   and len(collector.joints) > n, 5.0)
        assert not loop.plant.drops.counts and loop.plant.timeouts == 0
        if resend:
            assert collector.effort_messages > len(collector.efforts), 're-sent commands'
        loop.destroy()
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
    scenario = load_scenario(path).with_values(
        'dynamic_controller', wheel_torque_limit=WEAK_MOTORS).with_values(
        'plant_simulator', wheel_torque_limit=WEAK_MOTORS)
    result = simulate(scenario, DURATION)
    assert np.max(result.mu_hat) > 0.0 and np.max(result.torque_demand) > 1.0, \
        'the adaptation and the torque limit are exercised'
    _check_against_offline(collector, result)
    # the controller's wrench, which the plant did not take, is the offline one too
    ws, wrench = collector.series('wrench')
    np.testing.assert_allclose(wrench, result.wrench[:len(ws)], atol=TOL, rtol=0)


@pytest.mark.slow
@pytest.mark.timeout(400)   # four node processes stepping in lockstep: minutes on a busy machine
def test_effort_loop_as_processes_equals_offline_simulation(ros_context):
    """Controller and plant as separate processes on the effort path only: the same numbers."""
    path = os.path.join(CONFIG, 'uncertain.yaml')
    duration = 3.0
    executor = SingleThreadedExecutor(context=ros_context)
    # a namespace of its own: no node of another test in this ROS domain can count as one of
    # the plant's three odometry subscribers (it would start before the collector hears it)
    ns = '/' + unique('effort_processes')
    collector = EffortCollector(context=ros_context, namespace=ns, keep_all=True)
    executor.add_node(collector)
    effort = ['-p', 'command_interface:=effort', '-p',
              'effort_joints:=[left_wheel_joint, right_wheel_joint]', '-r', f'__ns:={ns}']
    procs = []
    try:
        for node, extra in (('reference_cart', []), ('kinematic_commander', []),
                            ('dynamic_controller', effort)):
            procs.append(subprocess.Popen(
                [sys.executable, '-m', f'mobile_robot_control.nodes.{node}',
                 '--ros-args', '--params-file', path, '-r', f'__ns:={ns}', *extra]))
        assert spin_until(executor, lambda: collector.matched(
            'reference', 'cmd_vel', EFFORT_TOPIC, 'controller_state'), 60.0)
        assert collector.subs['cmd_wrench'].get_publisher_count() == 0, 'efforts only'
        plant = subprocess.Popen(
            [sys.executable, '-m', 'mobile_robot_control.nodes.plant_simulator',
             '--ros-args', '--params-file', path, '-p', f'duration_s:={duration}',
             '-p', 'start_min_subscribers:=3', *effort])
        procs.append(plant)
        n = int(round(duration * 100))
        assert spin_until(executor, lambda: len(collector.odom) > n, 120.0)
        assert plant.wait(timeout=30) == 0, 'the plant exits 0 at its duration'
        spin_until(executor, lambda: len(collector.efforts) >= n and len(collector.joints) > n,
                   5.0)
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            p.wait(timeout=10)
        collector.destroy_node()
        executor.shutdown()
    _check_against_offline(collector, simulate(load_scenario(path), duration))


class _Probe:
    def __init__(self, ctx, node):
        self.node = node
        self.probe = Node('effort_probe', context=ctx)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(node)
        self.executor.add_node(self.probe)

    def close(self):
        self.node.destroy_node()
        self.probe.destroy_node()
        self.executor.shutdown()


def test_plant_takes_efforts_in_the_joint_order(ros_context):
    """A real-time plant on efforts: the joint order maps them to the right wheels."""
    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('time_mode', value='realtime'), Parameter('control_rate_hz', value=50.0),
        Parameter('command_interface', value='effort'), Parameter('cmd_timeout_s', value=0.0),
        Parameter('effort_joints', value=LEFT_FIRST)])
    h = _Probe(ros_context, plant)
    joints = []
    h.probe.create_subscription(JointState, 'joint_states', joints.append, LOOP_QOS)
    pub = h.probe.create_publisher(Float64MultiArray, EFFORT_TOPIC, LOOP_QOS)
    try:
        assert spin_until(h.executor, lambda: pub.get_subscription_count() > 0, 10.0)
        pub.publish(Float64MultiArray(data=[1.0, 2.0, 3.0]))  # three efforts, two joints
        assert spin_until(h.executor, lambda: plant.drops.counts, 10.0)
        assert plant.drops.counts == {f'{EFFORT_TOPIC}: 3 efforts for 2 joints': 1}
        pub.publish(Float64MultiArray(data=[-1.5, 2.5]))  # left, right

        def applied():
            return joints and tuple(joints[-1].effort) == pytest.approx((2.5, -1.5))
        assert spin_until(h.executor, applied, 10.0)
        assert list(joints[-1].name) == ['right_wheel_joint', 'left_wheel_joint']
        assert plant.drops.accepted[EFFORT_TOPIC] == 1
        # the right wheel pushes forward, the left back: the robot turns left
        assert spin_until(h.executor, lambda: plant.plant.odometry()[4] > 0.0, 10.0)
    finally:
        h.close()


def test_a_realtime_controllers_first_answers_are_not_stamped_before_its_zeros(ros_context):
    """
    Zeros before any odometry are stamped as the oldest odometry it would still act on.

    A plant drops a command whose stamp goes backwards (CI: a real-time loop's plant dropped
    one at its start, the loop's only warning). The first odometry was sampled before the
    last of the zeros went out: stamped with their sending time, they were newer than its
    answers. Stamped ``cmd_vel_timeout`` (0.5 s) before it, they are older than any odometry
    the controller acts on.
    """
    ctrl = DynamicControllerNode(context=ros_context, parameter_overrides=[
        Parameter('time_mode', value='realtime'), Parameter('control_rate_hz', value=50.0)])
    h = _Probe(ros_context, ctrl)
    got = []   # (receive time, stamp) [ns]
    h.probe.create_subscription(
        WrenchStamped, 'cmd_wrench', lambda m: got.append(
            (time.time_ns(), m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec)),
        LOOP_QOS)
    cmd, _, odom = pubs = _inputs(h)
    try:
        assert spin_until(h.executor, lambda: len(got) >= 2
                          and all(p.get_subscription_count() for p in pubs), 10.0)
        old = got[-1][0] - 10_000_000   # sampled 10 ms before the last zero arrived
        stamp = ns_to_stamp(old)
        odom.publish(fill_odom(Odometry(), stamp, (0.0, 0.0, 0.0), (0.0, 0.0), 'odom',
                               'base_link'))
        assert spin_until(h.executor, lambda: 'odom' in ctrl.latest, 10.0)
        m = TwistStamped()
        m.header.stamp, m.header.frame_id = stamp, 'base_link'
        m.twist.linear.x = 0.5
        cmd.publish(m)
        assert spin_until(h.executor, lambda: ctrl.last_step_ns is not None, 10.0)
        n = len(got)
        assert spin_until(h.executor, lambda: len(got) >= n + 2, 10.0), 'the answers came'
        stamps = [t for _, t in got]
        assert all(b >= a for a, b in zip(stamps, stamps[1:])), \
            [(b - a) * 1e-6 for a, b in zip(stamps, stamps[1:])]
        assert ctrl.last_step_ns == old and old in stamps, 'answered with its stamp'
        assert all(r - t == pytest.approx(0.5e9, abs=0.1e9) for r, t in got[:2]), \
            'the zeros: 0.5 s before they were sent'
    finally:
        h.close()


def _inputs(h):
    return (h.probe.create_publisher(TwistStamped, 'cmd_vel', LOOP_QOS),
            h.probe.create_publisher(AccelStamped, 'cmd_accel', LOOP_QOS),
            h.probe.create_publisher(Odometry, 'odom', LOOP_QOS))


def _send_step(pubs, stamp_ns):
    cmd, accel, odom = pubs
    stamp = ns_to_stamp(stamp_ns)
    m = TwistStamped()
    m.header.stamp, m.header.frame_id = stamp, 'base_link'
    m.twist.linear.x = 0.5
    cmd.publish(m)
    a = AccelStamped()
    a.header.stamp, a.header.frame_id = stamp, 'base_link'
    accel.publish(a)
    odom.publish(fill_odom(Odometry(), stamp, (0.0, 0.0, 0.0), (0.0, 0.0), 'odom', 'base_link'))


def test_lockstep_controller_stamps_its_effort_commands(ros_context):
    """Each effort command carries the stamp it answers; a repeated stamp repeats both."""
    ctrl = DynamicControllerNode(context=ros_context, parameter_overrides=[
        Parameter('command_interface', value='both')])
    h = _Probe(ros_context, ctrl)
    efforts, wrenches = [], []
    h.probe.create_subscription(WrenchStamped, 'cmd_wrench', wrenches.append, LOOP_QOS)
    effort_sub = h.probe.create_subscription(Float64MultiArray, EFFORT_TOPIC, efforts.append,
                                             LOOP_QOS)
    pubs = _inputs(h)
    try:
        assert spin_until(h.executor, lambda: all(p.get_subscription_count() for p in pubs)
                          and effort_sub.get_publisher_count() > 0, 10.0)
        _send_step(pubs, 0)
        assert spin_until(h.executor, lambda: efforts and wrenches, 10.0)
        _send_step(pubs, 0)  # the plant re-sent its state
        _send_step(pubs, 10_000_000)
        assert spin_until(h.executor, lambda: len(wrenches) == 3 and len(efforts) == 3, 10.0)
        assert [effort_stamp_ns(m) for m in efforts] == [0, 0, 10_000_000]
        assert efforts[0].data == efforts[1].data, 'a re-sent step: the same command'
        assert efforts[0].layout.dim[0].size == 2
        w = wrenches[0].wrench
        assert tuple(efforts[0].data) == pytest.approx(
            wheel_torques(w.force.x, w.torque.z, 0.165, 0.28), rel=1e-15)  # right, left
    finally:
        h.close()


def test_lockstep_plant_matches_effort_commands_to_its_steps(ros_context):
    """A command for the current step moves it on; a re-sent or early one does not."""
    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('command_interface', value='effort'),
        Parameter('start_min_subscribers', value=0)])
    h = _Probe(ros_context, plant)
    pub = h.probe.create_publisher(Float64MultiArray, EFFORT_TOPIC, LOOP_QOS)
    odom = []
    h.probe.create_subscription(Odometry, 'odom', odom.append, LOOP_QOS)
    efforts = EffortInterface({'effort_topic': EFFORT_TOPIC,
                               'right_wheel_names': ['right_wheel_joint'],
                               'left_wheel_names': ['left_wheel_joint'],
                               'effort_joints': ['right_wheel_joint', 'left_wheel_joint']})
    try:
        assert spin_until(h.executor, lambda: plant.started
                          and pub.get_subscription_count() > 0, 10.0)
        pub.publish(efforts.message(1.0, 1.0, 0))
        assert spin_until(h.executor, lambda: plant.k == 1, 10.0)
        pub.publish(efforts.message(1.0, 1.0, 0))  # re-sent: a step already taken
        pub.publish(efforts.message(1.0, 1.0, 20_000_000))  # ahead of the simulation
        assert spin_until(h.executor, lambda: plant.drops.counts, 10.0)
        assert plant.drops.counts == {f'{EFFORT_TOPIC}: stamp ahead of the simulation': 1}
        pub.publish(Float64MultiArray(data=[1.0, 1.0]))  # no stamp: the answer to t = 10 ms
        assert spin_until(h.executor, lambda: plant.k == 2, 10.0)
        spin_until(h.executor, lambda: False, 0.2)
        assert plant.k == 2 and plant.drops.accepted[EFFORT_TOPIC] == 3
        assert plant.plant.odometry()[3] > 0.0, 'both wheels pushed forward'
    finally:
        h.close()


def test_effort_interface_endpoints_and_bad_joint_orders(ros_context):
    """Effort only: no cmd_wrench at all; a joint order that misses a wheel is refused."""
    ctrl = DynamicControllerNode(context=ros_context, parameter_overrides=[
        Parameter('command_interface', value='effort'),
        Parameter('effort_topic', value='wheels_controller/commands')])
    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('command_interface', value='effort'),
        Parameter('effort_topic', value='wheels_controller/commands')])
    try:
        pubs = {p.topic_name: p.msg_type for p in ctrl.publishers}
        subs = {s.topic_name: s.msg_type for s in plant.subscriptions}
        assert pubs['/wheels_controller/commands'] is Float64MultiArray
        assert subs['/wheels_controller/commands'] is Float64MultiArray
        assert '/cmd_wrench' not in pubs and '/cmd_wrench' not in subs
    finally:
        ctrl.destroy_node()
        plant.destroy_node()
    for cls in (DynamicControllerNode, PlantSimulatorNode):
        for name, value, match in (
                ('effort_joints', ['right_wheel_joint', 'caster_joint'], 'effort_joints'),
                ('effort_topic', 'no spaces allowed', 'effort_topic')):
            with pytest.raises(ParameterError, match=match):
                cls(context=ros_context, parameter_overrides=[
                    Parameter('command_interface', value='effort'),
                    Parameter(name, value=value)])
    # a wrench-only node has neither the effort topic nor its checks
    ctrl = DynamicControllerNode(context=ros_context)
    try:
        assert ctrl.pub_effort is None and ctrl.pub_wrench is not None
    finally:
        ctrl.destroy_node()
