# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
nav2 drives the torque controller: ``cmd_vel`` alone, unstamped, 20 Hz.

A nav2 ``controller_server`` publishes ``geometry_msgs/Twist`` on ``cmd_vel`` at its
``controller_frequency`` (20 Hz by default) and no acceleration. A nav2-like publisher (a node
of the test) does that along a path: at rest, a straight line at 0.5 m/s, a left arc
(0.5 rad/s), a slower right arc (0.3 m/s, -0.4 rad/s), a stop; each leg's command is a step,
as a controller without a velocity smoother sends at a goal's start and end. The
``dynamic_controller`` (``command_source: velocity``, ``cmd_vel_stamped: false``) drives the
real-time ``plant_simulator`` of ``uncertain.yaml`` (mass and inertia 30 % above the nominal
model, friction, a 20 N sinusoidal disturbance), both processes.

The bound. The controller limits each step by the command envelope (its acceleration limits
``a``: 1.21 m/s^2 and 2.61 rad/s^2 here, half what the 20 N m motors give) and feeds forward
the low-pass filtered rate of the limited command (``rate_filter_hz``, 5 Hz: a lag of
``1 / (2 pi 5 Hz)`` = 32 ms); the loop's feedback does the rest. So after a step ``dx`` of the
command the measured velocity needs ``|dx| / a`` to ramp plus a settling time, bounded here
by 0.3 s (the filter's lag, a 20 Hz command period, the loop's own settling; measured
0.1-0.2 s). Outside those windows the measured velocity is within 0.04 m/s and 0.05 rad/s of
the command (measured: 0.013 m/s, 0.007 rad/s, the friction and disturbance the robust term
has not yet learnt); inside them it stays between the old and the new command, 0.05 beyond
either at most (no overshoot: measured 0.014 m/s).
"""

import os
import threading
import time

from geometry_msgs.msg import Twist
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from conftest import CONFIG
from mobile_robot_control.core import params as P
from mobile_robot_control.core.dynamic import DynamicController
from mobile_robot_control.core.scenario import load_scenario
from robot_emulator import logs, wait_until
import test_faults
from test_faults import NAMESPACE, Observer
from test_watchdogs import LoggedProcesses

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.serial]  # real time: alone

SCENARIO = os.path.join(CONFIG, 'uncertain.yaml')
RATE_HZ = 20.0           # nav2's controller_frequency
# (end of the leg [s], v [m/s], w [rad/s]) from the publisher's start
PATH = [(1.0, 0.0, 0.0), (4.0, 0.5, 0.0), (7.0, 0.5, 0.5), (10.0, 0.3, -0.4), (12.0, 0.0, 0.0)]
SETTLE_S = 0.3
TRACK = (0.04, 0.05)     # |v - v_c| [m/s], |w - w_c| [rad/s] outside the windows
OVERSHOOT = 0.05


def command(t):
    """Return the path's ``(v, w)`` at ``t`` [s] from the publisher's start."""
    for end, v, w in PATH:
        if t < end:
            return v, w
    return 0.0, 0.0


class Nav2Like(Node):
    """Twist on ``cmd_vel`` at 20 Hz along :data:`PATH`, once :meth:`go` is called."""

    def __init__(self, **kwargs):
        super().__init__('controller_server', namespace=NAMESPACE, **kwargs)
        self.pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.t0 = None
        self.sent = []   # (wall time, v, w)
        self.create_timer(1.0 / RATE_HZ, self._tick)

    def go(self):
        """Start along the path now."""
        self.t0 = time.time()

    def _tick(self):
        if self.t0 is None:
            return
        v, w = command(time.time() - self.t0)
        msg = Twist()
        msg.linear.x, msg.angular.z = v, w
        self.pub.publish(msg)
        self.sent.append((time.time(), v, w))


def _limits():
    """Return the envelope's acceleration limits (linear, angular) of the scenario."""
    values = load_scenario(SCENARIO).values['dynamic_controller']
    env = DynamicController(P.controller_config(values)).envelope
    return (min(env.linear.accel, env.linear.decel), min(env.angular.accel, env.angular.decel))


def test_a_nav2_like_twist_stream_drives_the_robot_within_the_bound(ros_context, tmp_path,
                                                                    monkeypatch):
    monkeypatch.setattr(test_faults, 'PARAMS', SCENARIO)
    executor = SingleThreadedExecutor(context=ros_context)
    observer = Observer(context=ros_context)
    nav = Nav2Like(context=ros_context)
    for node in (observer, nav):
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    processes = LoggedProcesses(str(tmp_path), {
        'plant_simulator': ['-p', 'initial_pose:=[0.0, 0.0, 0.0]'],
        'dynamic_controller': ['-p', 'command_source:=velocity', '-p', 'cmd_vel_stamped:=false']})
    try:
        processes.start('plant_simulator')
        processes.start('dynamic_controller')
        assert wait_until(lambda: observer.odom and nav.pub.get_subscription_count() > 0
                          and observer.count_publishers('cmd_wrench') > 0, 60.0), \
            logs(processes)
        nav.go()
        end = PATH[-1][0]
        assert wait_until(lambda: observer.odom[-1][0] > nav.t0 + end, end + 20.0)
        assert processes.alive(), logs(processes)
    finally:
        processes.stop_all()
        executor.shutdown()
        spinner.join(timeout=10.0)
        observer.destroy_node()
        nav.destroy_node()
    log = processes.log('dynamic_controller')
    assert 'velocity commands on cmd_vel (Twist)' in log, log
    a = _limits()
    odom = np.array([o for o in observer.odom
                     if nav.t0 + PATH[0][0] - 0.5 <= o[0] <= nav.t0 + end])
    t = odom[:, 0] - nav.t0
    measured = odom[:, 3:5]
    commanded = np.array([command(s) for s in t])
    # every change of the command: (time, old, new) per axis
    changes = [(leg[0], command(leg[0] - 1e-9), command(leg[0])) for leg in PATH[:-1]]
    window = np.zeros((len(t), 2), bool)
    for start, old, new in changes:
        for i in range(2):
            length = abs(new[i] - old[i]) / a[i] + SETTLE_S
            inside = (t >= start) & (t < start + length)
            window[inside, i] = True
            lo, hi = min(old[i], new[i]) - OVERSHOOT, max(old[i], new[i]) + OVERSHOOT
            x = measured[inside, i]
            assert np.all((x >= lo) & (x <= hi)), \
                (f'axis {i}: within [{lo}, {hi}] while it follows the step at {start} s', x)
    err = np.abs(measured - commanded)
    for i in range(2):
        outside = err[~window[:, i], i]
        assert len(outside) > 200 and outside.max() < TRACK[i], \
            (f'axis {i}: |error| {outside.max():.4f} outside the steps', TRACK[i])
        print(f'axis {i}: max |error| outside the steps {outside.max():.4f}, '
              f'{len(outside)} samples')
    assert len(nav.sent) >= RATE_HZ * (end - 1.0)
