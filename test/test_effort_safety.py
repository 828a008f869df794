# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The effort path never goes silent, on a robot that holds its last effort.

The robot is :mod:`robot_emulator`'s: a real-time plant driven by wheel efforts that it
keeps applying until another comes (a ros2_control ``JointGroupEffortController``), the loop
closed on ``wheel_odometry`` of its relayed ``joint_states``; the nodes are processes
(paper.yaml, real time). The robot follows the cart at about 0.5 m/s; then a fault:

* its ``joint_states`` stop (the cable is cut, the physics goes on): the controller stops
  the robot open loop from the last velocity it trusted, then sends zero efforts;
* ``cmd_vel`` stops (the commander SIGKILLed): the controller brakes on the odometry;
* the controller gets SIGINT, or SIGTERM: it brakes to rest, sends zero efforts, exits 0.

Each time the robot is at rest (``|v| < 0.05 m/s``, ``|w| < 0.05 rad/s``, measured from its
true motion) from 1.5 s after the fault on, for a second; after a stop signal the effort the
robot holds, read from its own joint states, is zero. Waits end on what is observed,
bounded.
"""

import signal
import time

from diagnostic_msgs.msg import DiagnosticStatus
import pytest

from mobile_robot_control.nodes.diagnostics import status_values
from robot_emulator import emulated_robot, first_rest, logs, still
from test_faults import NAMESPACE

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.serial]  # real time: alone

REST_WITHIN_S = 1.5   # the bound: at rest this long after the fault
HOLD_S = 1.0          # and so for this long after it
TIMEOUT_S = 0.5       # the controller's cmd_vel_timeout (default)


@pytest.fixture
def robot(own_domain, ros_context, tmp_path):
    """Yield the emulated robot following the cart (:func:`robot_emulator.emulated_robot`)."""
    assert ros_context.get_domain_id() == own_domain  # the tests kill processes
    with emulated_robot(ros_context, str(tmp_path)) as r:
        yield r


def _at_rest_after(robot, t_fault, what):
    """Assert that the robot is at rest over ``[t_fault + 1.5 s, + 1 s]``; return its stop."""
    t_end = t_fault + REST_WITHIN_S + HOLD_S
    assert robot.wait_until(lambda: robot.observer.odom[-1][0] > t_end, t_end - time.time()
                            + 10.0), 'the emulator runs on'
    after = robot.odom_after(t_fault)
    window = [o for o in after if t_fault + REST_WITHIN_S <= o[0] <= t_end]
    peak = max(abs(o[3]) for o in after)
    t_rest = first_rest([o for o in after if o[0] <= t_end])
    print(f'{what}: peak |v| after the fault {peak:.2f} m/s; at rest '
          f'{(t_rest - t_fault) if t_rest else float("nan"):.2f} s after it')
    moving = [o for o in window if not still(o)]
    assert window and not moving, (
        f'{what}: at rest from {REST_WITHIN_S} s after the fault for {HOLD_S} s; '
        f'{len(moving)} of {len(window)} samples moving, the first {moving[0][0] - t_fault:.2f}'
        f' s after the fault at v {moving[0][3]:.3f} m/s, w {moving[0][4]:.3f} rad/s (peak '
        f'|v| {peak:.2f})\n' + robot.timeline(t_fault - 1.0, t_end) + '\n' +
        logs(robot.processes)) if moving else window
    return t_rest


def test_joint_states_stop_the_controller_stops_the_robot_then_sends_zeros(robot):
    """
    The cable cut: at rest within 1.5 s, zero efforts held; a WARN and an ERROR status.

    Then the joint states come back: the watchdog clears and the robot follows the cart again.
    """
    mark = robot.processes.marks()
    reported = len(robot.observer.status.get(f'{NAMESPACE}/dynamic_controller', []))
    robot.cable.connected = False
    t_cut = time.time()
    _at_rest_after(robot, t_cut, 'joint_states cut')
    # the controller goes on sending zeros at the control rate: the robot holds zero
    held = robot.cable.efforts_since(t_cut + REST_WITHIN_S)
    assert len(held) > 50 and all(e == (0.0, 0.0) for e in held[-20:]), held[-20:]
    sent = [d for t, d in robot.efforts.commands if t > t_cut + REST_WITHIN_S]
    assert len(sent) > 50 and all(d == (0.0, 0.0) for d in sent), sent[:5]
    statuses = robot.observer.status.get(f'{NAMESPACE}/dynamic_controller', [])[reported:]
    fired = [st for st in statuses if 'odom older' in status_values(st).get('watchdog', '')]
    assert fired and all(st.level == DiagnosticStatus.ERROR for st in fired), \
        [(st.level, st.message) for st in statuses]
    log = robot.processes.log('dynamic_controller', mark['dynamic_controller'])
    assert '[WARN]' in log and 'watchdog: odom older than 0.5 s' in log, log

    robot.cable.connected = True
    t_back = time.time()
    assert robot.wait_until(lambda: robot.observer.odom[-1][0] > t_back + 0.5
                            and robot.moving(), 30.0), 'it follows the cart again'
    assert 'watchdog cleared' in robot.processes.log('dynamic_controller',
                                                     mark['dynamic_controller'])


def test_cmd_vel_stops_the_controller_brakes_the_robot_to_rest(robot):
    """The commander SIGKILLed: the controller brakes on the odometry, at rest within 1.5 s."""
    robot.processes.kill('kinematic_commander')
    t_kill = time.time()
    _at_rest_after(robot, t_kill, 'commander killed')
    assert robot.processes.alive()


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_stop_signal_brakes_to_rest_and_leaves_zero_efforts(robot, signum):
    """
    SIGINT or SIGTERM to the controller: it brakes, sends zeros, exits 0; the robot holds zero.

    The efforts the emulator applies after the controller's exit (its joint states) are
    zero, and so is the last command the controller sent.
    """
    proc = robot.processes.procs['dynamic_controller']
    proc.send_signal(signum)
    t_signal = time.time()
    assert robot.wait_until(lambda: proc.poll() is not None, 15.0), 'the controller exits'
    t_exit = time.time()
    assert proc.returncode == 0, logs(robot.processes)
    _at_rest_after(robot, t_signal, signal.Signals(signum).name)
    assert robot.efforts.commands and robot.efforts.commands[-1][1] == (0.0, 0.0), \
        robot.efforts.commands[-5:]
    held = robot.cable.efforts_since(t_exit)
    assert len(held) > 20 and all(e == (0.0, 0.0) for e in held), held[:5]
    log = robot.processes.log('dynamic_controller')
    assert 'stop signal: braking to rest, then zero efforts' in log, log
