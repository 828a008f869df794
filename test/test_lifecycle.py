# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The managed dynamic_controller, driven by the real ``ros2 lifecycle``.

``managed: true``: the controller starts unconfigured and its effort path sends zeros; the
transitions go through its lifecycle services with ``ros2 lifecycle set`` (ros2lifecycle of
``../shared/ros2-tools``), as nav2's lifecycle manager or an operator would call them. On
:mod:`robot_emulator`'s robot (it keeps the last effort it received), with the cart moving
from the start: unconfigured and inactive the robot stays at rest on zero efforts;
``activate`` starts control (the robot follows the cart); ``deactivate`` brakes it to rest
(within 1.5 s of the transition, measured from its true motion) and then sends zeros, which
the robot holds; ``cleanup`` and ``shutdown`` keep the zeros coming. The states are read back
with ``ros2 lifecycle get``, and every transition is seen on ``~/transition_event``.
"""

import subprocess
import time

from lifecycle_msgs.msg import TransitionEvent
import pytest

from mobile_robot_control.nodes.qos import LOOP_QOS
from robot_emulator import emulated_robot, logs, still
from test_faults import NAMESPACE

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.serial]  # real time: alone

NODE = f'{NAMESPACE}/dynamic_controller'
REST_WITHIN_S = 1.5
HOLD_S = 1.0


@pytest.fixture
def cli(ros2_cli_env):
    """
    Yield the ``ros2`` environment with a daemon of its own running; stopped after.

    The daemon keeps the graph: each ``ros2 lifecycle`` call asks it instead of discovering
    the graph anew (seconds each, and a node may be missed).
    """
    def daemon(verb):
        subprocess.run(['ros2', 'daemon', verb], env=ros2_cli_env, capture_output=True,
                       timeout=60)
    daemon('start')
    try:
        yield ros2_cli_env
    finally:
        daemon('stop')


def _lifecycle(env, *args, timeout_s=60.0):
    """Return the output of ``ros2 lifecycle <args>`` once it has found the node (bounded)."""
    deadline = time.monotonic() + timeout_s
    while True:
        proc = subprocess.run(['ros2', 'lifecycle', *args], env=env, capture_output=True,
                              text=True, timeout=60)
        out = (proc.stdout + proc.stderr).strip()
        if 'Node not found' not in out or time.monotonic() > deadline:
            return out
        time.sleep(0.5)


def _set(env, transition):
    out = _lifecycle(env, 'set', NODE, transition)
    assert out == 'Transitioning successful', (transition, out)


def _state(env):
    return _lifecycle(env, 'get', NODE)


def test_managed_controller_through_ros2_lifecycle(ros_context, cli, tmp_path):
    with emulated_robot(ros_context, str(tmp_path), wait_moving=False,
                        extra={'dynamic_controller': ['-p', 'managed:=true']}) as robot:
        events = []   # (arrival wall time, the state it goes to)
        listener = robot.cart   # a node of the test's executor
        listener.create_subscription(
            TransitionEvent, f'{NODE}/transition_event',
            lambda m: events.append((time.time(), m.goal_state.label)), LOOP_QOS)

        def zeros_held(since_s, n=30):
            """Whether ``n`` efforts the robot applied after ``since_s`` were all zero."""
            held = robot.cable.efforts_since(since_s)
            return len(held) >= n and all(e == (0.0, 0.0) for e in held)

        def commands_zero(since_s, n=30):
            sent = [d for t, d in robot.efforts.commands if t > since_s]
            return len(sent) >= n and all(d == (0.0, 0.0) for d in sent)

        assert _state(cli) == 'unconfigured [1]'
        t0 = time.time()
        assert robot.wait_until(lambda: commands_zero(t0) and zeros_held(t0), 10.0), \
            'unconfigured: zero efforts\n' + logs(robot.processes)
        assert all(still(o) for o in robot.odom_after(t0)), 'the robot stays at rest'

        _set(cli, 'configure')
        t1 = time.time()
        assert robot.wait_until(lambda: commands_zero(t1) and zeros_held(t1), 10.0)
        assert all(still(o) for o in robot.odom_after(t0)), 'inactive: at rest'

        _set(cli, 'activate')
        assert robot.wait_until(robot.moving, 40.0), 'active: the robot follows the cart\n' \
            + logs(robot.processes)

        _set(cli, 'deactivate')
        t_deactivated = next(t for t, label in events if label == 'deactivating')
        t_end = t_deactivated + REST_WITHIN_S + HOLD_S
        assert robot.wait_until(lambda: robot.observer.odom[-1][0] > t_end, 20.0)
        window = [o for o in robot.odom_after(t_deactivated + REST_WITHIN_S) if o[0] <= t_end]
        moving = [o for o in window if not still(o)]
        assert window and not moving, (f'at rest 1.5 s after the deactivation: {moving[:3]}\n'
                                       + robot.timeline(t_deactivated - 0.5, t_end) + '\n'
                                       + logs(robot.processes))
        assert zeros_held(t_deactivated + REST_WITHIN_S), 'then zero efforts, held'
        assert _state(cli) == 'inactive [2]'

        _set(cli, 'cleanup')
        _set(cli, 'shutdown')
        assert _state(cli) == 'finalized [4]'
        t_final = time.time()
        assert robot.wait_until(lambda: commands_zero(t_final) and zeros_held(t_final), 10.0), \
            'finalized: zeros until the process ends'
        assert [label for _, label in events] == [
            'configuring', 'inactive', 'activating', 'active', 'deactivating', 'inactive',
            'cleaningup', 'unconfigured', 'shuttingdown', 'finalized'], events
        log = robot.processes.log('dynamic_controller')
        for line in ('managed: zero efforts until activated', 'configured: zero efforts',
                     'active: controlling', 'deactivated: braking to rest, then zero efforts',
                     'cleaned up: unconfigured'):
            assert line in log, (line, log)
        assert robot.processes.alive()
