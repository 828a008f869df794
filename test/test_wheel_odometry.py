# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
wheel_odometry over DDS: the loop closed on the wheels' joint_states.

The plant publishes ``joint_states`` as joint_state_broadcaster does and its own pose on
``ground_truth/odom`` (remapped away from ``odom``); ``wheel_odometry`` turns the wheel
speeds into ``odom``, which the commander and the controller use; the controller drives the
plant through wheel efforts. That loop tracks like the loop on the plant's own odometry
(the offline simulator), and the wheel odometry equals the plant's pose to its integration
error (``test_core_wheels.py`` bounds it offline; measured here 2e-5 m after 5 s).
"""

import math
import os

import numpy as np
import pytest
from nav_msgs.msg import Odometry
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from conftest import CONFIG
from ros_helpers import spin_until, WarningLogger
from mobile_robot_control.core.model import wheel_speeds
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.nodes import tf
from mobile_robot_control.nodes.conversions import ns_to_stamp, odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.executor import make_executor
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from mobile_robot_control.nodes.wheel_odometry import WheelOdometryNode
from ros_loop import Collector

pytestmark = pytest.mark.ros

DURATION = 5.0
POSITION_TOL_M = 2e-4   # wheel odometry against the plant's pose (integration error)
YAW_TOL_RAD = 1e-4
TRACKING_TOL_M = 1e-3   # the loop on wheel odometry against the loop on the plant's pose


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


@pytest.mark.slow
def test_loop_closed_on_wheel_odometry_tracks_like_the_loop_on_the_plant_pose():
    path = os.path.join(CONFIG, 'uncertain.yaml')
    scenario = load_scenario(path)
    plant_values = scenario.values['plant_simulator']
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', path], context=ctx)
    # the nodes' own default executor: the loop equals the offline one on either
    # (test_nodes_equivalence.py), and runs faster on this one
    executor = make_executor('events', context=ctx)
    truth = {}
    nodes = []
    try:
        collector = Collector(context=ctx)

        def on_truth(m):
            pose, twist = odom_to_tuple(m)
            truth[stamp_ns(m.header.stamp)] = (*pose, *twist)
        collector.create_subscription(Odometry, 'ground_truth/odom', on_truth, LOOP_QOS)
        executor.add_node(collector)
        effort = Parameter('command_interface', value='effort')
        nodes = [
            ReferenceCartNode(context=ctx), KinematicCommanderNode(context=ctx),
            DynamicControllerNode(context=ctx, parameter_overrides=[effort]),
            WheelOdometryNode(context=ctx, parameter_overrides=[
                Parameter('initial_pose', value=plant_values['initial_pose']),
                Parameter('wheel_radius', value=plant_values['wheel_radius']),
                Parameter('wheel_separation', value=plant_values['wheel_separation'])]),
            PlantSimulatorNode(context=ctx, cli_args=['--ros-args', '-r',
                                                      'odom:=ground_truth/odom'],
                               parameter_overrides=[effort,
                                                    Parameter('duration_s', value=DURATION)]),
        ]
        for n in nodes:
            executor.add_node(n)
        plant = nodes[-1]
        assert spin_until(executor, lambda: plant.done.done(), 240.0), 'the run finished'
        n = int(round(DURATION * 100))
        spin_until(executor, lambda: len(collector.odom) > n and len(truth) > n, 5.0)
        assert plant.timeouts == 0
    finally:
        for node in nodes:
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
    stamps, odom = collector.series('odom')
    gt = np.array([truth[s] for s in stamps])
    assert len(stamps) == n + 1 and sorted(truth) == list(stamps)
    # the wheel odometry is the plant's pose up to its integration error
    pos_err = np.hypot(odom[:, 0] - gt[:, 0], odom[:, 1] - gt[:, 1])
    yaw_err = np.abs([_wrap(a - b) for a, b in zip(odom[:, 2], gt[:, 2])])
    assert pos_err.max() < POSITION_TOL_M and yaw_err.max() < YAW_TOL_RAD
    assert pos_err.max() > 0.0, 'a separate integration'
    np.testing.assert_allclose(odom[:, 3:], gt[:, 3:], atol=1e-12, rtol=0)
    # and the robot drives as on its own odometry (the offline loop)
    result = simulate(scenario, DURATION)
    drift = np.hypot(gt[:, 0] - result.pose[:, 0], gt[:, 1] - result.pose[:, 1])
    assert drift.max() < TRACKING_TOL_M
    es, err = collector.series('err')
    rms = np.sqrt(np.mean(err[:, :2] ** 2, axis=0))
    rms_offline = np.sqrt(np.mean(result.e[:len(es), :2] ** 2, axis=0))
    np.testing.assert_allclose(rms, rms_offline, rtol=0.01)


class _Probe:
    def __init__(self, ctx, node):
        self.node = node
        self.probe = Node('odometry_probe', context=ctx)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(node)
        self.executor.add_node(self.probe)
        self.odom = []
        self.probe.create_subscription(Odometry, 'odom', self.odom.append, LOOP_QOS)
        self.joints = self.probe.create_publisher(JointState, 'joint_states', LOOP_QOS)

    def ready(self):
        return spin_until(self.executor, lambda: self.joints.get_subscription_count() > 0
                          and self.node.pub_odom.get_subscription_count() > 0, 10.0)

    def send(self, t_ns, names, velocity, position=None):
        m = JointState(name=names, velocity=[float(v) for v in velocity])
        m.header.stamp = ns_to_stamp(t_ns)
        if position is not None:
            m.position = [float(p) for p in position]
        self.joints.publish(m)

    def close(self):
        self.node.destroy_node()
        self.probe.destroy_node()
        self.executor.shutdown()


def test_odometry_from_joint_states_with_other_joints(ros_context):
    """The wheels are picked by name; a repeated stamp is answered alike; bad ones dropped."""
    r, half_axle = 0.1, 0.25
    node = WheelOdometryNode(context=ros_context, parameter_overrides=[
        Parameter('wheel_radius', value=r), Parameter('wheel_separation', value=2.0 * half_axle),
        Parameter('enable_odom_tf', value=False)])
    h = _Probe(ros_context, node)
    names = ['caster_joint', 'left_wheel_joint', 'arm_joint', 'right_wheel_joint']
    right, left = wheel_speeds(0.5, 0.4, r, half_axle)
    try:
        assert h.ready()
        for k in range(3):
            h.send(k * 100_000_000, names, [9.0, left, -7.0, right])
        h.send(200_000_000, names, [9.0, left, -7.0, right])  # a lockstep re-send
        assert spin_until(h.executor, lambda: len(h.odom) == 4, 10.0)
        pose = [odom_to_tuple(m) for m in h.odom]
        assert pose[3] == pose[2], 'the same answer to a repeated stamp'
        (x, y, yaw), (v, w) = pose[2]
        # 0.2 s on an arc: yaw 0.08 rad, radius 1.25 m
        assert (v, w) == pytest.approx((0.5, 0.4), abs=1e-12)
        assert yaw == pytest.approx(0.08, abs=1e-12)
        assert (x, y) == pytest.approx((1.25 * math.sin(0.08), 1.25 * (1 - math.cos(0.08))),
                                       abs=1e-12)
        assert h.odom[0].header.frame_id == 'odom' and h.odom[0].child_frame_id == 'base_link'
        assert h.odom[2].header.stamp == ns_to_stamp(200_000_000)
        h.send(300_000_000, ['caster_joint'], [1.0])
        h.send(400_000_000, names, [])
        h.send(100_000_000, names, [0.0, 0.0, 0.0, 0.0])
        h.send(500_000_000, names, [0.0, math.nan, 0.0, 0.0])
        assert spin_until(h.executor, lambda: node.drops.total == 4, 10.0)
        assert set(node.drops.counts) == {
            'joint_states: no joint right_wheel_joint or left_wheel_joint',
            'joint_states: no velocity for each joint', 'joint_states: stamp went backwards',
            'joint_states: non-finite value'}
        assert len(h.odom) == 4
    finally:
        h.close()


def test_position_feedback_integrates_the_wheel_angles(ros_context):
    node = WheelOdometryNode(context=ros_context, parameter_overrides=[
        Parameter('position_feedback', value=True), Parameter('enable_odom_tf', value=False),
        Parameter('initial_pose', value=[1.0, 2.0, 0.0])])
    h = _Probe(ros_context, node)
    names = ['right_wheel_joint', 'left_wheel_joint']
    try:
        assert h.ready()
        h.send(0, names, [0.0, 0.0], [3.0, 3.0])
        h.send(10_000_000, names, [0.0, 0.0], [5.0, 5.0])  # 2 rad each: 0.33 m straight on
        assert spin_until(h.executor, lambda: len(h.odom) == 2, 10.0)
        (x, y, yaw), _ = odom_to_tuple(h.odom[1])
        assert (x, y, yaw) == pytest.approx((1.0 + 2.0 * 0.165, 2.0, 0.0), abs=1e-12)
    finally:
        h.close()


def test_tf_carries_the_odometry_pose(ros_context):
    """With tf2_msgs installed: odom -> base_link on /tf, the pose of odom."""
    tf_class = tf.tf_message_class()
    if tf_class is None:
        pytest.skip('tf2_msgs is not installed here: test_tf.py runs this test with '
                    '../shared/ros2-tools')
    node = WheelOdometryNode(context=ros_context)
    h = _Probe(ros_context, node)
    tfs = []
    h.probe.create_subscription(tf_class, '/tf', tfs.append, LOOP_QOS)
    names = ['right_wheel_joint', 'left_wheel_joint']
    try:
        assert h.ready() and spin_until(
            h.executor, lambda: node.tf_publisher.publisher.get_subscription_count() > 0, 10.0)
        h.send(0, names, [2.0, 1.0])
        h.send(50_000_000, names, [2.0, 1.0])
        assert spin_until(h.executor, lambda: len(tfs) == 2 and len(h.odom) == 2, 10.0)
        t = tfs[1].transforms[0]
        p = h.odom[1].pose.pose
        assert (t.header.frame_id, t.child_frame_id) == ('odom', 'base_link')
        assert t.header.stamp == h.odom[1].header.stamp
        assert (t.transform.translation.x, t.transform.translation.y) == \
            (p.position.x, p.position.y)
        assert t.transform.rotation == p.orientation and p.orientation.z != 0.0
    finally:
        h.close()


def test_without_tf2_msgs_the_node_says_so_once_and_publishes_odom(ros_context, monkeypatch):
    monkeypatch.setattr(tf, 'tf_message_class', lambda: None)
    logger = WarningLogger(rclpy.logging.get_logger('wheel_odometry'))
    monkeypatch.setattr(WheelOdometryNode, 'get_logger', lambda self: logger)
    node = WheelOdometryNode(context=ros_context)
    h = _Probe(ros_context, node)
    try:
        assert not node.tf_publisher.active
        assert all(p.topic_name != '/tf' for p in node.publishers)
        assert h.ready()
        for k in range(3):
            h.send(k * 10_000_000, ['right_wheel_joint', 'left_wheel_joint'], [1.0, 1.0])
        assert spin_until(h.executor, lambda: len(h.odom) == 3, 10.0)
        assert len(logger.warnings) == 1 and 'tf2_msgs' in logger.warnings[0]
    finally:
        h.close()
