# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The launch files with the real ``ros2 launch``.

``ros2 launch`` comes from ``../shared/ros2-tools`` (on a Jazzy machine, from the ROS
install); its ``install.sh`` registers this checkout in the venv's ament index, so that
``ros2 launch mobile_robot_control ...`` finds ``launch/`` as a colcon install would
(``test_colcon_install.py`` checks that colcon installs the launch files). ``ros2 launch``
is started in a session of its own and signalled as a process group (ros2-tools README).
Every launch runs in a namespace of its own.
"""

import math
import os
import re
import signal
import subprocess
import time
import warnings

from mcap_ros2.reader import read_ros2_messages
import pytest
import yaml

from conftest import CONFIG
from ros_helpers import in_the_participant_deletion, spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator')
DURATION = 2.0
STEPS = int(round(DURATION * 100)) + 1  # paper.yaml: 100 Hz, t = 0 .. DURATION
LOOP_TOPICS = ('odom', 'joint_states', 'clock', 'reference', 'reference/accel', 'cmd_vel',
               'cmd_accel', 'cmd_wrench', 'controller_state', 'tracking_error')


def _launch(env, log, *args):
    return subprocess.Popen(['ros2', 'launch', 'mobile_robot_control', *args], env=env,
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc):
    """SIGINT the launch's process group, then SIGKILL it if it does not end (bounded)."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)


def _finished_cleanly(out, names):
    """Whether launch says of each of ``names`` that its process finished cleanly."""
    return all(any(line.startswith(f'[INFO] [{n}-') and 'process has finished cleanly' in line
                   for line in out.splitlines()) for n in names)


def _output_of(out, name):
    """Return the lines ``ros2 launch`` printed of the process ``name``, without their prefix."""
    prefix = re.compile(rf'^\[{re.escape(name)}-\d+\] ?')
    return '\n'.join(prefix.sub('', line) for line in out.splitlines() if prefix.match(line))


def _died_with_1(out, name):
    """Whether launch says that the process ``name`` died with exit code 1."""
    return any(line.startswith(f'[ERROR] [{name}-') and 'process has died' in line
               and 'exit code 1,' in line for line in out.splitlines())


def _assert_ended_cleanly(rc, out, names):
    """
    Exit 0, each of ``names`` finished cleanly, none died; except the middleware's livelock.

    At most one of them may instead have died with status 1 inside the DDS participant's
    deletion, ended by the clean-up watchdog (``ros_helpers.in_the_participant_deletion``:
    Fast DDS 2.14.5, when peers leave at the same moment); the launch then exits 1
    (``loop.launch.py`` reports a failed node), and the test warns. Anything else fails.
    """
    stuck = [n for n in names
             if _died_with_1(out, n) and in_the_participant_deletion(_output_of(out, n))]
    assert len(stuck) <= 1, (stuck, out)
    assert _finished_cleanly(out, [n for n in names if n not in stuck]), out
    if not stuck:
        assert rc == 0 and 'has died' not in out, out
        return
    assert rc == 1 and out.count('process has died') == 1, out
    warnings.warn(f'{stuck[0]}: the Fast DDS participant deletion livelock (see '
                  'nodes/executor.py bounded_cleanup); the watchdog ended it, status 1')


def _stamp(msg):
    t = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
    return t.sec, t.nanosec


def test_loop_launch_runs_to_its_end_and_records_the_bag(launch_env, tmp_path):
    """
    duration_s set: the plant's end ends the launch, exit 0; the bag has the whole run.

    Every node's publishers wait until they have matched the recorder's subscriptions
    (``wait_for_subscribers``, from the publisher's side, which a loaded machine makes last).

    Read back with the independent mcap_ros2 reader: every loop topic in the namespace has
    one message per step, and ``/tf`` the plant's and the cart's transforms, each at the pose
    of the odometry of the same stamp.
    """
    ns = f'launch_loop_{os.getpid()}'
    bag = tmp_path / 'run.mcap'
    log_path = tmp_path / 'launch.log'
    with open(log_path, 'w') as log:
        proc = _launch(launch_env, log, 'loop.launch.py', f'namespace:={ns}',
                       f'duration_s:={DURATION}', 'record:=true', f'bag:={bag}')
        try:
            rc = proc.wait(timeout=240)
        finally:
            _stop(proc)
    out = log_path.read_text()
    assert 'plant_simulator has finished: shutting the loop down' in out, out
    _assert_ended_cleanly(rc, out, NODES + ('recorder',))
    messages = {}
    with open(bag, 'rb') as f:
        for m in read_ros2_messages(f):
            messages.setdefault(m.channel.topic, []).append(m.ros_msg)
    for topic in LOOP_TOPICS:
        # one message per step (a lockstep plant waiting for an answer re-sends its state)
        stamps = {_stamp(m) for m in messages.get(f'/{ns}/{topic}', [])}
        said = [line for line in out.splitlines() if 'recorder' in line or 'lockstep' in line]
        assert len(stamps) == STEPS, (topic, sorted(messages), said)
    odom = {(o.header.stamp.sec, o.header.stamp.nanosec): o.pose.pose
            for o in messages[f'/{ns}/odom']}
    ref = {(o.header.stamp.sec, o.header.stamp.nanosec): o.pose.pose
           for o in messages[f'/{ns}/reference']}
    transforms = [t for m in messages['/tf'] for t in m.transforms]
    sent = {(child, stamp) for child, poses in (('base_link', odom), ('reference', ref))
            for stamp in poses}
    got = {(t.child_frame_id, (t.header.stamp.sec, t.header.stamp.nanosec)) for t in transforms}
    assert len(transforms) == len(messages['/tf']) == 2 * STEPS, \
        ('one per node and step', 'missing', sorted(sent - got), 'extra', sorted(got - sent))
    by_child = {}
    for t in transforms:
        assert t.header.frame_id == 'odom'
        by_child.setdefault(t.child_frame_id, {})[(t.header.stamp.sec,
                                                   t.header.stamp.nanosec)] = t.transform
    assert sorted(by_child) == ['base_link', 'reference']
    for child, poses in (('base_link', odom), ('reference', ref)):
        tf = by_child[child]
        assert sorted(tf) == sorted(poses) and len(tf) == STEPS
        for stamp, pose in poses.items():
            tr = tf[stamp]
            assert (tr.translation.x, tr.translation.y, tr.translation.z) == \
                (pose.position.x, pose.position.y, 0.0)
            q = pose.orientation
            assert (tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w) == \
                (q.x, q.y, q.z, q.w)
    assert math.hypot(*[odom[max(odom)].position.x - odom[min(odom)].position.x,
                        odom[max(odom)].position.y - odom[min(odom)].position.y]) > 0.1, \
        'the robot moved'


def test_a_failing_node_ends_the_loop_launch_with_exit_1(launch_env, tmp_path):
    """The recorder refuses an existing bag: the launch ends (no lockstep wait), exit 1."""
    bag = tmp_path / 'exists.mcap'
    bag.write_bytes(b'kept')
    log_path = tmp_path / 'launch.log'
    with open(log_path, 'w') as log:
        proc = _launch(launch_env, log, 'loop.launch.py', f'namespace:=launch_fail_{os.getpid()}',
                       f'duration_s:={DURATION}', 'record:=true', f'bag:={bag}')
        try:
            rc = proc.wait(timeout=120)
        finally:
            _stop(proc)
    out = log_path.read_text()
    assert rc == 1, out
    assert 'refusing to overwrite' in out and 'recorder-4 failed (exit status 2)' in out, out
    assert _finished_cleanly(out, NODES), 'the others were shut down: ' + out
    assert bag.read_bytes() == b'kept'


def _kill_node(ns, name):
    """SIGKILL the node process ``name`` of the launch in namespace ``ns``; return its pid."""
    out = subprocess.run(['pgrep', '-f', f'{name} .*__ns:=/{ns}'], capture_output=True,
                         text=True).stdout.split()
    pids = [int(p) for p in out]
    assert len(pids) == 1, (name, ns, out)
    os.kill(pids[0], signal.SIGKILL)
    return pids[0]


def _kill_the_controller_mid_run(launch_env, tmp_path, ros_context, respawn):
    """Run the lockstep loop launch, SIGKILL its controller after 1 s simulated; return all."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from mobile_robot_control.nodes.qos import LOOP_QOS

    ns = f'launch_kill_{respawn}_{os.getpid()}'
    probe = Node('launch_probe', namespace=ns, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    odom, wrench = [], []
    probe.create_subscription(Odometry, 'odom', odom.append, LOOP_QOS)
    probe.create_subscription(WrenchStamped, 'cmd_wrench',
                              lambda m: wrench.append((time.time(), m)), LOOP_QOS)
    # the plant starts once the probe hears odom too (the commander's, the controller's and
    # the probe's subscriptions), and each controller process holds its wrenches until the
    # probe hears them: else a fast loop can end before the probe has matched the plant, or
    # the respawned controller
    with open(os.path.join(CONFIG, 'paper.yaml'), encoding='utf-8') as f:
        scenario = yaml.safe_load(f)
    scenario['/**']['ros__parameters']['start_min_subscribers'] = 3
    scenario['/**/dynamic_controller'] = {
        'ros__parameters': {'wait_for_subscribers': ['launch_probe']}}
    params = tmp_path / 'paper_probed.yaml'
    params.write_text(yaml.safe_dump(scenario))
    log_path = tmp_path / 'launch.log'
    try:
        with open(log_path, 'w') as log:
            proc = _launch(launch_env, log, 'loop.launch.py', f'namespace:={ns}',
                           f'params_file:={params}', 'duration_s:=6.0',
                           f'respawn:={respawn}')
            try:
                assert spin_until(executor, lambda: odom and odom[-1].header.stamp.sec >= 1
                                  or proc.poll() is not None, 120.0), log_path.read_text()
                assert proc.poll() is None, log_path.read_text()
                killed_at, answers = time.time(), len(wrench)
                _kill_node(ns, 'dynamic_controller')
                assert spin_until(executor, lambda: proc.poll() is not None, 240.0), \
                    log_path.read_text()
                rc = proc.wait(timeout=60)
            finally:
                _stop(proc)
    finally:
        probe.destroy_node()
        executor.shutdown()
    return rc, log_path.read_text(), odom, wrench[answers:], killed_at


def test_a_killed_controller_is_respawned_and_the_loop_goes_on(launch_env, tmp_path,
                                                               ros_context):
    """
    respawn:=true: a SIGKILLed controller is started again and the loop runs to its end.

    The lockstep plant re-sends its state until a controller answers: the new one does
    (its adaptation from mu_init), and the robot tracks on to the run's end, exit 0.
    """
    rc, out, odom, after, killed_at = _kill_the_controller_mid_run(
        launch_env, tmp_path, ros_context, 'true')
    assert 'dynamic_controller-3 died (exit status -9): starting it again' in out, out
    assert rc == 0 and 'plant_simulator has finished' in out, out
    # the new process says it has started (its start-up line, with its ROS time stamp)
    starts = [float(m.group(1)) for m in re.finditer(
        r'^\[dynamic_controller-3\] .*?\[INFO\] \[(\d+\.\d+)\] \[[\w.]+\]: lockstep at '
        r'100 Hz: controller ',
        out, re.M)]
    assert len(starts) == 2, out
    print(f'the controller was back {starts[1] - killed_at:.2f} s after its SIGKILL '
          f'(respawn delay 1 s)')
    assert after, 'and answers the plant'
    last = odom[-1]
    assert (last.header.stamp.sec, last.header.stamp.nanosec) == (6, 0), 'the run went on'
    assert math.hypot(last.pose.pose.position.x, last.pose.pose.position.y + 1.0) > 1.0, \
        'the robot drove on'


def test_a_killed_node_ends_the_launch_with_a_line_naming_it(launch_env, tmp_path,
                                                             ros_context):
    """Without respawn, a SIGKILLed controller ends the launch (exit 1), and says which."""
    rc, out, _, _, _ = _kill_the_controller_mid_run(launch_env, tmp_path, ros_context, 'false')
    assert rc == 1 and 'dynamic_controller-3 failed (exit status -9)' in out, out


def test_sigint_stops_the_realtime_loop_launch_with_exit_0(launch_env, tmp_path, ros_context):
    """
    A running real-time launch (odometry and wrenches seen): SIGINT ends every node, 0.

    Except the middleware's livelock in one node's clean-up (:func:`_assert_ended_cleanly`).
    """
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from mobile_robot_control.nodes.qos import LOOP_QOS

    ns = f'launch_rt_{os.getpid()}'
    probe = Node('launch_probe', namespace=ns, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    odom, wrench = [], []
    probe.create_subscription(Odometry, 'odom', odom.append, LOOP_QOS)
    probe.create_subscription(WrenchStamped, 'cmd_wrench', wrench.append, LOOP_QOS)
    log_path = tmp_path / 'launch.log'
    try:
        with open(log_path, 'w') as log:
            proc = _launch(launch_env, log, 'loop.launch.py', f'namespace:={ns}',
                           'time_mode:=realtime')
            try:
                assert spin_until(executor, lambda: len(odom) > 50 and len(wrench) > 50
                                  or proc.poll() is not None, 120.0), log_path.read_text()
                assert proc.poll() is None, log_path.read_text()
                os.killpg(proc.pid, signal.SIGINT)
                rc = proc.wait(timeout=60)
            finally:
                _stop(proc)
    finally:
        probe.destroy_node()
        executor.shutdown()
    _assert_ended_cleanly(rc, log_path.read_text(), NODES)


def test_controller_launch_runs_the_pair_on_the_robots_topics(launch_env, tmp_path,
                                                              ros_context):
    """
    controller.launch.py with the robot's topics remapped: the loop closes on them.

    Each node runs in its enclave, ``/mobile_robot_control/<node>`` (the ``enclave``
    argument's default).

    A stand-in for joint_state_broadcaster publishes resting wheels on the remapped
    ``joint_states``; wheel_odometry answers on the remapped ``odom``, and the controller
    sends wheel efforts (two, in the effort_joints order) on the given effort topic.
    """
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from mobile_robot_control.nodes.qos import LOOP_QOS

    ns = f'launch_robot_{os.getpid()}'
    probe = Node('robot_stand_in', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    efforts, odom = [], []
    probe.create_subscription(Float64MultiArray, f'/{ns}/wheels/commands', efforts.append,
                              LOOP_QOS)
    probe.create_subscription(Odometry, f'/{ns}/wheel_odom', odom.append, LOOP_QOS)
    joints = probe.create_publisher(JointState, f'/{ns}_robot/joint_states', LOOP_QOS)

    def send():
        m = JointState(name=['right_wheel_joint', 'left_wheel_joint'], velocity=[0.0, 0.0],
                       position=[0.0, 0.0])
        m.header.stamp = probe.get_clock().now().to_msg()
        joints.publish(m)
    probe.create_timer(0.01, send)
    log_path = tmp_path / 'launch.log'
    try:
        with open(log_path, 'w') as log:
            proc = _launch(launch_env, log, 'controller.launch.py', f'namespace:={ns}',
                           'odom:=wheel_odom', 'effort_topic:=wheels/commands',
                           f'joint_states:=/{ns}_robot/joint_states')
            try:
                # the controller sends zeros until the commander's first command: wait for
                # a moving one (the reference moves on), not for a count
                assert spin_until(executor, lambda: len(odom) > 10 and any(
                    m.data[0] != 0.0 for m in efforts) or proc.poll() is not None, 120.0), \
                    log_path.read_text()
                assert proc.poll() is None, log_path.read_text()
                # each in its SROS2 enclave (the launch's default root; security is not on)
                want = {(n, f'/mobile_robot_control/{n}') for n in (
                    'reference_cart', 'kinematic_commander', 'dynamic_controller',
                    'wheel_odometry')}

                def names():
                    return {(n, e) for n, s, e in
                            probe.get_node_names_and_namespaces_with_enclaves()
                            if s == f'/{ns}'}
                # node discovery may lag the data: wait (bounded) for the graph to show them
                assert spin_until(executor, lambda: names() == want, 30.0), names()
                assert all(len(m.data) == 2 and all(map(math.isfinite, m.data))
                           for m in efforts)
                # zeros until the first command (the controller's effort path never goes
                # silent): a cart that starts late is seen a moment later
                assert spin_until(executor, lambda: any(m.data[0] != 0.0 for m in efforts),
                                  30.0), 'the reference moves on'
                os.killpg(proc.pid, signal.SIGINT)
                rc = proc.wait(timeout=60)
            finally:
                _stop(proc)
    finally:
        probe.destroy_node()
        executor.shutdown()
    _assert_ended_cleanly(rc, log_path.read_text(), ('reference_cart', 'kinematic_commander',
                                                     'dynamic_controller', 'wheel_odometry'))
