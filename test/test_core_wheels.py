# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ros2_control view of the wheels, without ROS: effort order, diff-drive kinematics, odometry.

Wheel odometry integrates what the plant's wheels report; against the plant's own RK4 pose
it may differ only by its integration error, which these tests bound on the shipped
scenarios (measured: below 1e-4 m and 4e-5 rad after 20 s at 100 Hz).
"""

import math

import numpy as np
import pytest

from conftest import CONFIG
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import generalized_force, wheel_speeds, wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.core.wheels import (arc_step, body_twist, efforts_in_order,
                                              joint_permutation, wheel_torques_from_efforts,
                                              WheelOdometry)

R_L = ('right_wheel_joint', 'left_wheel_joint')


def test_joint_order_names_each_wheel_once():
    assert joint_permutation(R_L, list(R_L)) == (0, 1)
    assert joint_permutation(R_L, ['left_wheel_joint', 'right_wheel_joint']) == (1, 0)
    for bad in (['right_wheel_joint'], ['right_wheel_joint', 'right_wheel_joint'],
                ['right_wheel_joint', 'caster'], ['a', 'b', 'c']):
        with pytest.raises(ParameterError, match='effort_joints'):
            joint_permutation(R_L, bad)
    with pytest.raises(ParameterError, match='right_wheel_names'):
        joint_permutation(('w', 'w'), ['w', 'w'])


@pytest.mark.parametrize('order', [list(R_L), list(reversed(R_L))])
def test_efforts_round_trip_through_the_joint_order(order):
    perm = joint_permutation(R_L, order)
    data = efforts_in_order(3.0, -1.5, perm)
    assert data[order.index('right_wheel_joint')] == 3.0
    assert data[order.index('left_wheel_joint')] == -1.5
    assert wheel_torques_from_efforts(data, perm) == (3.0, -1.5)


def test_wheel_torques_through_bbar_and_back_are_the_wrench():
    """The effort path: taubar -> Bbar^-1 (controller) -> Bbar (plant) is the identity."""
    r, half_axle = 0.165, 0.28
    rng = np.random.default_rng(3)
    for force, torque in rng.uniform(-500.0, 500.0, (100, 2)):
        f, n = generalized_force(*wheel_torques(force, torque, r, half_axle), r, half_axle)
        assert f == pytest.approx(force, rel=1e-14, abs=1e-12)
        assert n == pytest.approx(torque, rel=1e-14, abs=1e-12)


def test_body_twist_inverts_wheel_speeds():
    for v, w in ((0.5, 0.125), (-1.0, 2.0), (0.0, -0.3)):
        got = body_twist(*wheel_speeds(v, w, 0.033, 0.08), 0.033, 0.08)
        assert got == pytest.approx((v, w), abs=1e-14)


def test_arc_step_is_exact_on_a_circle_and_a_line():
    radius, v = 4.0, 0.5
    w = v / radius
    x, y, th = 0.0, -radius, 0.0  # the circle about the origin, counter-clockwise
    dt = 0.37
    for _ in range(100):
        x, y, th = arc_step(x, y, th, v * dt, w * dt)
    assert math.hypot(x, y) == pytest.approx(radius, abs=1e-12)
    assert math.atan2(y, x) == pytest.approx(wrap(-math.pi / 2 + 100 * w * dt), abs=1e-12)
    assert arc_step(1.0, 2.0, math.pi / 2, 3.0, 0.0) == pytest.approx((1.0, 5.0, math.pi / 2))


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def test_odometry_of_a_constant_twist_is_exact():
    r, half_axle = 0.1, 0.3
    speeds = wheel_speeds(0.5, 0.25, r, half_axle)
    od = WheelOdometry(r, half_axle, pose0=(1.0, 0.0, math.pi / 2))
    for k in range(201):
        od.update(k * 10_000_000, speeds)
    # 2 s at 0.5 m/s, 0.25 rad/s: a 0.5 rad arc of radius 2 about (-1, 0)
    x, y, th = od.pose
    assert (x, y) == pytest.approx((-1.0 + 2.0 * math.cos(0.5), 2.0 * math.sin(0.5)), abs=1e-12)
    assert th == pytest.approx(math.pi / 2 + 0.5, abs=1e-12)
    assert od.twist == pytest.approx((0.5, 0.25), abs=1e-14)


def test_a_repeated_stamp_changes_nothing_and_an_older_one_is_refused():
    od = WheelOdometry(0.1, 0.3)
    assert od.update(0, (1.0, 1.0))
    assert od.update(10_000_000, (1.0, 1.0))
    pose = od.pose
    assert not od.update(10_000_000, (5.0, -5.0))
    assert od.pose == pose and od.samples == 2
    with pytest.raises(ValueError, match='older'):
        od.update(5_000_000, (1.0, 1.0))


@pytest.mark.slow
@pytest.mark.parametrize('name', ['uncertain', 'severe', 'indoor'])
def test_wheel_odometry_equals_the_plant_pose_to_the_integration_error(name):
    """The plant's wheels, integrated: within 2e-4 m and 1e-4 rad of its own pose after 20 s."""
    scenario = load_scenario(f'{CONFIG}/{name}.yaml')
    robot = scenario.plant().robot
    r, half_axle = robot.wheel_radius, robot.half_axle_length
    res = simulate(scenario, 20.0)
    t_ns = np.round(res.t * 1e9).astype(np.int64)
    speeds = [wheel_speeds(v, w, r, half_axle) for v, w in res.twist]
    by_speed = WheelOdometry(r, half_axle, pose0=res.pose[0])
    by_angle = WheelOdometry(r, half_axle, pose0=res.pose[0], position_feedback=True)
    angles = np.zeros(2)
    worst = np.zeros(2)
    for k, t in enumerate(t_ns):
        if k:  # the plant's wheel angles: the trapezoid of its wheel speeds
            dt = res.t[k] - res.t[k - 1]
            angles = angles + 0.5 * (np.array(speeds[k]) + speeds[k - 1]) * dt
        by_speed.update(t, speeds[k])
        by_angle.update(t, speeds[k], angles)
        x, y, th = by_speed.pose
        worst = np.maximum(worst, (math.hypot(x - res.pose[k, 0], y - res.pose[k, 1]),
                                   abs(wrap(th - res.pose[k, 2]))))
        assert by_angle.pose == pytest.approx(by_speed.pose, abs=1e-9)
        assert by_speed.twist == pytest.approx(tuple(res.twist[k]), abs=1e-12)
    assert worst[0] < 2e-4 and worst[1] < 1e-4, worst
    assert worst[0] > 0.0, 'the two integrations differ (else this test tests nothing)'
