# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The simulated plant's loop over ROS 2: lockstep and real time; prints a markdown section.

Lockstep: control steps per second of the four nodes (paper scenario, the command envelope
in the loop) in one process (SingleThreadedExecutor, EventsExecutor, and with
``bringup --intra-process``) and as four processes, each against a bare rclpy ring with the
same four hops and processes (the floor; in one process on the EventsExecutor also a ring
of seven hops, one per message of a step); the CPU each process uses per step; the CPU of a
lockstep plant waiting for its loop. Real time: odometry-stamp to wrench-publish latency
(p50, p99, the controller's) and missed periods (the plant's) in one process at 1 kHz and as
four processes at 200 Hz (also under ``SCHED_FIFO``), against a bare timer and relay with
the same hops, processes and QoS. Every figure is the median of ``--repeats`` runs, each in a
fresh process, the loop and its floor alternating; ``--full`` adds the rows without a goal.
The measuring functions are also bench_mujoco.py's and bench_security.py's.
"""

import json
import os
import statistics
import subprocess
import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
CONFIG = os.path.join(REPO, 'config', 'paper.yaml')
NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator')
sys.path.insert(0, HERE)


def _claim_environment():
    """
    Put this run's ``ROS_DOMAIN_ID`` and localhost discovery into ``os.environ``.

    Called once before any ``rclpy.init`` of this process: the observer nodes of this
    process and every child process (which inherit the environment) then share one domain,
    claimed by a file lock (``test/ros_helpers.claim_domain``, through ``soak``) so that no test
    or other benchmark uses it at the same time.
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if 'ROS_DOMAIN_ID' not in os.environ:
        from soak import claim_domain
        os.environ['ROS_DOMAIN_ID'] = str(claim_domain())


def _env():
    _claim_environment()
    return dict(os.environ)


def _stop(procs):
    """Stop child processes: SIGTERM, then SIGKILL for any still running after 5 s."""
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            print(f'  {p.args[1:3]} ignored SIGTERM for 5 s: killed', file=sys.stderr)
            p.kill()
            p.wait(timeout=5)


def _spin_for(executor, seconds, until=None):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        if until is not None and until():
            return True
    return False


def _executor(kind, ctx):
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=ctx)
    return SingleThreadedExecutor(context=ctx)


def lockstep_one_process(steps=1500, executor='single', intra_process=False, engine=None,
                         config=CONFIG):
    """
    Measure the steps per second of the in-process bringup (paper scenario).

    ``intra_process``: as ``bringup --intra-process`` (the nodes' messages on the local bus);
    ``engine``: the plant's (``mujoco``; None: the file's); ``config``: the scenario file.
    """
    from mobile_robot_control.nodes.bringup import Loop
    ctx = Context()
    more = ['-p', f'plant_simulator:engine:={engine}'] if engine else []
    rclpy.init(args=['--ros-args', '--params-file', config, *more], context=ctx)
    ex = _executor(executor, ctx)
    try:
        # the keyword only when asked: the baseline tree's Loop has none
        loop = Loop(ex, duration_s=steps / 100.0, context=ctx,
                    **({'intra_process': True} if intra_process else {}))
        _spin_for(ex, 30.0, until=lambda: loop.plant.started)
        t0, k0 = time.perf_counter(), loop.plant.k
        while not loop.plant.done.done():
            ex.spin_once(timeout_sec=0.1)
            if intra_process:  # the baseline tree's Loop has no bus, nor this method
                loop.raise_if_failed()
        elapsed = time.perf_counter() - t0
        rate = (loop.plant.k - k0) / elapsed
        loop.destroy()
        return rate
    finally:
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


UNCERTAIN = os.path.join(REPO, 'config', 'uncertain.yaml')


class _Answer(Node):
    """Answers each odometry with a wrench of its stamp: a velocity loop around 0.5 m/s."""

    def __init__(self, **kw):
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from mobile_robot_control.nodes.qos import LOOP_QOS
        super().__init__('bench_answer', **kw)
        self._msg = WrenchStamped()
        self._msg.header.frame_id = 'base_link'
        self.pub = self.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
        self.create_subscription(Odometry, 'odom', self._on_odom, LOOP_QOS)

    def _on_odom(self, m):
        w = self._msg
        w.header.stamp = m.header.stamp
        w.wrench.force.x = 100.0 * (0.5 - m.twist.twist.linear.x)
        w.wrench.torque.z = 10.0 * (0.2 - m.twist.twist.angular.z)
        self.pub.publish(w)


def plant_alone(engine='eq12', steps=3000, executor='events', config=UNCERTAIN):
    """
    Measure the lockstep steps per second of a plant node answered by a bare wrench node.

    The plant of ``config`` (the uncertain scenario: friction, disturbance, noise, 20 N m
    motors; physics at its 1 kHz) on ``engine``, and a node that answers each odometry with
    the wrench of a velocity loop, on one executor over DDS: the plant node's own cost per
    step and its two hops (odom, cmd_wrench). Real time is 100 steps/s.
    """
    from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', config, '-p', f'engine:={engine}',
                     '-p', f'duration_s:={steps / 100.0}', '--log-level', 'warn'], context=ctx)
    ex = _executor(executor, ctx)
    try:
        answer = _Answer(context=ctx)
        plant = PlantSimulatorNode(context=ctx)
        ex.add_node(answer)
        ex.add_node(plant)
        _spin_for(ex, 30.0, until=lambda: plant.started)
        t0, k0 = time.perf_counter(), plant.k
        while not plant.done.done():
            ex.spin_once(timeout_sec=0.1)
        rate = (plant.k - k0) / (time.perf_counter() - t0)
        plant.destroy_node()
        answer.destroy_node()
        return rate
    finally:
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


def mj_step_us(n=20000):
    """Return the wall time of one MuJoCo physics step of the uncertain robot [us]."""
    from dataclasses import replace
    from mobile_robot_control.core.scenario import load_scenario
    from mobile_robot_control.physics import make_plant
    plant = make_plant(replace(load_scenario(UNCERTAIN).plant(), engine='mujoco'))
    import mujoco
    t0 = time.perf_counter()
    mujoco.mj_step(plant.model, plant.data, n)
    bare = (time.perf_counter() - t0) / n * 1e6
    plant.reset()
    t0 = time.perf_counter()
    for _ in range(n // 10):
        plant.step((100.0, 1.0), 0.01)  # ten physics steps with friction and disturbance
    return {'mj_step': bare, 'plant': (time.perf_counter() - t0) / n * 1e6}


class _OdomTimer(Node):
    """Receive times of ``odom`` messages (an observer off the critical path)."""

    def __init__(self, **kw):
        from nav_msgs.msg import Odometry
        from mobile_robot_control.nodes.qos import LOOP_QOS
        super().__init__('bench_observer', **kw)
        self.times = []
        self.create_subscription(Odometry, 'odom',
                                 lambda m: self.times.append(time.perf_counter()), LOOP_QOS)


def _cpu_s(pid):
    """Return the CPU time [s] (user + system) a process has used, from /proc."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def lockstep_four_processes(steps=1500, profile=None, cpu=None, extra_args=()):
    """
    Measure the steps per second of the four nodes as four processes (paper scenario).

    ``profile``: a path; the kinematic commander then runs under ``cProfile`` writing there.
    ``cpu``: a dict; filled with each process's CPU time per step [ms] between step 300 and
    200 steps before the end (start-up and shut-down excluded), the observer's included.
    ``extra_args``: more ROS arguments for every node (e.g. ``-p executor:=single``).
    """
    ctx = Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    obs = _OdomTimer(context=ctx)
    ex.add_node(obs)
    procs = []
    try:
        for node in NODES:
            extra = ['-p', f'duration_s:={steps / 100.0}', '-p', 'start_min_subscribers:=3'] \
                if node == 'plant_simulator' else []
            prof = ['-m', 'cProfile', '-o', profile] \
                if profile and node == 'kinematic_commander' else []
            procs.append(subprocess.Popen(
                [sys.executable, *prof, '-m', f'mobile_robot_control.nodes.{node}', '--ros-args',
                 '--params-file', CONFIG, '--log-level', 'warn', *extra, *extra_args],
                env=_env()))
        marks = []

        def sample():
            n = len(obs.times)
            if cpu is not None and len(marks) < 2 and n >= (300, steps - 200)[len(marks)]:
                marks.append((n, [_cpu_s(p.pid) for p in procs], time.process_time()))
            # the plant's end, and (with ``cpu``) both marks: the observer may still be taking
            # the last 200 steps when the plant exits (a fast loop; a run lost its figures)
            return procs[-1].poll() is not None and (cpu is None or len(marks) == 2)
        _spin_for(ex, 120.0, until=sample)
        _spin_for(ex, 0.3)
        t = obs.times
        if cpu is not None and len(marks) == 2:
            (n0, c0, o0), (n1, c1, o1) = marks
            for node, a, b in zip(NODES, c0, c1):
                cpu[node] = (b - a) / (n1 - n0) * 1e3
            cpu['observer (this process)'] = (o1 - o0) / (n1 - n0) * 1e3
        return (len(t) - 1) / (t[-1] - t[0])
    finally:
        _stop(procs)
        obs.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


def ring(processes, seconds=8.0, hops=4, executor='single'):
    """Laps per second of a bare relay ring of ``hops`` nodes."""
    from ring_node import RingNode
    ctx = Context()
    rclpy.init(context=ctx)
    ex = _executor(executor, ctx)
    procs = []
    nodes = [RingNode(0, hops, context=ctx)]
    try:
        if processes:
            for i in range(1, hops):
                procs.append(subprocess.Popen([sys.executable, os.path.join(HERE, 'ring_node.py'),
                                               str(i), str(hops)], env=_env()))
        else:
            nodes += [RingNode(i, hops, context=ctx) for i in range(1, hops)]
        for n in nodes:
            ex.add_node(n)
        head = nodes[0]

        def matched():
            return all(head.count_subscribers(f'ring_{i}') > 0 for i in range(hops))
        _spin_for(ex, 30.0, until=matched)
        _spin_for(ex, 0.5)
        head.kick()
        _spin_for(ex, 5.0, until=lambda: head.laps > 10)
        l0, t0 = head.laps, time.perf_counter()
        _spin_for(ex, seconds)
        return (head.laps - l0) / (time.perf_counter() - t0)
    finally:
        _stop(procs)
        for n in nodes:
            n.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


class _Diagnostics(Node):
    def __init__(self, **kw):
        from diagnostic_msgs.msg import DiagnosticArray
        super().__init__('bench_diagnostics', **kw)
        self.latest = {}
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on, 50)

    def _on(self, msg):
        for st in msg.status:
            self.latest[st.name] = {kv.key: kv.value for kv in st.values}


def _median_run(runs):
    """Return the per-key median of several runs' result dicts, with the missed share's range."""
    out = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    out['missed_pct_min'] = min(r['missed_pct'] for r in runs)
    out['missed_pct_max'] = max(r['missed_pct'] for r in runs)
    out['steps'] = int(out['steps'])
    return out


def realtime(rate_hz, seconds=9.0, extra_args=()):
    """Latency p50/p99 [ms] and missed periods of the four processes at ``rate_hz``."""
    ctx = Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    diag = _Diagnostics(context=ctx)
    ex.add_node(diag)
    procs = []
    try:
        for node in NODES:
            procs.append(subprocess.Popen(
                [sys.executable, '-m', f'mobile_robot_control.nodes.{node}', '--ros-args',
                 '--params-file', CONFIG, '-p', 'time_mode:=realtime',
                 '-p', f'control_rate_hz:={float(rate_hz)}', '--log-level', 'error',
                 *extra_args],
                env=_env()))
        _spin_for(ex, seconds)
        ctrl = diag.latest.get('/dynamic_controller', {})
        plant = diag.latest.get('/plant_simulator', {})
        steps = int(plant.get('periods_last_5s', 0))
        missed = int(plant.get('missed_last_5s', 0))
        if not steps or 'latency_p50_ms' not in ctrl:
            raise RuntimeError(f'realtime {rate_hz} Hz: no /diagnostics from the plant and the '
                               'controller (nodes not started, or another ROS_DOMAIN_ID?)')
        return {'p50_ms': float(ctrl.get('latency_p50_ms', 'nan')),
                'p99_ms': float(ctrl.get('latency_p99_ms', 'nan')),
                'tick_p1_ms': float(plant.get('tick_interval_p1_ms', 'nan')),
                'tick_p99_ms': float(plant.get('tick_interval_p99_ms', 'nan')),
                'steps': steps, 'missed': missed,
                'missed_pct': 100.0 * missed / steps if steps else float('nan')}
    finally:
        _stop(procs)
        diag.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


def realtime_one_process(rate_hz, seconds=9.0, executor='events'):
    """
    Latency p50/p99 [ms] and missed periods of the in-process loop (bringup) at ``rate_hz``.

    The four nodes on one executor of ``executor``'s kind, in real time; the statistics are
    the nodes' own over their last 5 s (``_status()``, what they put on ``/diagnostics``).
    """
    from mobile_robot_control.nodes.bringup import Loop
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', CONFIG, '-p', 'time_mode:=realtime',
                     '-p', f'control_rate_hz:={float(rate_hz)}', '--log-level', 'error'],
               context=ctx)
    ex = _executor(executor, ctx)
    loop = None
    try:
        loop = Loop(ex, context=ctx)
        _spin_for(ex, seconds)
        plant, ctrl = loop.plant._status(), loop.controller._status()
        steps, missed = int(plant.get('periods_last_5s', 0)), int(plant.get('missed_last_5s', 0))
        if not steps or 'latency_p50_ms' not in ctrl:
            raise RuntimeError(f'realtime {rate_hz} Hz in one process: no statistics')
        return {'p50_ms': float(ctrl['latency_p50_ms']), 'p99_ms': float(ctrl['latency_p99_ms']),
                'steps': steps, 'missed': missed, 'missed_pct': 100.0 * missed / steps}
    finally:
        if loop is not None:
            loop.destroy()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


def waiting_plant_cpu_pct(seconds=5.0, settle_s=3.0):
    """CPU share [%] of a lockstep plant process that waits for a loop that never comes."""
    proc = subprocess.Popen([sys.executable, '-m', 'mobile_robot_control.nodes.plant_simulator',
                             '--ros-args', '--params-file', CONFIG, '--log-level', 'warn'],
                            env=_env())
    try:
        time.sleep(settle_s)  # its start-up (imports, DDS) is not the waiting
        c0, t0 = _cpu_s(proc.pid), time.monotonic()
        time.sleep(seconds)
        return 100.0 * (_cpu_s(proc.pid) - c0) / (time.monotonic() - t0)
    finally:
        _stop([proc])


class _LatencyProbe(Node):
    """Source and sink of the real-time floor: a stamped Header out, back through a relay."""

    def __init__(self, rate_hz, **kw):
        from std_msgs.msg import Header
        from mobile_robot_control.nodes.qos import LOOP_QOS
        super().__init__('bench_latency_probe', **kw)
        self._header = Header
        self.pub = self.create_publisher(Header, 'ring_0', LOOP_QOS)
        self.create_subscription(Header, 'ring_1', self._on_reply, LOOP_QOS)
        self.samples = []  # (monotonic time [s], latency [ns] or None for a missed period)
        self.pending = False
        self.running = False
        self.create_timer(1.0 / rate_hz, self._tick)

    def _tick(self):
        if not self.running:
            return
        if self.pending:
            self.samples.append((time.monotonic(), None))
        msg = self._header()
        msg.stamp = self.get_clock().now().to_msg()
        self.pending = True
        self.pub.publish(msg)

    def _on_reply(self, msg):
        sent = msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec
        self.samples.append((time.monotonic(), self.get_clock().now().nanoseconds - sent))
        self.pending = False


def realtime_floor(rate_hz, seconds=9.0, window_s=5.0, priority=0):
    """
    Latency of two bare rclpy hops through another process at ``rate_hz`` (the floor of (d)).

    A timer in this process stamps a ``std_msgs/Header`` and publishes it; a relay process
    (``ring_node.py 1 2``) republishes it; this process measures receive time minus stamp.
    Two hops and a process boundary each way, as odom -> commander -> cmd_vel -> controller;
    a missed period is a tick whose previous message has not come back yet. Statistics over
    the last ``window_s`` seconds, as the nodes report theirs. ``priority`` > 0: both
    processes' threads under ``SCHED_FIFO`` at it (the floor of nodes run with
    ``realtime_priority``).
    """
    prefix = []
    if priority > 0:   # this process's threads made from here on inherit it
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        prefix = ['chrt', '-f', str(priority)]
    ctx = Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    probe = _LatencyProbe(rate_hz, context=ctx)
    ex.add_node(probe)
    relay = subprocess.Popen(prefix + [sys.executable, os.path.join(HERE, 'ring_node.py'), '1',
                                       '2'], env=_env())
    try:
        _spin_for(ex, 30.0, until=lambda: probe.count_subscribers('ring_0') > 0
                  and probe.count_publishers('ring_1') > 0)
        _spin_for(ex, 0.5)
        probe.running = True
        _spin_for(ex, seconds)
        probe.running = False
        end = time.monotonic()
        last = [lat for t, lat in probe.samples if t >= end - window_s]
        lat = sorted(x for x in last if x is not None)
        missed = sum(1 for x in last if x is None)
        if not lat:
            raise RuntimeError('realtime floor: no message came back through the relay')
        return {'p50_ms': lat[len(lat) // 2] * 1e-6,
                'p99_ms': lat[min(len(lat) - 1, int(0.99 * len(lat)))] * 1e-6,
                'steps': len(last), 'missed': missed,
                'missed_pct': 100.0 * missed / len(last)}
    finally:
        _stop([relay])
        probe.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


def compute_cost_us(n=20000):
    """Return the mean cost [us] of one commander step and one controller step (the core)."""
    from mobile_robot_control.core.dynamic import DynamicController
    from mobile_robot_control.core.kinematic import commander_step
    from mobile_robot_control.core.scenario import load_scenario
    sc = load_scenario(CONFIG)
    gains, ctrl = sc.commander(), DynamicController(sc.controller())
    pose, twist, ref_pose, ref_twist = (0.1, -0.2, 0.3), (0.4, 0.1), (0.0, 0.0, 0.0), (0.5, 0.125)
    t0 = time.perf_counter()
    for _ in range(n):
        commander_step(pose, twist, ref_pose, ref_twist, (0.0, 0.0), gains)
    t1 = time.perf_counter()
    for _ in range(n):
        ctrl.step((0.5, 0.1), (0.0, 0.0), twist, 0.01)
    t2 = time.perf_counter()
    return (t1 - t0) / n * 1e6, (t2 - t1) / n * 1e6


def profile_one_process(steps=500, top=8):
    """Return markdown rows of the in-process loop's profile (own time) and callbacks per step."""
    import cProfile
    import pstats
    prof = cProfile.Profile()
    prof.enable()
    lockstep_one_process(steps)
    prof.disable()
    st = pstats.Stats(prof)
    total = sum(v[2] for v in st.stats.values())
    rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    out = ['| function | calls | own time [s] | share |', '|---|---|---|---|']
    for (path, line, name), (cc, nc, tt, ct, _) in rows:
        where = f'{os.path.basename(path)}:{line}({name})' if path != '~' else name
        out.append(f'| `{where}` | {nc} | {tt:.3f} | {100 * tt / total:.0f} % |')
    return out


# name -> python expression over this module (``b``), evaluated in a fresh process
MEASURE = {
    'lockstep 1 single': "b.lockstep_one_process(executor='single')",
    'lockstep 1 events': "b.lockstep_one_process(executor='events')",
    'lockstep 1 events intra': "b.lockstep_one_process(executor='events', intra_process=True)",
    'lockstep 1 single intra': "b.lockstep_one_process(executor='single', intra_process=True)",
    'ring 1 single': 'b.ring(False, seconds=5.0)',
    'ring 1 events': "b.ring(False, seconds=5.0, executor='events')",
    'ring 1 events 7': "b.ring(False, seconds=5.0, hops=7, executor='events')",
    'lockstep 4': "(lambda c: {'rate': b.lockstep_four_processes(cpu=c), 'cpu': c})({})",
    'lockstep 4 single': "(lambda c: {'rate': b.lockstep_four_processes("
                         "cpu=c, extra_args=['-p', 'executor:=single']), 'cpu': c})({})",
    'ring 4': 'b.ring(True, seconds=5.0)',
    'rt 1 1000': 'b.realtime_one_process(1000, seconds=8.0)',
    'rt 1 1000 single': "b.realtime_one_process(1000, seconds=8.0, executor='single')",
    'rt floor 1000': 'b.realtime_floor(1000, seconds=8.0)',
    'waiting plant': 'b.waiting_plant_cpu_pct()',
}
for _rate in (100, 200, 500, 1000):
    MEASURE[f'rt 4 {_rate}'] = f'b.realtime({_rate}, seconds=8.0)'
    MEASURE[f'rt floor {_rate}'] = f'b.realtime_floor({_rate}, seconds=8.0)'
    MEASURE[f'rt 4 {_rate} fifo'] = (f'b.realtime({_rate}, seconds=8.0, '
                                     "extra_args=['-p', 'realtime_priority:=20'])")
    MEASURE[f'rt floor {_rate} fifo'] = f'b.realtime_floor({_rate}, seconds=8.0, priority=20)'
# (label, loop, floor, goal ratio of loop / floor at least); full: rows without a goal
LOCKSTEP = [('1 process, SingleThreadedExecutor', 'lockstep 1 single', 'ring 1 single', 0.9),
            ('1 process, EventsExecutor', 'lockstep 1 events', 'ring 1 events', 0.5),
            ('1 process, EventsExecutor, against a ring of 7 hops (a step\'s messages)',
             'lockstep 1 events', 'ring 1 events 7', None),
            ('1 process, EventsExecutor, `bringup --intra-process`',
             'lockstep 1 events intra', 'ring 1 events', 0.5),
            ('4 processes (EventsExecutor)', 'lockstep 4', 'ring 4', 0.5)]
LOCKSTEP_FULL = [('1 process, SingleThreadedExecutor, `bringup --intra-process`',
                  'lockstep 1 single intra', 'ring 1 single', None),
                 ('4 processes, SingleThreadedExecutor', 'lockstep 4 single', 'ring 4', None)]
# (label, rate, loop, floor, goal: (p99 / floor's p99 at most, missed % below))
REALTIME = [('1 process, EventsExecutor', 1000, 'rt 1 1000', 'rt floor 1000', (None, 0.5)),
            ('4 processes', 200, 'rt 4 200', 'rt floor 200', (1.3, 0.1)),
            ('4 processes, realtime_priority 20 (floor: SCHED_FIFO 20 too)', 200,
             'rt 4 200 fifo', 'rt floor 200 fifo', (1.3, 0.1))]
REALTIME_FULL = [('1 process, SingleThreadedExecutor', 1000, 'rt 1 1000 single',
                  'rt floor 1000', None),
                 ('4 processes', 100, 'rt 4 100', 'rt floor 100', None),
                 ('4 processes', 500, 'rt 4 500', 'rt floor 500', None),
                 ('4 processes', 1000, 'rt 4 1000', 'rt floor 1000', None),
                 ('4 processes, realtime_priority 20 (floor: SCHED_FIFO 20 too)', 500,
                  'rt 4 500 fifo', 'rt floor 500 fifo', None)]


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def measure(name, timeout_s=300):
    """Run measurement ``name`` of :data:`MEASURE` in a fresh process; return its value."""
    code = ('import json, sys; sys.path.insert(0, %r); import bench_ros as b; '
            'b._claim_environment(); print(json.dumps(%s)); sys.stdout.flush(); '
            'import os; os._exit(0)' % (HERE, MEASURE[name]))
    # os._exit: an EventsExecutor keeps a thread that never ends after its shutdown
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=timeout_s, env=_env(), cwd=REPO)
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ['(no output)']
        raise RuntimeError(f'{name}: {tail[0]}')
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _median(values):
    if isinstance(values[0], dict):
        out = {}
        for k in values[0]:
            if isinstance(values[0][k], dict):
                out[k] = _median([v[k] for v in values])
            elif isinstance(values[0][k], (int, float)):
                out[k] = statistics.median(v[k] for v in values)
        if 'missed_pct' in values[0]:
            out['missed_range'] = [v['missed_pct'] for v in values]
        return out
    return statistics.median(values)


def run_plan(names, repeats):
    """Measure every name ``repeats`` times, in rounds; return ``{name: median}``."""
    runs = {n: [] for n in names}
    for r in range(repeats):
        for n in names:
            try:
                runs[n].append(measure(n))
            except (RuntimeError, subprocess.TimeoutExpired) as e:
                log(f'  {n}: not measured: {e}')
            log(f'  run {r + 1}/{repeats}: {n} done')
    return {n: _median(v) for n, v in runs.items() if v}


def _rate(m):
    return m['rate'] if isinstance(m, dict) else m


def _met(ok):
    return '**met**' if ok else '**missed**'


def lockstep_section(m, rows, repeats, goals):
    """Return the markdown of the lockstep rows."""
    out = ['## Lockstep over ROS 2: control steps per second (the simulated plant\'s loop)', '',
           'Paper scenario (the command envelope in the loop), 1500 steps, four hops per step '
           '(plant -> /clock -> reference_cart -> reference -> commander -> cmd_vel -> '
           'controller -> cmd_wrench -> plant); the floor is a bare rclpy ring of relay nodes '
           f'with the same hops and processes. Median of {repeats} runs, each in a fresh '
           'process, loops and rings alternating.', '',
           '| loop | steps/s | floor [laps/s] | loop / floor | goal |', '|---|---|---|---|---|']
    for label, loop, floor, goal in rows:
        if loop not in m or floor not in m:
            out.append(f'| {label} | n/a | n/a | | not measured (see the progress log) |')
            if goal is not None:
                goals.append((f'lockstep {label}: >= {goal:g} of the floor', False))
            continue
        ratio = _rate(m[loop]) / _rate(m[floor])
        text = ''
        if goal is not None:
            text = f'>= {goal:g}: {_met(ratio >= goal)}'
            goals.append((f'lockstep {label}: >= {goal:g} of the floor', ratio >= goal))
        out.append(f'| {label} | {_rate(m[loop]):.0f} | {_rate(m[floor]):.0f} | '
                   f'{ratio:.2f} | {text} |')
    if 'lockstep 4' in m and 'cpu' in m['lockstep 4']:
        cpu = m['lockstep 4']['cpu']
        out += ['', 'CPU per step of each process, four processes in lockstep [ms] (from /proc '
                'between step 300 and 200 steps before the end): '
                + ', '.join(f'{k} {v:.2f}' for k, v in cpu.items()) + '.']
    if 'waiting plant' in m:
        out += ['', f"A lockstep plant waiting for its loop uses {m['waiting plant']:.2f} % of "
                'a core.']
    return out


def realtime_section(m, rows, repeats, goals):
    """Return the markdown of the real-time rows."""
    out = ['## Real time over ROS 2: latency and missed periods (the simulated plant\'s loop)',
           '', 'Paper scenario in real time (wall timers), the command envelope in the loop; '
           'latency = wrench publish time minus the stamp of the odometry it answers (the '
           'controller\'s: odom -> commander -> cmd_vel -> controller); missed = a plant '
           'tick with no answer yet to the previous odometry; the nodes\' own statistics '
           'over their last 5 s of an 8 s run. Floor: a bare rclpy timer stamps a '
           '`std_msgs/Header` and gets it back through a relay in another process (two hops, '
           f'the same QoS). Median of {repeats} runs, loop and floor alternating; the missed '
           'share also gives each run\'s.', '',
           '| loop | rate [Hz] | p50 [ms] | p99 [ms] | missed [%] (runs) | floor p99 [ms] | '
           'floor missed [%] | goal |', '|---|---|---|---|---|---|---|---|']
    for label, rate, loop, floor, goal in rows:
        if loop not in m or floor not in m:
            out.append(f'| {label} | {rate} | n/a | n/a | n/a | n/a | n/a | not measured |')
            if goal is not None:
                goals.append((f'real time {label}, {rate} Hz', False))
            continue
        r, f = m[loop], m[floor]
        text = ''
        if goal is not None:
            ratio_max, missed_max = goal
            ok = r['missed_pct'] < missed_max
            parts = []
            if ratio_max is not None:
                ratio = r['p99_ms'] / f['p99_ms']
                ok &= ratio <= ratio_max
                parts.append(f'p99 {ratio:.2f}x the floor\'s (<= {ratio_max:g}x)')
            parts.append(f'< {missed_max:g} % missed')
            text = f"{_met(ok)}: {', '.join(parts)}"
            goals.append((f'real time {label}, {rate} Hz: ' + ', '.join(parts), ok))
        runs = ', '.join(f'{x:.2f}' for x in r.get('missed_range', [r['missed_pct']]))
        out.append(f"| {label} | {rate} | {r['p50_ms']:.3f} | {r['p99_ms']:.3f} | "
                   f"{r['missed_pct']:.2f} ({runs}) | {f['p99_ms']:.3f} | "
                   f"{f['missed_pct']:.2f} | {text} |")
    return out


def main(argv=None):
    """Run the lockstep and real-time rows side by side; print the markdown sections."""
    import argparse
    from run_all import write_goals
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--repeats', type=int, default=2, help='runs per figure (median)')
    ap.add_argument('--full', action='store_true', help='also the rows without a goal')
    ap.add_argument('--goals', default=None, help='append the goals met/missed (JSON lines)')
    args, _ = ap.parse_known_args(argv)
    repeats = max(args.repeats, 3) if args.full else args.repeats
    _claim_environment()
    lock = LOCKSTEP + (LOCKSTEP_FULL if args.full else [])
    rt = REALTIME + (REALTIME_FULL if args.full else [])
    names = list(dict.fromkeys([n for row in lock for n in row[1:3]]
                               + [n for row in rt for n in row[2:4]] + ['waiting plant']))
    m = run_plan(names, repeats)
    goals = []
    lines = lockstep_section(m, lock, repeats, goals)
    if any(not met for g, met in goals if g.startswith('lockstep')):
        lines += ['', 'What the in-process loop spends its time on (a profile of 500 steps on '
                  'the SingleThreadedExecutor, own time):', ''] + profile_one_process()
    lines += [''] + realtime_section(m, rt, repeats, goals)
    us_cmd, us_ctrl = compute_cost_us()
    lines += ['', f'The computation is not what limits either: a commander step takes '
              f'{us_cmd:.1f} us and a controller step (the envelope included) {us_ctrl:.1f} us '
              'here (measured in this run); a step is mostly the middleware\'s hops and '
              'rclpy\'s executor.']
    print('\n'.join(lines))
    write_goals(args.goals, 'ROS 2 loop', goals)
    return 0


if __name__ == '__main__':
    sys.exit(main())
