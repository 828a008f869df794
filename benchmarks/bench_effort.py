# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The effort chain at the robot's rate; prints a markdown section.

A ros2_control robot closes the loop through ``joint_states`` -> wheel_odometry -> ``odom``
-> kinematic_commander -> ``cmd_vel`` -> dynamic_controller -> ``effort_controller/commands``
(``config/ros2_control/robot.yaml``, real time, the command envelope in the loop), with
reference_cart as the reference source. The hardware is a stand-in
(``hardware_standin.py``, a process of its own: ``joint_states`` on a wall timer, the efforts
read back and applied to two wheel inertias, as joint_state_broadcaster and
JointGroupEffortController do); it measures the latency from a joint state's stamp to the
effort that answers it and the missed periods (a tick whose previous state has no answer).

Rows: the four nodes in one process on one executor (``effort_chain.py``, the way a robot's
bring-up composes them) at 500 Hz and 1 kHz, their messages through the middleware and on
the intra-process bus (``--intra-process``), and as processes of their own (the three of the
chain, and the reference source) at 200 Hz, each with its goal; without a goal, the one
process through the middleware at 1 kHz under ``SCHED_FIFO`` (``realtime_priority``; the
stand-in and the floor too), as ros2_control runs its controller manager. The floor,
measured in the same run, alternating with the chain: bare rclpy relays with the same hops,
message types, topics, processes and QoS (``effort_ring.py``), driven by the same stand-in.
Each cell pools ``--repeats`` runs of ``--seconds`` each (after a warm-up); the missed share
also gives each run's.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
ROBOT = os.path.join(REPO, 'config', 'ros2_control', 'robot.yaml')
NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'wheel_odometry')
ROLES = ('reference', 'commander', 'controller', 'odometry')
sys.path.insert(0, HERE)
# (label, processes of the chain, rate [Hz], goal: (p99 / floor's at most, missed % below),
# SCHED_FIFO priority of every process, the stand-in's and the floor's too: 0 none)
ROWS = [('one process', 1, 500, (1.3, 0.1), 0),
        ('one process', 1, 1000, (None, 0.5), 0),
        ('one process, `--intra-process`', 'intra', 500, (1.3, 0.1), 0),
        ('one process, `--intra-process`', 'intra', 1000, (None, 0.5), 0),
        ('three processes', 3, 200, (1.3, 0.1), 0),
        ('one process, realtime_priority 20', 1, 1000, None, 20)]
FIFO = 20


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def _cpu_s(pid):
    """Return the CPU time [s] (user + system) a process has used, from /proc (0: gone)."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def commands(kind, processes, rate, priority=0):
    """Return the command lines of the chain (``loop``) or of its floor, as processes."""
    py = sys.executable
    if kind == 'loop':
        ros = ['--ros-args', '--params-file', ROBOT, '-p', f'control_rate_hz:={float(rate)}',
               '--log-level', 'fatal', '-p', f'realtime_priority:={priority}']
        if processes in (1, 'intra'):
            intra = ['--intra-process'] if processes == 'intra' else []
            return [[py, os.path.join(HERE, 'effort_chain.py'), *intra, *ros]]
        return [[py, '-m', f'mobile_robot_control.nodes.{n}', *ros] for n in NODES]
    ring = (['chrt', '-f', str(priority)] if priority else []) + [
        py, os.path.join(HERE, 'effort_ring.py')]
    if processes in (1, 'intra'):
        return [ring + ['all', '--rate', str(rate)]]
    return [ring + [role, '--rate', str(rate)] for role in ROLES]


def run(kind, processes, rate, seconds, warmup, priority=0):
    """Run the chain or its floor once, driven by the stand-in; return what it measured."""
    from bench_ros import _env, _stop
    env = _env()
    procs = [subprocess.Popen(c, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for c in commands(kind, processes, rate, priority)]
    try:
        chrt = ['chrt', '-f', str(priority)] if priority else []
        standin = subprocess.Popen(
            chrt + [sys.executable, os.path.join(HERE, 'hardware_standin.py'), '--rate',
                    str(rate), '--seconds', str(seconds), '--warmup', str(warmup)],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # the window starts when the stand-in says so: the CPU of every process from there
        line = ''
        for line in standin.stderr:   # its log lines, then 'measuring' (or its end)
            if line.startswith('measuring'):
                break
        t0 = time.monotonic()
        c0 = [_cpu_s(p.pid) for p in procs] + [_cpu_s(standin.pid)]
        time.sleep(max(0.0, seconds - 0.5))
        c1 = [_cpu_s(p.pid) for p in procs] + [_cpu_s(standin.pid)]
        t1 = time.monotonic()
        out, err = standin.communicate(timeout=120)
        if standin.returncode != 0 or not line.startswith('measuring'):
            raise RuntimeError(f'{kind} {processes} {rate} Hz: the stand-in: '
                               f'{(line + err + out).strip()[-300:]}')
        res = json.loads(out.strip().splitlines()[-1])
        res['cpu_ms_per_period'] = [(b - a) / ((t1 - t0) * rate) * 1e3
                                    for a, b in zip(c0, c1)]
        return res
    finally:
        _stop(procs)


def pooled(runs):
    """Return the pooled statistics of several runs."""
    lat = np.concatenate([np.asarray(r['latencies_ms'], dtype=float) for r in runs])
    ticks = np.concatenate([np.asarray(r['tick_ms'], dtype=float) for r in runs])
    periods = sum(r['periods'] for r in runs)
    missed = sum(r['missed'] for r in runs)
    cpu = np.array([r['cpu_ms_per_period'] for r in runs])
    return {'p50': float(np.percentile(lat, 50)), 'p99': float(np.percentile(lat, 99)),
            'periods': periods, 'missed_pct': 100.0 * missed / max(1, periods),
            'missed_range': [100.0 * r['missed'] / max(1, r['periods']) for r in runs],
            'tick_p1': float(np.percentile(ticks, 1)), 'tick_p99': float(np.percentile(ticks, 99)),
            'cpu': [float(statistics.median(c)) for c in cpu.T]}


def _goal_name(label, rate, goal):
    ratio_max, missed_max = goal
    return (f'effort chain, {label}, {rate} Hz: '
            + (f'p99 <= {ratio_max:g}x the floor\'s, ' if ratio_max is not None else '')
            + f'< {missed_max:g} % missed')


def goal_text(loop, floor, goal):
    """Return ``(met, text)`` of a row's goal."""
    ratio_max, missed_max = goal
    parts, met = [], True
    if ratio_max is not None:
        ratio = loop['p99'] / floor['p99']
        ok = ratio <= ratio_max
        met &= ok
        parts.append(f'p99 {ratio:.2f}x the floor\'s (<= {ratio_max:g}x: '
                     f"{'met' if ok else 'missed'})")
    ok = loop['missed_pct'] < missed_max
    met &= ok
    parts.append(f"{loop['missed_pct']:.2f} % missed (< {missed_max:g} %: "
                 f"{'met' if ok else 'missed'})")
    return met, '; '.join(parts)


def main(argv=None):
    """Measure every row, the chain and its floor alternating; print the markdown section."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--repeats', type=int, default=2, help='runs per cell (pooled)')
    ap.add_argument('--seconds', type=float, default=8.0, help='measured time of a run [s]')
    ap.add_argument('--warmup', type=float, default=2.0, help='unmeasured time first [s]')
    ap.add_argument('--goals', default=None, help='append the goals met/missed (JSON lines)')
    args, _ = ap.parse_known_args(argv)
    from bench_ros import _claim_environment
    _claim_environment()
    cells = {}
    for label, processes, rate, _, prio in ROWS:
        for kind in ('loop', 'floor'):
            cells[(processes, rate, prio, kind)] = []
    for r in range(args.repeats):
        for label, processes, rate, _, prio in ROWS:
            for kind in ('loop', 'floor'):
                try:
                    res = run(kind, processes, rate, args.seconds, args.warmup, prio)
                except (RuntimeError, subprocess.TimeoutExpired, ValueError) as e:
                    log(f'  run {r + 1}: {label}, {rate} Hz, {kind}: not measured: {e}')
                    continue
                cells[(processes, rate, prio, kind)].append(res)
                log(f'  run {r + 1}: {label}, {rate} Hz, {kind}: {res["missed"]} of '
                    f'{res["periods"]} missed, p99 '
                    f'{np.percentile(res["latencies_ms"], 99):.3f} ms')
    lines = ['## The effort chain at the robot\'s rate (ros2_control)', '',
             'joint_states -> wheel_odometry -> odom -> kinematic_commander -> cmd_vel -> '
             'dynamic_controller -> effort_controller/commands, real time '
             '(`config/ros2_control/robot.yaml`: the effort interface, the command envelope in '
             'the loop), reference_cart the reference source; a hardware stand-in '
             '(`benchmarks/hardware_standin.py`, its own process) publishes joint_states on a '
             'wall timer and applies the efforts it reads back to two wheel inertias. Latency: '
             'receive time of an effort minus the stamp of the joint state it answers; missed: '
             'a tick whose previous state has no answer yet. Floor: bare rclpy relays with the '
             'same hops, message types, processes and QoS (`benchmarks/effort_ring.py`), the same '
             f'stand-in, alternating with the chain. Each cell pools {args.repeats} runs of '
             f'{args.seconds:g} s (after {args.warmup:g} s of warm-up).', '',
             '| chain | rate [Hz] | p50 [ms] | p99 [ms] | missed [%] (runs) | floor p50 [ms] | '
             'floor p99 [ms] | floor missed [%] | stand-in tick p1-p99 [ms] | goal |',
             '|---|---|---|---|---|---|---|---|---|---|']
    cpu_rows, goals = [], []
    for label, processes, rate, goal, prio in ROWS:
        if not cells[(processes, rate, prio, 'loop')] or not cells[(processes, rate, prio,
                                                                    'floor')]:
            lines.append(f'| {label} | {rate} | n/a | | | | | | | not measured (see the '
                         'progress log) |')
            if goal is not None:
                goals.append((_goal_name(label, rate, goal), False))
            continue
        loop = pooled(cells[(processes, rate, prio, 'loop')])
        floor = pooled(cells[(processes, rate, prio, 'floor')])
        if goal is None:
            met, text = None, (f"{loop['missed_pct']:.2f} % missed, p99 "
                               f"{loop['p99'] / floor['p99']:.2f}x the floor's")
        else:
            met, text = goal_text(loop, floor, goal)
            goals.append((_goal_name(label, rate, goal), met))
        runs = ', '.join(f'{x:.2f}' for x in loop['missed_range'])
        lines.append(f"| {label} | {rate} | {loop['p50']:.3f} | {loop['p99']:.3f} | "
                     f"{loop['missed_pct']:.2f} ({runs}) | {floor['p50']:.3f} | "
                     f"{floor['p99']:.3f} | {floor['missed_pct']:.2f} | "
                     f"{loop['tick_p1']:.2f}-{loop['tick_p99']:.2f} | "
                     + ('' if met is None else '**met**: ' if met else '**missed**: ')
                     + f'{text} |')
        cpu_rows.append((label, rate, loop['cpu'], floor['cpu']))
    lines += ['', 'CPU per period of each process over the measured window [ms] (the chain\'s, '
              'then the floor\'s; the last number is the stand-in\'s):', '',
              '| chain | rate [Hz] | chain processes | floor processes |', '|---|---|---|---|']
    for label, rate, a, b in cpu_rows:
        fmt = (lambda xs: ' + '.join(f'{x:.3f}' for x in xs[:-1]) + f' (stand-in {xs[-1]:.3f})')
        lines.append(f'| {label} | {rate} | {fmt(a)} | {fmt(b)} |')
    lines += ['', f'`realtime_priority {FIFO}`: every thread of the chain\'s process under '
              f'`SCHED_FIFO` {FIFO} (`nodes/executor.py`), and of the stand-in\'s and the '
              'floor\'s (`chrt`), as ros2_control runs its controller manager.']
    print('\n'.join(lines))
    from run_all import write_goals
    write_goals(args.goals, 'effort chain', goals)
    return 0


if __name__ == '__main__':
    sys.exit(main())
