# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Faults survived, with the four nodes as four processes in real time.

Each node is a ``python -m mobile_robot_control.nodes.<node>`` process on
``config/paper.yaml`` with ``time_mode:=realtime``; the test observes from a node on a
private context. The position error is measured from the truth, not from the loop: the
distance between the plant's odometry position and the reference cart's position
interpolated at the odometry's stamp (both stamped with the machine's wall clock).

Wall-clock real time is noisy on a loaded two-core machine, so the bounds below are wide
(several times the measured values, noted next to each) and every wait is bounded; no other
timing is asserted. Every subprocess is terminated (then killed) in ``finally``.
"""

import math
import os
import signal
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from conftest import CONFIG
from lossy_relay import DROP_REASON, LossyRelay
from mobile_robot_control.nodes.conversions import odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.qos import LOOP_QOS
from ros_helpers import spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.serial]  # real time: alone

PARAMS = os.path.join(CONFIG, 'paper.yaml')
# Each test's graph runs in a namespace of its own (the nodes' topics are relative): a node
# of another test in the same ROS domain, still shutting down, cannot feed this one.
NAMESPACE = f'/faults_{os.getpid()}'

# --- 1. controller killed -------------------------------------------------------------------
CMD_TIMEOUT_S = 0.3
BRAKE_TAU_S = 0.5        # time constant of core.model.braking_wrench
# Stopped: |v| and |w| below these from at most STOP_DEADLINE_S after the SIGKILL on. The
# plant holds the last wrench for the timeout, then v and w fall as exp(-t / 0.5 s) from
# ~0.5-1 m/s; measured: below both bounds 1.4-1.8 s after the kill (12 runs).
STOP_SPEED_M_S = 0.05
STOP_YAW_RATE_RAD_S = 0.05
STOP_DEADLINE_S = CMD_TIMEOUT_S + 8 * BRAKE_TAU_S   # 4.3 s
STOP_HOLD_S = 0.5        # and it stays at rest while no controller runs
# Position error bound (max over the last second): reached before the fault, exceeded after
# it (the robot stands while the cart runs on: measured 0.6-0.8 m at the restart, up to
# 2.3 m in the catch-up), and reached again after the restart; measured 1.8-8.6 s after
# starting the new controller process (its start-up included), over 12 runs.
ERROR_BOUND_M = 0.15
RECOVERY_S = 20.0
SETTLE_S = 40.0          # bounded wait for the first convergence (measured 1-10 s)
WINDOW_S = 1.0
# --- 2. lossy odometry ------------------------------------------------------------------------
DROP_FRACTION = 0.3
DROP_SEED = 6
LOSSY_OBSERVE_S = 10.0
# Once the position error is below 0.3 m it stays there for the 10 s (measured max 0.015-0.20
# m) and its last second is below 0.1 m (measured 0.004-0.045 m); |v|, |w| stay below 2
# (measured 0.52-1.02 m/s, 0.15-0.26 rad/s; the cart runs at 0.5 m/s, 0.125 rad/s).
LOSSY_ERROR_BOUND_M = 0.3
# the observation starts once the last second's error is below 0.2 m, past the start-up
# transient: on a loaded machine the reference cart can start seconds after the loop, and a
# last second just below 0.3 m can still be in the middle of that transient
LOSSY_SETTLED_M = 0.2
LOSSY_FINAL_BOUND_M = 0.1
LOSSY_SPEED_BOUND = 2.0
# A dropped odometry holds the wrench for two or more periods, but the robust term's boundary
# layer is sized for one (boundary_layer_factor 1: rho_hat / eps_eff = min(Mbar_o) / dt, so a
# hold of h periods multiplies the yaw-rate error by about 1 - h). With the default, 1 of 6
# runs here diverged (v -> 300 m/s) and another spiked to 45 rad/s; a factor of 3 keeps holds
# of up to ~6 periods stable (longer ones need 6 drops in a row: 0.3^6, 0.07 % of steps).
LOSSY_BOUNDARY_LAYER_FACTOR = 3.0


class Observer(Node):
    """Records odometry (``truth``), reference poses and ``/diagnostics`` statuses."""

    def __init__(self, truth='odom', **kwargs):
        super().__init__('fault_observer', namespace=NAMESPACE, **kwargs)
        self.odom = []   # (stamp s, x, y, v, w)
        self.ref = []    # (stamp s, x, y)
        self.status = {}  # node name -> [DiagnosticStatus]
        self.create_subscription(Odometry, truth, self._on_odom, LOOP_QOS)
        self.create_subscription(Odometry, 'reference', self._on_ref, LOOP_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)

    def _on_odom(self, msg):
        (x, y, _), (v, w) = odom_to_tuple(msg)
        self.odom.append((stamp_ns(msg.header.stamp) * 1e-9, x, y, v, w))

    def _on_ref(self, msg):
        (x, y, _), _ = odom_to_tuple(msg)
        self.ref.append((stamp_ns(msg.header.stamp) * 1e-9, x, y))

    def _on_diag(self, msg):
        for st in msg.status:
            self.status.setdefault(st.name, []).append(st)

    def errors(self, since_s=-math.inf):
        """Return ``(stamps, position errors)`` of the odometry stamped after ``since_s``."""
        odom = np.array([o for o in self.odom if o[0] > since_s]).reshape(-1, 5)
        ref = np.array(self.ref).reshape(-1, 3)
        if len(ref) < 2:
            return odom[:0, 0], odom[:0, 0]
        # only where the reference is known on both sides: no extrapolation
        odom = odom[(odom[:, 0] >= ref[0, 0]) & (odom[:, 0] <= ref[-1, 0])]
        rx = np.interp(odom[:, 0], ref[:, 0], ref[:, 1])
        ry = np.interp(odom[:, 0], ref[:, 0], ref[:, 2])
        return odom[:, 0], np.hypot(odom[:, 1] - rx, odom[:, 2] - ry)

    def window_error(self, since_s=-math.inf, min_samples=30):
        """Return the max position error over the last ``WINDOW_S`` of data (None: too few)."""
        t, e = self.errors(since_s)
        if len(t) == 0:
            return None
        e = e[t >= t[-1] - WINDOW_S]
        return float(e.max()) if len(e) >= min_samples else None


class NodeProcesses:
    """
    The loop's nodes as subprocesses; :meth:`stop_all` terminates, then kills, them all.

    ``args`` maps a node to its extra ROS arguments, used at every start of that node.
    """

    def __init__(self, args=None):
        self.args = dict(args or {})
        self.procs = {}
        self.retired = []

    def command(self, node):
        """Return the command line of ``node``: real time, paper's parameters, NAMESPACE."""
        return [sys.executable, '-m', f'mobile_robot_control.nodes.{node}', '--ros-args',
                '--params-file', PARAMS, '-p', 'time_mode:=realtime', '-r', f'__ns:={NAMESPACE}',
                *self.args.get(node, ())]

    def start(self, node):
        """Start ``node`` in real time on the paper's parameters."""
        self.procs[node] = subprocess.Popen(self.command(node))
        return self.procs[node]

    def start_loop(self, executor, observer):
        """
        Start the loop with the robot on the reference, the reference cart last.

        In real time the cart starts moving when its process starts; starting it after the
        others are up (bounded wait) and the robot where the cart starts keeps the start-up
        error small, so that the tests see their fault rather than a start-up transient.
        """
        self.args.setdefault('plant_simulator', [])
        self.args['plant_simulator'] = _p('plant_simulator', 'initial_pose', '[0.0, 0.0, 0.0]') \
            + list(self.args['plant_simulator'])
        for node in ('plant_simulator', 'kinematic_commander', 'dynamic_controller'):
            self.start(node)
        assert spin_until(executor, lambda: observer.odom and all(
            observer.count_publishers(t) > 0 for t in ('cmd_vel', 'cmd_wrench')), 30.0), \
            'the plant, the commander and the controller are up'
        self.start('reference_cart')

    def kill(self, node):
        """SIGKILL ``node`` and reap it."""
        proc = self.procs.pop(node)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        self.retired.append(proc)

    def alive(self):
        """Whether every running node is still running."""
        return all(p.poll() is None for p in self.procs.values())

    def stop_all(self, timeout_s=5.0):
        """Terminate every process, kill what has not exited after ``timeout_s``."""
        procs = list(self.procs.values()) + self.retired
        for p in procs:
            if p.poll() is None:
                p.terminate()
        deadline = time.monotonic() + timeout_s
        for p in procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5.0)


def _p(node, name, value):
    """
    Return the ROS arguments that set one node's parameter.

    With the node's name: a node's own section of the parameter file takes precedence over
    a plain ``-p name:=value`` (which applies to every node, like ``/**``).
    """
    return ['-p', f'{node}:{name}:={value}']


def rest_since(odom, stopped):
    """Return the first time of ``odom`` from which every sample is ``stopped`` (or None)."""
    last_moving = next((o[0] for o in reversed(odom) if not stopped(o)), None)
    return next((o[0] for o in odom if last_moving is None or o[0] > last_moving), None)


def _settled(observer, bound, since_s=-math.inf, every_s=0.2):
    """
    Return a predicate: the last window's error is below ``bound`` (checked every 0.2 s).

    ``spin_until`` calls its predicate after every callback (some 300 a second here), and
    the error over all samples so far grows with the run: evaluated each time, it would take
    the test process's CPU from the relay and the observer it shares the executor with.
    """
    last = [-math.inf, False]  # (time of the last evaluation, its result)

    def check():
        now = time.monotonic()
        if now - last[0] >= every_s:
            e = observer.window_error(since_s)
            last[:] = [now, e is not None and e < bound]
        return last[1]
    return check


def test_controller_killed_robot_brakes_and_new_controller_recovers(own_domain, ros_context):
    """
    SIGKILL the controller: the plant brakes to rest; a new controller restores tracking.

    The plant runs with ``cmd_timeout_s = 0.3`` and ``timeout_action: brake``. Properties:
    (1) from at most 4.3 s after the kill (the 0.3 s timeout plus 8 braking time constants
    of 0.5 s) on, the odometry's ``|v| < 0.05 m/s`` and ``|w| < 0.05 rad/s``, and so it stays
    (0.5 s) while no controller runs; (2) the position error, below 0.15 m before the fault
    and above it after (the cart ran on), is back below 0.15 m within 20 s of starting a new
    controller process (which starts from ``mu_init``).
    """
    assert ros_context.get_domain_id() == own_domain  # the SIGKILL's domain is its own
    executor = SingleThreadedExecutor(context=ros_context)
    observer = Observer(context=ros_context)
    executor.add_node(observer)
    nodes = NodeProcesses({'plant_simulator': _p('plant_simulator', 'cmd_timeout_s',
                                                 CMD_TIMEOUT_S)
                           + _p('plant_simulator', 'timeout_action', 'brake')})
    try:
        nodes.start_loop(executor, observer)
        assert spin_until(executor, _settled(observer, ERROR_BOUND_M), SETTLE_S), \
            f'the loop converges below {ERROR_BOUND_M} m (error {observer.window_error()})'
        assert nodes.alive()
        pre_fault = observer.window_error()
        v_pre = observer.odom[-1][3]

        nodes.kill('dynamic_controller')
        t_kill = time.time()

        def stopped(o):
            return abs(o[3]) < STOP_SPEED_M_S and abs(o[4]) < STOP_YAW_RATE_RAD_S

        # At rest over [deadline, deadline + hold]: not "from the first stop on", since the
        # wrench held for cmd_timeout_s can carry v or w through zero (a stop) before the
        # brake takes over; a controller killed mid-correction held a saturated one in CI.
        t_rest = t_kill + STOP_DEADLINE_S
        spin_until(executor, lambda: observer.odom[-1][0] > t_rest + STOP_HOLD_S,
                   STOP_DEADLINE_S + STOP_HOLD_S + 5.0)
        after = [o for o in observer.odom if o[0] > t_kill]
        window = [o for o in after if t_rest <= o[0] <= t_rest + STOP_HOLD_S]
        assert after[-1][0] > t_rest + STOP_HOLD_S and window, 'the plant keeps publishing'
        moving = [o for o in window if not stopped(o)]
        peak_v = max(abs(o[3]) for o in after)
        peak_w = max(abs(o[4]) for o in after)
        assert not moving, (
            f'the robot is at rest from {STOP_DEADLINE_S} s after the kill for {STOP_HOLD_S} s: '
            f'{len(moving)} of {len(window)} odometry messages moving, the first '
            f'{moving[0][0] - t_kill:.2f} s after the kill (v {moving[0][3]:.3f} m/s, w '
            f'{moving[0][4]:.3f} rad/s; peaks after the kill {peak_v:.2f} m/s, {peak_w:.2f} '
            f'rad/s); publishers: cmd_wrench {observer.count_publishers("cmd_wrench")}, odom '
            f'{observer.count_publishers("odom")}')
        t_stop = rest_since(after, stopped)
        assert t_stop is not None

        nodes.start('dynamic_controller')
        t_restart = time.time()
        outage = observer.window_error(since_s=t_stop)
        assert outage is not None and outage > ERROR_BOUND_M, 'the fault cost tracking'
        assert spin_until(executor, _settled(observer, ERROR_BOUND_M, t_restart + 0.5),
                          RECOVERY_S), \
            f'the error returns below {ERROR_BOUND_M} m within {RECOVERY_S} s of the restart'
        t_recovered = observer.odom[-1][0]
        assert nodes.alive()
        t, e = observer.errors(since_s=t_restart)
        print(f'pre-fault error {pre_fault:.3f} m, v {v_pre:.2f} m/s; stopped '
              f'{t_stop - t_kill:.2f} s after the kill; error after the outage {outage:.2f} m, '
              f'max {e.max():.2f} m; recovered {t_recovered - t_restart:.1f} s after the '
              f'restart')
    finally:
        nodes.stop_all()
        observer.destroy_node()
        executor.shutdown()


def test_lossy_odometry_loop_stays_stable(ros_context):
    """
    Drop 30 % of odometry (seeded) between the plant and the loop: tracking holds.

    The plant publishes ``odom_raw``; :class:`lossy_relay.LossyRelay` (in this process)
    forwards it to ``odom`` dropping each message with probability 0.3, so that the commander
    and the controller both miss it. Lockstep could not run like this (the plant would wait
    for the command of a lost state), so this is real time, with the controller's boundary
    layer sized for held wrenches (``boundary_layer_factor`` 3, see above). Properties: once
    the position error (truth: ``odom_raw`` against the reference) has been below 0.2 m for a
    second, it stays below 0.3 m for the next 10 s and ends below 0.1 m, with ``|v| < 2 m/s`` and
    ``|w| < 2 rad/s``; 20-40 % of the odometry is dropped, and the relay reports its count on
    ``/diagnostics``.
    """
    executor = SingleThreadedExecutor(context=ros_context)
    observer = Observer(truth='odom_raw', context=ros_context)
    relay = LossyRelay(DROP_FRACTION, seed=DROP_SEED, namespace=NAMESPACE, context=ros_context)
    executor.add_node(observer)
    executor.add_node(relay)
    nodes = NodeProcesses({
        'plant_simulator': ['-r', 'odom:=odom_raw'],
        'dynamic_controller': _p('dynamic_controller', 'boundary_layer_factor',
                                 LOSSY_BOUNDARY_LAYER_FACTOR)})
    try:
        nodes.start_loop(executor, observer)
        assert spin_until(executor, _settled(observer, LOSSY_SETTLED_M), SETTLE_S), \
            f'the loop converges below {LOSSY_SETTLED_M} m ({observer.window_error()})'
        t_start = observer.odom[-1][0]
        received0, dropped0 = relay.received, relay.dropped
        spin_until(executor, lambda: observer.odom[-1][0] > t_start + LOSSY_OBSERVE_S,
                   LOSSY_OBSERVE_S + 10.0)
        assert nodes.alive()
        received, dropped = relay.received - received0, relay.dropped - dropped0
        t, e = observer.errors(since_s=t_start)
        assert t[-1] - t[0] >= LOSSY_OBSERVE_S - 0.1, 'ten seconds observed'
        assert np.all(np.isfinite(e)) and e.max() < LOSSY_ERROR_BOUND_M, \
            f'position error stays below {LOSSY_ERROR_BOUND_M} m (max {e.max():.3f} m)'
        final = e[t >= t[-1] - WINDOW_S].max()
        assert final < LOSSY_FINAL_BOUND_M, f'and ends below {LOSSY_FINAL_BOUND_M} m ({final})'
        odom = np.array([o for o in observer.odom if o[0] > t_start])
        v_max, w_max = np.abs(odom[:, 3]).max(), np.abs(odom[:, 4]).max()
        assert v_max < LOSSY_SPEED_BOUND and w_max < LOSSY_SPEED_BOUND, (v_max, w_max)
        share = dropped / received
        assert 0.2 < share < 0.4, f'{dropped} of {received} odometry messages dropped'

        total = relay.dropped
        name = relay.get_fully_qualified_name()

        def reported():
            for st in observer.status.get(name, []):
                values = {kv.key: kv.value for kv in st.values}
                if int(values.get(f'dropped odom_raw: {DROP_REASON}', 0)) >= total:
                    return st
            return None
        assert spin_until(executor, lambda: reported() is not None, 5.0), \
            'the relay reports its drops on /diagnostics'
        assert reported().level == DiagnosticStatus.WARN
        print(f'lossy odometry: {dropped} of {received} dropped ({share:.0%}); position error '
              f'over {t[-1] - t[0]:.1f} s: max {e.max():.3f} m, last second {final:.3f} m; '
              f'max |v| {v_max:.2f} m/s, |w| {w_max:.2f} rad/s')
    finally:
        nodes.stop_all()
        relay.destroy_node()
        observer.destroy_node()
        executor.shutdown()
