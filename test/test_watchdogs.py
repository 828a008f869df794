# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Watchdogs that stop the robot, with their defaults.

The four nodes run as four processes in real time on ``config/paper.yaml`` (the helpers of
``test_faults.py``), each with its output in a file; one of them is SIGKILLed:

* the controller: the plant, receiving no ``cmd_wrench``, brakes to rest by default
  (``timeout_action: brake``, ``cmd_timeout_s`` 0.5 s), logs one line, and reports its
  watchdog (WARN) on ``/diagnostics`` until a new controller's wrenches come, when it says
  so and goes back to OK. Then the plant: the commander, without odometry, sends zero
  ``v_c`` (20 Hz), and the controller publishes no wrench (both WARN);
* the commander, or the reference cart: the robot comes to rest all the same, and stays
  there, the controller braking (no ``cmd_vel``) or the commander sending ``v_c = 0`` (no
  ``reference``), that node reporting its watchdog, the plant's never firing.

Waits end on what the test observes (odometry at rest, a status, a message), bounded.
"""

import os
import subprocess
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped, WrenchStamped
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor

from mobile_robot_control.nodes.conversions import stamp_ns
from mobile_robot_control.nodes.diagnostics import status_values
from mobile_robot_control.nodes.qos import LOOP_QOS
from test_faults import NAMESPACE, NodeProcesses, Observer, rest_since, spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.serial]  # real time: alone

MOVING_M_S = 0.3         # the cart drives at 0.5 m/s: the robot follows it
TIMEOUT_S = 0.5          # the default cmd_timeout_s, cmd_vel_timeout and reference_timeout
STOP_SPEED = 0.05        # |v| [m/s] and |w| [rad/s] at rest
# The plant and the controller brake with a time constant of 0.5 s from ~0.5 m/s; the
# commander's v_c = 0 is faster. At rest (and 0.5 s so) measured 1.9-3.2 s after the kill
# (braking), 0.5-1.0 s (v_c = 0); bound: the timeout and 10 time constants.
STOP_DEADLINE_S = TIMEOUT_S + 5.0
# v_c = 0, held by the robust law in a loaded real-time loop: measured up to 0.03
HOLD_SPEED = 0.15
WARN, ERROR, OK = DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.OK


class LoggedProcesses(NodeProcesses):
    """:class:`test_faults.NodeProcesses` with each node's output in ``<dir>/<node>.<n>.log``."""

    def __init__(self, log_dir, args=None):
        super().__init__(args)
        self.log_dir = log_dir
        self.logs = {}    # node -> path of its latest process's output
        self.starts = {}  # node -> processes started

    def start(self, node):
        """Start ``node`` in real time on the paper's parameters, its output to a file."""
        n = self.starts[node] = self.starts.get(node, 0) + 1
        path = os.path.join(self.log_dir, f'{node}.{n}.log')
        self.logs[node] = path
        env = dict(os.environ, RCUTILS_LOGGING_BUFFERED_STREAM='0', PYTHONUNBUFFERED='1')
        with open(path, 'w') as out:
            self.procs[node] = subprocess.Popen(self.command(node), stdout=out,
                                                stderr=subprocess.STDOUT, env=env)
        return self.procs[node]

    def log(self, node, since=0):
        """Return the output of ``node``'s latest process so far (from character ``since``)."""
        with open(self.logs[node], encoding='utf-8') as f:
            return f.read()[since:]

    def marks(self):
        """Return where each running node's output is now (for :meth:`log` ``since``)."""
        return {node: len(self.log(node)) for node in self.procs}


class Watcher(Observer):
    """The fault observer, also keeping ``cmd_vel`` and ``cmd_wrench`` (arrival time, msg)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.stamped = {}  # node name -> [(arrival wall time, DiagnosticStatus)]
        self.cmd_vel, self.wrench = [], []
        self.create_subscription(TwistStamped, 'cmd_vel',
                                 lambda m: self.cmd_vel.append((time.time(), m)), LOOP_QOS)
        self.create_subscription(WrenchStamped, 'cmd_wrench',
                                 lambda m: self.wrench.append((time.time(), m)), LOOP_QOS)

    def status_of(self, node, since_s=0.0):
        """Return the statuses of ``/<node>`` received after ``since_s`` (wall time)."""
        return [st for t, st in self.stamped.get(f'{NAMESPACE}/{node}', []) if t > since_s]

    def _on_diag(self, msg):
        super()._on_diag(msg)
        for st in msg.status:
            self.stamped.setdefault(st.name, []).append((time.time(), st))


def _watchdog(st):
    return status_values(st).get('watchdog', '')


def _reported(watcher, node, level, text, since_s):
    """Return a predicate: ``node`` reported ``level`` (or worse) with ``text`` in its watchdog."""
    return lambda: any(st.level >= level and text in _watchdog(st)
                       for st in watcher.status_of(node, since_s))


def _stopped(o):
    return abs(o[3]) < STOP_SPEED and abs(o[4]) < STOP_SPEED


def _first_stop(watcher, t_from, hold_s=0.5):
    """Return the first odometry time after ``t_from`` from which ``hold_s`` are at rest."""
    odom = [o for o in watcher.odom if o[0] > t_from]
    start = rest_since(odom, _stopped)
    if start is None or odom[-1][0] < start + hold_s:
        return None
    return start


@pytest.fixture
def loop(own_domain, ros_context, tmp_path):
    """
    Yield ``(executor, watcher, processes)``: the loop started, moving; all stopped after.

    In a domain of the test's own: the tests SIGKILL nodes (``conftest.own_domain``).
    """
    assert ros_context.get_domain_id() == own_domain
    executor = SingleThreadedExecutor(context=ros_context)
    watcher = Watcher(context=ros_context)
    executor.add_node(watcher)
    nodes = LoggedProcesses(str(tmp_path))
    try:
        nodes.start_loop(executor, watcher)
        assert spin_until(executor, lambda: watcher.odom and watcher.odom[-1][3] > MOVING_M_S,
                          40.0), 'the robot follows the cart'
        assert nodes.alive()
        yield executor, watcher, nodes
    finally:
        nodes.stop_all()
        watcher.destroy_node()
        executor.shutdown()


def _brought_to_rest(executor, watcher, t_kill):
    """Return when the robot is first at rest once the watchdogs can have acted (bounded)."""
    t_fired = t_kill + TIMEOUT_S  # before, a robot may pass through rest (a frozen reference)
    spin_until(executor, lambda: _first_stop(watcher, t_fired) is not None,
               STOP_DEADLINE_S + 5.0)
    t_stop = _first_stop(watcher, t_fired)
    assert t_stop is not None, 'the robot stops'
    assert t_stop - t_kill <= STOP_DEADLINE_S, f'stopped {t_stop - t_kill:.2f} s after the kill'
    return t_stop


def _log_time(line):
    """Return the time [s] of a node's log line ``[LEVEL] [seconds.nanoseconds] [name]: ...``."""
    return float(line.split('] [', 1)[1].split(']', 1)[0])


def _odom_gap_before(odom, t, gap_s=0.4):
    """Whether the observer saw no odometry stamped in some ``gap_s`` of the 1.5 s before ``t``."""
    stamps = [o[0] for o in odom if t - 1.5 <= o[0] <= t + 0.5]
    edges = [t - 1.5] + stamps + [t]
    return any(b - a > gap_s for a, b in zip(edges[:-1], edges[1:]) if a < t)


def _fired(nodes, node, since=0, expected='', odom=None):
    """
    Return the watchdog lines of ``node``'s log from ``since``; check there are few of them.

    A watchdog logs when it fires, not once per period: over the seconds each test keeps one
    fired (hundreds of periods) its node logs one line, the first or second (a node may see
    its inputs go stale in either order) with the ``expected`` reason. A loaded machine can
    starve a node of an input for half a second meanwhile, which is a firing too: at most
    three lines. With ``odom`` (the observer's odometry), an "odom older" firing at a time
    when the observer too saw no odometry for 0.4 s of the 1.5 s before it (the plant did
    not run: a VM whose host takes its CPU, seen in CI) is the watchdog doing its job, and is
    not counted.
    """
    lines = [line for line in nodes.log(node, since).splitlines() if 'watchdog:' in line]
    counted = [line for line in lines if odom is None or expected in line or not (
        'odom older' in line and _odom_gap_before(odom, _log_time(line)))]
    assert 1 <= len(counted) <= 3 and any(expected in line for line in counted[:2]), lines
    return lines


def test_controller_killed_plant_brakes_then_plant_killed_commander_sends_zero(loop):
    """The plant's default watchdog brakes; without the plant, zero v_c and no wrench."""
    executor, watcher, nodes = loop
    plant_name = 'plant_simulator'
    start = nodes.marks()
    nodes.kill('dynamic_controller')
    t_kill = time.time()
    t_stop = _brought_to_rest(executor, watcher, t_kill)
    assert spin_until(executor, _reported(watcher, plant_name, WARN,
                                          'no cmd_wrench for 0.5 s (cmd_timeout_s): braking',
                                          t_kill), 5.0), 'the plant reports its watchdog'
    # two more reports later, still braking and still one line in the plant's log
    assert spin_until(executor, lambda: len(watcher.status_of(plant_name, t_stop)) >= 2, 10.0)
    assert all(st.level == WARN for st in watcher.status_of(plant_name, t_stop)), \
        [(st.level, st.message) for st in watcher.status_of(plant_name, t_stop)]
    moving = [o for o in watcher.odom if o[0] > t_stop and not _stopped(o)]
    assert not moving, moving[:5]
    _fired(nodes, plant_name, start[plant_name],
           expected='no cmd_wrench for 0.5 s (cmd_timeout_s): braking to rest')

    nodes.start('dynamic_controller')
    t_restart = time.time()
    assert spin_until(executor, lambda: any(
        st.level == OK and _watchdog(st) == 'ok'
        for st in watcher.status_of(plant_name, t_restart)), 30.0), \
        'OK again once the new controller sends wrenches'
    assert 'cmd_wrench back after' in nodes.log(plant_name)

    mark = nodes.marks()  # a loaded machine may have starved a node before: count from here
    nodes.kill(plant_name)
    t_kill = time.time()

    def zero_v_c():
        return [m for t, m in watcher.cmd_vel if t > t_kill + TIMEOUT_S
                and m.twist.linear.x == 0.0 and m.twist.angular.z == 0.0]
    assert spin_until(executor, lambda: len(zero_v_c()) >= 10, 10.0), \
        'the commander sends zero v_c without odometry'
    assert all(stamp_ns(m.header.stamp) * 1e-9 > t_kill for m in zero_v_c()), 'stamped now'
    for node, level in (('kinematic_commander', WARN), ('dynamic_controller', ERROR)):
        assert spin_until(executor, _reported(watcher, node, level, 'odom older', t_kill),
                          5.0), node
        _fired(nodes, node, mark[node], expected='odom older')
    # the controller takes the zero commands and follows none of them without odometry: it
    # stops the robot open loop from the last velocity it trusted, then sends zeros, at the
    # control rate (a ros2_control robot holds the last command it received)

    def taking():
        took = [int(status_values(st).get('accepted cmd_vel', 0)) for st in
                watcher.status_of('dynamic_controller', t_kill + TIMEOUT_S + 0.5)]
        return len(took) >= 2 and took[-1] > took[0]
    assert spin_until(executor, taking, 10.0), 'zero v_c keeps arriving at the controller'
    # the open-loop stop (the envelope's deceleration from the last velocity), then zeros:
    # once a zero has come, only zeros, and they go on at the control rate

    def zeros():
        late = [m for t, m in watcher.wrench if t > t_kill + TIMEOUT_S]
        first = next((i for i, m in enumerate(late) if m.wrench.force.x == 0.0
                      and m.wrench.torque.z == 0.0), None)
        return [] if first is None else late[first:]
    assert spin_until(executor, lambda: len(zeros()) >= 20, 10.0), \
        'the effort path ends on zeros, at the control rate'
    assert all(m.wrench.force.x == 0.0 and m.wrench.torque.z == 0.0 for m in zeros()), \
        'and stays there'


@pytest.mark.parametrize('killed, reporter, text, hold, level', [
    ('kinematic_commander', 'dynamic_controller', 'cmd_vel older', STOP_SPEED, ERROR),
    ('reference_cart', 'kinematic_commander', 'reference older', HOLD_SPEED, WARN)])
def test_upstream_node_killed_robot_comes_to_rest(loop, killed, reporter, text, hold, level):
    """
    Without commands, or a reference, the robot is brought to rest and held there.

    The controller brakes without ``cmd_vel`` (and its |v|, |w| stay below 0.05); without a
    reference the commander sends ``v_c = 0``, which the robust law holds within 0.15.
    """
    executor, watcher, nodes = loop
    mark = nodes.marks()
    nodes.kill(killed)
    t_kill = time.time()
    t_stop = _brought_to_rest(executor, watcher, t_kill)
    assert spin_until(executor, _reported(watcher, reporter, level, text, t_kill), 5.0)
    assert spin_until(executor, lambda: watcher.odom[-1][0] > t_stop + 2.0, 5.0)
    after = np.array([o[3:] for o in watcher.odom if o[0] > t_stop])
    print(f'{killed} killed: at rest {t_stop - t_kill:.2f} s after; then max |v| '
          f'{np.abs(after[:, 0]).max():.3f} m/s, |w| {np.abs(after[:, 1]).max():.3f} rad/s')
    assert np.abs(after).max() < hold, 'and stays at rest'
    _fired(nodes, reporter, mark[reporter], expected=text, odom=watcher.odom)
    # the plant gets commands all along: its own watchdog never fired
    assert all(_watchdog(st) == 'ok' for st in watcher.status_of('plant_simulator', t_kill))
