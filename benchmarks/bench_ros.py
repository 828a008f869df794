# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Benchmarks over ROS 2 (issue 5, items 4c and 4d); prints a markdown section.

(c) lockstep: control steps per second of the four-node loop, in one process and as four
    processes, against a bare rclpy ring with the same four hops and processes (the floor),
    measured in the same run.
(d) real time: odometry-stamp to wrench-publish latency (p50, p99, measured in the
    controller) and missed control periods (counted by the plant) at 100, 200, 1000 Hz,
    the four nodes as four processes.
"""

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


def profile_commander_process(steps=1500, top=6):
    """
    Profile the commander's process in the 4-process loop; return markdown lines.

    Gives its CPU per step (own time of everything but rclpy's blocking wait) against the
    time it spends blocked in the wait, and the largest own times.
    """
    import pstats
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, 'commander.prof')
        rate = lockstep_four_processes(steps, profile=path)
        st = pstats.Stats(path)
    total = sum(v[2] for v in st.stats.values())
    waited = sum(v[2] for k, v in st.stats.items()
                 if k[2] == '<built-in method rclpy._rclpy_pybind11.wait>')
    rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    out = [f'({rate:.0f} steps/s under the profiler, which slows Python code.) The '
           f'commander spent {waited:.2f} s blocked in rclpy\'s wait and {total - waited:.2f} s '
           'working (start-up included); its largest own times:', '',
           '| function | calls | own time [s] | share of the process |', '|---|---|---|---|']
    for (path_, line, name), (cc, nc, tt, ct, _) in rows:
        where = f'{os.path.basename(path_)}:{line}({name})' if path_ != '~' else name
        out.append(f'| `{where}` | {nc} | {tt:.3f} | {100 * tt / total:.0f} % |')
    return out


MEASUREMENTS = {
    'loop, 1 process': lockstep_one_process,
    'bare ring, 1 process': lambda: ring(False),
    'loop, 1 process, EventsExecutor': lambda: lockstep_one_process(executor='events'),
    'bare ring, 1 process, EventsExecutor': lambda: ring(False, executor='events'),
    'loop, 4 processes': lockstep_four_processes,
    'bare ring, 4 processes': lambda: ring(True),
}


def _measure_in_subprocess(name):
    proc = subprocess.run([sys.executable, os.path.abspath(__file__), '--measure', name],
                          capture_output=True, text=True, timeout=300, env=_env())
    if proc.returncode != 0:
        raise RuntimeError(f'{name}: {proc.stderr.strip().splitlines()[-1:]}')
    return float(proc.stdout.strip().splitlines()[-1])


def main():
    """Run (c) and (d) side by side and print the markdown section."""
    _claim_environment()
    repeats = 3
    c = {}
    for name in MEASUREMENTS:
        # each measurement in a fresh process: an executor left behind (the EventsExecutor
        # keeps a thread spinning after shutdown) must not slow the next one
        runs = [_measure_in_subprocess(name) for _ in range(repeats)]
        c[name] = statistics.median(runs)
        print(f'  {name}: {c[name]:.0f} steps/s (median of {repeats})', file=sys.stderr)
    lines = ['## (c) Lockstep over ROS 2: control steps per second', '',
             'Paper scenario, four hops per step (plant -> /clock -> reference_cart -> '
             'reference -> commander -> cmd_vel -> controller -> cmd_wrench -> plant), '
             f'median of {repeats} runs; the floor is a bare rclpy ring of four relay nodes '
             'with the same hops and processes, measured in the same run.', '',
             '| processes | loop [steps/s] | floor [laps/s] | loop / floor | goal >= 0.5 |',
             '|---|---|---|---|---|']
    for procs in ('1 process', '1 process, EventsExecutor', '4 processes'):
        loop, floor = c[f'loop, {procs}'], c[f'bare ring, {procs}']
        ratio = loop / floor
        lines.append(f'| {procs} | {loop:.0f} | {floor:.0f} | {ratio:.2f} | '
                     f"{'met' if ratio >= 0.5 else f'missed by {0.5 - ratio:.2f}'} |")
    lines += ['', 'What limits the loop (a profile of the in-process loop, 500 steps, own time):',
              '']
    lines += profile_one_process()
    lines += ['', 'In one process most of the time is rclpy\'s executor rebuilding its wait '
              'set for every entity of every node on each wake-up (`_wait_for_ready_callbacks`, '
              '`callback_groups.can_execute`, the context managers), then taking and '
              'publishing messages; our code (the core and the message conversions) is a few '
              'percent. A step of the loop wakes 8 message callbacks (clock; reference, '
              'reference/accel, odom; cmd_vel, cmd_accel, odom; cmd_wrench) and publishes 10 '
              'messages, where the ring wakes 4 and publishes 4, and each of our nodes carries '
              'more entities (parameter services, /diagnostics, timers). The loop nodes are '
              'built without rclpy\'s default QoS-event handlers (`loop_node.LoopNode`): with '
              'them, two more waitables per publisher and subscription, this row measured '
              'about 440 steps/s (0.4 of the floor). rclpy\'s experimental EventsExecutor '
              'removes the wait-set cost (the EventsExecutor row; the bare ring gains far more '
              'from it), but it missed timers and ignored SIGTERM here, so the nodes do not '
              'use it.', '',
              'As four processes, the CPU each process uses per step (the four node processes '
              'and the observer share 2 cores):', '']
    cpu = {}
    rate4 = lockstep_four_processes(cpu=cpu)
    total_ms = sum(cpu.values())
    lines += ['| process | CPU per step [ms] |', '|---|---|']
    lines += [f'| {name} | {ms:.2f} |' for name, ms in cpu.items()]
    lines += [f'| all | {total_ms:.2f} |', '',
              f'(a run of {rate4:.0f} steps/s, i.e. {1e3 / rate4:.2f} ms of wall time per step; '
              f'CPU from /proc between step 300 and 200 steps before the end.) The processes '
              f'use {total_ms:.2f} ms of CPU per step together, '
              f'{total_ms / 2:.2f} ms on each of 2 cores if perfectly spread: '
              f'{100 * total_ms / 2 / (1e3 / rate4):.0f} % of the wall time per step. Each '
              'node process pays an executor pass and a message take for each of its 2-3 '
              'inputs and 2-4 publishes per step, where a relay of the ring takes one message '
              'and publishes one. The profile of the commander process under cProfile:', '']
    lines += profile_commander_process()
    hop_loop_ms = 1e3 / (4 * c['loop, 4 processes'])
    hop_ring_ms = 1e3 / (4 * c['bare ring, 4 processes'])
    lines += ['', '## (d) Real time over ROS 2: latency and missed periods', '',
              'Four processes, wall timers; latency = wrench publish time minus the stamp of '
              'the odometry it answers (measured in the controller: odom -> commander -> '
              'cmd_vel -> controller, two hops between processes); a missed period = a plant '
              'tick with no answer yet to the previous odometry. Each rate runs 9 s; the '
              "statistics are the nodes' own over the last 5 s (start-up excluded), read from "
              '/diagnostics. The floor, measured in the same run: a bare rclpy timer stamps a '
              '`std_msgs/Header` at the same rate and gets it back through a relay in another '
              'process (two hops, two process boundaries), same QoS, same 5 s window.', '',
              f'Each cell is the median of {repeats} runs (loop and floor alternating); the '
              'missed share also gives the range over the runs, and the plant tick interval '
              '(p1-p99) shows how well the timer itself keeps the period.', '',
              '| rate [Hz] | loop p50 [ms] | loop p99 [ms] | loop periods | loop missed [%] '
              '(range) | plant tick interval p1-p99 [ms] | floor p50 [ms] | floor p99 [ms] '
              '| floor missed [%] | goal (200 Hz: p99 < 2 ms, < 0.1 % missed) |',
              '|---|---|---|---|---|---|---|---|---|---|']
    d = {}
    for rate in (100, 200, 1000):
        # alternate loop and floor runs, so that both see the same machine
        pairs = [(realtime(rate), realtime_floor(rate)) for _ in range(repeats)]
        r, f = (_median_run([p[i] for p in pairs]) for i in (0, 1))
        d[rate] = (r, f)
        print(f'  realtime {rate} Hz: {r}; floor: {f}', file=sys.stderr)
        goal = ''
        if rate == 200:
            p99_ok, missed_ok = r['p99_ms'] < 2.0, r['missed_pct'] < 0.1
            goal = ('met' if p99_ok and missed_ok else 'missed: ' + '; '.join(
                ([] if p99_ok else [f"p99 {r['p99_ms'] - 2.0:.2f} ms over"])
                + ([] if missed_ok else [f"{r['missed_pct']:.2f} % missed, not < 0.1 %"])))
        lines.append(f"| {rate} | {r['p50_ms']:.3f} | {r['p99_ms']:.3f} | {r['steps']} | "
                     f"{r['missed_pct']:.2f} "
                     f"({r['missed_pct_min']:.2f}-{r['missed_pct_max']:.2f}) "
                     f"| {r['tick_p1_ms']:.2f}-{r['tick_p99_ms']:.2f} "
                     f"| {f['p50_ms']:.3f} | {f['p99_ms']:.3f} | "
                     f"{f['missed_pct']:.2f} | {goal} |")
    r200, f200 = d[200]
    us_cmd, us_ctrl = compute_cost_us()
    lines += ['', 'What limits the latency, from the numbers of this page: the computation is '
              f'not it (the commander step takes {us_cmd:.1f} us and the controller step '
              f'{us_ctrl:.1f} us here, measured in this run). A hop between our nodes costs '
              f'{hop_loop_ms:.2f} ms in the 4-process lockstep loop of (c) '
              '(1 / (4 hops x steps/s)), against '
              f'{hop_ring_ms:.2f} ms between bare relays: the same rclpy wait-set cost per '
              'wake-up that the profile of (c) shows, paid by nodes that carry parameter '
              'services, /diagnostics and timers. The two hops of the real-time path at that '
              f'cost take about {2 * hop_loop_ms:.1f} ms before any scheduling delay, and the '
              'four node processes share the 2 cores with each other and with the observer, so '
              'the tail adds whole scheduler slices. The bare floor at 200 Hz, '
              f"p50 {f200['p50_ms']:.2f} ms and p99 {f200['p99_ms']:.2f} ms, is what rclpy "
              'itself allows here; our loop is at '
              f"{r200['p99_ms'] / f200['p99_ms']:.1f}x the floor's p99. A period is missed "
              'when its answer comes back after the next tick: at 200 Hz that takes a latency '
              'above the 5 ms period (beyond the p99) or a wrench that arrives as the tick is '
              "due (rclpy's executor serves a node's ready timers before its ready "
              'subscriptions, `executors.py`), so the share moves between runs with what else '
              'the two cores do (the range column). At 1 kHz the period (1 ms) is shorter than '
              'two of our hops, so nearly every period is missed by construction (even the '
              'bare floor misses some); the loop stays stable because the controller counts '
              'the dead time in its boundary layer (docs/theory.md, sampled-loop safeguards).']
    print('\n'.join(lines))


if __name__ == '__main__':
    if len(sys.argv) == 3 and sys.argv[1] == '--measure':
        _claim_environment()
        print(MEASUREMENTS[sys.argv[2]]())
        os._exit(0)  # do not wait for an executor thread that never stops
    main()
