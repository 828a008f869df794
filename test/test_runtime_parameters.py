# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Parameters that mean what they say at run time.

* every start-up parameter of every loop node is read-only in its descriptor, and a change
  is refused, through the node and through its parameter service, with the reason
  ``set at start-up; restart the node``;
* a change the plant accepts takes effect at the next step without re-seeding its noise or
  moving the robot: the odometry equals a core ``Plant`` changed at the same step;
* the controller keeps ``mu_hat`` across a gain change and refuses a switch to or from
  ``kinematic`` once it runs; the reference cart keeps its teleop command across a change
  and refuses to re-plan a waypoints path;
* the control rate: a controller whose ``control_rate_hz`` is not the plant's (the period of
  the odometry stamps) says so once and reports ``control_rate_mismatch`` (ERROR) on
  ``/diagnostics``, in lockstep and in real time; in lockstep it publishes no wrench.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, Twist, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from ros_helpers import spin_until
from mobile_robot_control.core import params as P
from mobile_robot_control.core.model import Plant
from mobile_robot_control.core.spec import NameListSpec, NODE_SPECS
from mobile_robot_control.nodes.conversions import fill_odom, ns_to_stamp, odom_to_tuple, \
    stamp_ns
from mobile_robot_control.nodes.diagnostics import status_values
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.parameters import STARTUP_ONLY
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
pytestmark = pytest.mark.ros

NODES = {'reference_cart': ReferenceCartNode, 'kinematic_commander': KinematicCommanderNode,
         'dynamic_controller': DynamicControllerNode, 'plant_simulator': PlantSimulatorNode}
# what the issue found accepted at run time and not applied, or applied wrongly
MUST_BE_STARTUP = {'time_mode', 'control_rate_hz', 'mode', 'initial_pose', 'initial_twist',
                   'disturbance.seed', 'mu_init', 'reference_accel_required', 'teleop_stamped'}
TOL = 1e-12


class Bench:
    """The node under test and a probe node on one executor; both destroyed by close()."""

    def __init__(self, ctx, node):
        self.node = node
        self.probe = Node('probe', context=ctx)
        self.executor = SingleThreadedExecutor(context=ctx)
        for n in (node, self.probe):
            self.executor.add_node(n)
        self.diags = []
        self.probe.create_subscription(DiagnosticArray, '/diagnostics', self.diags.append, 10)

    def matched(self, *pubs):
        """Wait until every probe publisher has a subscription (bounded)."""
        assert spin_until(self.executor, lambda: all(p.get_subscription_count() > 0 for p in pubs))

    def status(self, predicate):
        """Return the first of the node's ``/diagnostics`` statuses that satisfies it."""
        name = self.node.get_fully_qualified_name()
        for arr in self.diags:
            for st in arr.status:
                if st.name == name and predicate(st):
                    return st
        return None

    def close(self):
        """Destroy both nodes and the executor."""
        self.node.destroy_node()
        self.probe.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def bench(ros_context):
    made = []

    def make(node_cls, overrides=()):
        b = Bench(ros_context, node_cls(context=ros_context, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides]))
        made.append(b)
        return b
    yield make
    for b in made:
        b.close()


def test_the_spec_marks_the_start_up_parameters():
    """What the issue found mis-applied at run time is a start-up parameter everywhere."""
    for node, specs in NODE_SPECS.items():
        for s in specs:
            if s.name in MUST_BE_STARTUP:
                assert s.read_only, f'{node}.{s.name}'


@pytest.mark.parametrize('node_name', sorted(NODES))
def test_start_up_parameters_are_refused_with_the_reason(ros_context, node_name):
    """Each read-only parameter: refused by set_parameters and atomically, value unchanged."""
    node = NODES[node_name](context=ros_context)
    try:
        startup = [s for s in NODE_SPECS[node_name] if s.read_only]
        assert startup, node_name
        for s in startup:
            assert node.describe_parameter(s.name).read_only, s.name
            assert STARTUP_ONLY in node.describe_parameter(s.name).additional_constraints
            before = node.params.values[s.name]
            # a list of names is declared by type: an empty one has no ROS value to set again
            value = ['name'] if isinstance(s, NameListSpec) else s.default
            for result in (node.set_parameters([Parameter(s.name, value=value)])[0],
                           node.set_parameters_atomically([Parameter(s.name, value=value)])):
                assert not result.successful, s.name
                assert result.reason == f"'{s.name}' is read-only: {STARTUP_ONLY}"
            assert node.params.values[s.name] == before, s.name
        # a change that may happen at run time still does
        changeable = next(s for s in NODE_SPECS[node_name] if not s.read_only)
        assert node.set_parameters([Parameter(changeable.name,
                                              value=changeable.default)])[0].successful
    finally:
        node.destroy_node()


def test_the_parameter_service_gives_the_reason(bench):
    """Through /plant_simulator/set_parameters (what ``ros2 param set`` calls)."""
    b = bench(PlantSimulatorNode)
    client = AsyncParameterClient(b.probe, 'plant_simulator')
    assert client.wait_for_services(timeout_sec=10.0)
    future = client.set_parameters([Parameter('mode', value='kinematic'),
                                    Parameter('mass', value=60.0)])
    assert spin_until(b.executor, future.done)
    refused, accepted = future.result().results
    assert not refused.successful and refused.reason == f"'mode' is read-only: {STARTUP_ONLY}"
    assert accepted.successful
    assert b.node.plant.config.mode == 'dynamic' and b.node.plant.config.robot.mass == 60.0


def _wrench(stamp, f, n):
    w = WrenchStamped()
    w.header.stamp = ns_to_stamp(stamp)
    w.header.frame_id = 'base_link'
    w.wrench.force.x, w.wrench.torque.z = f, n
    return w


def test_plant_change_takes_effect_at_once_without_reseeding(bench):
    """
    A change between two steps of a noisy plant acts on the next step, nothing else.

    Mass, friction and ``com_offset`` change between steps 2 and 3: the odometry after five
    steps equals a core Plant given the same change at the same step, its noise stream going
    on (a re-seeded or rebuilt plant would differ).
    """
    start = [('duration_s', 0.05), ('disturbance.noise_bound', [20.0, 2.0]),
             ('disturbance.seed', 7), ('initial_pose', [0.3, -0.2, 0.1])]
    b = bench(PlantSimulatorNode, start)
    w_pub = b.probe.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
    odoms = []
    b.probe.create_subscription(Odometry, 'odom', odoms.append, LOOP_QOS)
    b.matched(w_pub)
    values = P.defaults('plant_simulator')
    values.update(dict(start))
    core = Plant(P.plant_config(values), pose=values['initial_pose'])
    change = {'mass': 80.0, 'friction.viscous': [8.0, 1.5], 'com_offset': 0.2}
    wrenches = [(100.0, 5.0), (50.0, -2.0), (20.0, 4.0), (-30.0, 1.0), (10.0, 10.0)]
    for k, (f, n) in enumerate(wrenches):
        stamp = k * 10_000_000
        assert spin_until(b.executor,
                          lambda: any(stamp_ns(m.header.stamp) == stamp for m in odoms))
        if k == 2:
            pose_before = odom_to_tuple(odoms[-1])[0]
            result = b.node.set_parameters_atomically([Parameter(name, value=v)
                                                       for name, v in change.items()])
            assert result.successful, result.reason
            values.update(change)
            core.set_config(P.plant_config(values))
            assert core.odometry()[:3] == pytest.approx(pose_before, abs=TOL), \
                'a new com_offset does not move base_link'
        w_pub.publish(_wrench(stamp, f, n))
        core.step((f, n), 0.01)
    assert spin_until(b.executor,
                      lambda: any(stamp_ns(m.header.stamp) == 50_000_000 for m in odoms))
    last = [m for m in odoms if stamp_ns(m.header.stamp) == 50_000_000][-1]
    pose, twist = odom_to_tuple(last)
    x, y, yaw, v, w = core.odometry()
    assert pose == pytest.approx((x, y, yaw), abs=TOL)
    assert twist == pytest.approx((v, w), abs=TOL)
    reseeded = Plant(P.plant_config(values), pose=values['initial_pose'])
    for f, n in wrenches:
        reseeded.step((f, n), 0.01)
    assert abs(reseeded.odometry()[3] - v) > 1e-9, 'the noise matters in this test'


def test_controller_gain_change_keeps_mu_hat_and_refuses_kinematic(bench):
    """k4 and sigma change at once, mu_hat stays; robust_adaptive -> kinematic is refused."""
    b = bench(DynamicControllerNode)
    pubs = (b.probe.create_publisher(TwistStamped, 'cmd_vel', LOOP_QOS),
            b.probe.create_publisher(AccelStamped, 'cmd_accel', LOOP_QOS),
            b.probe.create_publisher(Odometry, 'odom', LOOP_QOS))
    wrenches = []
    b.probe.create_subscription(WrenchStamped, 'cmd_wrench', wrenches.append, LOOP_QOS)
    b.matched(*pubs)
    cmd_pub, acc_pub, odom_pub = pubs
    for k in range(3):
        c = TwistStamped()
        c.header.stamp = ns_to_stamp(k * 10_000_000)
        c.header.frame_id = 'base_link'
        c.twist.linear.x = 0.5
        a = AccelStamped()
        a.header = c.header
        odom_pub.publish(fill_odom(Odometry(), c.header.stamp, (0.0, 0.0, 0.0), (0.1, 0.0),
                                   'odom', 'base_link'))
        acc_pub.publish(a)
        cmd_pub.publish(c)
        assert spin_until(b.executor, lambda: len(wrenches) > k)
    mu = b.node.controller.mu_hat
    assert any(m > 0.0 for m in mu), 'adapted'
    assert b.node.set_parameters([Parameter('k4', value=[80.0, 70.0]),
                                  Parameter('sigma', value=0.01)])[1].successful
    assert b.node.controller.mu_hat == mu, 'a gain change keeps the adaptive state'
    assert b.node.controller.config.gains.k4 == (80.0, 70.0)
    result = b.node.set_parameters([Parameter('controller', value='kinematic')])[0]
    assert not result.successful and STARTUP_ONLY in result.reason
    assert b.node.get_parameter('controller').value == 'robust_adaptive'
    assert b.node.set_parameters([Parameter('controller',
                                            value='computed_torque')])[0].successful


def test_cart_keeps_its_teleop_command_and_its_waypoint_plan(bench):
    """A run-time change keeps the teleop velocity; a waypoints path refuses a new v_r."""
    b = bench(ReferenceCartNode, [('shape', 'teleop')])
    pub = b.probe.create_publisher(Twist, 'reference/cmd_vel', LOOP_QOS)
    b.matched(pub)
    t = Twist()
    t.linear.x, t.angular.z = 0.4, -0.2
    pub.publish(t)
    assert spin_until(b.executor, lambda: b.node.cart.command == (0.4, -0.2))
    assert b.node.set_parameters([Parameter('teleop_timeout_s', value=2.0),
                                  Parameter('child_frame_id', value='cart')])[1].successful
    assert b.node.cart.command == (0.4, -0.2), 'the teleop command survives a change'
    wp = bench(ReferenceCartNode, [('shape', 'waypoints'),
                                   ('waypoints', [0.0, 0.0, 2.0, 0.0, 2.0, 2.0])]).node
    result = wp.set_parameters([Parameter('v_r', value=0.8)])[0]
    assert not result.successful and STARTUP_ONLY in result.reason
    for shape in ('circle', 'teleop'):
        assert not wp.set_parameters([Parameter('shape', value=shape)])[0].successful
    assert b.node.set_parameters([Parameter('shape', value='circle')])[0].successful
    assert not b.node.set_parameters([Parameter('shape', value='waypoints')])[0].successful


def _mismatch_reported(b):
    st = b.status(lambda s: 'control_rate_mismatch' in status_values(s))
    return st is not None and st.level == DiagnosticStatus.ERROR


@pytest.mark.parametrize('time_mode', ['lockstep', 'realtime'])
def test_controller_refuses_odometry_at_another_rate(bench, time_mode):
    """
    A 200 Hz controller fed odometry every 10 ms (a 100 Hz plant): reported once measured.

    Lockstep measures the first interval exactly, and then publishes nothing; real time
    measures the median of the last intervals, from 20 on, and goes on controlling.
    """
    b = bench(DynamicControllerNode, [('time_mode', time_mode), ('control_rate_hz', 200.0),
                                      ('cmd_vel_timeout', 0.0)])
    pubs = (b.probe.create_publisher(TwistStamped, 'cmd_vel', LOOP_QOS),
            b.probe.create_publisher(AccelStamped, 'cmd_accel', LOOP_QOS),
            b.probe.create_publisher(Odometry, 'odom', LOOP_QOS))
    wrenches = []
    b.probe.create_subscription(WrenchStamped, 'cmd_wrench', wrenches.append, LOOP_QOS)
    b.matched(*pubs)
    cmd_pub, acc_pub, odom_pub = pubs
    t0 = b.node.get_clock().now().nanoseconds - 1_000_000_000 if time_mode == 'realtime' \
        else 0
    steps = 2 if time_mode == 'lockstep' else 25
    for k in range(steps):
        stamp = t0 + k * 10_000_000
        odom_pub.publish(fill_odom(Odometry(), ns_to_stamp(stamp), (0.0, 0.0, 0.0), (0.1, 0.0),
                                   'odom', 'base_link'))
        assert spin_until(b.executor, lambda: b.node.latest.get('odom', (None,))[0] == stamp)
        c = TwistStamped()
        c.header.stamp = ns_to_stamp(stamp)
        c.header.frame_id = 'base_link'
        c.twist.linear.x = 0.5
        a = AccelStamped()
        a.header = c.header
        acc_pub.publish(a)
        cmd_pub.publish(c)
        if k == 0 or time_mode == 'realtime':
            # each step answered before the next odometry (in real time the controller keeps
            # the newest sample of each input: a later odometry must not overtake this one)
            assert spin_until(b.executor, lambda: any(stamp_ns(w.header.stamp) == stamp
                                                      for w in wrenches)), \
                'no period measured yet' if k == 0 else f'step {k} not answered'
    assert spin_until(b.executor, lambda: b.node.drops.accepted.get('cmd_vel', 0) == steps)
    assert b.node.rate_mismatch is not None and '10.000 ms' in b.node.rate_mismatch
    assert spin_until(b.executor, lambda: _mismatch_reported(b), 5.0)
    if time_mode == 'lockstep':
        assert len(wrenches) == 1, 'no wrench while the rates disagree'
    else:
        # every odometry answered, the later ones after the mismatch was measured too (the
        # effort path's zeros before the first one came are not answers)
        stamps = {t0 + k * 10_000_000 for k in range(steps)}
        assert stamps <= {stamp_ns(w.header.stamp) for w in wrenches}, 'reported, not refused'
