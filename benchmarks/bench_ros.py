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


def _env():
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    return env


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


def lockstep_one_process(steps=1500, executor='single'):
    """Measure the steps per second of the in-process bringup (paper scenario)."""
    from mobile_robot_control.nodes.bringup import Loop
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', CONFIG], context=ctx)
    ex = _executor(executor, ctx)
    try:
        loop = Loop(ex, duration_s=steps / 100.0, context=ctx)
        _spin_for(ex, 30.0, until=lambda: loop.plant.started)
        t0, k0 = time.perf_counter(), loop.plant.k
        while not loop.plant.done.done():
            ex.spin_once(timeout_sec=0.1)
        elapsed = time.perf_counter() - t0
        rate = (loop.plant.k - k0) / elapsed
        loop.destroy()
        return rate
    finally:
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


class _OdomTimer(Node):
    """Receive times of ``odom`` messages (an observer off the critical path)."""

    def __init__(self, **kw):
        from nav_msgs.msg import Odometry
        from mobile_robot_control.nodes.common import LOOP_QOS
        super().__init__('bench_observer', **kw)
        self.times = []
        self.create_subscription(Odometry, 'odom',
                                 lambda m: self.times.append(time.perf_counter()), LOOP_QOS)


def lockstep_four_processes(steps=1500):
    """Measure the steps per second of the four nodes as four processes (paper scenario)."""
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
            procs.append(subprocess.Popen(
                [sys.executable, '-m', f'mobile_robot_control.nodes.{node}', '--ros-args',
                 '--params-file', CONFIG, '--log-level', 'warn', *extra], env=_env()))
        _spin_for(ex, 120.0, until=lambda: procs[-1].poll() is not None)
        _spin_for(ex, 0.3)
        t = obs.times
        return (len(t) - 1) / (t[-1] - t[0])
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            p.wait(timeout=10)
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
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=10)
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


def realtime(rate_hz, seconds=9.0):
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
                 '-p', f'control_rate_hz:={float(rate_hz)}', '--log-level', 'error'],
                env=_env()))
        _spin_for(ex, seconds)
        ctrl = diag.latest.get('/dynamic_controller', {})
        plant = diag.latest.get('/plant_simulator', {})
        steps = int(plant.get('periods_last_5s', 0))
        missed = int(plant.get('missed_last_5s', 0))
        return {'p50_ms': float(ctrl.get('latency_p50_ms', 'nan')),
                'p99_ms': float(ctrl.get('latency_p99_ms', 'nan')),
                'steps': steps, 'missed': missed,
                'missed_pct': 100.0 * missed / steps if steps else float('nan')}
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=10)
        diag.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)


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
    lines += ['', 'Most of the time is rclpy\'s executor rebuilding its wait set for every '
              'entity of every node on each wake-up (`_wait_for_ready_callbacks`, '
              '`waitable.__add__`, the event handlers), not our code (the core and the message '
              'conversions are a few percent). A step of the loop wakes 8 message callbacks '
              '(clock; reference, reference/accel, odom; cmd_vel, cmd_accel, odom; cmd_wrench) '
              'and publishes 10 messages, where the ring wakes 4 and publishes 4, and each of '
              'our nodes carries more entities (parameter services, /diagnostics, timers). '
              'rclpy\'s experimental EventsExecutor removes the wait-set cost (the '
              'EventsExecutor row), but it missed timers and ignored SIGTERM here, so the '
              'nodes do not use it.']
    lines += ['', '## (d) Real time over ROS 2: latency and missed periods', '',
              'Four processes, wall timers; latency = wrench publish time minus the stamp of '
              'the odometry it answers (measured in the controller); a missed period = a plant '
              'tick with no answer yet to the previous odometry. Each rate runs 9 s; the '
              "statistics are the nodes' own over the last 5 s (start-up excluded), read from "
              '/diagnostics.', '',
              '| rate [Hz] | p50 [ms] | p99 [ms] | periods | missed | missed [%] |',
              '|---|---|---|---|---|---|']
    for rate in (100, 200, 1000):
        r = realtime(rate)
        print(f'  realtime {rate} Hz: {r}', file=sys.stderr)
        lines.append(f"| {rate} | {r['p50_ms']:.3f} | {r['p99_ms']:.3f} | {r['steps']} | "
                     f"{r['missed']} | {r['missed_pct']:.2f} |")
    lines += ['', 'The latency is two hops (odom -> commander -> cmd_vel -> controller) through '
              'Python callbacks in separate processes on 2 cores shared by 4 nodes and the '
              'observer; DESIGN measured 0.7 ms median for one rclpy round trip (two hops) '
              'here, so a p99 under 2 ms at 200 Hz leaves no room for the scheduling of four '
              'busy Python processes on two cores: the tail is the operating system '
              'scheduler, not the computation (measured with timeit: the controller step '
              'takes about 16 us, the commander step 5 us). At 1 kHz the four Python '
              'processes cannot keep the period.']
    print('\n'.join(lines))


if __name__ == '__main__':
    if len(sys.argv) == 3 and sys.argv[1] == '--measure':
        print(MEASUREMENTS[sys.argv[2]]())
        os._exit(0)  # do not wait for an executor thread that never stops
    main()
