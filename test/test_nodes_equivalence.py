# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A lockstep run over DDS equals the offline simulator.

Tolerance: 1e-9 absolute on every published number. Both worlds call the same core objects
in the same order, and the offline run passes yaw through the same quaternion conversion
as a message, so in practice they agree bit for bit.
"""

import os

import numpy as np
import pytest

from conftest import CONFIG
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.core.spec import EXECUTORS
from ros_loop import run_bringup

pytestmark = [pytest.mark.ros, pytest.mark.slow]

TOL = 1e-9
DURATION = 5.0


def _compare(collector, result):
    t_ns = np.round(result.t * 1e9).astype(np.int64)
    stamps, odom = collector.series('odom')
    assert len(stamps) == len(t_ns), 'one odometry per control period, t = 0 .. duration'
    assert np.array_equal(stamps, t_ns)
    np.testing.assert_allclose(odom[:, :3], result.pose, atol=TOL, rtol=0)
    np.testing.assert_allclose(odom[:, 3:], result.twist, atol=TOL, rtol=0)
    ws, wrench = collector.series('wrench')
    n = len(ws)
    assert n >= len(t_ns) - 1
    np.testing.assert_allclose(wrench, result.wrench[:n], atol=TOL, rtol=0)
    ss, state = collector.series('state')
    np.testing.assert_allclose(state[:, 2:6], result.mu_hat[:len(ss)], atol=TOL, rtol=0)
    np.testing.assert_allclose(state[:, 6], result.rho_hat[:len(ss)], atol=TOL, rtol=0)
    np.testing.assert_allclose(state[:, 8], result.torque_demand[:len(ss)], atol=TOL, rtol=0)
    cs, cmd = collector.series('cmd')
    np.testing.assert_allclose(cmd, result.v_c[:len(cs)], atol=TOL, rtol=0)


@pytest.mark.parametrize('executor', EXECUTORS)
def test_in_process_bringup_equals_offline_simulation(executor):
    """The four nodes on one executor (of either kind) reproduce simulate() (uncertain)."""
    path = os.path.join(CONFIG, 'uncertain.yaml')
    finished, collector, _ = run_bringup(path, DURATION, executor=executor)
    assert finished, 'the lockstep run reached its duration'
    result = simulate(load_scenario(path), DURATION)
    assert np.max(result.mu_hat) > 0.0, 'the adaptation is exercised'
    _compare(collector, result)


def test_four_processes_equal_offline_simulation(ros_context):
    """
    The four nodes as four processes reproduce simulate() too, seen by a slow observer.

    The observer sleeps 5 ms on every odometry message, longer than a lockstep step of the
    four nodes takes: it falls behind the loop by hundreds of steps and must still hear each
    one (it keeps all it is sent). With keep-last 100 it lost steps and the run never reached
    its count (CI, a loaded machine). Every node waits for the observer's subscriptions
    (``wait_for_subscribers``): its own side of the match comes first, and without the wait
    a loaded machine's plant matched it after starting (the first 14 of 501 steps lost).
    """
    import subprocess
    import sys

    from rclpy.executors import SingleThreadedExecutor

    from ros_helpers import spin_until, unique
    from ros_loop import Collector

    path = os.path.join(CONFIG, 'uncertain.yaml')
    executor = SingleThreadedExecutor(context=ros_context)
    # in a namespace of its own, with its own clock: the nodes wait for a subscriber named
    # collector, and one elsewhere on the domain's /odom (CI) let the plant's t = 0 go first
    ns = '/' + unique('equivalence')
    collector = Collector(context=ros_context, namespace=ns, odom_delay_s=0.005, keep_all=True,
                          every_output=True)
    executor.add_node(collector)
    procs = []
    try:
        held = ['-r', f'__ns:={ns}', '-r', '/clock:=clock',
                '-p', f'wait_for_subscribers:=[{collector.get_name()}]']
        for node in ('reference_cart', 'kinematic_commander', 'dynamic_controller'):
            procs.append(subprocess.Popen(
                [sys.executable, '-m', f'mobile_robot_control.nodes.{node}',
                 '--ros-args', '--params-file', path, *held]))
        # the observer must hear every step: wait until it is matched to the three nodes
        assert spin_until(executor, lambda: collector.matched(
            'reference', 'cmd_vel', 'cmd_wrench', 'controller_state', 'tracking_error'), 60.0)
        plant = subprocess.Popen(
            [sys.executable, '-m', 'mobile_robot_control.nodes.plant_simulator',
             '--ros-args', '--params-file', path, '-p', f'duration_s:={DURATION}',
             '-p', 'start_min_subscribers:=3', *held])
        procs.append(plant)
        n_expected = int(round(DURATION * 100)) + 1
        heard = spin_until(executor, lambda: len(collector.odom) >= n_expected, 90.0)
        missing = sorted(set(range(0, n_expected * 10_000_000, 10_000_000)) - set(collector.odom))
        assert heard, (f'{len(collector.odom)} of {n_expected} odometry steps heard (missing: '
                       f'{[t * 1e-9 for t in missing[:5]]} s); exit codes (None: running): '
                       f'{[p.poll() for p in procs]}')
        assert plant.wait(timeout=30) == 0, 'the plant exits 0 at its duration'
        spin_until(executor, lambda: False, 0.3)
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            p.wait(timeout=10)
        collector.destroy_node()
        executor.shutdown()
    result = simulate(load_scenario(path), DURATION)
    _compare(collector, result)
