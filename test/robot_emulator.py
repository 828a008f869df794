# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A robot emulator for the effort-path tests: what a ros2_control robot does.

A ros2_control robot whose wheels an ``effort_controllers/JointGroupEffortController``
drives keeps applying the last effort it received, for as long as nothing else arrives: it
has no "command timeout" of a simulated plant (its hardware interface may have one: see
docs/usage.md). The emulator is the real-time ``plant_simulator`` with
``command_interface: effort`` and ``cmd_timeout_s: 0`` (the last command held forever),
its true motion on ``true/odom`` (what the tests measure) and its wheels'
``joint_states`` on ``hardware/joint_states``. :class:`JointStatesCable`, a node of the test
process, relays those to ``joint_states``, which ``wheel_odometry`` turns into the ``odom``
the commander and the controller close the loop on; cutting the cable stops the
controller's feedback while the physics goes on, as an unplugged encoder or a dead
joint_state_broadcaster would. The cable also keeps the efforts the emulator applies (the
``effort`` of its joint states: the torques it holds), which the tests read.

The nodes run as processes (``test_faults.NodeProcesses``, output in files); the reference
cart is a node of the test process (no signal goes to it). The test's nodes spin in a
thread of their own, so that the cable carries the joint states whatever the test's main
thread does (it builds the cart, evaluates what it waits for). :func:`emulated_robot` starts
them, the robot on the reference, and waits (bounded) until it follows the cart.
"""

import contextlib
import os
import threading
import time

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from mobile_robot_control.bag.cdr import joint_state_from_cdr
from mobile_robot_control.nodes.qos import LOOP_QOS, REALTIME_INPUT_QOS
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from test_faults import NAMESPACE, Observer, PARAMS
from test_watchdogs import LoggedProcesses

EFFORT_TOPIC = 'effort_controller/commands'
START = '[0.0, 0.0, 0.0]'  # the robot where the cart starts: no start-up transient
ROBOT_ARGS = {
    # the robot: holds the last effort forever, its true motion and its wheels elsewhere
    'plant_simulator': ['-p', 'command_interface:=effort', '-p', 'cmd_timeout_s:=0.0',
                        '-p', 'enable_odom_tf:=false', '-p', f'initial_pose:={START}',
                        '-r', 'joint_states:=hardware/joint_states', '-r', 'odom:=true/odom'],
    'wheel_odometry': ['-p', 'enable_odom_tf:=false', '-p', f'initial_pose:={START}'],
    'dynamic_controller': ['-p', 'command_interface:=effort'],
    'kinematic_commander': [],
}
CRUISE_M_S = (0.4, 0.6)   # the cart drives at 0.5 m/s: the robot cruises behind it
CRUISE_S = 0.5   # for this long before a test begins


class JointStatesCable(Node):
    """
    ``hardware/joint_states`` -> ``joint_states`` while :attr:`connected`; keeps the efforts.

    Relays the CDR bytes as they came (no message objects), the newest only (keep-last 1,
    as a real-time subscriber: no backlog of old states after a stall). :attr:`efforts` is
    ``[(arrival wall time [s], (effort, ...))]`` of every joint state of the emulator.
    """

    def __init__(self, **kwargs):
        super().__init__('joint_states_cable', namespace=NAMESPACE, **kwargs)
        self.connected = True
        self.efforts = []
        self.relayed = 0
        self.pub = self.create_publisher(JointState, 'joint_states', LOOP_QOS)
        self.create_subscription(JointState, 'hardware/joint_states', self._on_joints,
                                 REALTIME_INPUT_QOS, raw=True)

    def _on_joints(self, data):
        self.efforts.append((time.time(), joint_state_from_cdr(data).effort))
        if self.connected:
            self.pub.publish(data)
            self.relayed += 1

    def efforts_since(self, t_s):
        """Return the efforts the emulator applied in the joint states that came after ``t_s``."""
        return [e for t, e in self.efforts if t > t_s]


class EffortWatcher(Node):
    """The controller's effort commands, as the emulator's JointGroupEffortController gets them."""

    def __init__(self, **kwargs):
        super().__init__('effort_watcher', namespace=NAMESPACE, **kwargs)
        self.commands = []  # (arrival wall time [s], data)
        self.create_subscription(Float64MultiArray, EFFORT_TOPIC,
                                 lambda m: self.commands.append((time.time(), tuple(m.data))),
                                 LOOP_QOS)


class Robot:
    """What :func:`emulated_robot` yields: the executor, the nodes of the test, the processes."""

    def __init__(self, executor, observer, cable, efforts, processes, cart):
        self.executor, self.observer, self.cable = executor, observer, cable
        self.efforts, self.processes, self.cart = efforts, processes, cart

    def wait_until(self, predicate, timeout_s, period_s=0.02):
        """Wait until ``predicate()`` holds, evaluated every ``period_s``; bounded."""
        return wait_until(predicate, timeout_s, period_s)

    def moving(self, speed=0.3):
        """Whether the robot's true speed is above ``speed`` [m/s]."""
        odom = self.observer.odom
        return bool(odom) and odom[-1][3] > speed

    def cruising(self):
        """Whether the robot's true speed has been within :data:`CRUISE_M_S` for 0.5 s."""
        odom = self.observer.odom
        if not odom or odom[-1][0] - odom[0][0] < CRUISE_S:
            return False
        recent = [o[3] for o in odom[-100:] if o[0] > odom[-1][0] - CRUISE_S]
        return all(CRUISE_M_S[0] < v < CRUISE_M_S[1] for v in recent)

    def timeline(self, t_from, t_to, step_s=0.1):
        """
        Return what happened from ``t_from`` to ``t_to`` (wall time [s]), a line per step.

        The true ``v, w``, the newest effort command of the controller and the effort the
        robot applied, for an assertion's message.
        """
        lines = []
        t = t_from
        while t <= t_to:
            odom = [o for o in self.observer.odom if o[0] <= t]
            cmd = [d for s, d in self.efforts.commands if s <= t]
            held = [e for s, e in self.cable.efforts if s <= t]
            v, w = odom[-1][3:] if odom else (float('nan'),) * 2
            lines.append(f'{t - t_from:+6.2f} s: v {v:+.3f} w {w:+.3f}; command '
                         f'{_pair(cmd[-1]) if cmd else "-"}; held '
                         f'{_pair(held[-1]) if held else "-"}')
            t += step_s
        return '\n'.join(lines)

    def odom_after(self, t_s):
        """Return the true odometry ``(stamp, x, y, v, w)`` stamped after ``t_s``."""
        return [o for o in self.observer.odom if o[0] > t_s]


def _pair(x):
    return '(' + ', '.join(f'{v:+.2f}' for v in x) + ')'


def still(o, speed=0.05):
    """Whether a true odometry sample ``(stamp, x, y, v, w)`` is at rest (|v|, |w| < speed)."""
    return abs(o[3]) < speed and abs(o[4]) < speed


def first_rest(odom, speed=0.05):
    """Return the stamp from which every sample of ``odom`` is at rest, or ``None``."""
    moving = [o[0] for o in odom if not still(o, speed)]
    rest = [o[0] for o in odom if not moving or o[0] > moving[-1]]
    return rest[0] if rest else None


def wait_until(predicate, timeout_s, period_s=0.02):
    """Return once ``predicate()`` holds (True) or ``timeout_s`` have passed (its last value)."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        time.sleep(period_s)
    return True


@contextlib.contextmanager
def emulated_robot(context, log_dir, extra=None, cart_args=(), wait_moving=True):
    """
    Run the emulated robot and the loop on it; yield a :class:`Robot`; stop everything after.

    ``extra`` maps a node to more ROS arguments (after :data:`ROBOT_ARGS`'); ``cart_args``
    are the reference cart's. The cart starts once the other nodes are up; with
    ``wait_moving``, the context is entered once the robot cruises behind it (bounded).
    """
    executor = SingleThreadedExecutor(context=context)
    observer = Observer(truth='true/odom', context=context)
    cable = JointStatesCable(context=context)
    efforts = EffortWatcher(context=context)
    for node in (observer, cable, efforts):
        executor.add_node(node)
    args = {node: list(a) + list((extra or {}).get(node, ())) for node, a in ROBOT_ARGS.items()}
    processes = LoggedProcesses(log_dir, args)
    cart = None
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        for node in ('plant_simulator', 'wheel_odometry', 'kinematic_commander',
                     'dynamic_controller'):
            processes.start(node)
        assert wait_until(lambda: observer.odom and cable.relayed > 0 and all(
            observer.count_publishers(t) > 0 for t in ('odom', 'cmd_vel', EFFORT_TOPIC)),
            60.0), logs(processes)
        cart = ReferenceCartNode(context=context, cli_args=[
            '--ros-args', '--params-file', PARAMS, '-p', 'time_mode:=realtime',
            '-p', 'enable_odom_tf:=false', '-r', f'__ns:={NAMESPACE}', *cart_args])
        executor.add_node(cart)
        robot = Robot(executor, observer, cable, efforts, processes, cart)
        if wait_moving:
            assert robot.wait_until(robot.cruising, 40.0), 'the robot follows the cart\n' + \
                logs(processes)
        assert processes.alive(), logs(processes)
        yield robot
    finally:
        processes.stop_all()
        executor.shutdown()   # ends the spin
        spinner.join(timeout=10.0)
        for node in (cart, observer, cable, efforts):
            if node is not None:
                node.destroy_node()


def _spin(executor):
    """Spin ``executor`` until it is shut down (the test's thread of nodes)."""
    with contextlib.suppress(Exception):   # the context's shutdown ends it too
        executor.spin()


def logs(processes):
    """Return every node's output so far (for an assertion's message)."""
    out = []
    for node in processes.logs:
        if os.path.exists(processes.logs[node]):
            out.append(f'--- {node}\n{processes.log(node)[-3000:]}')
    return '\n'.join(out)
