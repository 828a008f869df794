# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Nodes that say what they do.

* each node logs one start-up line: its time mode, rate and key parameters, with the
  values it runs with (a ``-p`` override included);
* the lockstep plant says once that it waits, for how many subscribers, once that it
  starts, and when it has finished, after how many simulated seconds;
* a lockstep controller at another rate than the plant's says so, and the loop does not run
  (the plant reports the step it waits for);
* ``/diagnostics`` carries the node's time: its ROS clock with ``use_sim_time``, and in
  lockstep without it the simulated time it has reached (the stamps of its outputs).

The first two run the four nodes as four processes (lockstep, ``config/paper.yaml``).
"""

import os
import re
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from conftest import CONFIG
from ros_helpers import spin_until
from mobile_robot_control.nodes.conversions import ns_to_stamp, stamp_ns
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.qos import CLOCK_QOS

pytestmark = pytest.mark.ros

PARAMS = os.path.join(CONFIG, 'paper.yaml')
NODES = ('plant_simulator', 'reference_cart', 'kinematic_commander', 'dynamic_controller')
LINE = re.compile(r'^\[(\w+)\] \[[\d.]+\] \[(\w+)\]: (.*)$')
# what each start-up line says with paper.yaml (and the plant's -p mass:=60.0)
STARTUP = {
    'plant_simulator': ('lockstep at 100 Hz: dynamic plant on cmd_wrench, physics at 1000 Hz; '
                        'm = 60 kg, I = 6 kg m^2, d = 0.1 m', 'from (-0.5, -0.5, 0)',
                        'for 0.5 s'),
    'reference_cart': ('lockstep, on each /clock: circle: v_r = 0.5 m/s, w_r = 0.125 rad/s; '
                       'from (0, 0, 0)',),
    'kinematic_commander': ('lockstep at 100 Hz: eq. 9 (reversible law): k1 = 10, k2 = 8, '
                            'k3 = 20', 'waits for reference/accel'),
    'dynamic_controller': ('lockstep at 100 Hz: controller robust_adaptive (proof law); '
                           'nominal m_o = 50 kg', 'wheel torque limit 20 N m'),
}


def _start(node, log_dir, *ros_args):
    env = dict(os.environ, RCUTILS_LOGGING_BUFFERED_STREAM='0', PYTHONUNBUFFERED='1')
    path = os.path.join(log_dir, f'{node}.log')
    with open(path, 'w') as out:
        proc = subprocess.Popen([sys.executable, '-m', f'mobile_robot_control.nodes.{node}',
                                 '--ros-args', '--params-file', PARAMS, *ros_args],
                                stdout=out, stderr=subprocess.STDOUT, env=env)
    return proc, path


def _lines(path):
    """Return ``(level, node, text)`` of each log line of a node's output."""
    with open(path, encoding='utf-8') as f:
        return [m.groups() for m in map(LINE.match, f.read().splitlines()) if m]


def _wait_for(path, text, timeout_s):
    """Wait until a line of the log at ``path`` contains ``text`` (bounded); return it."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = [line for line in _lines(path) if text in line[2]]
        if found:
            return found[0]
        time.sleep(0.05)
    return None


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


@pytest.mark.slow
def test_four_processes_say_what_they_do(own_domain, tmp_path):
    """
    One start-up line each; the plant waits (said once), starts and finishes, exit 0.

    In a domain of its own: the plant counts the subscribers of the absolute ``/odom``, and
    those of an earlier test's processes still leaving the session's domain were counted
    (``now 3``).
    """
    procs, logs = [], {}
    try:
        p, logs['plant_simulator'] = _start('plant_simulator', str(tmp_path),
                                            '-p', 'duration_s:=0.5', '-p', 'mass:=60.0')
        procs.append(p)
        assert _wait_for(logs['plant_simulator'], 'lockstep: waiting for', 60.0), \
            'the plant says it waits'
        for node in NODES[1:]:
            p, logs[node] = _start(node, str(tmp_path))
            procs.append(p)
        assert procs[0].wait(timeout=120) == 0, 'the plant finishes and exits 0'
        for node in NODES[1:]:
            assert _wait_for(logs[node], 'lockstep', 30.0), node
    finally:
        _stop(procs)
    for node, path in logs.items():
        # the INFO lines (without tf2_msgs, the plant and the cart warn once that /tf is off)
        info = [text for level, name, text in _lines(path) if name == node and level == 'INFO']
        startup = [text for text in info if text.startswith(('lockstep at', 'lockstep, on'))]
        assert len(startup) == 1, (node, info)
        for part in STARTUP[node]:
            assert part in startup[0], (node, part, startup[0])
        assert info[0] == startup[0], 'the start-up line comes first'
    plant = [text for _, _, text in _lines(logs['plant_simulator'])]
    waiting = [t for t in plant if t.startswith('lockstep: waiting for')]
    assert waiting == ['lockstep: waiting for 1 subscriber of odom (now 0) and a publisher '
                       'of cmd_wrench'], plant
    assert sum(t.startswith('lockstep: starting at t = 0 s') for t in plant) == 1, plant
    finished = [t for t in plant if t.startswith('finished after')]
    assert len(finished) == 1 and finished[0].startswith(
        'finished after 0.5 s simulated (50 steps in '), plant


@pytest.mark.slow
def test_lockstep_rate_mismatch_is_said_and_not_run(own_domain, tmp_path):
    """
    ``-p control_rate_hz:=200.0`` to the controller alone: it refuses, the plant says why.

    In a domain of its own, as the test above: no other test's controller answers ``/odom``.
    """
    procs, logs = [], {}
    try:
        for node in NODES:
            extra = {'plant_simulator': ['-p', 'step_timeout_s:=0.3'],
                     'dynamic_controller': ['-p', 'control_rate_hz:=200.0']}.get(node, [])
            p, logs[node] = _start(node, str(tmp_path), *extra)
            procs.append(p)
        error = _wait_for(logs['dynamic_controller'], 'odometry every 10.000 ms', 60.0)
        assert error is not None and error[0] == 'ERROR', 'the controller says so'
        assert 'control_rate_hz 200 (5.000 ms)' in error[2] and 'no wrench' in error[2]
        warning = _wait_for(logs['plant_simulator'], 'lockstep step at t = 0.010 s: no '
                            'cmd_wrench', 30.0)
        assert warning is not None, 'the plant reports the step it waits for'
        assert all(p.poll() is None for p in procs)
    finally:
        _stop(procs)


def test_lockstep_diagnostics_carry_the_simulated_time():
    """Without use_sim_time, each loop node's /diagnostics stamp is the time it reached."""
    from mobile_robot_control.nodes.bringup import Loop
    ctx = Context()
    rclpy.init(context=ctx, args=['--ros-args', '--params-file', PARAMS])
    executor = SingleThreadedExecutor(context=ctx)
    probe = Node('diag_probe', context=ctx)
    stamps = {}
    probe.create_subscription(DiagnosticArray, '/diagnostics', lambda m: stamps.update(
        {st.name: stamp_ns(m.header.stamp) for st in m.status}), 10)
    executor.add_node(probe)
    loop = None
    try:
        loop = Loop(executor, duration_s=0.3, context=ctx)
        assert spin_until(executor, loop.plant.done.done, 60.0)
        stamps.clear()
        names = {n.get_fully_qualified_name() for n in loop.nodes}
        assert spin_until(executor, lambda: names <= set(stamps), 10.0), stamps
        for name in names:
            assert stamps[name] == 300_000_000, (name, stamps[name])
    finally:
        if loop is not None:
            loop.destroy()
        probe.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)


def test_diagnostics_stamp_follows_use_sim_time(ros_context):
    """With use_sim_time, /diagnostics is stamped with the node's clock: /clock's time."""
    node = KinematicCommanderNode(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('time_mode', value='realtime')])
    probe = Node('clock_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (node, probe):
        executor.add_node(n)
    clock = probe.create_publisher(Clock, '/clock', CLOCK_QOS)
    stamps = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', lambda m: stamps.extend(
        stamp_ns(m.header.stamp) for st in m.status if st.name == '/kinematic_commander'), 10)
    sim_ns = 12_345_000_000
    try:
        assert spin_until(executor, lambda: clock.get_subscription_count() > 0, 10.0)

        def ticking():
            clock.publish(Clock(clock=ns_to_stamp(sim_ns)))
            return node.get_clock().now().nanoseconds == sim_ns
        assert spin_until(executor, ticking, 10.0)
        assert spin_until(executor, lambda: stamps, 5.0)
        assert stamps[-1] == sim_ns
    finally:
        node.destroy_node()
        probe.destroy_node()
        executor.shutdown()
