# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The nodes on either executor: timers on both clocks, SIGINT, SIGTERM.

rclpy's EventsExecutor runs its ``spin()`` in C++ and never serves a signal; the nodes spin
it in slices (``nodes.executor.spin``). Here the four loop nodes run as four processes in
real time with ``-p executor:=<kind>``: the reference cart's wall-clock (ROS time) timer
drives the loop and every node's steady-clock ``/diagnostics`` timer reports; then each
process gets SIGINT or SIGTERM and must exit 0. The lockstep loop on both executors equals
the offline simulator in test_nodes_equivalence.py.
"""

import os
import select
import signal
import subprocess
import sys
import threading
import time
import warnings

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from conftest import CONFIG
from ros_helpers import in_the_participant_deletion, spin_until, start_node
from mobile_robot_control.core.spec import EXECUTOR, EXECUTORS
from mobile_robot_control.nodes.executor import CLEANUP_S, DELIVER_S, make_executor, SLICE_S
from mobile_robot_control.nodes.qos import LOOP_QOS

pytestmark = [pytest.mark.ros, pytest.mark.slow]

NODES = ('plant_simulator', 'kinematic_commander', 'dynamic_controller', 'reference_cart')
NAMESPACE = f'/executors_{os.getpid()}'
REPORTS = 2          # /diagnostics reports (1 s steady timer) seen from each node
ODOMETRY = 200       # odometry messages at 100 Hz: the loop runs
EXIT_S = CLEANUP_S + 5.0  # bound on the exit after the signal (the clean-up's, and a margin)


class Watcher(Node):
    """Counts odometry and reference messages and /diagnostics reports per node."""

    def __init__(self, **kwargs):
        super().__init__('executor_watcher', namespace=NAMESPACE, **kwargs)
        self.counts = {'odom': 0, 'reference': 0}
        self.reports = {}
        for topic in self.counts:
            self.create_subscription(Odometry, topic, self._counter(topic), LOOP_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)

    def _counter(self, topic):
        def count(_):
            self.counts[topic] += 1
        return count

    def _on_diag(self, msg):
        for st in msg.status:
            self.reports[st.name] = self.reports.get(st.name, 0) + 1


def test_the_default_executor_is_one_of_the_kinds_and_a_wrong_kind_is_refused(
        ros_context):
    """``make_executor`` builds both kinds; another name is a ParameterError."""
    from mobile_robot_control.core.errors import ParameterError
    assert EXECUTOR.default in EXECUTORS and SLICE_S <= 0.1
    for kind in EXECUTORS:
        ex = make_executor(kind, context=ros_context)
        ex.shutdown()
    with pytest.raises(ParameterError, match='executor'):
        make_executor('multi')


BURST = 'burst'      # a burst of SIGINTs:
BURST_COUNT = 20     # 20 of them,
BURST_GAP_S = 0.005  # 5 ms apart


def _send(procs, sig):
    """Send ``sig`` to every process; ``BURST`` stands for a burst of SIGINTs."""
    if sig != BURST:
        for p in procs.values():
            p.send_signal(sig)
        return
    for _ in range(BURST_COUNT):
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        time.sleep(BURST_GAP_S)


def _end(proc):
    """Kill ``proc`` if a failed test left it running (bounded)."""
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=5)


@pytest.mark.parametrize('kind', EXECUTORS)
@pytest.mark.parametrize('sig', [signal.SIGTERM, BURST], ids=['SIGTERM', 'SIGINT-burst'])
def test_loop_runs_on_the_executor_and_every_node_exits_0_on_the_signal(ros_context, kind,
                                                                        sig, tmp_path):
    """
    Four real-time node processes on ``kind``: timers on both clocks fire; ``sig`` ends each.

    Properties: 200 odometry and reference messages arrive (the reference cart's ROS-time
    timer and the loop behind it run), two ``/diagnostics`` reports of every node (its
    steady-clock timer), and each process exits within ``EXIT_S`` of the signal, with no
    traceback, and with status 0; except at most one process of the four, and only if the
    clean-up watchdog ended it (status 1) inside the middleware's participant deletion
    (``ros_helpers.in_the_participant_deletion``: a rare Fast DDS livelock, which the test
    reports as a warning). The burst (a first SIGINT, then 19
    more 5 ms apart, which cover a single one) is Ctrl-C on ``ros2 launch``: the terminal
    interrupts the whole process group, then launch signals each node again; with
    Python's own handler, a second interrupt broke the clean-up off (exit -2, or a node
    that launch had to kill).
    """
    executor = SingleThreadedExecutor(context=ros_context)
    watcher = Watcher(context=ros_context)
    executor.add_node(watcher)
    params = os.path.join(CONFIG, 'paper.yaml')
    procs = {}
    try:
        for node in NODES:
            procs[node] = subprocess.Popen(
                [sys.executable, '-m', f'mobile_robot_control.nodes.{node}', '--ros-args',
                 '--params-file', params, '-p', 'time_mode:=realtime', '-p',
                 f'executor:={kind}', '-r', f'__ns:={NAMESPACE}'],
                stderr=open(tmp_path / f'{node}.err', 'w'))
        names = [f'{NAMESPACE}/{n}' for n in NODES]
        assert spin_until(executor, lambda: min(watcher.counts.values()) >= ODOMETRY and all(
            watcher.reports.get(n, 0) >= REPORTS for n in names), 60.0), \
            f'the loop runs on {kind} ({watcher.counts}, reports {watcher.reports})'
        assert all(p.poll() is None for p in procs.values()), 'every node still runs'
        _send(procs, sig)
        codes = {n: p.wait(timeout=EXIT_S) for n, p in procs.items()}
        errors = {n: (tmp_path / f'{n}.err').read_text() for n in NODES}
        what = 'a burst of SIGINTs' if sig == BURST else sig.name
        stuck = [n for n in NODES if codes[n] == 1 and in_the_participant_deletion(errors[n])]
        assert len(stuck) <= 1, f'{stuck} stuck in the middleware after {what}: {errors}'
        assert {n: c for n, c in codes.items() if n not in stuck} == {
            n: 0 for n in NODES if n not in stuck}, f'exit statuses after {what}: {codes} {errors}'
        assert not [n for n in NODES if 'Traceback' in errors[n]], errors
        if stuck:
            warnings.warn(f'{stuck[0]}: the Fast DDS participant deletion livelock (see '
                          'nodes/executor.py bounded_cleanup); the watchdog ended it, status 1')
    finally:
        for p in procs.values():
            _end(p)
        watcher.destroy_node()
        executor.shutdown()


@pytest.mark.parametrize('kind', EXECUTORS)
def test_waiting_lockstep_plant_starts_on_matched_events_not_polling(ros_context, kind):
    """
    The lockstep plant waits without polling and starts on the middleware's matched events.

    Its timers: ``/diagnostics`` (1 s) and the step watch, every ``step_timeout_s / 4``
    (here 10 s; the plant polled the graph at 100 Hz before): the start that follows an
    odometry subscriber and a ``cmd_wrench`` publisher within 5 s came from their matched
    events.
    """
    from geometry_msgs.msg import WrenchStamped
    from rclpy.parameter import Parameter

    from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
    executor = make_executor(kind, context=ros_context)
    plant = PlantSimulatorNode(namespace=NAMESPACE, context=ros_context,
                               parameter_overrides=[Parameter('step_timeout_s', value=40.0)])
    probe = Node('matched_probe', namespace=NAMESPACE, context=ros_context)
    odom = []
    try:
        executor.add_node(plant)
        executor.add_node(probe)
        periods = sorted(t.timer_period_ns for t in plant.timers)
        assert periods == [1_000_000_000, 10_000_000_000], \
            f'timers: /diagnostics (1 s) and the step watch (10 s) only, not {periods}'
        executor.spin_once(timeout_sec=0.1)
        assert not plant.started, 'nothing to start with'
        probe.create_subscription(Odometry, 'odom', odom.append, LOOP_QOS)
        probe.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
        assert spin_until(executor, lambda: len(odom) > 0, 5.0), \
            'the plant started (its first odometry) on the matched events'
        assert plant.started
    finally:
        probe.destroy_node()
        plant.destroy_node()
        executor.shutdown()


STUCK = """
import sys, time
from mobile_robot_control.nodes.executor import bounded_cleanup
with bounded_cleanup(timeout_s=float(sys.argv[1])):
    def stuck_in_the_clean_up():
        time.sleep(float(sys.argv[2]))
    stuck_in_the_clean_up()
print('cleaned up')
"""


@pytest.mark.parametrize('stuck', [False, True], ids=['finishes', 'stuck'])
def test_a_clean_up_that_hangs_says_where_and_exits_1(stuck):
    """
    ``bounded_cleanup``: a clean-up that outlasts its bound prints its stack and exits 1.

    A node process stuck in its clean-up answered neither SIGINT nor SIGTERM; bounded, it
    ends by itself and says where it was. One that finishes in time prints nothing of it.
    """
    bound, takes = (0.5, 60.0) if stuck else (30.0, 0.1)
    proc = subprocess.run([sys.executable, '-c', STUCK, str(bound), str(takes)],
                          capture_output=True, text=True, timeout=60)
    if stuck:
        assert proc.returncode == 1, proc
        assert 'stuck_in_the_clean_up' in proc.stderr and 'cleaned up' not in proc.stdout
    else:
        assert proc.returncode == 0 and proc.stdout == 'cleaned up\n', proc
        assert 'Traceback' not in proc.stderr and 'Thread' not in proc.stderr, proc.stderr


def _blocked(task):
    """Return the signal numbers in the ``SigBlk`` mask of a thread's /proc directory."""
    with open(f'{task}/status') as status:
        mask = int(next(line.split()[1] for line in status if line.startswith('SigBlk:')), 16)
    return {s for s in range(1, 65) if mask & (1 << (s - 1))}


@pytest.mark.skipif(not os.path.isdir('/proc/self/task'), reason='needs Linux /proc')
@pytest.mark.parametrize('kind', EXECUTORS)
def test_only_the_main_thread_of_a_node_process_takes_sigint_and_sigterm(kind, tmp_path):
    """
    In a running node process, every thread but the main one blocks SIGINT and SIGTERM.

    The kernel gives a signal sent to the process to any thread that does not block it; the
    middleware's threads (several) inherit the mask of the thread that started them. The
    node process then ends on SIGINT with status 0.
    """
    err = tmp_path / 'node.err'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'mobile_robot_control.nodes.kinematic_commander', '--ros-args',
         '-p', 'time_mode:=realtime', '-p', f'executor:={kind}', '-r',
         f'__ns:={NAMESPACE}_mask'], stderr=open(err, 'w'))
    try:
        deadline = time.monotonic() + 60.0
        while 'realtime at' not in err.read_text() and proc.poll() is None:
            assert time.monotonic() < deadline, err.read_text()
            time.sleep(0.05)
        tasks = f'/proc/{proc.pid}/task'
        stop = {signal.SIGINT, signal.SIGTERM}
        # the start line is logged while the node is built, the main thread's block on
        while stop & _blocked(f'{tasks}/{proc.pid}'):
            assert proc.poll() is None and time.monotonic() < deadline, \
                f'the main thread takes both signals once started: {err.read_text()}'
            time.sleep(0.05)
        masks = {int(t): _blocked(f'{tasks}/{t}') for t in os.listdir(tasks)}
        others = {t: m for t, m in masks.items() if t != proc.pid}
        assert len(others) >= 2, f'the middleware runs threads: {sorted(masks)}'
        takers = [t for t, m in others.items() if stop - m]
        assert not takers, 'threads that take SIGINT or SIGTERM: ' + ', '.join(
            f'{t} ({open(f"{tasks}/{t}/comm").read().strip()})' for t in takers)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=EXIT_S) == 0, err.read_text()
    finally:
        _end(proc)


HELD = """
import os, signal, time
from mobile_robot_control.nodes.executor import clean_up
def step():
    print('cleaning up', flush=True)
    os.kill(os.getpid(), signal.SIGTERM)
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.2)
    print('cleaned up', flush=True)
clean_up(None, step)
print('exits', flush=True)
"""


def test_a_signal_during_the_clean_up_neither_breaks_it_off_nor_ends_the_process():
    """
    SIGTERM and SIGINT sent during ``clean_up`` are held: it finishes and the process exits 0.

    Here without rclpy's handlers: SIGTERM's default action killed the process in the
    middle of its clean-up (status -15), and SIGINT's ``KeyboardInterrupt`` broke it off.
    """
    proc = subprocess.run([sys.executable, '-c', HELD], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc
    assert proc.stdout == 'cleaning up\ncleaned up\nexits\n', proc


SLOW = """
import sys, time
from rclpy.node import Node
from mobile_robot_control.nodes.executor import run

class SlowCallback(Node):
    def __init__(self):
        super().__init__('slow_callback')
        self.create_timer(0.05, self.tick)

    def tick(self):
        print('in the callback', flush=True)
        time.sleep(1.0)
        print('callback finished', flush=True)

sys.exit(run(SlowCallback))
"""


def test_sigint_ends_the_spin_after_the_running_callback_not_inside_it():
    """
    A SIGINT that arrives during a callback lets it finish; the spin ends; the process exits 0.

    Before, the first SIGINT raised ``KeyboardInterrupt`` wherever the interpreter was: in
    the callback (which never finished), or in rclpy's executor between two of its lines.
    """
    proc = subprocess.Popen([sys.executable, '-c', SLOW], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline() == 'in the callback\n'
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=EXIT_S)
        assert proc.returncode == 0, err
        assert out == 'callback finished\n', (out, err)
        assert 'Traceback' not in err, err
    finally:
        _end(proc)


PUBLISHING = """
import sys, time
from rclpy.node import Node
from std_msgs.msg import String
from mobile_robot_control.nodes.executor import run

class SlowPublisher(Node):
    def __init__(self):
        super().__init__('slow_publisher')
        self.pub = self.create_publisher(String, 'slow', 10)
        self.create_timer(0.05, self.tick)

    def tick(self):
        print('in the callback', flush=True)
        time.sleep(1.0)
        self.pub.publish(String(data='the end of the step'))
        print('published', flush=True)

sys.exit(run(SlowPublisher))
"""


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_lets_the_running_callback_publish_then_ends_the_spin(sig):
    """
    SIGINT or SIGTERM during a callback: it still publishes, then the process exits 0.

    Before, rclpy's own handler shut the context down from its signal thread at once: the
    callback's publish failed ("publisher's context is invalid") and the executor logged
    it as FATAL, on every Ctrl-C that came in the middle of a step.
    """
    proc = subprocess.Popen([sys.executable, '-c', PUBLISHING], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline() == 'in the callback\n'
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=EXIT_S)
        assert proc.returncode == 0, err
        assert out == 'published\n', (out, err)
        assert 'context is invalid' not in err and 'Exception in' not in err, err
    finally:
        _end(proc)


LISTENER = """
import os
import signal
import sys
import rclpy
from nav_msgs.msg import Odometry
from mobile_robot_control.nodes.qos import LOOP_QOS
rclpy.init()
node = rclpy.create_node('dying_listener', namespace=sys.argv[1])
heard = []
def on_odom(_):
    if not heard:
        heard.append(1)
        print('heard', flush=True)
        os.kill(os.getpid(), signal.SIGKILL)  # it acknowledges nothing from here on
node.create_subscription(Odometry, 'odom', on_odom, LOOP_QOS)
print('ready', flush=True)
rclpy.spin(node)
"""


def _line(proc, timeout_s=60.0):
    """Return the next line of ``proc``'s stdout, or '' if none comes within ``timeout_s``."""
    ready, _, _ = select.select([proc.stdout], [], [], timeout_s)
    return proc.stdout.readline() if ready else ''


def _dying_listener(ns):
    """Start :data:`LISTENER` in ``ns``: it dies (SIGKILL) as it hears the first odometry."""
    return subprocess.Popen([sys.executable, '-c', LISTENER, ns],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED='1'))


def _said_odom_unacknowledged_once(proc, err, ns):
    """``proc`` exited 0 and said once, with the bound, that ``<ns>/odom`` was not acknowledged."""
    assert proc.returncode == 0, err
    assert 'Traceback' not in err, err
    said = [line for line in err.splitlines() if 'not acknowledged' in line]
    assert len(said) == 1 and f'{ns}/odom' in said[0], err
    assert f'{DELIVER_S:g} s' in said[0], said


def test_a_node_that_ends_by_itself_waits_for_its_last_messages_to_be_acknowledged():
    """
    At its end (``duration_s``) the plant gives its subscribers a bounded time to acknowledge.

    A subscriber that died as it heard the first message (SIGKILL: it acknowledges nothing,
    and stays matched until its participant's lease ends) holds the plant :data:`DELIVER_S`
    at most; the plant says which topic was not acknowledged and exits 0: a reliable message
    lost on its way (an overflowing queue under load) is sent again only while its publisher
    exists, or a recording of the run would lack its last step. A dead process, not a
    stopped one (SIGSTOP): a process stopped in the middleware can hold what other
    participants wait for.
    """
    ns = f'/acked_{os.getpid()}'
    listener = _dying_listener(ns)
    plant = None
    try:
        # the listener first: a plant that ran its 4 s before a late listener matched (a
        # loaded machine) was never heard, and the test hung on its output
        assert _line(listener) == 'ready\n', 'the listener starts'
        plant = start_node('plant_simulator', '-r', f'__ns:={ns}', '-p',
                           'time_mode:=realtime', '-p', 'duration_s:=4.0')
        assert _line(listener) == 'heard\n', 'the listener hears the plant'
        _, err = plant.communicate(timeout=60)
        _said_odom_unacknowledged_once(plant, err, ns)
    finally:
        for proc in (listener, plant):
            if proc is not None:
                _end(proc)


def test_bringup_at_its_end_waits_for_its_last_messages_to_be_acknowledged():
    """
    ``bringup``, at the run's end, gives the loop's subscribers a bounded time to acknowledge.

    As :func:`run` does for a node that ends by itself (the test above): a subscriber of
    ``odom`` in another process that died as it heard the first message holds bringup
    :data:`DELIVER_S` at most, bringup says which topic was not acknowledged and exits 0:
    destroyed at once, its nodes would never send again a last odometry lost on its way
    under load, and a viewer would wait for it in vain.
    """
    ns = f'/bringup_acked_{os.getpid()}'
    listener = _dying_listener(ns)
    proc = None
    try:
        assert _line(listener) == 'ready\n', 'the listener starts'
        proc = subprocess.Popen([sys.executable, '-m', 'mobile_robot_control.nodes.bringup',
                                 '--duration', '5', '--no-visualize', '--quiet', '--ros-args',
                                 '--params-file', os.path.join(CONFIG, 'paper.yaml'),
                                 '-r', f'__ns:={ns}', '-r', '/clock:=clock',
                                 '-p', 'start_min_subscribers:=3'],  # and the listener
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        assert _line(listener) == 'heard\n', 'the listener hears the loop'
        _, err = proc.communicate(timeout=120)
        _said_odom_unacknowledged_once(proc, err, ns)
    finally:
        for p in (listener, proc):
            if p is not None:
                _end(p)


MID_RUN_S = 12.0  # simulated seconds after which bringup is stopped ("sim time" lines)


def _read_lines(proc, until, timeout_s):
    """
    Read ``proc``'s stderr in a thread until a line satisfies ``until`` (bounded).

    Return the lines (a list the thread goes on filling: the process never blocks on a full
    pipe), the thread (it ends at the pipe's end) and whether such a line came in time.
    """
    lines, found = [], threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line)
            if until(line):
                found.set()
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return lines, reader, found.wait(timeout_s)


def _sim_time_at_least(seconds):
    return lambda line: line.startswith('sim time') and float(line.split()[2]) >= seconds


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_bringup_stopped_by_a_signal_mid_run_exits_130_without_a_failed_callback(sig):
    """
    ``bringup`` (the four nodes on one executor, always busy in lockstep) stopped mid-run.

    It exits 130 (an interrupted run) after the callback that runs (rclpy's own handler
    would shut the context down under it, and the callback's publish fail, logged as
    FATAL). The loop runs in a namespace of its own, with its own ``clock`` (as ``Loop``
    puts each robot of a fleet), so that no other test's clock reaches it; a failure shows
    what bringup printed.
    """
    ns = f'/mid_run_{os.getpid()}_{sig.name.lower()}'
    proc = subprocess.Popen([sys.executable, '-m', 'mobile_robot_control.nodes.bringup',
                             '--duration', '60', '--no-visualize', '--ros-args',
                             '--params-file', os.path.join(CONFIG, 'paper.yaml'),
                             '-r', f'__ns:={ns}', '-r', '/clock:=clock'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        # a line every 6 s of simulated time: the loop has run for a while
        lines, reader, ran = _read_lines(proc, _sim_time_at_least(MID_RUN_S), 90.0)
        assert ran, f'bringup (exit {proc.poll()}) printed: {"".join(lines)[-3000:]}'
        proc.send_signal(sig)
        proc.wait(timeout=EXIT_S)
        reader.join(timeout=30.0)
        err = ''.join(lines)
        assert proc.returncode == 130, err
        assert 'context is invalid' not in err and 'Exception in' not in err, err
        assert 'Traceback' not in err, err
    finally:
        _end(proc)


def _imported(module):
    """``-X importtime`` writes a line as each import ends: the one of ``module``."""
    return lambda line: (line.startswith('import time:')
                         and line.rstrip().split('|')[-1].strip() == module)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('name, status', [('plant_simulator', 0), ('bringup', 130)])
def test_a_stop_signal_during_the_imports_ends_the_executable_quietly(name, status, sig):
    """
    A node executable stopped while it still loads its modules exits as if stopped running.

    A launch whose recorder refused its bag (exit 2, within a second) sent SIGINT to nodes
    that were still importing: each printed a ``KeyboardInterrupt`` traceback from inside
    ``dataclasses`` and died of the signal (exit -2), and the launch reported them failed.
    The installed executable (``.venv/bin/<name>``, as ``ros2 run`` starts it) takes the
    stop signals before it loads anything heavy. ``-X importtime`` says when ``numpy.version``
    (the first module of numpy, which the nodes' package loads first) has been imported; the
    signal then arrives during the imports that follow (numpy, rclpy, the core, the node's
    module: the package loads numpy and rclpy with both signals blocked, so that the signal
    is taken, at the latest, as that block ends).
    """
    exe = os.path.join(sys.prefix, 'bin', name)
    if not os.path.exists(exe):
        pytest.skip(f'{exe} is not installed (make venv links it)')
    proc = subprocess.Popen([exe, '--ros-args', '-p', 'duration_s:=1.0', '-r',
                             f'__ns:=/imports_{os.getpid()}', '-r', '/clock:=clock'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPROFILEIMPORTTIME='1',
                                     PYTHONUNBUFFERED='1'))
    try:
        lines, reader, imported = _read_lines(proc, _imported('numpy.version'), 60.0)
        assert imported, ''.join(lines)[-3000:]
        proc.send_signal(sig)
        proc.wait(timeout=EXIT_S + 30.0)
        reader.join(timeout=30.0)
        err = ''.join(lines)
        tail = '\n'.join(line for line in err.splitlines()
                         if not line.startswith('import time:'))
        assert proc.returncode == status, tail
        assert 'Traceback' not in err and 'KeyboardInterrupt' not in err, tail
    finally:
        _end(proc)
